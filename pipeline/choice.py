"""Each departure flown on by the runtime's own flight (docs/method.md: Transitions).

The departure search (:mod:`eclimb.pipeline.transitions`) gives each (n1, n2) pair of
each jump its departure energy. From there the build flies the rest of the transition
with :mod:`eclimb.runtime.flight` itself, searches off: n1 through Ē until the arc that
joins the new branch needs n2, that arc, the hand-over to the tracking law. So the
table's rejoin, costs and envelope are what ``fly`` flies from the table's departure,
not a model of it. The best pair is the one of least excess over the instant jump; its
flight over a common stretch of energy is compared with tracking h* straight through the
jump (the table's ``pair_cost`` and ``track_cost``, which ``transitions="auto"`` reads).
"""

from __future__ import annotations

import math
import os

import numpy as np
import xarray as xr

from eclimb.runtime.atmosphere import Atmosphere
from eclimb.runtime.constants import EARTH_RADIUS, G_STANDARD
from eclimb.runtime.flight import FlightSettings, _climb, law_params
from eclimb.runtime.guidance import (BRANCH, DEPARTURE, END, GROUND, R_ALPHA, R_COST, R_E, R_GAMMA, R_H, R_M,
                                     R_N, R_PASSED, R_PHASE, R_Q, R_T, STATE, ZOOM_SIZE, _branch_angle,
                                     energy_state_prediction, guide_at)
from eclimb.runtime.guide import resolve_guide
from eclimb.runtime.schema import CHOICE_VARIABLES, FLOWN_AXES, FLOWN_VARIABLES, TRANSITION_STATUS
from eclimb.runtime.table_vehicle import check_vehicle_sha256, table_vehicle
from eclimb.runtime.vehicle import Vehicle

__all__ = ["flown_transitions", "transition_window", "window_params", "fly_window", "pair_guide", "transition_span"]

#: The energy-state prediction's steps over a transition (its excess). [1]
_PREDICTION_STEPS = 500


def transition_window(energy: np.ndarray, Ebar: float, E_d: float, lower: float | None) -> tuple[float, float]:
    """The stretch of energy a jump's flights are compared over: from
    ``E0 = E_d − 0.1 (Ē − E_d)`` on the path (E_d the earliest departure of the jump's
    pairs), no lower than half-way from the jump below (``lower``: its Ē, None where there
    is none) or the energy axis, to ``E1 = Ē + 3 (Ē − E0)``, room for the rejoin and for
    the tracking law to close its altitude offset, within the energy axis. A jump above
    may lie inside: every flight of the window tracks straight through it. [m]"""
    E0 = E_d - 0.1 * (Ebar - E_d)
    E0 = max(E0, 0.5 * (lower + E_d)) if lower is not None else max(E0, float(energy[0]))
    return E0, min(Ebar + 3.0 * (Ebar - E0), float(energy[-1]))


def window_params(table: xr.Dataset, K: float, dt: float = 1.0):
    """The flight constants (:func:`~eclimb.runtime.flight.law_params`, searches off) of a
    table's window flights at K, with the step ``dt`` [s]. No least mass: a window from
    the table's lightest node burns below it at once, on the guidance held at that node."""
    return law_params(FlightSettings(search=False), objective=table.attrs["objective"],
                      omega_gamma=float(table.attrs["omega_gamma"]), flat_earth=table.attrs["earth_model"] == "flat",
                      K=float(K), dt=dt, mass_min=0.0)


def fly_window(guide, vehicle: Vehicle, atm: Atmosphere, p, E0: float, E1: float, mass: float):
    """Fly from the path at (E0, mass) to the energy E1 with the runtime's flight, searches
    off: the start on the table's path (h*, V*, γ* = asin(dh*/dE P*/V*)), ``guide`` the
    table at one K with the transitions it should fly.

    Returns
    -------
    (rec, reason)
        The flight's record (:data:`~eclimb.runtime.guidance.RECORD_COLUMNS`, one row per
        step) and its stop reason (:data:`~eclimb.runtime.guidance.STOP_REASONS` code);
        None, −1 where the path has no guidance at (E0, mass).
    """
    gd = np.zeros(9)
    if not guide_at(guide, E0, mass, 0, gd):
        return None, -1
    h = gd[0]
    pot = h if p.flat_earth else h * EARTH_RADIUS / (EARTH_RADIUS + h)
    V = math.sqrt(max(2.0 * G_STANDARD * (E0 - pot), 1.0))
    gamma = math.asin(min(max(gd[1] * gd[2] / V, -1.0), 1.0))
    y0 = np.array([h, V, gamma, mass, 0.0, 0.0, 0.0])
    rec, n, reason, _, _, _ = _climb(guide, vehicle.model, atm, p, y0, E1, np.zeros(ZOOM_SIZE),
                                     FlightSettings(search=False))
    return rec[:n], reason


