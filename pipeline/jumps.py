"""Jumps of the energy-state path along E (docs/method.md: Jumps, Transitions).

A jump is an energy Ē at which the global maximiser over V switches between two
separated local maxima (one of which may sit on a constraint edge, Fig. 10). On the
table's energy grid a jump shows as a swap: the best maximum after the cell is the
continuation of the second-best before it, or the best before it continues as the
second-best after it. Each swap is refined by a bracketing root find on E (Illinois,
:func:`_bracketed_root`) until the two maxima, each tracked in its own window of
speeds, are equal (a final bracket of ``jump_rtol``, 2e-7 of Ē, by default); if one
maximum ceases to exist inside the cell (it runs into the edge of the feasible set),
the refinement converges on that energy instead.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..runtime.constants import G_STANDARD
from ..runtime.schema import JUMP_KINDS
from .energy_state import Maxima, Problem, _altitude, _eval_J, branch_values, maximise, speed_range

__all__ = ["JUMP_KINDS", "Jumps", "find_jump_cells", "refine_jumps"]


class Jumps(NamedTuple):
    """Refined jumps (1-D arrays, one entry per jump)."""

    column: np.ndarray  #: index of the (mass, K) column the jump belongs to
    E: np.ndarray  #: Ē [m]
    V1: np.ndarray  #: speed of the branch before the jump [m s-1]
    V2: np.ndarray  #: speed of the branch after it [m s-1]
    h1: np.ndarray  #: [m]
    h2: np.ndarray  #: [m]
    gamma1: np.ndarray  #: flight-path angle of branch 1 when flown, sin γ = (dh/dE) P / V [rad]
    gamma2: np.ndarray  #: [rad]
    J1: np.ndarray  #: objective of branch 1 at Ē
    J2: np.ndarray  #: objective of branch 2 at Ē
    kind: np.ndarray  #: JUMP_KINDS code
    constraint1: np.ndarray  #: constraint code of branch 1 at Ē
    constraint2: np.ndarray  #: constraint code of branch 2 at Ē


def find_jump_cells(h: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cells of the energy grid in which the best branch swaps.

    Parameters
    ----------
    h : ndarray, shape (n_energy, 2, n_columns)
        Altitude of branches 0 and 1 along the energy grid. [m]
    valid : ndarray of bool, same shape

    Returns
    -------
    column, cell : ndarray of int
        The column and the index i of the cell [E_i, E_i+1] of each swap, sorted by
        column then energy.
    """
    h0, h1 = h[:, 0], h[:, 1]
    v0, v1 = valid[:, 0], valid[:, 1]
    both = v0[:-1] & v0[1:]
    stay = np.abs(h0[1:] - h0[:-1])
    inf = np.inf
    to_second = np.where(v1[:-1], np.abs(h0[1:] - h1[:-1]), inf)  # new best continues the old second
    from_best = np.where(v1[1:], np.abs(h1[1:] - h0[:-1]), inf)  # old best continues as the new second
    swap = both & ((to_second < stay) | (from_best < stay))
    cell, column = np.nonzero(swap)
    order = np.lexsort((cell, column))
    return column[order], cell[order]


def _track(pb: Problem, E, m, K, V_guess, half_width, settings):
    """The best maximum within ``V_guess ± half_width`` at each point (a tracked branch)."""
    lo_r, hi_r, _ = speed_range(pb, E)
    lo = np.clip(V_guess - half_width, lo_r, hi_r)
    hi = np.clip(V_guess + half_width, lo_r, hi_r)
    return maximise(pb, E, m, K, lo, hi, settings, n_grid=settings["jump_window_points"], window=True)


def _track_pair(pb: Problem, EA, EB, m, K, VA, VB, half_width, settings) -> tuple[Maxima, Maxima]:
    """Two tracked branches, A at ``EA`` around ``VA`` and B at ``EB`` around ``VB``, in one
    :func:`_track` call (the points are independent; one call halves the per-call cost of
    the many small array operations)."""
    n = EA.size
    mx = _track(pb, np.concatenate([EA, EB]), np.concatenate([m, m]), np.concatenate([K, K]),
                np.concatenate([VA, VB]), np.concatenate([half_width, half_width]), settings)
    return Maxima(*(x[:n] for x in mx)), Maxima(*(x[n:] for x in mx))


#: Most iterations of :func:`_bracketed_root` (bisection from any double-precision bracket
#: reaches adjacent numbers in fewer).
_ROOT_ITERATIONS = 64


