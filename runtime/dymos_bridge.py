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

__all__ = ["set_dymos_guess", "openmdao_units"]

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
    raise ValueError(f"units {units!r}: not a CF/UDUNITS product of powers ('m s-1', 'kg m-3')")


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
    (with OpenMDAO's unit conversion). A variable without a ``units`` attribute, or a
    phase variable without units, is set unconverted.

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
        raise ValueError("trajectory has no 't': expected a flight over t, as eclimb.fly returns it")
    t_var = trajectory["t"]
    if t_var.ndim != 1:
        raise ValueError(f"trajectory['t'] has dims {t_var.dims}: expected one flight (select a case of a batch)")
    rows = np.isfinite(np.asarray(t_var.values, dtype=float))  # a fly_batch case is padded with NaN
    if getattr(phase, "_problem_meta", None) is None:
        raise RuntimeError(f"phase {_phase_name(phase)}: call set_dymos_guess after problem.setup()")

    def convert(values, units, target, what):
        src = openmdao_units(units)
        if units is None or target is None:  # nothing to convert from or to
            return values
        if (src is None) != (target == "unitless"):  # "1" against units, or units against "unitless"
            raise ValueError(f"{what}: the trajectory's units {units!r} do not convert to the phase's {target!r}")
        if src is None:
            return values
        if not valid_units(src):
            raise ValueError(f"{what}: the trajectory's units {units!r} (OpenMDAO {src!r}) are not known to OpenMDAO")
        if not is_compatible(src, target):
            raise ValueError(f"{what}: the trajectory's units {units!r} do not convert to the phase's {target!r}")
        return convert_units(values, src, target)

    def values(var, target, what):
        if var not in trajectory.variables:
            raise ValueError(f"{what}: {var!r} is not a variable of the trajectory (it has: "
                             f"{', '.join(sorted(map(str, trajectory.data_vars)))})")
        da = trajectory[var]
        if da.dims != t_var.dims:
            raise ValueError(f"{what}: trajectory[{var!r}] has dims {da.dims}: expected {t_var.dims}, as t")
        vals = np.asarray(da.values, dtype=float)[rows]
        if not np.all(np.isfinite(vals)):
            raise ValueError(f"{what}: trajectory[{var!r}] has non-finite values")
        return convert(vals, da.attrs.get("units"), target, what)

    # Check everything before setting anything: a refused guess leaves the phase as it was.
    t_units = phase.time_options["units"]
    t = values("t", t_units, "time")
    if t.size < 2 or not np.all(np.diff(t) > 0):
        raise ValueError("trajectory['t']: expected at least two increasing times")
    todo = []
    for kind, names, options in (("state", states, phase.state_options), ("control", controls, phase.control_options)):
        for name, var in names.items():
            if name not in options:
                have = ", ".join(options) or "none"
                raise ValueError(f"{kind} {name!r}: phase {_phase_name(phase)} has no such {kind} (its {kind}s: {have})")
            units = options[name]["units"]
            todo.append((kind, name, values(var, units, f"{kind} {name!r} (from {var!r})"), units))

    if time:
        phase.set_time_val(initial=float(t[0]), duration=float(t[-1] - t[0]), units=t_units)
    for kind, name, vals, units in todo:
        setter = phase.set_state_val if kind == "state" else phase.set_control_val
        setter(name, vals, time_vals=t, units=units)


def _phase_name(phase) -> str:
    return repr(getattr(phase, "pathname", "") or getattr(phase, "name", "") or type(phase).__name__)
