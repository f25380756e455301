"""Fly a mission with a table: the energy-state path tracked on the full equations, its
transitions flown, the end reached (docs/method.md: Jumps, Transitions, Flying; issue: the runtime).

:func:`fly` flies one mission and returns its trajectory as an ``xarray.Dataset``;
:func:`fly_batch` flies many. The numerical work is in :mod:`eclimb.runtime.guidance`
(compiled with numba where it is installed), the table at the mission's K in
:mod:`eclimb.runtime.guide`; this module checks the inputs, orchestrates the flight's
segments (the climb, the terminal manoeuvre) and writes the result.
"""

from __future__ import annotations

import math
import os
import warnings
from typing import Iterable, NamedTuple

import numpy as np
import xarray as xr

from .constants import EARTH_RADIUS
from .earth import energy_height_s
from .eom import OBJECTIVES
from .errors import MissionError, OptionError, TableError, show_value
from .guidance import (BRANCH, BUFFER_FULL, DEPARTURE, END, PAIR_DEP, PAIR_N1, PAIR_OK, PHASES, R_ALPHA, R_COST,
                       R_E, R_FLYING, R_GAMMA, R_H, R_M, R_PASSED, R_PHASE, R_T, R_V, R_VOLUME, RECORD_COLUMNS, REJOIN,
                       STATE, STOP_REASONS, TERMINAL, ZOOM_ALPHA_CAP, ZOOM_GAMMA, ZOOM_H, ZOOM_LEVEL, ZOOM_PULL,
                       ZOOM_REAIM, ZOOM_SIZE, Guide, Params, energy_state_prediction, fly_segment, guide_at, jump_at,
                       next_jump)
from .guide import Guidance, _pair_index
from .mission import Mission, default_mission, load_mission
from .prepared import _guidance
from .schema import flag_attrs
from .table_vehicle import check_vehicle_sha256
from .vehicle import Vehicle

__all__ = ["fly", "fly_batch", "FlightSettings", "TRAJECTORY_VARIABLES"]

#: Trajectory variables: units and long name.
TRAJECTORY_VARIABLES = {
    "h": ("m", "altitude"),
    "V": ("m s-1", "speed relative to the Earth"),
    "gamma": ("rad", "flight-path angle"),
    "m": ("kg", "mass"),
    "E": ("m", "energy height, h R/(R+h) + V^2/(2 g_s)"),
    "mach": ("1", "Mach number"),
    "alpha": ("rad", "angle of attack"),
    "pi_a": ("1", "air-breather throttle"),
    "pi_r": ("1", "rocket throttle"),
    "n": ("1", "load factor (L + T_gamma)/(m g)"),
    "q": ("Pa", "dynamic pressure"),
    "range": ("m", "ground range"),
    "fuel_used": ("kg", "fuel and propellant burned"),
    "fuel_volume_used": ("m3", "volume of fuel and propellant burned"),
    "cost": ("kg", "cost: fuel + K x volume (s for the time objective)"),
}

TRANSITION_MODES = ("auto", "table", "track")

#: Rows of a flight's record buffer at first (it doubles when full).
_BUFFER_ROWS = 4096

#: Tolerances of the terminal zoom's start search: the arrival speed (the end is met
#: within 2 m/s; the miss has steps of a few tenths of a m/s where a step of the flight
#: moves across an event), and the bracket of the start energy. [m s-1], [m]
_ZOOM_SPEED_TOLERANCE = 0.5
_ZOOM_ENERGY_TOLERANCE = 1.0

#: The departures a flight tries from its own state before each transition (FlightSettings
#: ``search``): departure energies ``E_d + f (Ē − E_d)`` around the table's E_d, then first-
#: arc load factors n1 + dn around the table's (the other sign for a climb), each flown to
#: the energy ``Ē + _DEPARTURE_COMMON (Ē − E_d)`` past the rejoin. [1]
_DEPARTURE_OFFSETS = (-0.3, 0.0, 0.3)
_DEPARTURE_N1 = (-0.1, 0.1)
_DEPARTURE_COMMON = 1.5

#: The terminal manoeuvres a flight tries (FlightSettings ``search``), as changes of the
#: settings: the pull-up's load factor (a factor), its α cap [deg] and the push-over's
#: level (added); the first is the settings' own.
_ZOOM_CANDIDATES = ((1.0, 0.0, 0.0), (1.0, -1.0, 0.0), (0.75, 0.0, 0.0), (1.0, 0.0, 0.3))

#: A terminal candidate's trial is abandoned where its cost passes the cheapest manoeuvre
#: met so far by this fraction of that manoeuvre's own cost (from its start to the end):
#: another start energy may still make it cheaper, a manoeuvre that costly cannot be. [1]
_ZOOM_BOUND_MARGIN = 0.5

#: Step of the scan for the zoom's start energy, as a fraction of the end energy. [1]
_ZOOM_SCAN_STEP = 0.03

#: A target point is met within these: altitude [m], speed [m s-1], path angle [rad].
_END_TOLERANCES = (50.0, 2.0, math.radians(0.5))

#: How far from an energy or orbit end's energy a flight may stop and be "ok" (the last
#: step lands on it within a millimetre or so); farther is "end_missed". [m]
_END_ENERGY_TOLERANCE = 1.0


