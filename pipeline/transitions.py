"""The departures of a table's altitude transitions (docs/method.md: Jumps, Transitions).

A transition replaces a jump of the energy-state path by flying the first arc at a
constant load factor n1 from a departure energy E_d on the branch before the jump,
chosen so that the arc crosses Ē at the speed V̄ of Eq. 19. Many trial arcs (lanes) are
flown by one compiled loop with a flight's own steps (:mod:`eclimb.runtime.integrator`):
fixed-step RK4, α from ``L + T_γ = n m g`` at each step's start and held over the step,
the crossing of Ē landed on inside the last step by a partial step. E_d is the root of
``V(Ē; E_d) − V̄``: found by a scan of trial departures below Ē, all flown together,
then Illinois iterations on the bracket.

The rest of each transition (the rejoin of the new branch, its costs and envelope) is
flown by the runtime's own flight from that departure (:mod:`eclimb.pipeline.choice`).
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple

import numpy as np

from eclimb.runtime.constants import G_STANDARD
from eclimb.runtime.guidance import Params
from eclimb.runtime.integrator import ARC_COLUMNS, ARC_STATUS, fly_arc_lanes
from eclimb.runtime.schema import TRANSITION_STATUS

from .energy_state import Problem, _altitude
from eclimb.runtime.errors import OptionError

__all__ = ["ARC_STATUS", "TRANSITION_STATUS", "ArcResult", "arc_params", "column_departures", "find_departure",
           "fly_arcs", "node_branch_state"]


class ArcResult(NamedTuple):
    """Lane states where each arc stopped."""

    h: np.ndarray  #: [m]
    V: np.ndarray  #: [m s-1]
    gamma: np.ndarray  #: [rad]
    m: np.ndarray  #: [kg]
    t: np.ndarray  #: time flown [s]
    E: np.ndarray  #: energy height [m]
    status: np.ndarray  #: ARC_STATUS code


def _lane_interp(nodes, lanes, E):
    """Per-lane linear interpolation in E of node values (clamped at the ends): one energy
    per lane."""
    energy, values = nodes
    i = np.clip(np.searchsorted(energy, E) - 1, 0, energy.size - 2)
    w = np.clip((E - energy[i]) / (energy[i + 1] - energy[i]), 0.0, 1.0)
    return values[lanes, i] * (1.0 - w) + values[lanes, i + 1] * w


def arc_params(pb: Problem, dt: float) -> Params:
    """The flight constants of :func:`~eclimb.runtime.integrator._rk4` for a problem's arcs:
    its Earth model and objective, the step ``dt`` [s]; K = 0 (an arc's cost is computed
    from its fuel and volume afterwards) and the tracking law's fields unused."""
    return Params(omega_gamma=float(pb.omega_gamma), radius=float(pb.radius), flat_earth=bool(pb.flat_earth), K=0.0,
                  objective=int(pb.objective), dt=float(dt), omega=math.nan, zeta=math.nan, max_correction=math.nan,
                  min_altitude=-1e300, max_mach=1e300, mass_min=0.0, t_max=math.inf, fly_transitions=False)


def fly_arcs(pb: Problem, h, V, gamma, m, n, pi_a, pi_r, *, stop_E=None, dt: float = 1.0,
             t_max: float = 300.0) -> ArcResult:
    """Fly constant-load-factor arcs (lanes) until an energy, with a flight's own steps.

    Parameters
    ----------
    pb : Problem
    h, V, gamma, m : ndarray, shape (L,)
        Initial states. [m, m s-1, rad, kg]
    n : ndarray, shape (L,)
        Load factor of each arc. [1]
    pi_a, pi_r : ndarray, shape (L,)
        Throttles, held along the arc. [1]
    stop_E : ndarray, shape (L,), optional
        Stop where the energy reaches this value (the event). [m]
    dt : float
        Step. [s]
    t_max : float
        Give up after this long (status ``time_limit``). [s]

    Returns
    -------
    ArcResult
        The state where each arc stopped.

    Notes
    -----
    Each lane is :func:`~eclimb.runtime.integrator.fly_arc`: RK4 with α held over each
    step, solved at its start by the flight's warm-started secant
    (:func:`~eclimb.runtime.integrator.alpha_warm_found`), the energy event landed on by
    secant steps on the last step's fraction (within 1 mm). An arc whose α cannot reach
    n at a step's start stops there (``alpha_limit``).
    """
    if not (math.isfinite(dt) and dt > 0.0):
        raise OptionError(f"dt={dt!r} s: expected a positive step")
    L = np.shape(h)[0]
    y0 = np.zeros((L, 7))
    for q, x in enumerate((h, V, gamma, m)):
        y0[:, q] = x
    lane = [np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=np.float64), (L,))) for x in (n, pi_a, pi_r)]
    target = np.full(L, np.nan) if stop_E is None else np.ascontiguousarray(stop_E, dtype=np.float64)
    out = np.empty((L, len(ARC_COLUMNS)))
    status = np.empty(L, dtype=np.int8)
    fly_arc_lanes(pb.model, pb.atmosphere, arc_params(pb, dt), float(t_max), y0, *lane, target, out, status)
    return ArcResult(*(out[:, c].copy() for c in range(len(ARC_COLUMNS))), status)