def transition_span(rec: np.ndarray, slot: int) -> tuple[int, int, int]:
    """Rows of a flight's record where the transition of jump ``slot`` departs, crosses Ē
    (the first row with the slot passed) and hands over to the tracking law (the first
    row tracked after the departure); −1 for each that the record does not reach."""
    phase = rec[:, R_PHASE]
    dep = np.flatnonzero(phase == DEPARTURE)
    if dep.size == 0:
        return -1, -1, -1
    d = int(dep[0])
    passed = (rec[d:, R_PASSED].astype(np.int64) >> slot) & 1
    bar = np.flatnonzero(passed)
    hand = np.flatnonzero(phase[d:] == BRANCH)
    return d, (d + int(bar[0]) if bar.size else -1), (d + int(hand[0]) if hand.size else -1)


def _flown(guide, vehicle, atm, p, rec, reason, slot) -> tuple[int, dict]:
    """The transition of ``slot`` in a window's flight: its status
    (:data:`~eclimb.runtime.schema.TRANSITION_STATUS`) and, where ok, its
    :data:`~eclimb.runtime.schema.FLOWN_VARIABLES` but ``choice_cost``. Not ok: a flight
    that did not reach the window's end (``ground`` where it flew into it, else
    ``no_rejoin``), a path steeper than vertical (a loop: ``steep_path``), q above q_max."""
    d, bar, hand = transition_span(rec, slot)
    if reason != END or hand < 0 or bar < 0:
        return TRANSITION_STATUS.index("ground" if reason == GROUND else "no_rejoin"), {}
    span = rec[d:hand + 1]
    if np.abs(span[:, R_GAMMA]).max() > 0.5 * math.pi:
        return TRANSITION_STATUS.index("steep_path"), {}
    if span[:, R_Q].max() > vehicle.model.q_max * (1.0 + 1e-9):
        return TRANSITION_STATUS.index("dynamic_pressure_limit"), {}
    r = rec[hand]
    gd = np.zeros(9)  # the guidance at the hand-over, as _branch_angle looks it up
    gamma_b = _branch_angle(guide, vehicle.model, atm.table, p, r[STATE].copy(), r[R_ALPHA], int(r[R_PASSED]), gd)
    t, fuel, cost, _ = energy_state_prediction(guide, float(rec[d, R_E]), float(r[R_E]), float(rec[d, R_M]),
                                               _PREDICTION_STEPS)
    out = {"gamma_bar": rec[bar, R_GAMMA], "h_bar": rec[bar, R_H], "rejoin_E": r[R_E], "rejoin_dh": r[R_H] - gd[0],
           "rejoin_dgamma": r[R_GAMMA] - gamma_b, "transition_time": r[R_T] - rec[d, R_T],
           "transition_fuel": rec[d, R_M] - r[R_M], "transition_cost": r[R_COST] - rec[d, R_COST],
           # α and n of the transition's own steps (the hand-over's row has the tracking law's)
           "transition_q_peak": span[:, R_Q].max(), "transition_alpha_peak": np.abs(span[:-1, R_ALPHA]).max(),
           "transition_n_low": span[:-1, R_N].min(), "transition_n_high": span[:-1, R_N].max()}
    out["excess_time"] = out["transition_time"] - t
    out["excess_fuel"] = out["transition_fuel"] - fuel
    out["excess_cost"] = out["transition_cost"] - cost
    return 0, out


def pair_guide(guide, table: xr.Dataset, k: int, slot: int, a: int, b: int, arrays: dict | None = None):
    """``guide`` (the table at its K node k, tracking through every jump) with jump
    ``slot`` flown by the pair (a, b) at every mass where its departure was found.
    ``arrays``: the table's ``depart_E``, ``transition_n1``, ``transition_n2`` as numpy
    arrays, if already read."""
    arrays = arrays or {name: table[name].values for name in ("depart_E", "transition_n1", "transition_n2")}
    E_d = arrays["depart_E"][slot, a, b, :, k]
    ok = np.isfinite(E_d)
    pairs = np.zeros_like(guide.pairs)
    pairs[slot, :, 0] = ok[::-1]
    for col, x in ((1, arrays["transition_n1"]), (2, arrays["transition_n2"]), (3, arrays["depart_E"])):
        pairs[slot, :, col] = np.where(ok, x[slot, a, b, :, k], 0.0)[::-1]
    return guide._replace(pairs=pairs)