class FlightSettings(dict):
    """Numerical settings of a flight (a dict; the defaults below).

    ``dt`` [s] the RK4 step, controls held over each step (a guidance update rate); 0
    (the default) chooses by the mission's end: 0.5 s for a target point, 1 s for an
    energy or an orbit. Measured (benchmarks/bench_fly.py): halving 1 s changes the ssto
    ascent's time and fuel by about 0.01 %; the F-4's zoom to its target point needs
    0.5 s for that (1 s → 0.5 s: 0.37 %; 0.5 s → 0.25 s: 0.06 %);
    ``omega`` [rad s-1] and ``zeta`` the tracking loop's bandwidth and damping;
    ``max_correction_deg`` the limit of its altitude term; ``t_max`` [s];
    ``smoothing_m`` [m] the half-width of the energy window the tracked h* is averaged
    over (never across a jump; 0: none);
    the terminal manoeuvre (docs/method.md, Flying a mission): ``zoom_pull`` the pull-up's
    load factor, ``zoom_alpha_cap_deg`` its angle-of-attack cap, ``zoom_level`` the load
    factor of the levelling arc at which the pull-up ends, ``zoom_reaim`` the fraction of
    the arc's speed change below which its load factor is held, ``zoom_start`` and
    ``zoom_above`` the lowest and highest start energies tried, as fractions of the end
    energy below and above it (2 g capped at 4° and levelled from −0.3 g flew the F-4's
    standard climb fastest of a grid of 1.5-4 g, 3-8° and −1..0.6 g, by 0.3-8 s);
    ``search`` (True or False): choose each transition's departure and the terminal
    manoeuvre at run time from the aircraft's own state (a few candidates flown, the
    cheapest kept; the result's ``departure`` and ``terminal`` say what was chosen), or
    fly the fixed laws (the table's departure; the settings' zoom), the fastest;
    ``search_dt`` [s] the step of the searches' trial flights where it is coarser than
    ``dt`` (the candidate chosen is flown again at ``dt``; the zoom's start re-solved).
    """

    DEFAULTS = {"dt": 0.0, "omega": 0.15, "zeta": 0.8, "max_correction_deg": 10.0, "t_max": 20000.0,
                "smoothing_m": 500.0, "zoom_pull": 2.0, "zoom_alpha_cap_deg": 4.0, "zoom_level": -0.3,
                "zoom_reaim": 0.01, "zoom_start": 0.75, "zoom_above": 0.05, "search": True, "search_dt": 1.0}

    #: Settings that are switches (True or False); the others are numbers.
    SWITCHES = ("search",)

    def __init__(self, **changes):
        unknown = sorted(set(changes) - set(self.DEFAULTS))
        if unknown:
            raise OptionError(f"settings: unknown {unknown}; expected some of {sorted(self.DEFAULTS)}")
        super().__init__({**self.DEFAULTS, **changes})
        for key, value in self.items():
            if key in self.SWITCHES:
                if not isinstance(value, (bool, np.bool_)):
                    raise OptionError(f"settings: {key}={value!r} must be True or False")
                continue
            least = -math.inf if key == "zoom_level" else 0.0 if key in ("dt", "smoothing_m") else math.ulp(0.0)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value)
                                               and value >= least):
                what = "a finite number" if least == -math.inf else ">= 0" if least == 0 else "> 0"
                raise OptionError(f"settings: {key}={value!r} must be a number {what}".replace("number a ", ""))
        if self["zoom_reaim"] >= 1.0:
            raise OptionError(f"settings: zoom_reaim={self['zoom_reaim']!r} must be a fraction below 1")


# --------------------------------------------------------------------------------------
# Checks


def _as_mission(mission, table: xr.Dataset) -> Mission:
    if mission is None:
        return default_mission(table.attrs["vehicle"])
    if isinstance(mission, Mission):
        return mission
    if isinstance(mission, dict):
        return Mission.from_dict(mission)
    if isinstance(mission, (str, os.PathLike)):
        return load_mission(mission)
    raise MissionError(f"mission={show_value(mission)}: expected a Mission, a mission file's path or its dict "
                       f"(got {type(mission).__name__})")


def _check_vehicle_name(table: xr.Dataset, mission: Mission) -> None:
    name = table.attrs["vehicle"]
    if mission.vehicle != name:
        raise MissionError(f"{mission.source}: vehicle={mission.vehicle!r}: the table is for vehicle {name!r}")


def _check(table: xr.Dataset, mission: Mission, vehicle: Vehicle) -> None:
    """The mission and its vehicle against the table (the vehicle's name was checked
    before the vehicle was loaded: :func:`_check_vehicle_name`)."""
    src = mission.source
    check_vehicle_sha256(table, vehicle)
    flat_table = table.attrs["earth_model"] == "flat"
    if mission.flat_earth != flat_table:
        raise MissionError(f"{src}: flat_earth={mission.flat_earth!r}: the table was built on a "
                           f"{'flat' if flat_table else 'spherical'} Earth")
    om_t = float(table.attrs["omega_gamma"])
    if not flat_table and not math.isclose(mission.omega_gamma, om_t, rel_tol=1e-6, abs_tol=1e-9):
        warnings.warn(f"{src}: Omega_gamma {mission.omega_gamma:.6g} rad/s differs from the table's {om_t:.6g} rad/s "
                      "(built for another launch latitude or azimuth): the guidance is that of the table's",
                      stacklevel=4)
    masses = table["mass"].values
    m0 = mission.start.mass_kg
    if not (masses[0] <= m0 <= masses[-1]):
        raise MissionError(f"{src}: start.mass_kg={m0!r}: outside the table's masses "
                           f"{masses[0]:g}..{masses[-1]:g} kg")
    Ks = table["K"].values
    if not (Ks[0] - 1e-9 <= mission.K_kg_m3 <= Ks[-1] + 1e-9):
        only = " (the table's one K node: it flies that K only)" if Ks.size == 1 else ""
        raise MissionError(f"{src}: K_kg_m3={mission.K_kg_m3!r}: outside the table's K {Ks[0]:g}..{Ks[-1]:g} kg/m3"
                           f"{only}")
    _check_energies(table, mission)


def _end_fields(mission: Mission) -> str:
    """The fields that fix a mission's end energy, as ``key=value`` (for messages)."""
    e = mission.end
    if e.kind == "energy":
        return f"end.energy_m={e.energy_m!r}"
    if e.kind == "orbit":
        return f"end.orbit_altitude_m={e.orbit_altitude_m!r}"
    speed = f"end.mach={e.mach!r}" if e.speed_m_s is None else f"end.speed_m_s={e.speed_m_s!r}"
    return f"end.altitude_m={e.altitude_m!r}, {speed}"


def _check_energies(table: xr.Dataset, mission: Mission) -> None:
    """The start's and the end's energies within the table's energy axis: outside it the
    guidance has nothing to follow, and a flight would stop anywhere (issue 17: a start
    above the table once flew to a false "ok")."""
    src = mission.source
    energy = table["energy"].values
    lo, hi = float(energy[0]), float(energy[-1])
    why = f"is outside the table's energies {lo:g}..{hi:g} m; expected a mission inside it (or a table built to cover it)"
    E0 = mission.start_energy()
    if not (lo <= E0 <= hi):
        s = mission.start
        raise MissionError(f"{src}: start.altitude_m={s.altitude_m!r}, start.speed_m_s={s.speed_m_s!r}: start energy "
                           f"{E0:.7g} m {why}")
    E1 = mission.end_energy()
    if not (lo <= E1 <= hi):
        raise MissionError(f"{src}: {_end_fields(mission)}: end energy {E1:.7g} m {why}")


# --------------------------------------------------------------------------------------
# Flying