def find_departure(pb: Problem, branch_state: Callable, E_bar, V_bar, n1, *, trials=(0.003, 0.01, 0.02, 0.04,
                   0.08, 0.12, 0.18, 0.25, 0.33, 0.4), tol: float = 0.05, iterations: int = 30, dt: float = 1.0,
                   E_floor=None):
    """Departure energy E_d < Ē from which the n1 arc crosses Ē at V̄ (lanes).

    Parameters
    ----------
    pb : Problem
    branch_state : callable
        ``E_d -> (h, V, gamma, m, pi_a, pi_r)`` of branch 1 at energies E_d (lanes).
    E_bar, V_bar, n1 : ndarray, shape (L,)
        Jump energy [m], crossing speed [m s-1], load factor of the first arc [1].
    trials : sequence of float
        Departures tried first, as fractions of Ē below it (the bracket search).
    tol : float
        Tolerance on the crossing speed. [m s-1]
    E_floor : ndarray, shape (L,), optional
        No departure at or below this energy (the previous jump of the column, or the
        grid's first node). [m]

    Returns
    -------
    E_d : ndarray
        NaN where no departure on the scanned range reaches V̄ at Ē.
    arc : ArcResult or None
        The n1 arcs from E_d, for the lanes ``found`` only.
    status : ndarray of int8
        0 found, 1 no departure in the scanned range (V(Ē) never reaches V̄).
    found : ndarray of int
        The lanes with a departure (the order of ``arc``).
    """
    L = E_bar.shape[0]
    fr = np.asarray(trials, dtype=np.float64)
    nt = fr.size
    Ed = (E_bar[:, None] * (1.0 - fr[None, :])).ravel()
    rep = np.repeat(np.arange(L), nt)

    def shoot(E_d, lanes):
        h, V, g, m, pa, pr = branch_state(E_d, lanes)
        arc = fly_arcs(pb, h, V, g, m, n1[lanes], pa, pr, stop_E=E_bar[lanes], dt=dt)
        miss = np.where(arc.status == 0, arc.V - V_bar[lanes], np.nan)
        return miss, arc

    miss, trial_arc = shoot(Ed, rep)
    if E_floor is not None:
        miss = np.where(Ed > E_floor[rep], miss, np.nan)
    miss = miss.reshape(L, nt)
    E_grid = Ed.reshape(L, nt)
    # the first sign change of V(Ē) − V̄ between successive flown trials, counting
    # departures downwards from Ē (unflown trials are skipped over, not counted)
    flown = np.isfinite(miss)
    col = np.arange(nt)[None, :]
    last = np.maximum.accumulate(np.where(flown, col, -1), axis=1)  # latest flown trial so far
    prev = np.concatenate([np.full((L, 1), -1), last[:, :-1]], axis=1)  # ... before this one
    rows = np.arange(L)[:, None]
    m_prev = np.where(prev >= 0, miss[rows, np.maximum(prev, 0)], np.nan)
    change = flown & (prev >= 0) & (np.sign(miss) != np.sign(m_prev))
    found = change.any(axis=1)
    j = np.argmax(change, axis=1)
    i = prev[np.arange(L), j]
    lanes = np.flatnonzero(found)
    a, fa = E_grid[lanes, i[lanes]], miss[lanes, i[lanes]]  # arrives short of V̄ (nearer Ē)
    b, fb = E_grid[lanes, j[lanes]], miss[lanes, j[lanes]]  # overshoots (farther below)
    best_E, best_f = a.copy(), fa.copy()
    best_arc = ArcResult(*(x[lanes * nt + i[lanes]] for x in trial_arc))
    side = np.zeros(lanes.size, dtype=np.int8)
    for it in range(iterations):
        # only the lanes still outside the tolerance fly again: the others keep their best,
        # whatever else shares the call (so a lane's departure does not depend on its task)
        todo = np.flatnonzero(np.abs(best_f) >= tol)
        if todo.size == 0:
            break
        A, FA, B, FB, S = a[todo], fa[todo], b[todo], fb[todo], side[todo]
        c = (A * FB - B * FA) / (FB - FA)
        # every third step a bisection: the bracket shrinks even where regula falsi stalls
        c = np.where(np.isfinite(c) & (it % 3 != 2), c, 0.5 * (A + B))
        fc, arc_c = shoot(c, lanes[todo])
        ok = np.isfinite(fc)
        fc = np.where(ok, fc, FB)  # an arc that failed: treat as beyond the root
        better = ok & (np.abs(fc) < np.abs(best_f[todo]))
        won = todo[better]
        best_E[won], best_f[won] = c[better], fc[better]
        for kept, new in zip(best_arc, arc_c):
            kept[won] = new[better]
        same_as_a = np.sign(fc) == np.sign(FA)
        FB = np.where(same_as_a & (S == 1), 0.5 * FB, FB)
        FA = np.where(~same_as_a & (S == -1), 0.5 * FA, FA)
        a[todo], fa[todo] = np.where(same_as_a, c, A), np.where(same_as_a, fc, FA)
        b[todo], fb[todo] = np.where(same_as_a, B, c), np.where(same_as_a, FB, fc)
        side[todo] = np.where(same_as_a, 1, -1)
    E_d = np.full(L, np.nan)
    E_d[lanes] = best_E
    status = np.where(found, 0, 1).astype(np.int8)
    return E_d, (best_arc if lanes.size else None), status, lanes