def flown_transitions(table: xr.Dataset, dt: float = 1.0, *,
                      vehicle: Vehicle | str | os.PathLike | None = None) -> dict:
    """Every departure of a table flown on by the runtime's flight, and every jump tracked
    straight through, over each jump's :func:`transition_window`.

    Parameters
    ----------
    table : xarray.Dataset
        A table with its departures (the build's, before this stage).
    dt : float
        Step of the flights. [s]
    vehicle : Vehicle, str or path, optional
        The table's vehicle; by default
        :func:`~eclimb.runtime.table_vehicle.table_vehicle` (during a build: the file
        being built).

    Returns
    -------
    dict
        Over (jump, n1, n2, mass, K): ``status`` (the departure's, or why the flight from
        it failed, :func:`_flown`; ``not_flown`` in a table with one node on a flown
        axis, which no flight can fly) and
        :data:`~eclimb.runtime.schema.FLOWN_VARIABLES` (NaN where not ok). Over (jump,
        mass, K): ``best_n1``, ``best_n2`` (the pair of least ``choice_cost``) and
        :data:`~eclimb.runtime.schema.CHOICE_VARIABLES`; NaN where no pair flies.

    Raises
    ------
    TableError
        If the vehicle is not the table's (``vehicle_sha256``), or none is found.
    """
    v = table_vehicle(table, vehicle)  # not checked_table_vehicle: the table is being built, not complete yet
    check_vehicle_sha256(table, v)
    atm = Atmosphere.us76()
    status = table["transition_status"].values.copy()
    n_slot, na, nb, nm, nK = status.shape
    out = {name: np.full(status.shape, np.nan) for name in FLOWN_VARIABLES}
    out |= {name: np.full((n_slot, nm, nK), np.nan) for name in (*CHOICE_VARIABLES, "best_n1", "best_n2")}
    energy, masses, Ks = table["energy"].values, table["mass"].values, table["K"].values
    jump_E = table["jump_E"].values
    arrays = {name: table[name].values for name in ("depart_E", "transition_n1", "transition_n2")}
    depart_E, n1_flown, n2_flown = arrays["depart_E"], arrays["transition_n1"], arrays["transition_n2"]
    if any(table.sizes[axis] < 2 for axis in FLOWN_AXES):  # a table no flight can fly: the departures only
        out["status"] = np.where(status == 0, TRANSITION_STATUS.index("not_flown"), status).astype(status.dtype)
        return out
    for k, K in enumerate(Ks):
        track = resolve_guide(table, float(K), None, "track")
        p = window_params(table, float(K), dt)
        for j, m in enumerate(masses):
            col = jump_E[:, j, k]
            order = [s for s in np.argsort(np.where(np.isfinite(col), col, np.inf)) if np.isfinite(col[s])]
            for rank, s in enumerate(order):
                ok = status[s, :, :, j, k] == 0
                if not ok.any():
                    continue
                E0, E1 = transition_window(energy, col[s], float(np.min(depart_E[s, :, :, j, k][ok])),
                                           col[order[rank - 1]] if rank > 0 else None)
                costs = np.full((na, nb), np.nan)
                for a, b in zip(*np.nonzero(ok)):
                    g = pair_guide(track, table, k, s, a, b, arrays)
                    rec, reason = fly_window(g, v, atm, p, E0, E1, float(m))
                    st, flown = (TRANSITION_STATUS.index("no_rejoin"), {}) if rec is None else \
                        _flown(g, v, atm, p, rec, reason, s)
                    status[s, a, b, j, k] = st
                    for name, value in flown.items():
                        out[name][s, a, b, j, k] = value
                    if st == 0:
                        costs[a, b] = rec[-1, R_COST]
                out["choice_cost"][s, :, :, j, k] = costs
                if np.isnan(costs).all():
                    continue
                # the best pair: the least excess over the instant jump, among those flown
                a, b = np.unravel_index(np.nanargmin(out["excess_cost"][s, :, :, j, k]), costs.shape)
                rec, reason = fly_window(track, v, atm, p, E0, E1, float(m))
                out["best_n1"][s, j, k], out["best_n2"][s, j, k] = n1_flown[s, a, b, j, k], n2_flown[s, a, b, j, k]
                out["pair_cost"][s, j, k] = costs[a, b]
                out["track_cost"][s, j, k] = rec[-1, R_COST] if reason == END else np.nan
                out["choice_E0"][s, j, k], out["choice_E1"][s, j, k] = E0, E1
    out["status"] = status
    return out