def fly(table, mission=None, n1: float | None = None, n2: float | None = None, *, transitions: str = "auto",
        settings: dict | None = None, vehicle: Vehicle | str | os.PathLike | None = None,
        **overrides: float) -> xr.Dataset:
    """Fly a mission with a table on the full point-mass equations (Eq. 1, ε1 = ε2 = 1).

    Parameters
    ----------
    table : str, path, xarray.Dataset or Guidance
        A table file, a shipped vehicle's name, what :func:`~eclimb.open_table` returned,
        or a :class:`Guidance` (which keeps the prepared table between flights).
    mission : Mission, str, path or dict, optional
        The mission (a :class:`~eclimb.runtime.mission.Mission`, a mission file or its
        dict); by default the table vehicle's shipped mission.
    n1, n2 : float, optional
        Fly every transition with this pair (dive convention: n1 < 1 < n2; a climb flies
        the swapped pair) instead of the table's best.
    transitions : {"auto", "table", "track"}
        ``table``: fly each jump's transition where the pair flies it, else track through;
        ``track``: track h* straight through every jump; ``auto``: fly the table's best
        pair only where the table says that beats tracking through (``pair_cost`` <
        ``track_cost``, both flown with this law when the table was built). With n1, n2
        given, ``auto`` flies them wherever they can.
    settings : dict, optional
        :class:`FlightSettings`.
    vehicle : Vehicle, str or path, optional
        The vehicle to fly, as for :class:`Guidance` (not with a Guidance as ``table``:
        it has its vehicle); by default the table's (:func:`table_vehicle`).

    Returns
    -------
    xarray.Dataset
        Over ``t`` [s]: :data:`TRAJECTORY_VARIABLES` and ``phase``; the summary in the
        attributes (``status`` "ok" or the reason the flight stopped, ``final_time``,
        ``fuel_used``, ``fuel_volume_used``, ``cost``, ``end_error_*``, ``out_of_table``,
        ``vehicle_sha256``, ``vehicle_source`` (the vehicle file flown), ``table_sha256``,
        ``energy_state_time/fuel/cost``, ...). A mission that cannot be flown to its end
        returns its trajectory up to the failure.

    Raises
    ------
    MissionError, TableError, ValueError
        For a mission that does not fit the table (vehicle, Earth model, mass, K, a
        start or end energy outside the table's energies), a table built for another
        vehicle (or ``vehicle`` not the table's), a table whose vehicle is not found, a
        table with one energy or mass node, or bad options.
    TypeError
        For an argument of the wrong kind (``table``, ``n1``, ``n2``, ``settings``), or
        an unknown override.

    Notes
    -----
    ``**overrides`` change the mission's common fields, as ``eclimb fly``'s options of
    the same names: ``mass`` [kg], ``K`` [kg m-3], ``altitude`` [m], ``speed``
    [m s-1] of the start; the end: ``end_energy`` [m], ``end_orbit_altitude`` [m], or
    ``end_altitude`` [m] with ``end_speed`` [m s-1] or ``end_mach``
    (:func:`eclimb.runtime.study.with_overrides`); a refusal names the option and its
    value (``--mass 1e+09: ...``). ``eclimb.fly_study`` flies grids of them.
    """
    gd = _guidance(table, vehicle)
    if not overrides:
        job = _prepare(gd, mission, n1, n2, transitions, settings)
        return _dataset(job, *_record(job))
    from .study import _given, naming_options, with_overrides

    base = _as_mission(mission, gd.table)
    flown = with_overrides(base, **overrides)
    with naming_options(flown.source, base.source, _given(overrides)):
        job = _prepare(gd, flown, n1, n2, transitions, settings)
    return _dataset(job, *_record(job))


class _Job(NamedTuple):
    """One flight, checked and ready for the kernels."""

    guidance: "Guidance"
    mission: Mission
    vehicle: Vehicle
    guide: Guide
    params: Params
    settings: FlightSettings
    transitions: str


def _prepare(gd: "Guidance", mission, n1, n2, transitions, settings) -> _Job:
    table = gd.table
    mission = _as_mission(mission, table)
    _check_vehicle_name(table, mission)  # before loading the vehicle, so the message names the mission file
    vehicle = gd.vehicle(mission.vehicle)
    _check(table, mission, vehicle)
    if transitions not in TRANSITION_MODES:
        raise OptionError(f"transitions={transitions!r}; expected one of {', '.join(TRANSITION_MODES)}")
    if settings is not None and not isinstance(settings, dict):
        raise TypeError(f"settings={show_value(settings)}: expected a dict of FlightSettings "
                        f"(got {type(settings).__name__})")
    s = FlightSettings(**(settings or {}))
    pair = _pair_index(table, n1, n2)
    # a pair given flies wherever it can (the table's comparison is of its best pair)
    guide = gd.guide(mission.K_kg_m3, pair, "table" if (pair is not None and transitions == "auto") else transitions)
    return _Job(gd, mission, vehicle, guide, _params(table, mission, vehicle, s), s, transitions)


def _params(table, mission, vehicle, s) -> Params:
    lim = mission.limits
    return law_params(s, objective=table.attrs["objective"], omega_gamma=float(mission.omega_gamma),
                      flat_earth=bool(mission.flat_earth), K=float(mission.K_kg_m3),
                      dt=float(s["dt"]) or (0.5 if mission.end.kind == "point" else 1.0),
                      mass_min=float(vehicle.mass_range[0]), min_altitude=lim.min_altitude_m, max_mach=lim.max_mach)


def law_params(s: "FlightSettings", *, objective: str, omega_gamma: float, flat_earth: bool, K: float, dt: float,
               mass_min: float, min_altitude: float | None = None, max_mach: float | None = None) -> Params:
    """The kernels' :class:`~eclimb.runtime.guidance.Params` of a flight: the one place
    they are put together, for the runtime's flights and the build's choice flights
    (:mod:`eclimb.pipeline.choice`) alike.

    Parameters
    ----------
    s : FlightSettings
        The laws' settings: tracking gains, the altitude term's limit, ``t_max``,
        ``smoothing_m``.
    objective : {"fuel", "time"}
        The table's objective.
    omega_gamma : float
        Coriolis term Ω_γ. [rad s-1]
    flat_earth : bool
        Constant g and no centrifugal term.
    K : float
        Fuel-volume weight. [kg m-3]
    dt : float
        Integration step. [s]
    mass_min : float
        The vehicle's smallest mass (fuel exhausted below it). [kg]
    min_altitude, max_mach : float or None
        The mission's path limits [m, 1]; None: none.
    """
    return Params(
        omega_gamma=omega_gamma, radius=EARTH_RADIUS, flat_earth=flat_earth, K=K, objective=OBJECTIVES[objective],
        dt=dt, omega=float(s["omega"]), zeta=float(s["zeta"]), max_correction=math.radians(s["max_correction_deg"]),
        min_altitude=-1e300 if min_altitude is None else float(min_altitude),
        max_mach=1e300 if max_mach is None else float(max_mach),
        mass_min=mass_min, t_max=float(s["t_max"]), fly_transitions=True, smoothing=float(s["smoothing_m"]))