def _bracketed_root(f, a: np.ndarray, b: np.ndarray, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """Shrink brackets [a, b] of sign changes of ``f`` (positive at a) to ``b − a ≤ rtol |b|``.

    Illinois (regula falsi whose retained end has its value halved when the same end is
    kept twice running), vectorised over lanes, each with its own bracket; lanes that
    have converged are no longer evaluated. A new point stays at least ``rtol |b| / 2``
    inside the bracket, so that once the secant lands within that distance of the root
    the next point crosses it and the bracket closes. Where the secant cannot be drawn
    (a value at an end that is not finite, or no sign change between the ends) the lane
    bisects, and it bisects once whenever three points have not halved its bracket. As
    in plain bisection, a point where ``f > 0`` is False (negative, −inf or NaN)
    becomes the upper end ``b``; one where ``f`` is exactly zero becomes both ends.

    Parameters
    ----------
    f : callable
        ``f(E, lane) -> ndarray``: the function at points ``E`` of the lanes ``lane``
        (integer indices into ``a``; a lane may appear more than once).
    a, b : ndarray, shape (n,)
        Lower and upper ends of the brackets, ``a < b``. [m]
    rtol : float
        Relative width of the final brackets. [1]

    Returns
    -------
    a, b : ndarray, shape (n,)
        The final brackets. [m]
    """
    a, b = a.copy(), b.copy()
    n = a.size
    lanes = np.arange(n)
    ends = f(np.concatenate([a, b]), np.concatenate([lanes, lanes]))
    fa, fb = ends[:n].copy(), ends[n:].copy()
    kept = np.zeros(n, dtype=np.int8)  # the end moved last: +1 a, -1 b
    ref_width = b - a  # the width the bracket has to halve from
    since = np.zeros(n, dtype=np.int64)  # points since it last did
    for _ in range(_ROOT_ITERATIONS):
        i = np.flatnonzero(b - a > rtol * np.abs(b))
        if i.size == 0:
            break
        ai, bi, fai, fbi = a[i], b[i], fa[i], fb[i]
        step = 0.5 * rtol * np.abs(bi)
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            secant = (fai > 0.0) & (fbi < 0.0) & np.isfinite(fai) & np.isfinite(fbi) & (since[i] < 3)
            c = np.where(secant, np.clip(bi - fbi * (bi - ai) / (fbi - fai), ai + step, bi - step), 0.5 * (ai + bi))
        g = f(c, i)
        ahead = g > 0.0  # the root is above c
        # Illinois: the end kept a second time running has its value halved
        fa[i] = np.where(ahead, g, np.where(kept[i] == -1, 0.5 * fai, fai))
        fb[i] = np.where(ahead, np.where(kept[i] == 1, 0.5 * fbi, fbi), g)
        a[i] = np.where(g >= 0.0, c, ai)  # a root hit exactly closes the bracket on it
        b[i] = np.where(ahead, bi, c)
        kept[i] = np.where(ahead, 1, -1)
        halved = b[i] - a[i] <= 0.5 * ref_width[i]
        ref_width[i] = np.where(halved | ~secant, b[i] - a[i], ref_width[i])
        since[i] = np.where(halved | ~secant, 0, since[i] + 1)
    return a, b


def _altitude_slope(pb: Problem, E, V, dV_dE):
    """dh/dE along a path V(E) through Eq. 2: h from y = E − V²/(2 g_s) (flat: h = y;
    spherical: h = y R/(R − y), dh/dy = R²/(R − y)²)."""
    dy = 1.0 - V * dV_dE / G_STANDARD
    if pb.flat_earth:
        return dy
    y = E - V * V / (2.0 * G_STANDARD)
    return dy * (pb.radius / (pb.radius - y)) ** 2


def _branch_slope(pb: Problem, E, m, K, mx, side: int, V_guess, s_guess, half_width, settings):
    """dh*/dE of the tracked branch ``mx`` (column 0) at E, for γ of Eq. 17.

    An interior maximum moves with E as dV*/dE = −J_VE / J_VV (the implicit function
    theorem on ∂J/∂V = 0), with J's derivatives from central differences at fixed speeds
    around V* on the maximum's own vertex. The stencil spans ±Δh of altitude
    (``jump_slope_altitude_step``: hV = g_s Δh / V*, hE = Δh), several cells of the
    tabulated atmosphere, whose linear interpolation puts a kink in J at every node: a
    derivative taken inside one cell differs from the smooth atmosphere's by several
    per cent (7 % at the F-4's jump), one taken across four agrees with a 1 m atmosphere
    to 3e-3. It is also well conditioned: golden section leaves V* uncertain at about √ε
    of the speed (at the top of a maximum J is flat to rounding), and the old finite
    difference of two such maxima a few metres of energy apart turned that into 1e-4 of
    γ between CPUs whose vector maths differ in the last bit; here it moves the stencil
    by a few 1e-6 of its width.

    A maximum on a constraint edge (or whose stencil leaves the feasible set) moves along
    the edge instead: the secant of two edge speeds Δh of energy apart on the branch's own
    side (``side`` −1 below E, +1 above), each bisected to the last bit of V.
    """
    V = mx.V[:, 0]
    slope = np.full(V.shape, np.nan)
    exists = np.isfinite(V)
    dh = settings["jump_slope_altitude_step"]
    i = np.flatnonzero(exists & (mx.constraint[:, 0] == 0))
    Vi, Ei = V[i], E[i]
    hV = G_STANDARD * dh / Vi

    def J(dEi, dVi):
        return _eval_J(pb, Ei + dEi, Vi + dVi, m[i], K[i], mx.vertex[i, 0], settings)[0]

    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        J_VV = (J(0.0, hV) - 2.0 * J(0.0, 0.0) + J(0.0, -hV)) / (hV * hV)
        J_VE = (J(dh, hV) - J(dh, -hV) - J(-dh, hV) + J(-dh, -hV)) / (4.0 * dh * hV)
        dV_dE = -J_VE / J_VV
    interior = np.isfinite(dV_dE) & (J_VV < 0.0)
    slope[i[interior]] = _altitude_slope(pb, Ei[interior], Vi[interior], dV_dE[interior])
    edge = exists & np.isnan(slope)
    if edge.any():
        fine = dict(settings, edge_iterations=60)  # bisection to the last bit of V
        i = np.flatnonzero(edge)
        dE = side * dh
        here = _track(pb, E[i], m[i], K[i], V_guess[i], half_width[i], fine)
        there = _track(pb, E[i] + dE, m[i], K[i], V_guess[i] + s_guess[i] * dE, half_width[i], fine)
        h_here = _altitude(pb, E[i], here.V[:, 0])
        h_there = _altitude(pb, E[i] + dE, there.V[:, 0])
        slope[i] = (h_there - h_here) / dE
    return slope


def refine_jumps(pb: Problem, energy: np.ndarray, column: np.ndarray, cell: np.ndarray, mass: np.ndarray,
                 K: np.ndarray, V: np.ndarray, settings: dict) -> Jumps:
    """Refine the swaps found by :func:`find_jump_cells` to the energy of equal maxima.

    Parameters
    ----------
    pb : Problem
    energy : ndarray, shape (n_energy,)
        The energy grid. [m]
    column, cell : ndarray of int
        From :func:`find_jump_cells`.
    mass, K : ndarray, shape (n_columns,)
        Mass [kg] and K [kg m-3] of each column.
    V : ndarray, shape (n_energy, 2, n_columns)
        Branch speeds on the grid. [m s-1]
    settings : dict
        Numerical settings (``jump_rtol``, ``jump_window_points`` and those of
        :func:`~eclimb.pipeline.energy_state.maximise`).

    Returns
    -------
    Jumps
    """
    n = column.size
    if n == 0:
        e = np.zeros(0)
        ei = np.zeros(0, dtype=np.int8)
        return Jumps(column, e, e, e, e, e, e, e, e, e, ei, ei, ei)
    m = mass[column]
    k = K[column]
    a = energy[cell].astype(np.float64)
    b = energy[cell + 1].astype(np.float64)
    Ea, Eb = a.copy(), b.copy()
    VA = V[cell, 0, column]  # the best maximum before the cell
    VB = V[cell + 1, 0, column]  # the best after it
    # Each branch drifts with E: follow it with the slope of its own neighbouring cell.
    n_e = energy.size
    prev = np.maximum(cell - 1, 0)
    nxt = np.minimum(cell + 2, n_e - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        sA = (VA - V[prev, 0, column]) / (energy[cell] - energy[prev])
        sB = (V[nxt, 0, column] - VB) / (energy[nxt] - energy[cell + 1])
    sA = np.where(np.isfinite(sA) & (cell > 0), sA, 0.0)
    sB = np.where(np.isfinite(sB) & (cell + 2 < n_e), sB, 0.0)

    def guess_A(E, lane):
        return VA[lane] + sA[lane] * (E - Ea[lane])

    def guess_B(E, lane):
        return VB[lane] + sB[lane] * (E - Eb[lane])

    mid = 0.5 * (a + b)
    every = np.arange(n)
    half = 0.45 * np.abs(guess_B(mid, every) - guess_A(mid, every))

    def gap(E, lane):
        """J_A − J_B at energies ``E`` of the jumps ``lane`` (both maxima in one call)."""
        both = _track_pair(pb, E, E, m[lane], k[lane], guess_A(E, lane), guess_B(E, lane), half[lane], settings)
        with np.errstate(invalid="ignore"):
            return both[0].J[:, 0] - both[1].J[:, 0]

    # The maxima are equal (or A ceases to exist) between a and b.
    a, b = _bracketed_root(gap, a, b, settings["jump_rtol"])
    Ebar = 0.5 * (a + b)
    mxA, mxB = _track_pair(pb, Ebar, Ebar, m, k, guess_A(Ebar, every), guess_B(Ebar, every), half, settings)
    # A maximum that ceases to exist inside the cell (or appears in it) is taken on its
    # own side of the final bracket, at most jump_rtol away from Ē.
    EA = np.where(np.isnan(mxA.V[:, 0]), a, Ebar)
    EB = np.where(np.isnan(mxB.V[:, 0]), b, Ebar)
    if np.any(EA != Ebar) or np.any(EB != Ebar):
        mxA, mxB = _track_pair(pb, EA, EB, m, k, guess_A(EA, every), guess_B(EB, every), half, settings)
    # Branch slopes dh*/dE, each on its own side of the jump (see _branch_slope).
    vA = branch_values(pb, EA, m, k, mxA, settings)
    vB = branch_values(pb, EB, m, k, mxB, settings)
    h1, h2 = vA["h"][:, 0], vB["h"][:, 0]
    V1, V2 = mxA.V[:, 0], mxB.V[:, 0]
    VA_bar = np.where(np.isnan(V1), guess_A(EA, every), V1)
    VB_bar = np.where(np.isnan(V2), guess_B(EB, every), V2)
    s1 = _branch_slope(pb, EA, m, k, mxA, -1, VA_bar, sA, half, settings) * vA["P"][:, 0] / V1
    s2 = _branch_slope(pb, EB, m, k, mxB, 1, VB_bar, sB, half, settings) * vB["P"][:, 0] / V2
    # |sin γ| > 1: the branch's path is steeper than vertical, γ does not exist (NaN)
    s1, s2 = (np.where(np.abs(s) <= 1.0, s, np.nan) for s in (s1, s2))
    kind = np.where(h1 > h2, 1, 2).astype(np.int8)
    return Jumps(column, Ebar, V1, V2, h1, h2, np.arcsin(s1), np.arcsin(s2), mxA.J[:, 0], mxB.J[:, 0], kind,
                 vA["constraint"][:, 0], vB["constraint"][:, 0])



def align_jump_slots(columns: list[tuple[int, int]], features: dict) -> tuple[dict, int]:
    """Give each jump a slot so that a slot is the same physical jump in every column.

    Columns are visited mass by mass within each K (the order of ``columns``); each
    jump is matched to the jump of the same kind in the neighbouring column already
    visited (the previous mass, else the previous K) that is nearest in
    (ln Ē, h1, h2), the altitudes scaled by the jump's own height; a jump with no
    match within distance 1 opens a new slot. Slots are then numbered in order of their
    median energy.

    Parameters
    ----------
    columns : list of (j, k)
        Mass and K indices, in visiting order.
    features : dict
        ``(j, k) -> (E, h1, h2, kind)``: arrays of that column's jumps, sorted by E.

    Returns
    -------
    slots : dict
        ``(j, k) -> list of slot numbers``, one per jump of the column.
    n_slots : int
    """
    slot_of: dict = {}
    slot_E: list[list[float]] = []
    for j, k in columns:
        E, h1, h2, kind = features[(j, k)]
        ref = (j - 1, k) if (j - 1, k) in slot_of else ((j, k - 1) if (j, k - 1) in slot_of else None)
        taken: set = set()
        mine = []
        for i in range(E.size):
            best, best_d = None, 1.0
            if ref is not None:
                rE, rh1, rh2, rkind = features[ref]
                for r, slot in enumerate(slot_of[ref]):
                    if rkind[r] != kind[i] or slot in taken:
                        continue
                    scale = max(abs(rh1[r] - rh2[r]), 1000.0)
                    d = abs(np.log(E[i] / rE[r])) + (abs(h1[i] - rh1[r]) + abs(h2[i] - rh2[r])) / scale
                    if d < best_d:
                        best, best_d = slot, d
            if best is None:
                best = len(slot_E)
                slot_E.append([])
            taken.add(best)
            slot_E[best].append(float(E[i]))
            mine.append(best)
        slot_of[(j, k)] = mine
    order = np.argsort([np.median(e) for e in slot_E], kind="stable")
    renumber = {int(old): new for new, old in enumerate(order)}
    return {col: [renumber[s] for s in slots] for col, slots in slot_of.items()}, len(slot_E)
