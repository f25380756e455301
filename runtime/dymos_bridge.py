"""A flown eclimb trajectory as the initial guess of a Dymos phase.

:func:`set_dymos_guess` takes what :func:`eclimb.fly` returns (a Dataset over ``t`` whose
variables carry CF/UDUNITS ``units`` attributes, ``"m s-1"``) and sets a Dymos phase's
time, states and controls from it, interpolated at the phase's own nodes and converted
to the units the phase declares.

Dymos and OpenMDAO are imported inside the function only (the ``dymos`` extra:
``pip install "eclimb[dymos]"``), so ``import eclimb`` never needs them.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

import numpy as np

from .errors import OptionError

__all__ = ["set_dymos_guess", "openmdao_units", "min_time_climb_problem", "MIN_TIME_CLIMB_END"]

#: The end of Dymos' minimum-time-climb example: altitude [m], Mach [1], flight-path angle [rad].
MIN_TIME_CLIMB_END = {"h": 20000.0, "mach": 1.0, "gam": 0.0}

#: One factor of a CF/UDUNITS unit string: a name and an optional integer exponent
#: ("s-1", "m3", "m^2").
_FACTOR = re.compile(r"^([A-Za-z_]+)\^?(-?\d+)?$")


def openmdao_units(units: str | None) -> str | None:
    """The OpenMDAO spelling of a CF/UDUNITS unit string: ``"m s-1"`` -> ``"m/s"``,
    ``"kg m-3"`` -> ``"kg/m**3"``, ``"m3"`` -> ``"m**3"``; ``"1"`` (dimensionless) and
    ``None`` -> None (no units). A string that is not a product of powers of names
    (``"m/s"``, already OpenMDAO's) is returned as it is."""
    if units is None or units.strip() in ("", "1"):
        return None
    num, den = [], []
    for token in units.split():
        match = _FACTOR.match(token)
        if match is None:
            return units if len(units.split()) == 1 else _bad_units(units)
        name, power = match.group(1), int(match.group(2) or 1)
        side = num if power > 0 else den
        side.append(name if abs(power) == 1 else f"{name}**{abs(power)}")
    if not num and not den:
        return None
    out = "*".join(num) or "1"
    for name in den:
        out += f"/{name}"
    return out


def _bad_units(units: str):
    raise OptionError(f"units {units!r}: not a CF/UDUNITS product of powers ('m s-1', 'kg m-3')")


def set_dymos_guess(phase, trajectory, states: Mapping[str, str] | None = None,
                    controls: Mapping[str, str] | None = None, *, time: bool = True) -> None:
    """Set a Dymos phase's initial guess from a flown trajectory. Call it after
    ``problem.setup()`` (and before ``run_driver``/``dymos.run_problem``).

    The phase's time is set to the trajectory's (initial ``t[0]``, duration
    ``t[-1] - t[0]``); each state and control is interpolated linearly in time at the
    phase's own nodes (the transcription's state and control input nodes, through
    Dymos' ``Phase.set_state_val`` / ``set_control_val``), the trajectory's span mapped
    onto the phase's, after conversion from the trajectory's ``units`` attribute
    (CF/UDUNITS, see :func:`openmdao_units`) to the units the phase declares for it
    (with OpenMDAO's unit conversion), and clipped into the ``lower``/``upper`` bounds the
    phase declares for it (a flight that arrives a centimetre above an altitude bound would
    otherwise be an invalid design variable). A variable without a ``units`` attribute, or
    a phase variable without units, is set unconverted.

    Parameters
    ----------
    phase : dymos.Phase
        A phase of a problem that has been set up.
    trajectory : xarray.Dataset
        One flight over ``t``, as :func:`eclimb.fly` returns it, or one case of
        :func:`eclimb.fly_batch` (``t`` over ``step``, its NaN padding dropped): 1-D
        variables over the dimension of ``t``, with ``units`` attributes.
    states, controls : mapping of str to str, optional
        Dymos name -> trajectory variable, e.g. for Dymos' minimum-time-climb example
        ``states={"r": "range", "h": "h", "v": "V", "gam": "gamma", "m": "m"}``,
        ``controls={"alpha": "alpha"}``. Phase variables not named keep their values.
    time : bool
        Set the phase's initial time and duration from the trajectory (default). With
        False the phase keeps its own times and the trajectory is stretched onto them.

    Raises
    ------
    ValueError
        For a trajectory without ``t`` (or with fewer than two times, or times not
        increasing), a name not in the trajectory or not over t's dimension, non-finite
        values, a state or control the phase does not have, units that do not convert.
    RuntimeError
        If the phase's problem has not been set up.
    ImportError
        If dymos or openmdao is not installed.
    """
    try:  # the phase is Dymos' (its set_*_val methods do the interpolation); the units are OpenMDAO's
        from openmdao.utils.units import convert_units, is_compatible, valid_units
    except ImportError as exc:
        raise ImportError(f"set_dymos_guess needs dymos and openmdao ({exc}): pip install 'eclimb[dymos]'") from None

    states = dict(states or {})
    controls = dict(controls or {})
    if "t" not in trajectory.variables:
        raise OptionError("trajectory has no 't': expected a flight over t, as eclimb.fly returns it")
    t_var = trajectory["t"]
    if t_var.ndim != 1:
        raise OptionError(f"trajectory['t'] has dims {t_var.dims}: expected one flight (select a case of a batch)")
    rows = np.isfinite(np.asarray(t_var.values, dtype=float))  # a fly_batch case is padded with NaN
    if getattr(phase, "_problem_meta", None) is None:
        raise RuntimeError(f"phase {_phase_name(phase)}: call set_dymos_guess after problem.setup()")

    def convert(values, units, target, what):
        src = openmdao_units(units)
        if units is None or target is None:  # nothing to convert from or to
            return values
        if (src is None) != (target == "unitless"):  # "1" against units, or units against "unitless"
            raise OptionError(f"{what}: the trajectory's units {units!r} do not convert to the phase's {target!r}")
        if src is None:
            return values
        if not valid_units(src):
            raise OptionError(f"{what}: the trajectory's units {units!r} (OpenMDAO {src!r}) are not known to OpenMDAO")
        if not is_compatible(src, target):
            raise OptionError(f"{what}: the trajectory's units {units!r} do not convert to the phase's {target!r}")
        return convert_units(values, src, target)

    def values(var, target, what):
        if var not in trajectory.variables:
            raise OptionError(f"{what}: {var!r} is not a variable of the trajectory (it has: "
                              f"{', '.join(sorted(map(str, trajectory.data_vars)))})")
        da = trajectory[var]
        if da.dims != t_var.dims:
            raise OptionError(f"{what}: trajectory[{var!r}] has dims {da.dims}: expected {t_var.dims}, as t")
        vals = np.asarray(da.values, dtype=float)[rows]
        if not np.all(np.isfinite(vals)):
            raise OptionError(f"{what}: trajectory[{var!r}] has non-finite values")
        return convert(vals, da.attrs.get("units"), target, what)

    # Check everything before setting anything: a refused guess leaves the phase as it was.
    t_units = phase.time_options["units"]
    t = values("t", t_units, "time")
    if t.size < 2 or not np.all(np.diff(t) > 0):
        raise OptionError("trajectory['t']: expected at least two increasing times")
    todo = []
    for kind, names, options in (("state", states, phase.state_options), ("control", controls, phase.control_options)):
        for name, var in names.items():
            if name not in options:
                have = ", ".join(options) or "none"
                raise OptionError(f"{kind} {name!r}: phase {_phase_name(phase)} has no such {kind} "
                                  f"(its {kind}s: {have})")
            units = options[name]["units"]
            vals = values(var, units, f"{kind} {name!r} (from {var!r})")
            # into the bounds the phase declares (in its units): a guess outside them is an
            # invalid design variable to OpenMDAO, e.g. a flight arriving 1 cm above h's bound
            lower, upper = options[name]["lower"], options[name]["upper"]
            vals = np.clip(vals, -np.inf if lower is None else lower, np.inf if upper is None else upper)
            todo.append((kind, name, vals, units))

    if time:
        phase.set_time_val(initial=float(t[0]), duration=float(t[-1] - t[0]), units=t_units)
    for kind, name, vals, units in todo:
        setter = phase.set_state_val if kind == "state" else phase.set_control_val
        setter(name, vals, time_vals=t, units=units)


def _phase_name(phase) -> str:
    return repr(getattr(phase, "pathname", "") or getattr(phase, "name", "") or type(phase).__name__)


def min_time_climb_problem(transcription: str = "radau", segments: int = 15, order: int = 3, maxiter: int = 500,
                           tol: float = 1e-6, end: Mapping[str, float] | None = None):
    """Bryson's minimum time to climb (the F-4 to 20 km, Mach 1, level) as Dymos' own
    example poses it, with scipy's SLSQP, set up: ``(problem, phase)``.

    ``end`` changes the final boundary constraints (keys of :data:`MIN_TIME_CLIMB_END`:
    ``h`` [m], ``mach`` [1], ``gam`` [rad]); the altitude bound is then the larger of
    20 km and the end altitude. The start (and its mass) is set with the initial guess.

    The ODE is Dymos' (``dymos.examples.min_time_climb``, imported); the states are
    ``r h v gam m`` and the control ``alpha`` (deg), as :func:`set_dymos_guess` maps them
    from an eclimb trajectory (``{"r": "range", "h": "h", "v": "V", "gam": "gamma", "m":
    "m"}``, ``{"alpha": "alpha"}``). For benchmarks and tests of the bridge; needs the
    ``dymos`` extra.
    """
    import dymos as dm
    import openmdao.api as om
    from dymos.examples.min_time_climb.min_time_climb_ode import MinTimeClimbODE

    end = {**MIN_TIME_CLIMB_END, **(end or {})}
    unknown = sorted(set(end) - set(MIN_TIME_CLIMB_END))
    if unknown:
        raise OptionError(f"end: unknown {unknown}; expected some of {sorted(MIN_TIME_CLIMB_END)}")
    h_top = max(20000.0, float(end["h"]))
    p = om.Problem(reports=False)
    p.driver = om.ScipyOptimizeDriver(optimizer="SLSQP", maxiter=maxiter, tol=tol, disp=False)
    p.driver.declare_coloring(show_summary=False)
    tx = {"radau": dm.Radau, "gauss-lobatto": dm.GaussLobatto}[transcription](num_segments=segments, order=order)
    traj = p.model.add_subsystem("traj", dm.Trajectory())
    phase = traj.add_phase("phase0", dm.Phase(ode_class=MinTimeClimbODE, transcription=tx))
    phase.set_time_options(fix_initial=True, duration_bounds=(50, 400), duration_ref=100.0)
    phase.add_state("r", fix_initial=True, lower=0, upper=1.0e6, ref=1.0e3, defect_ref=1.0e3, units="m",
                    rate_source="flight_dynamics.r_dot")
    phase.add_state("h", fix_initial=True, lower=0, upper=h_top, ref=20000, defect_ref=20000, units="m",
                    rate_source="flight_dynamics.h_dot", targets=["h"])
    phase.add_state("v", fix_initial=True, lower=10.0, ref=1.0e2, defect_ref=1.0e2, units="m/s",
                    rate_source="flight_dynamics.v_dot", targets=["v"])
    phase.add_state("gam", fix_initial=True, lower=-1.5, upper=1.5, ref=1.0, defect_ref=1.0, units="rad",
                    rate_source="flight_dynamics.gam_dot", targets=["gam"])
    phase.add_state("m", fix_initial=True, lower=10.0, upper=1.0e5, ref=10000, defect_ref=10000, units="kg",
                    rate_source="prop.m_dot", targets=["m"])
    phase.add_control("alpha", units="deg", lower=-8.0, upper=8.0, scaler=1.0, rate_continuity=True,
                      rate_continuity_scaler=100.0, rate2_continuity=False, targets=["alpha"])
    phase.add_parameter("S", val=49.2386, units="m**2", opt=False, targets=["S"])
    phase.add_parameter("Isp", val=1600.0, units="s", opt=False, targets=["Isp"])
    phase.add_parameter("throttle", val=1.0, opt=False, targets=["throttle"])
    phase.add_boundary_constraint("h", loc="final", equals=end["h"], scaler=1.0e-3)
    phase.add_boundary_constraint("aero.mach", loc="final", equals=end["mach"])
    phase.add_boundary_constraint("gam", loc="final", equals=end["gam"])
    phase.add_path_constraint(name="h", lower=100.0, upper=h_top, ref=20000)
    phase.add_path_constraint(name="aero.mach", lower=0.1, upper=1.8)
    phase.add_objective("time", loc="final", ref=1.0)
    p.model.linear_solver = om.DirectSolver()
    p.setup(check=False)
    return p, phase