def _record(job: _Job) -> tuple:
    """Fly a prepared flight: (records, status, first row outside the table or −1, E_end,
    the energy-state prediction (time, fuel, cost, ok), what was flown and why).
    Only compiled kernels run here for long (they release the GIL: batches use threads)."""
    mission, p, s = job.mission, job.params, job.settings
    model, atm, guide = job.vehicle.model, job.guidance.atmosphere, job.guide
    st = mission.start
    y0 = np.array([st.altitude_m, st.speed_m_s, math.radians(st.flight_path_angle_deg), st.mass_kg, 0.0, 0.0, 0.0])
    E_end = mission.end_energy(atm)
    end = mission.end
    point = end.kind == "point"
    # a target point's climb goes on above the end energy: the zoom to it may start there
    E_climb = min(E_end + s["zoom_above"] * E_end, float(guide.energy[-1])) if point else E_end
    zoom_choice = None
    rec, k, reason, oot, guide, choices = _climb(guide, model, atm, p, y0, E_climb, np.zeros(ZOOM_SIZE), s)
    status = STOP_REASONS[reason]
    if point and (reason == END or np.max(rec[:k, R_E]) >= E_end):
        rec, k, reason, oot, zoom_choice = _terminal(guide, model, atm, p, rec, k, E_end, mission, s, oot)
        status = STOP_REASONS[reason] if reason >= 0 else "terminal_unreachable"
    rec = rec[:k]
    es = energy_state_prediction(guide, float(rec[0, R_E]), float(rec[-1, R_E]), float(rec[0, R_M]), 500)
    flown = {"search": bool(s["search"]), "departures": choices, "terminal": zoom_choice,
             "rejoin_dh": _rejoin_offsets(guide, rec)}
    return rec, ("ok" if status == "end" else status), oot, E_end, es, flown


def _rejoin_offsets(guide, rec) -> list:
    """h − h* of the joined branch where each flown transition's rejoin ends (the first
    row tracked after it). [m]"""
    phase = rec[:, R_PHASE]
    ends = np.flatnonzero((phase[1:] == BRANCH) & (phase[:-1] == REJOIN)) + 1
    gd = np.zeros(9)
    out = []
    for i in ends:
        r = rec[i]
        if guide_at(guide, r[R_E], r[R_M], int(r[R_PASSED]), gd):
            out.append(float(r[R_H] - gd[0]))
    return out


def _fly_from(guide, model, atm, p, row, phase, E_stop, zoom, out, k0=0):
    """:func:`~eclimb.runtime.guidance.fly_segment` from a record row (its state, time,
    passed jumps, slot flown and α) in ``phase``, writing from row k0 of ``out``."""
    flying = int(row[R_FLYING]) if phase == int(row[R_PHASE]) and phase in (DEPARTURE, REJOIN) else -1
    return fly_segment(guide, model, atm.table, p, row[STATE].copy(), row[R_T], phase, int(row[R_PASSED]), flying,
                       row[R_ALPHA], E_stop, zoom, out, k0)


def _search_params(p: Params, s: "FlightSettings") -> Params:
    """The Params of a run-time search's trial flights: the step ``search_dt`` where it
    is coarser than the flight's own (the candidate chosen is flown again at that)."""
    return p._replace(dt=max(p.dt, float(s["search_dt"])))


def _climb(guide, model, atm, p, y0, E_stop, zoom, s):
    """Fly from the start to E_stop, growing the record buffer as the flight needs.

    With ``s["search"]``, each transition's departure is chosen from the aircraft's own
    state (:func:`_choose_departure`) before it is flown. Returns (records, rows,
    reason, first row outside the table, the guide flown at the end, the departures
    chosen)."""
    rec = np.empty((_BUFFER_ROWS, len(RECORD_COLUMNS)))
    k, y, t, phase, passed, flying, alpha, oot = 0, y0, 0.0, BRANCH, 0, -1, 0.0, -1
    searched = 0  # bit mask of the jump slots whose departure was chosen
    choices = []
    while True:
        E_seg, slot = E_stop, -1
        if s["search"] and phase == BRANCH:
            slot, Ebar, kind, row = next_jump(guide, y[3], passed)
            if slot >= 0 and row[PAIR_OK] > 0.5 and not (searched >> slot) & 1:
                E_pre = row[PAIR_DEP] + (_DEPARTURE_OFFSETS[0] - 0.05) * (Ebar - row[PAIR_DEP])  # margin: the mass falls
                if energy_height_s(y[0], y[1], p.radius, p.flat_earth) < E_pre < E_stop:
                    E_seg = E_pre
                else:
                    slot = -1
            else:
                slot = -1
        k, reason, phase, passed, alpha, o, flying = fly_segment(guide, model, atm.table, p, y, t, phase, passed,
                                                                 flying, alpha, E_seg, zoom, rec, k)
        if o >= 0 and oot < 0:
            oot = o
        if reason == BUFFER_FULL:
            # go on from the last row written (the state before the step not taken)
            rec = np.concatenate([rec, np.empty_like(rec)])
        elif slot >= 0 and reason == END:
            searched |= 1 << slot
            rec, k, guide, choice, o = _choose_departure(guide, model, atm, p, rec, k, slot, E_stop, zoom, s)
            if o >= 0 and oot < 0:
                oot = o
            if choice is not None:
                choices.append(choice)
                if rec[k - 1, R_E] >= E_stop - 1e-6:  # the chosen transition's rows reach the end
                    return rec, k, END, oot, guide, choices
        else:
            return rec, k, reason, oot, guide, choices
        k -= 1
        y, t, alpha = rec[k, STATE].copy(), rec[k, R_T], rec[k, R_ALPHA]
        phase, passed, flying = int(rec[k, R_PHASE]), int(rec[k, R_PASSED]), int(rec[k, R_FLYING])