def node_branch_state(pb: Problem, energy: np.ndarray, nodes: dict, mass: np.ndarray) -> Callable:
    """The state of a branch at any energy, as the table gives it (lanes).

    Parameters
    ----------
    pb : Problem
    energy : ndarray, shape (n_e,)
        The energy grid. [m]
    nodes : dict
        ``V``, ``gamma``, ``pi_a``, ``pi_r``: the branch on the grid, arrays (L, n_e) (one
        row per lane; see :func:`_before_nodes`).
    mass : ndarray, shape (L,)
        Mass of each lane. [kg]

    Returns
    -------
    callable
        ``(E, lanes) -> (h, V, gamma, m, pi_a, pi_r)``: V and γ interpolated on the nodes,
        h from the energy, the throttles of the node below. No new maximisation per
        trial; and γ from the nodes' smooth slope, not from a finite difference of two
        refined maxima, whose last-digit noise the departure is sensitive to.
    """

    def state(E, lanes):
        V = _lane_interp((energy, nodes["V"]), lanes, E)
        gamma = _lane_interp((energy, nodes["gamma"]), lanes, E)
        i = np.clip(np.searchsorted(energy, E) - 1, 0, energy.size - 1)
        return _altitude(pb, E, V), V, gamma, mass[lanes], nodes["pi_a"][lanes, i], nodes["pi_r"][lanes, i]

    return state


#: Default load-factor grids: a dive flies (n1, n2) from these; a climb the swapped pair.
DIVE_N1 = (0.3, 0.5, 0.7)
DIVE_N2 = (1.5, 2.0, 2.5)


def _fill(values: np.ndarray) -> np.ndarray:
    """Fill NaN along the last axis from the valid node before (forward), and where there is
    none, from the first valid node after it; a row with no valid node stays NaN."""
    n = values.shape[-1]
    index = np.arange(n)
    valid = ~np.isnan(values)
    before = np.maximum.accumulate(np.where(valid, index, -1), axis=-1)
    after = np.flip(np.minimum.accumulate(np.flip(np.where(valid, index, n), axis=-1), axis=-1), axis=-1)
    source = np.where(before >= 0, before, after)
    out = np.take_along_axis(values, np.minimum(source, n - 1), axis=-1)
    return np.where(source < n, out, np.nan)


def _before_nodes(energy, col, Ebar):
    """The nodes (L, n_e) of the branch flown before each lane's jump: the global maximum
    below Ē, the other maximum (branch 1, where it exists) beyond it, gaps filled from
    neighbours; γ from the nodes' slope, sin γ = (dh/dE) P / V."""
    own = energy[None, :] < Ebar[:, None]
    out = {}
    for name in ("V", "h", "P", "pi_a", "pi_r"):
        b0 = np.where(col["valid"][:, :, 0] > 0, col[name][:, :, 0], np.nan)
        b1 = np.where(col["valid"][:, :, 1] > 0, col[name][:, :, 1], np.nan)
        out[name] = _fill(np.where(own, b0, b1))
    slope = np.gradient(out["h"], energy, axis=1)
    out["gamma"] = np.arcsin(np.clip(slope * out["P"] / out["V"], -1.0, 1.0))
    return out