def _choose_departure(guide, model, atm, p, rec, k, slot, E_stop, zoom, s):
    """The transition of jump ``slot`` flown from the aircraft's state at row k − 1: the
    departure energies :data:`_DEPARTURE_OFFSETS` around the table's with its n1, then
    the first-arc load factors :data:`_DEPARTURE_N1` around it at the best of those, each
    flown to a common energy past the rejoin at the searches' step
    (:func:`_search_params`); the cheapest there (cost, back on the branch) is kept and
    flown again at the flight's step. A candidate is abandoned where its cost passes the
    cheapest's (``cost_bound``: it cannot be cheaper at the common energy). Returns
    (records, rows, the guide with the chosen departure, what was chosen or None where no
    candidate rejoined, the first row outside the table or −1)."""
    start = rec[k - 1]
    Ebar, kind, row = jump_at(guide, slot, start[R_M])
    dep0, n1_0 = row[PAIR_DEP], row[PAIR_N1]
    span = Ebar - dep0
    E_common = min(Ebar + _DEPARTURE_COMMON * span, E_stop)
    trial = np.empty((_BUFFER_ROWS, len(RECORD_COLUMNS)))
    p_try = _search_params(p, s)
    best = None  # (cost, guide, f, n1, its rows and first row outside the table where flown at p's step)
    tried = 0

    def with_departure(f, n1):
        pairs = guide.pairs.copy()
        pairs[slot, :, PAIR_DEP] = dep0 + f * span
        pairs[slot, :, PAIR_N1] = n1
        return guide._replace(pairs=pairs)

    def fly(g, q):
        """Rows, and whether they flew the transition (not tracked through) back to the branch."""
        n, reason, phase, passed, _, o, _ = _fly_from(g, model, atm, q, start, BRANCH, E_common, zoom, trial)
        flew = np.any(trial[:n, R_PHASE] == REJOIN)
        return n, o, reason == END and phase == BRANCH and flew and bool((passed >> slot) & 1)

    def candidate(f, n1):
        nonlocal best, tried
        if not (n1 < 1.0 if kind != 2 else n1 > 1.0) or not start[R_E] < dep0 + f * span < Ebar:
            return
        g = with_departure(f, n1)
        n, o, ok = fly(g, p_try if best is None else p_try._replace(cost_max=best[0]))
        tried += 1
        if ok and (best is None or trial[n - 1, R_COST] < best[0]):
            best = (trial[n - 1, R_COST], g, f, n1, (trial[:n].copy(), o) if p_try.dt == p.dt else None)

    for f in _DEPARTURE_OFFSETS:
        candidate(f, n1_0)
    f_best = best[2] if best is not None else 0.0
    for dn in _DEPARTURE_N1:
        candidate(f_best, n1_0 + (dn if kind != 2 else -dn))
    if best is None:
        return rec, k, guide, None, -1
    _, g, f, n1, flown = best
    if flown is None:  # the chosen, at the flight's own step
        n, o, _ = fly(g, p)
        flown = trial[:n], o
    rows, o = flown
    n = rows.shape[0]
    if k - 1 + n > rec.shape[0]:
        rec = np.concatenate([rec, np.empty((n, rec.shape[1]))])
    rec[k - 1:k - 1 + n] = rows
    return rec, k - 1 + n, g, {"slot": slot, "depart_E": dep0 + f * span, "n1": n1, "table_depart_E": dep0,
                               "table_n1": n1_0, "tried": tried}, (k - 1 + o if o >= 0 else -1)


def _zoom_parameters(mission: Mission, s: FlightSettings, pull: float, alpha_cap_deg: float,
                     level: float) -> np.ndarray:
    """The terminal manoeuvre's parameter array of :func:`~eclimb.runtime.guidance.fly_segment`."""
    zoom = np.zeros(ZOOM_SIZE)
    zoom[ZOOM_H] = mission.end.altitude_m
    zoom[ZOOM_GAMMA] = math.radians(mission.end.flight_path_angle_deg or 0.0)
    zoom[ZOOM_PULL] = pull
    zoom[ZOOM_ALPHA_CAP] = math.radians(alpha_cap_deg)
    zoom[ZOOM_LEVEL] = level
    zoom[ZOOM_REAIM] = s["zoom_reaim"]
    return zoom


def _zoom_start(miss, E_lo: float, E_hi: float, dE: float, guess: tuple | None):
    """The zoom's start energy: the latest root of ``miss(E_z)`` (the arrival speed's
    miss, which grows with E_z: a later start carries more energy) in [E_lo, E_hi].

    Without a guess, a scan down from E_hi in steps dE to the first sign change; with one
    (another manoeuvre's root and the miss's slope there), a secant step from it. Then
    Illinois iterations (secant steps where there is no bracket). Returns (E_z, its
    miss, the slope of the miss there [m s-1 / m]): the least miss seen; E_z None where
    no trial flew."""
    seen = []

    def f(E):
        E = min(max(E, E_lo), E_hi)
        x = miss(E)
        if math.isfinite(x):
            seen.append((abs(x), E, x))
        return E, x

    if guess is None:
        b, fb = f(E_hi)
        a, fa = b, fb
        while a > E_lo and not (math.isfinite(fa) and fa < 0.0 and math.isfinite(fb) and fb > 0.0):
            b, fb = a, fa
            a, fa = f(a - dE)
    else:
        E0, slope = guess
        a, fa = f(E0)
        b, fb = (f(E0 - fa / slope) if math.isfinite(fa) else (a, fa))
        if b < a:
            a, fa, b, fb = b, fb, a, fa
    side = 0
    for _ in range(30):
        if not seen or min(seen)[0] < _ZOOM_SPEED_TOLERANCE or not (math.isfinite(fa) and math.isfinite(fb)) \
                or fa == fb or abs(b - a) < _ZOOM_ENERGY_TOLERANCE:
            break
        bracket = fa < 0.0 < fb
        c, fc = f((a * fb - b * fa) / (fb - fa))
        if not math.isfinite(fc):
            break
        if not bracket:  # secant steps until the root is bracketed
            a, fa, b, fb = (a, fa, c, fc) if abs(fb) > abs(fa) else (b, fb, c, fc)
            if b < a:
                a, fa, b, fb = b, fb, a, fa
            continue
        if fc < 0.0:
            a, fa = c, fc
            if side == 1:
                fb *= 0.5
            side = 1
        else:
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
    if not seen:
        return None, math.nan, math.nan
    _, E, x = min(seen)
    pts = sorted(seen, key=lambda q: abs(q[1] - E))[:2]
    slope = (pts[1][2] - pts[0][2]) / (pts[1][1] - pts[0][1]) if len(pts) == 2 and pts[1][1] != pts[0][1] \
        else math.nan
    return E, x, (slope if slope > 0.0 else math.nan)


def _meets_end(row: np.ndarray, mission: Mission, target_V: float) -> bool:
    """Whether a record row is at the target point within :data:`_END_TOLERANCES`."""
    dh, dV, dgamma = _END_TOLERANCES
    return (abs(row[R_H] - mission.end.altitude_m) <= dh and abs(row[R_V] - target_V) <= dV
            and abs(row[R_GAMMA] - math.radians(mission.end.flight_path_angle_deg or 0.0)) <= dgamma)


def _terminal(guide, model, atm, p, rec, k, E_end, mission, s, oot):
    """The terminal manoeuvre to a target point (docs/method.md, the terminal manoeuvre):
    leave the path at the energy E_z, pull up at a load factor with the angle of attack
    capped, then fly the arc that levels at the target's altitude and path angle
    (re-aimed as it goes). E_z is the latest root of the arrival speed's miss
    (:func:`_zoom_start`) between ``zoom_start`` × E_end and the climb's last energy,
    which lies above E_end (the zoom may lose energy). Each trial continues the climb
    from the recorded row below E_z to E_z exactly, then flies the manoeuvre. With
    ``search``, the pull-up's load factor, α cap and push-over level are chosen among a
    few (:data:`_ZOOM_CANDIDATES`, each with its own E_z) by the cost at the end, among
    those that meet the end's tolerances; a candidate's trial that costs more than the
    cheapest met so far by :data:`_ZOOM_BOUND_MARGIN` of that one's manoeuvre is
    abandoned (``cost_bound``), and the candidate with it. The
    trials fly at the searches' step (:func:`_search_params`); the manoeuvre chosen is
    solved again at the flight's own step from its E_z there. Returns (records, rows,
    reason, first row outside the table, what was chosen)."""
    target_V = mission.end_speed(atm)
    E_rows = rec[:k, R_E]
    E_lo = max(E_rows[0], s["zoom_start"] * E_end)
    E_hi = float(np.max(E_rows))
    if not E_hi > E_lo:
        return rec, k, -1, oot, None
    trial = np.empty((_BUFFER_ROWS, len(RECORD_COLUMNS)))

    def shoot(q, zoom, E_z, kept):
        """The arrival speed's miss of the manoeuvre from E_z (NaN where it did not end);
        ``kept`` holds the rows of the least miss so far (row i of ``rec`` their first)."""
        below = np.flatnonzero(E_rows <= E_z)  # E is not monotonic through a transition
        i = int(below[-1]) if below.size else 0
        row = rec[i]
        if row[R_E] >= E_z:  # the row itself is the start
            trial[0] = row
            n0, o1 = 1, -1
        else:
            n0, reason, _, _, _, o1, _ = _fly_from(guide, model, atm, q, row, int(row[R_PHASE]), E_z, zoom, trial)
            if reason != END:
                return math.nan
        n, reason, _, _, _, o2, _ = _fly_from(guide, model, atm, q, trial[n0 - 1], TERMINAL, math.inf, zoom, trial,
                                              n0 - 1)
        if reason != END:
            return math.nan
        miss = trial[n - 1, R_V] - target_V
        if abs(miss) < kept["miss"]:
            kept.update(miss=abs(miss), rows=trial[:n].copy(), i=i, o=(o1 if o1 >= 0 else o2))
        return miss

    def solve(q, zoom, guess):
        kept = {"miss": math.inf}
        E_z, _, slope = _zoom_start(lambda E: shoot(q, zoom, E, kept), E_lo, E_hi, dE, guess)
        return E_z, slope, kept

    cands = _ZOOM_CANDIDATES if s["search"] else _ZOOM_CANDIDATES[:1]
    dE = _ZOOM_SCAN_STEP * E_end
    p_try = _search_params(p, s)
    best = None  # (rank, E_z, slope, rows kept, zoom, what)
    guess = None
    bound = math.inf
    for pull, cap, level in cands:
        zoom = _zoom_parameters(mission, s, s["zoom_pull"] * pull, s["zoom_alpha_cap_deg"] + cap,
                                s["zoom_level"] + level)
        E_z, slope, kept = solve(p_try._replace(cost_max=bound), zoom, guess)
        if E_z is None:
            continue
        if guess is None and math.isfinite(slope):
            guess = (E_z, slope)
        end = kept["rows"][-1]
        met = _meets_end(end, mission, target_V)
        rank = (0 if met else 1, end[R_COST] if met else kept["miss"])
        if met:  # the rows start at the recorded row just below E_z
            bound = min(bound, end[R_COST] + _ZOOM_BOUND_MARGIN * (end[R_COST] - kept["rows"][0, R_COST]))
        if best is None or rank < best[0]:
            best = (rank, E_z, slope, kept, zoom, dict(zoom_pull=zoom[ZOOM_PULL], zoom_alpha_cap_deg=math.degrees(
                zoom[ZOOM_ALPHA_CAP]), zoom_level=zoom[ZOOM_LEVEL], zoom_start_E=E_z, tried=len(cands)))
    if best is None:
        return rec, k, -1, oot, None
    _, E_z, slope, kept, zoom, chosen = best
    if p_try.dt != p.dt:  # the manoeuvre chosen, at the flight's own step
        E_fine, _, fine = solve(p, zoom, (E_z, slope) if math.isfinite(slope) else None)
        if E_fine is None or not _meets_end(fine["rows"][-1], mission, target_V):
            # the coarse root led nowhere at this step (a zoom near the edge of what the
            # aircraft can do): the full scan at it, and the better of the two
            E_scan, _, scan = solve(p, zoom, None)
            if E_scan is not None and (E_fine is None or scan["miss"] < fine["miss"]):
                E_fine, fine = E_scan, scan
        if E_fine is not None:
            kept, chosen["zoom_start_E"] = fine, E_fine
    rows, i, o = kept["rows"], kept["i"], kept["o"]
    # the trial's first row is row i itself (its start state)
    rec = np.concatenate([rec[:i], rows])
    if o >= 0 and oot < 0:
        oot = i + o
    return rec, rec.shape[0], END, oot, chosen