def column_departures(pb: Problem, energy: np.ndarray, col: dict, jumps: dict, K: np.ndarray, mass: np.ndarray,
                      n1_grid=DIVE_N1, n2_grid=DIVE_N2, dt: float = 1.0) -> dict:
    """The departure of every jump of some table columns for every (n1, n2) pair.

    Parameters
    ----------
    pb : Problem
    energy : ndarray, shape (n_e,)
        The energy grid. [m]
    col : dict
        Branch variables of each jump's column, ``name -> (J, n_e, 2)`` (one row per jump).
    jumps : dict
        ``E, V1, V2, gamma1, gamma2, h1, h2, kind, E_prev`` arrays of shape (J,): the jumps
        and the energy of the jump before each on its column (−inf if none).
    K, mass : ndarray, shape (J,)
        Each jump's column. [kg m-3, kg]
    n1_grid, n2_grid : sequence of float
        Load factors of a dive's two arcs; a climb flies the swapped pair (n1 from
        ``n2_grid``, n2 from ``n1_grid``).
    dt : float
        Step of the arcs. [s]

    Returns
    -------
    dict
        The table's :data:`~eclimb.runtime.schema.DEPARTURE_VARIABLES` and
        ``transition_status``, arrays of shape (J, len(n1_grid), len(n2_grid)): the load
        factors flown, V̄ (Eq. 19), the departure energy (NaN where not found) and the
        status (:data:`TRANSITION_STATUS`: ``ok`` where the departure was found and its
        arc crossed Ē).
    """
    from eclimb.runtime.transition import transition_speed

    J = jumps["E"].size
    a, b = len(n1_grid), len(n2_grid)
    shape = (J, a, b)
    jj = np.repeat(np.arange(J), a * b)
    p1 = np.tile(np.repeat(np.asarray(n1_grid, float), b), J)
    p2 = np.tile(np.tile(np.asarray(n2_grid, float), a), J)
    dive = jumps["kind"][jj] == 1
    n1 = np.where(dive, p1, p2)
    n2 = np.where(dive, p2, p1)
    status = np.zeros(jj.size, dtype=np.int8)
    V_bar = np.full(jj.size, np.nan)
    E_d = np.full(jj.size, np.nan)
    if J:
        lim = (n1 >= pb.model.load_factor_min) & (n1 <= pb.model.load_factor_max) & \
            (n2 >= pb.model.load_factor_min) & (n2 <= pb.model.load_factor_max)
        status[~lim] = TRANSITION_STATUS.index("load_factor_limit")
        # a jump whose branches were not both found at Ē (its refinement lost one) is not flown
        resolved = np.isfinite(jumps["V1"]) & np.isfinite(jumps["V2"]) & np.isfinite(jumps["h1"]) & \
            np.isfinite(jumps["h2"])
        # nor one where a branch's path would climb or dive faster than vertically (|sin γ| > 1:
        # the energy-state model does not hold there, nor Eq. 19 with it)
        steep = resolved & ~(np.isfinite(jumps["gamma1"]) & np.isfinite(jumps["gamma2"]))
        status[~resolved[jj]] = TRANSITION_STATUS.index("jump_unresolved")
        status[steep[jj]] = TRANSITION_STATUS.index("steep_path")
        go = np.flatnonzero(lim & resolved[jj] & ~steep[jj])
    else:
        go = np.zeros(0, dtype=np.int64)
    if go.size:
        Ebar = jumps["E"][jj]
        # R' and g at the transition: the mean altitude of the two branches at Ē
        radius = None if pb.flat_earth else pb.radius + 0.5 * (jumps["h1"][jj][go] + jumps["h2"][jj][go])
        g = G_STANDARD if pb.flat_earth else G_STANDARD * (pb.radius / radius) ** 2
        V_bar[go] = transition_speed(jumps["V1"][jj][go], jumps["V2"][jj][go], n1[go], n2[go],
                                     jumps["gamma1"][jj][go], jumps["gamma2"][jj][go], omega_gamma=pb.omega_gamma,
                                     radius=radius, g=g)
        lane_col = {k: v[jj[go]] for k, v in col.items()}
        state = node_branch_state(pb, energy, _before_nodes(energy, lane_col, Ebar[go]), mass[jj][go])
        # no departure below the previous jump of the column, nor below the grid's first
        # node (where the branch state would be clamped to that node's, off the path)
        floor = np.maximum(jumps["E_prev"][jj][go], energy[0])
        Ed_g, arc1, st, found = find_departure(pb, state, Ebar[go], V_bar[go], n1[go], dt=dt, E_floor=floor)
        status[go[st != 0]] = TRANSITION_STATUS.index("no_departure")
        if found.size:
            # the departure's own arc stopped short of Ē (α out of reach, the ground)
            status[go[found]] = np.array([0, 2, 3, 4])[arc1.status]
        E_d[go] = Ed_g
    E_d = np.where(status == 0, E_d, np.nan)
    return {"transition_n1": n1.reshape(shape), "transition_n2": n2.reshape(shape), "V_bar": V_bar.reshape(shape),
            "depart_E": E_d.reshape(shape), "transition_status": status.reshape(shape)}