def _summary(job: _Job, rec: np.ndarray, status: str, oot: int, E_end: float, es: tuple, flown: dict) -> dict:
    """The summary attributes of a flight."""
    mission, table, atm = job.mission, job.guidance.table, job.guidance.atmosphere
    t = rec[:, R_T]
    last = rec[-1]
    end = mission.end
    attrs = {
        "status": status,
        "final_time": float(t[-1]),
        "fuel_used": float(mission.start.mass_kg - last[R_M]),
        "fuel_volume_used": float(last[R_VOLUME]),
        "cost": float(last[R_COST]),
        "mission": mission.source,
        "vehicle": mission.vehicle,
        "K": float(mission.K_kg_m3),
        "objective": table.attrs["objective"],
        "transitions": job.transitions,
        "vehicle_sha256": job.vehicle.sha256,
        "vehicle_source": job.vehicle.source,
        "table_sha256": job.guidance.table_sha256,
        "out_of_table": int(oot >= 0),
    }
    if oot >= 0:
        attrs["out_of_table_time"] = float(t[min(oot, t.size - 1)])
        attrs["out_of_table_energy"] = float(rec[min(oot, t.size - 1), R_E])
    if end.kind == "point":
        target_V = mission.end_speed(atm)
        attrs["end_error_altitude"] = float(last[R_H] - end.altitude_m)
        attrs["end_error_speed"] = float(last[R_V] - target_V)
        attrs["end_error_flight_path_angle"] = float(last[R_GAMMA] - math.radians(end.flight_path_angle_deg or 0.0))
        if status == "ok" and not _meets_end(last, mission, target_V):
            attrs["status"] = "end_missed"
    else:
        attrs["end_error_energy"] = float(last[R_E] - E_end)
        if status == "ok" and not abs(attrs["end_error_energy"]) <= _END_ENERGY_TOLERANCE:
            attrs["status"] = "end_missed"  # the kernel stopped, but not at the end energy
    if end.kind == "orbit":
        attrs["insertion_altitude_remaining"] = float(end.orbit_altitude_m - last[R_H])
        attrs["insertion_speed_remaining"] = float(mission.end_speed(atm) - last[R_V])
        attrs["insertion_flight_path_angle"] = float(last[R_GAMMA])
    # the energy-state prediction over the same energies, with instantaneous jumps
    es_t, es_f, es_c, es_ok = es
    attrs["energy_state_time"] = float(es_t) if es_ok else math.nan
    attrs["energy_state_fuel"] = float(es_f) if es_ok else math.nan
    attrs["energy_state_cost"] = float(es_c) if es_ok else math.nan
    phases = rec[:, R_PHASE]
    # the choice made at each jump passed: its transition flown, or tracked straight through
    attrs["transitions_flown"] = int(np.sum((phases[1:] == DEPARTURE) & (phases[:-1] != DEPARTURE))
                                     + (phases[0] == DEPARTURE))
    attrs["jumps_tracked_through"] = bin(int(last[R_PASSED])).count("1") - attrs["transitions_flown"]
    # what the run-time searches chose, and why
    attrs["searches"] = int(flown["search"])
    if flown["rejoin_dh"]:
        attrs["rejoin_dh_max"] = float(max(flown["rejoin_dh"], key=abs))
    if attrs["transitions_flown"]:
        if flown["departures"]:
            attrs["departure"] = "; ".join(
                f"jump {c['slot']}: from the aircraft's state at E_d {c['depart_E']:.0f} m with n1 {c['n1']:.2f} "
                f"(table {c['table_depart_E']:.0f} m, {c['table_n1']:.2f}): the cheapest of {c['tried']} tried"
                for c in flown["departures"])
        else:
            attrs["departure"] = "the table's (depart_E, n1, n2: the paper's V-bar matching)"
    z = flown["terminal"]
    if z is not None:
        attrs["terminal"] = (f"pull-up {z['zoom_pull']:.2f} g capped at alpha {z['zoom_alpha_cap_deg']:.1f} deg, "
                             f"push-over from level {z['zoom_level']:.2f}, from E {z['zoom_start_E']:.0f} m: "
                             + (f"the cheapest of {z['tried']} tried meeting the end" if z["tried"] > 1
                                else "the settings' (no search)"))
    return attrs


def _columns(job: _Job, rec: np.ndarray) -> dict:
    """Trajectory variables from the records."""
    data = {name: rec[:, RECORD_COLUMNS.index(name)] for name in ("h", "V", "gamma", "m", "E", "mach", "alpha", "pi_a",
                                                                  "pi_r", "n", "q", "range", "fuel_volume_used", "cost")}
    data["fuel_used"] = job.mission.start.mass_kg - data["m"]
    data["phase"] = rec[:, R_PHASE].astype(np.int8)
    return data


_PHASE_ATTRS = {"long_name": "guidance phase", **flag_attrs(PHASES)}


def _dataset(job: _Job, rec: np.ndarray, status: str, oot: int, E_end: float, es: tuple,
             flown: dict) -> xr.Dataset:
    data = _columns(job, rec)
    variables = {name: ("t", data[name], {"units": units, "long_name": long_name})
                 for name, (units, long_name) in TRAJECTORY_VARIABLES.items()}
    variables["phase"] = ("t", data["phase"], dict(_PHASE_ATTRS))
    # the CF global attributes, then the summary, each number with a <name>_units attribute
    from .outputs import cf_attributes, cost_units, flight_summary_units, with_units

    objective = job.guidance.table.attrs["objective"]
    variables["cost"][2]["units"] = cost_units(objective)
    title = (f"Trajectory of {job.mission.vehicle} flown with its energy-state table ({objective} objective, "
             f"K = {job.mission.K_kg_m3:g} kg m-3)")
    attrs = {**cf_attributes(title, "eclimb.fly"),
             **with_units(_summary(job, rec, status, oot, E_end, es, flown), flight_summary_units(objective))}
    return xr.Dataset(variables, coords={"t": ("t", rec[:, R_T], {"units": "s", "long_name": "time"})}, attrs=attrs)


def _mission_list(missions) -> list:
    """``fly_batch``'s missions as a list; one mission (a path, a dict or a Mission),
    which iterating would take apart, or something not iterable is a TypeError."""
    one = isinstance(missions, (str, bytes, os.PathLike, dict, Mission))
    if not one:
        try:
            return list(missions)
        except TypeError:
            pass
    what = "one mission" if one else "not iterable"
    raise TypeError(f"missions={show_value(missions)}: expected a list (an iterable) of missions, got "
                    f"{type(missions).__name__} ({what}; fly one mission with fly(), or pass [mission])")


def fly_batch(table, missions: Iterable, n1: float | None = None, n2: float | None = None, *,
              transitions: str = "auto", settings: dict | None = None, workers: int | None = None,
              vehicle: Vehicle | str | os.PathLike | None = None, scheduler=None) -> xr.Dataset:
    """Fly many missions; one Dataset with a ``case`` dimension.

    Parameters
    ----------
    table, n1, n2, transitions, settings, vehicle
        As for :func:`fly` (every case flies with them).
    missions : iterable
        Missions as :func:`fly` takes them (Mission objects, files or dicts).
    workers : int, optional
        Threads flying cases at once (the compiled kernels release the GIL); default the
        machine's CPU count.
    scheduler : str or distributed.Client, optional
        Fly the cases on this dask.distributed cluster (a scheduler's address or a
        Client, as the table builds take it) instead of local threads; the same result.
        Each worker opens the table by its path (the same file there: its sha256 is
        checked) and flies chunks of the cases.

    Returns
    -------
    xarray.Dataset
        Over ``(case, step)``: ``t`` (a coordinate) and the :data:`TRAJECTORY_VARIABLES`
        and ``phase``, with the units :func:`fly` gives them, padded with NaN (phase −1)
        after each case's end; over ``case``: the coordinates of each case's mission
        (``mass`` the start mass, ``K``, ``altitude`` and ``speed`` of the start,
        ``end_energy``, ``mission`` its source; NaN and "" where the mission did not
        load), ``status`` (fixed-width text) and the summary numbers of :func:`fly`
        (``final_time``, ``fuel_used``, ``fuel_volume_used``, ``cost``,
        ``energy_state_*``, the ``end_error_*`` of the cases' ends, ...), with units. A
        case whose mission is refused carries ``status = "error: <the message>"``, one
        that stops short its reason; neither stops the batch.
    """
    missions = _mission_list(missions)
    gd = _guidance(table, vehicle)
    cases = []  # (mission or None, job or None, why refused or None)
    for m in missions:
        mission = job = why = None
        try:
            mission = _as_mission(m, gd.table)
            job = _prepare(gd, mission, n1, n2, transitions, settings)
        except (MissionError, TableError, ValueError) as exc:
            why = str(exc)
        cases.append((mission, job, why))
    todo = [job for _, job, _ in cases if job is not None]
    if scheduler is not None:
        from .study import scheduled_records  # distributed is imported there, on this path only

        flown = iter(scheduled_records(gd, todo, n1, n2, transitions, settings, scheduler))
    else:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
            flown = iter(list(pool.map(_record, todo)))
    results = [None if job is None else next(flown) for _, job, _ in cases]
    return _batch_dataset(gd, cases, results, transitions)


#: The summary numbers of a batch's cases, in this order (those of an end no case has left out).
_BATCH_NUMBERS = ("final_time", "fuel_used", "fuel_volume_used", "cost", "energy_state_time", "energy_state_fuel",
                  "energy_state_cost", "end_error_altitude", "end_error_speed", "end_error_flight_path_angle",
                  "end_error_energy", "insertion_altitude_remaining", "insertion_speed_remaining",
                  "insertion_flight_path_angle", "out_of_table", "out_of_table_time", "out_of_table_energy",
                  "transitions_flown", "jumps_tracked_through", "rejoin_dh_max")
_BATCH_ALWAYS = ("final_time", "fuel_used", "fuel_volume_used", "cost", "energy_state_time", "energy_state_fuel",
                 "energy_state_cost", "out_of_table", "transitions_flown", "jumps_tracked_through")

#: A batch's case coordinates: the mission's parameters (name, units, long name).
_CASE_COORDS = (("mass", "kg", "start mass"), ("K", "kg m-3", "fuel-volume weight K"),
                ("altitude", "m", "start altitude"), ("speed", "m s-1", "start speed relative to the Earth"),
                ("end_energy", "m", "end energy height"))


def _batch_dataset(gd: "Guidance", cases: list, results: list, transitions: str) -> xr.Dataset:
    from .outputs import cost_units, flight_summary_units

    objective = gd.table.attrs["objective"]
    units = flight_summary_units(objective)
    n_case = len(cases)
    n_t = max([r[0].shape[0] for r in results if r is not None] or [1])
    names = list(TRAJECTORY_VARIABLES)
    arrays = {name: np.full((n_case, n_t), np.nan) for name in names + ["t"]}
    phase = np.full((n_case, n_t), -1, dtype=np.int8)
    summary = {key: np.full(n_case, np.nan) for key in _BATCH_NUMBERS}
    present = set(_BATCH_ALWAYS)
    params = {name: np.full(n_case, np.nan) for name, _, _ in _CASE_COORDS}
    sources, status = [], []
    for c, ((mission, job, why), res) in enumerate(zip(cases, results)):
        sources.append("" if mission is None else str(mission.source))
        if mission is not None:
            s = mission.start
            params["mass"][c], params["K"][c] = s.mass_kg, mission.K_kg_m3
            params["altitude"][c], params["speed"][c] = s.altitude_m, s.speed_m_s
            params["end_energy"][c] = mission.end_energy(gd.atmosphere)
        if res is None:
            status.append(f"error: {why}")
            continue
        rec = res[0]
        n = rec.shape[0]
        data = _columns(job, rec)
        arrays["t"][c, :n] = rec[:, R_T]
        for name in names:
            arrays[name][c, :n] = data[name]
        phase[c, :n] = data["phase"]
        attrs = _summary(job, *res)
        for key in _BATCH_NUMBERS:
            if key in attrs:
                summary[key][c] = attrs[key]
                present.add(key)
        status.append(attrs["status"])
    variables = {}
    for name, (unit, long_name) in TRAJECTORY_VARIABLES.items():
        unit = cost_units(objective) if name == "cost" else unit
        variables[name] = (("case", "step"), arrays[name], {"units": unit, "long_name": long_name})
    variables["phase"] = (("case", "step"), phase, {**_PHASE_ATTRS, "comment": "-1 after the case's end"})
    for key in _BATCH_NUMBERS:
        if key in present:
            variables[key] = ("case", summary[key], {"units": units.get(key, "1")})
    variables["status"] = ("case", np.array(status, dtype=str),
                           {"long_name": "\"ok\", the reason the flight stopped, or \"error: ...\" (refused)"})
    coords = {"t": (("case", "step"), arrays["t"], {"units": "s", "long_name": "time"})}
    for name, unit, long_name in _CASE_COORDS:
        coords[name] = ("case", params[name], {"units": unit, "long_name": long_name})
    coords["mission"] = ("case", np.array(sources, dtype=str), {"long_name": "the mission's source"})
    return xr.Dataset(variables, coords=coords,
                      attrs={"table_sha256": gd.table_sha256, "transitions": transitions,
                             "vehicle": gd.table.attrs["vehicle"], "objective": objective})
