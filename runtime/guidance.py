"""The flight kernels: the table's guidance at a state, the tracking law, and the
integrator that flies the full point-mass equations with them (docs/method.md: Jumps, Transitions, Flying).

Everything here works on scalars and plain arrays so that it compiles with numba
(:func:`~eclimb.runtime.jit.jit`); without numba the same code runs as Python, the
checking path. :mod:`eclimb.runtime.flight` prepares the inputs and reads the results.

The guidance is a :class:`Guide`: the table resolved at one K (the mission's) over
(energy, mass), for the two stored maxima of each node, with the jumps and the chosen
transition of each jump at every mass node. At a query (E, m) it picks, node by node,
the maximum on the same stretch of path as the query (:func:`node_branch`; docs/method.md:
Flying a mission: never interpolate across a jump cell), and interpolates bilinearly in
E and 1/m (:func:`guide_at`). :mod:`eclimb.runtime.branch` resolves the table at K and
serves ``eclimb.lookup`` with the same choice of maximum (its ``method="linear"`` is
this guidance).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .atmosphere import atmosphere_s
from .constants import G_STANDARD
from .earth import energy_height_s, gravity_s
from .eom import forces_s
from .integrator import _rk4, alpha_warm, land_on_energy
from .jit import inline_kernel, jit, kernel

#: Variables of :attr:`Guide.values`, in order.
GUIDE_VARIABLES = ("h", "P", "Phi", "fuel_flow", "pi_a", "pi_r", "valid")
_H, _P, _PHI, _FF, _PA, _PR, _VALID = range(7)

#: Flight phases (the ``phase`` variable of a trajectory), and their codes.
PHASES = ("branch", "departure", "rejoin", "terminal")
BRANCH, DEPARTURE, REJOIN, TERMINAL = range(len(PHASES))

#: Why a flight segment stopped, and their codes (``cost_bound``: its cost passed
#: ``Params.cost_max``, the cheapest of a search so far).
STOP_REASONS = ("end", "fuel_exhausted", "ground", "envelope", "time_limit", "ceiling", "buffer_full", "cost_bound")
END, FUEL_EXHAUSTED, GROUND, ENVELOPE, TIME_LIMIT, CEILING, BUFFER_FULL, COST_BOUND = range(len(STOP_REASONS))

#: Least altitude the tracking law is asked to hold. [m]
_GROUND_CLEARANCE = 10.0

#: Time constant of the energy-rate filter of the tracking law. [s]
_EDOT_TAU = 2.0

#: Columns of a flight's record (``rec`` of :func:`fly_segment`): t [s], the state (h,
#: V, γ, m, range, fuel volume, cost: :data:`STATE`), E [m], α [rad], π_a, π_r, n, q
#: [Pa], the phase (:data:`PHASES`), out of the table (1) or not, the mask of the jumps
#: passed, Mach, the slot of the jump being flown (−1: none); and their indices.
RECORD_COLUMNS = ("t", "h", "V", "gamma", "m", "range", "fuel_volume_used", "cost", "E", "alpha", "pi_a", "pi_r", "n",
                  "q", "phase", "out_of_table", "passed", "mach", "flying")
(R_T, R_H, R_V, R_GAMMA, R_M, R_RANGE, R_VOLUME, R_COST, R_E, R_ALPHA, R_PI_A, R_PI_R, R_N, R_Q, R_PHASE, R_OUT,
 R_PASSED, R_MACH, R_FLYING) = range(len(RECORD_COLUMNS))
#: The state's columns of a record row: ``rec[k, STATE]`` is (h, V, γ, m, range, fuel volume, cost).
STATE = slice(R_H, R_COST + 1)

#: Transition columns of :attr:`Guide.pairs`: whether the pair flies (1) or not (0), n1,
#: n2, departure energy.
PAIR_OK, PAIR_N1, PAIR_N2, PAIR_DEP = range(4)


class Guide(NamedTuple):
    """The table at one K, ready for the kernels (arrays only)."""

    energy: np.ndarray  #: (n_e,) [m]
    inv_mass: np.ndarray  #: (n_m,) 1/m of the mass nodes, increasing [kg-1]
    values: np.ndarray  #: (7, 2, n_e, n_m) GUIDE_VARIABLES per stored maximum
    jump_E: np.ndarray  #: (n_s, n_m) Ē of each jump slot at each mass node, NaN: none [m]
    jump_kind: np.ndarray  #: (n_s, n_m) 1 dive, 2 climb, 0 none
    pairs: np.ndarray  #: (n_s, n_m, 4) the transition flown at each jump (see PAIR_OK ...)


class Params(NamedTuple):
    """Constants of one flight (scalars)."""

    omega_gamma: float  #: [rad s-1]
    radius: float  #: [m]
    flat_earth: bool
    K: float  #: [kg m-3]
    objective: int  #: 0 fuel, 1 time
    dt: float  #: [s]
    omega: float  #: tracking bandwidth [rad s-1]
    zeta: float  #: tracking damping [1]
    max_correction: float  #: limit of the altitude term, as a path-angle correction [rad]
    min_altitude: float  #: [m] (-inf: none)
    max_mach: float  #: [1] (inf: none)
    mass_min: float  #: the vehicle's smallest mass: below it the fuel is exhausted [kg]
    t_max: float  #: longest flight (time since its start) [s]
    fly_transitions: bool  #: fly the pairs of ``Guide.pairs``, or track through every jump
    smoothing: float = 0.0  #: half-width of the energy window h* is averaged over when tracked [m]
    cost_max: float = math.inf  #: stop (``cost_bound``) where the cost passes this [kg or s]


# --------------------------------------------------------------------------------------
# The guidance at a state


@kernel
def _cell(axis, x):
    """Index i with axis[i] <= x < axis[i+1], clamped to the axis; and whether x is outside."""
    n = axis.shape[0]
    if x < axis[0]:
        return 0, True
    if x > axis[n - 1]:
        return n - 2, True
    i = np.searchsorted(axis, x, side="right") - 1
    if i > n - 2:
        i = n - 2
    return i, False


@inline_kernel
def jump_between(a, b, w):
    """Ē between two nodes' jump energies ``a`` and ``b`` (NaN: none there), weight w on
    b: linear where both have the jump, else the nearer node's (NaN if that has none).
    The one rule across masses (:func:`_jump_energy`) and across K
    (:mod:`eclimb.runtime.branch`). [m]"""
    if math.isnan(a) and math.isnan(b):
        return math.nan
    if math.isnan(a):
        return b if w >= 0.5 else math.nan
    if math.isnan(b):
        return a if w < 0.5 else math.nan
    return a + (b - a) * w


@kernel
def _jump_energy(g, s, j, w):
    """Ē of slot s between mass nodes j and j+1 (weight w on j+1, linear in 1/m); NaN if none."""
    return jump_between(g.jump_E[s, j], g.jump_E[s, j + 1], w)


@kernel
def _query_slots(g, E, j, w, passed):
    """Bit masks of the jump slots a query sees at mass weight (j, w): those that exist
    there, and those below it (at or below E, or flown through already: ``passed``)."""
    exist = 0
    below = 0
    for s in range(g.jump_E.shape[0]):
        e = _jump_energy(g, s, j, w)
        if math.isnan(e):
            continue
        exist |= 1 << s
        if e <= E or (passed >> s) & 1:
            below |= 1 << s
    return exist, below


@kernel
def _node_slots(g, i, j):
    """The same masks at table node (energy i, mass j)."""
    exist = 0
    below = 0
    for s in range(g.jump_E.shape[0]):
        e = g.jump_E[s, j]
        if math.isnan(e):
            continue
        exist |= 1 << s
        if e <= g.energy[i]:
            below |= 1 << s
    return exist, below


@inline_kernel
def node_branch(g, ii, jj, q_exist, q_below):
    """Which stored maximum of node (energy ii, mass jj) is the query's, given the query's
    jump masks (:func:`_query_slots`): 0 where node and query lie on the same side of
    every jump both have, 1 (the node's other maximum) where of one, −1 where of more or
    where that maximum is not valid (the node does not count)."""
    n_exist, n_below = _node_slots(g, ii, jj)
    d = _bits((q_below ^ n_below) & q_exist & n_exist)
    if d == 0:
        br = 0
    elif d == 1:
        br = 1
    else:
        return -1
    if g.values[_VALID, br, ii, jj] < 0.5:
        return -1
    return br


@kernel
def _bits(x):
    n = 0
    while x:
        n += x & 1
        x >>= 1
    return n


@kernel
def guide_at(g, E, m, passed, out):
    """The table's guidance at (E, m).

    Parameters
    ----------
    g : Guide
    E : float
        Energy height. [m]
    m : float
        Mass. [kg]
    passed : int
        Bit mask of the jump slots flown through already: they count as below the query
        whatever E, so that a transition that loses energy after Ē keeps the new
        branch's guidance.
    out : ndarray, shape (9,)
        Filled with h*, dh*/dE, P*, Φ*, fuel flow*, π_a, π_r [m, 1, m s-1, kg s-1, kg s-1,
        1, 1] and the number of jumps below; entry 8 is 1 where (E, m) is outside the table.

    Returns
    -------
    bool
        Whether any node on the query's stretch is valid (else ``out`` is unchanged).
    """
    i, e_out = _cell(g.energy, E)
    j, m_out = _cell(g.inv_mass, 1.0 / m)
    we = (E - g.energy[i]) / (g.energy[i + 1] - g.energy[i])
    wm = (1.0 / m - g.inv_mass[j]) / (g.inv_mass[j + 1] - g.inv_mass[j])
    we = min(max(we, 0.0), 1.0)
    wm = min(max(wm, 0.0), 1.0)
    q_exist, q_below = _query_slots(g, E, j, wm, passed)
    # h on the two energy columns (for the slope) and the other variables bilinearly
    h_c0 = h_c1 = w_c0 = w_c1 = 0.0
    a_h = a_p = a_phi = a_ff = 0.0
    wsum = 0.0
    best_w = -1.0
    bi, bj, bbr = 0, 0, 0
    for a in range(2):
        for b in range(2):
            ii = i + a
            jj = j + b
            br = node_branch(g, ii, jj, q_exist, q_below)
            if br < 0:
                continue
            wa = we if a == 1 else 1.0 - we
            wb = wm if b == 1 else 1.0 - wm
            hv = g.values[_H, br, ii, jj]
            if a == 0:
                h_c0 += wb * hv
                w_c0 += wb
            else:
                h_c1 += wb * hv
                w_c1 += wb
            w = wa * wb
            a_h += w * hv
            a_p += w * g.values[_P, br, ii, jj]
            a_phi += w * g.values[_PHI, br, ii, jj]
            a_ff += w * g.values[_FF, br, ii, jj]
            wsum += w
            if w > best_w:
                best_w = w
                bi, bj, bbr = ii, jj, br
    if best_w < 0.0:
        return False
    if wsum > 0.0:
        a_h /= wsum
        a_p /= wsum
        a_phi /= wsum
        a_ff /= wsum
    else:  # only nodes of zero weight are on the stretch: the first of them
        a_h = g.values[_H, bbr, bi, bj]
        a_p = g.values[_P, bbr, bi, bj]
        a_phi = g.values[_PHI, bbr, bi, bj]
        a_ff = g.values[_FF, bbr, bi, bj]
    pa = g.values[_PA, bbr, bi, bj]
    pr = g.values[_PR, bbr, bi, bj]
    slope = 0.0
    if w_c0 > 0.0 and w_c1 > 0.0:
        slope = (h_c1 / w_c1 - h_c0 / w_c0) / (g.energy[i + 1] - g.energy[i])
    out[0] = a_h
    out[1] = slope
    out[2] = a_p
    out[3] = a_phi
    out[4] = a_ff
    out[5] = pa
    out[6] = pr
    out[7] = _bits(q_below)
    out[8] = 1.0 if (e_out or m_out) else 0.0
    return True


@kernel
def smoothed_branch(g, E, m, passed, width, h0, slope0, scratch):
    """h* and dh*/dE averaged over the energy window E ± w (weights ¼, ½, ¼; the slope a
    central difference over it), w = ``width`` or half the distance to the nearest jump
    if less, so that the window never holds a jump: it rounds the kinks of the path (where it leaves the ground, or a constraint
    starts) and keeps each stretch's own shape. ``h0``, ``slope0``: the guidance at E,
    returned where the window shrinks to nothing or leaves the table. [m, 1]"""
    j, _ = _cell(g.inv_mass, 1.0 / m)
    wm = min(max((1.0 / m - g.inv_mass[j]) / (g.inv_mass[j + 1] - g.inv_mass[j]), 0.0), 1.0)
    w = width
    for s in range(g.jump_E.shape[0]):
        e = _jump_energy(g, s, j, wm)
        if not math.isnan(e):
            w = min(w, 0.5 * abs(e - E))
    if w < 1.0:
        return h0, slope0
    if not guide_at(g, E - w, m, passed, scratch) or scratch[8] > 0.5:
        return h0, slope0
    h_lo = scratch[0]
    if not guide_at(g, E + w, m, passed, scratch) or scratch[8] > 0.5:
        return h0, slope0
    h_hi = scratch[0]
    return 0.25 * h_lo + 0.5 * h0 + 0.25 * h_hi, (h_hi - h_lo) / (2.0 * w)


@kernel
def jump_at(g, s, m):
    """Jump slot s at mass m: (Ē, kind, the pair row: ok, n1, n2, departure energy); Ē
    is NaN where the slot has no jump at this mass."""
    j, _ = _cell(g.inv_mass, 1.0 / m)
    wm = (1.0 / m - g.inv_mass[j]) / (g.inv_mass[j + 1] - g.inv_mass[j])
    wm = min(max(wm, 0.0), 1.0)
    none = (0.0, 0.0, 0.0, 0.0)
    if s < 0:
        return math.nan, 0, none
    e = _jump_energy(g, s, j, wm)
    kind = g.jump_kind[s, j] if g.jump_kind[s, j] > 0 else g.jump_kind[s, j + 1]
    a = g.pairs[s, j]
    b = g.pairs[s, j + 1]
    if a[PAIR_OK] > 0.5 and b[PAIR_OK] > 0.5 and a[PAIR_N1] == b[PAIR_N1] and a[PAIR_N2] == b[PAIR_N2]:
        return e, kind, (1.0, a[1] + (b[1] - a[1]) * wm, a[2] + (b[2] - a[2]) * wm, a[3] + (b[3] - a[3]) * wm)
    if a[PAIR_OK] > 0.5 and wm < 0.5:
        return e, kind, (a[0], a[1], a[2], a[3])
    if b[PAIR_OK] > 0.5 and wm >= 0.5:
        return e, kind, (b[0], b[1], b[2], b[3])
    return e, kind, none


@kernel
def next_jump(g, m, passed):
    """The lowest jump at mass m not flown through yet (``passed``: bit mask of slots):
    (slot, Ē, kind, pair row as :func:`jump_at`); slot −1 if none."""
    j, _ = _cell(g.inv_mass, 1.0 / m)
    wm = (1.0 / m - g.inv_mass[j]) / (g.inv_mass[j + 1] - g.inv_mass[j])
    wm = min(max(wm, 0.0), 1.0)
    best = -1
    best_E = math.inf
    for s in range(g.jump_E.shape[0]):
        if (passed >> s) & 1:
            continue
        e = _jump_energy(g, s, j, wm)
        if not math.isnan(e) and e < best_E:
            best, best_E = s, e
    e, kind, row = jump_at(g, best, m)
    return best, best_E, kind, row


# --------------------------------------------------------------------------------------
# The terminal manoeuvre

#: Entries of the terminal manoeuvre's parameter array (``zoom`` of :func:`fly_segment`).
ZOOM_H, ZOOM_GAMMA, ZOOM_PULL, ZOOM_ALPHA_CAP, ZOOM_LEVEL, ZOOM_REAIM = range(6)
ZOOM_SIZE = 6

#: How far beyond n2 (as a fraction of n2 − 1) the rejoin's arc may pull. [1]
_REJOIN_MARGIN = 0.2

#: The rejoin's load factor is re-aimed until the speed change left to the branch has
#: fallen to this fraction of its value at the rejoin's start, then held. [1]
_REJOIN_REAIM = 0.3

#: Steepest pull-up: the push-over starts here whatever its load factor. [rad]
_ZOOM_STEEPEST = math.radians(75.0)

@kernel
def arc_load_factor(V, gamma, V_f, gamma_f):
    """The constant load factor of an arc from (V, γ) that reaches the path angle γ_f at
    the speed V_f where thrust balances drag: ``n = (V cos γ − V_f cos γ_f)/(V − V_f)``.

    With T = D, dV/dt = −g sin γ and dγ/dt = g (n − cos γ)/V (flat, non-rotating
    Earth), so d/dt [V (cos γ − n)] = 0: the arc keeps V (cos γ − n) (docs/method.md,
    the terminal manoeuvre and the rejoin). Where V_f ≈ V the ratio is 0/0: its sign is
    kept and the load-factor limits clip it. [1]
    """
    den = V - V_f
    if abs(den) < 1e-6:
        den = 1e-6 if den >= 0.0 else -1e-6
    return (V * math.cos(gamma) - V_f * math.cos(gamma_f)) / den


@kernel
def rejoin_load_factor(h, V, gamma, h_b, gamma_b, grav):
    """The load factor of the constant-load-factor arc from (h, V, γ) that joins a branch
    at altitude h_b and path angle γ_b, energy conserved (thrust ≈ drag): it ends at the
    speed V_b = √(V² + 2 g (h − h_b)). [1]"""
    V2 = V * V + 2.0 * grav * (h - h_b)
    if V2 <= 0.0:
        return math.inf if h_b > h else -math.inf
    return arc_load_factor(V, gamma, math.sqrt(V2), gamma_b)


@kernel
def _speed_change_to(h, V, h_b, grav):
    """|V_b − V|: the speed change of an arc from (h, V) to the altitude h_b, energy
    conserved. [m s-1]"""
    return abs(math.sqrt(max(V * V + 2.0 * grav * (h - h_b), 0.0)) - V)


# --------------------------------------------------------------------------------------
# Flying


@kernel
def _mach_floor_altitude(atm, E, max_mach, radius, flat_earth, h_ref):
    """Lowest altitude at energy E where the speed is at most ``max_mach``, or ``h_ref``
    where that lies at or below it (the Mach number at a given energy falls with
    altitude: one evaluation tells). [m]"""
    if energy_height_s(h_ref, max_mach * atmosphere_s(atm, h_ref)[3], radius, flat_earth) >= E:
        return h_ref
    lo = -1000.0
    hi = E
    for _ in range(26):  # to (E + 1 km)/2^26: a millimetre below 60 km
        mid = 0.5 * (lo + hi)
        a = atmosphere_s(atm, mid)[3]
        V = max_mach * a
        if energy_height_s(mid, V, radius, flat_earth) > E:
            hi = mid
        else:
            lo = mid
    return hi


@kernel
def track_load_factor(h, V, gamma, h_ref, gamma_ref, g, p):
    """Commanded load factor of the tracking law (docs/method.md: Flying).

    ``γ_c = γ* + clip(ω/(2ζ) (h* − h)/V, ±max_correction)``, ``dγ/dt = 2ζω (γ_c − γ)``, and
    the load factor that gives that dγ/dt in Eq. 1: a second-order altitude loop of
    bandwidth ω and damping ζ whose altitude term is limited (a raw law overshoots).
    """
    corr = p.omega / (2.0 * p.zeta) * (h_ref - h) / V
    corr = min(max(corr, -p.max_correction), p.max_correction)
    gdot = 2.0 * p.zeta * p.omega * (gamma_ref + corr - gamma)
    centrifugal = 0.0 if p.flat_earth else V / (p.radius + h)
    return V / g * (gdot + (g / V - centrifugal) * math.cos(gamma) - 2.0 * p.omega_gamma)


@kernel
def _branch_angle(g, model, atm, p, y, alpha, passed, gd):
    """Path angle of the table's branch at state y, sin γ* = (dh*/dE) Ė / V, with Ė the
    vehicle's own energy rate there (at α); ``gd`` is scratch for :func:`guide_at`. [rad]"""
    E = energy_height_s(y[0], y[1], p.radius, p.flat_earth)
    if not guide_at(g, E, y[3], passed, gd):
        return 0.0
    fo = forces_s(model, atm, y[0], y[1], y[3], alpha, gd[5], gd[6], p.radius, p.flat_earth)
    Edot = y[1] * (fo[4] - fo[3]) / (y[3] * G_STANDARD)
    return math.asin(min(max(gd[1] * Edot / y[1], -1.0), 1.0))


@kernel
def _write_row(rec, k, t, y, E, alpha, pa, pr, fo, phase, out_of_table, passed, flying):
    """Record row k (:data:`RECORD_COLUMNS`); ``fo`` the forces there (:func:`forces_s`)."""
    rec[k, R_T] = t
    for q in range(7):
        rec[k, R_H + q] = y[q]
    rec[k, R_E] = E
    rec[k, R_ALPHA] = alpha
    rec[k, R_PI_A] = pa
    rec[k, R_PI_R] = pr
    rec[k, R_N] = fo[9]
    rec[k, R_Q] = fo[1]
    rec[k, R_PHASE] = phase
    rec[k, R_OUT] = out_of_table
    rec[k, R_PASSED] = passed
    rec[k, R_MACH] = fo[0]
    rec[k, R_FLYING] = flying


#: Events within a step (:func:`_step_event`): none, the segment's end energy, the
#: departure energy, Ē, the terminal manoeuvre's end (γ through the target's angle).
_NO_EVENT, _EVENT_END, _EVENT_DEPART, _EVENT_EBAR, _EVENT_TERMINAL = range(5)


@kernel
def _rejoin_law(g, model, atm, p, y, alpha, phase, passed, flying, kind, n2, gd, scratch, grav, Edot, n_hold,
                dV_rejoin):
    """The transition's phase past Ē (docs/method.md, the rejoin): the departure's arc
    goes on until the arc that joins the new branch (its h*, γ*) needs n2, then that arc
    is flown (re-aimed while far from the branch, then held), handing over to tracking
    where γ crosses γ* or the branch needs no more pull-up (push-over after a climb).
    ``kind`` and ``n2`` those of the jump flown (:func:`jump_at`), ``gd`` the guidance at
    the state, ``scratch`` room for :func:`_branch_angle`.
    Returns (phase, the rejoin arc's load factor, the speed change at its start)."""
    h, V, gamma = y[0], y[1], y[2]
    if not (passed >> flying) & 1:
        return phase, n_hold, dV_rejoin
    gamma_b = _branch_angle(g, model, atm, p, y, alpha, passed, scratch)
    dive = kind != 2
    if phase == REJOIN and (kind == 0 or (gamma >= gamma_b if dive else gamma <= gamma_b)):
        return BRANCH, n_hold, dV_rejoin
    # the branch where the arc will end: h* there, the energy having changed at its rate
    # over the arc's remaining time
    n_arc = n2 if phase == DEPARTURE else n_hold
    tau = abs(gamma_b - gamma) * V / (grav * max(abs(n_arc - math.cos(gamma)), 0.05))
    h_b = gd[0] + gd[1] * Edot * tau
    n_rejoin = rejoin_load_factor(h, V, gamma, h_b, gamma_b, grav)
    dV = _speed_change_to(h, V, h_b, grav)
    if phase == DEPARTURE and (n_rejoin >= n2 if dive else n_rejoin <= n2):
        phase = REJOIN
        dV_rejoin = dV
        n_hold = n_rejoin
    if phase == REJOIN and (n_rejoin < 1.0 if dive else n_rejoin > 1.0):
        return BRANCH, n_hold, dV_rejoin  # the branch needs no more pull-up: the tracking law joins it
    if phase == REJOIN and dV > _REJOIN_REAIM * dV_rejoin:
        n_hold = n_rejoin  # re-aimed while far from the branch, then held (0/0 there)
    return phase, n_hold, dV_rejoin


@kernel
def _transition_load_factor(phase, kind, n1, n2, n_hold):
    """The commanded load factor of a transition's phase: the departure's n1, or the
    rejoin's predicted arc (re-aimed, :func:`_rejoin_law`) no harder than a little
    beyond n2 (:data:`_REJOIN_MARGIN`); ``kind``, ``n1``, ``n2`` those of the jump
    flown (:func:`jump_at`). [1]"""
    if phase == DEPARTURE:
        return n1
    n_cap = 1.0 + (n2 - 1.0) * (1.0 + _REJOIN_MARGIN)
    return min(max(n_hold, 1.0), n_cap) if kind != 2 else max(min(n_hold, 1.0), n_cap)


@kernel
def _zoom_law(h, V, gamma, zoom, grav, pushing, dV_push, n_push):
    """The terminal manoeuvre's command (docs/method.md, the terminal manoeuvre): the
    pull-up at ``zoom[ZOOM_PULL]`` with α capped until the arc that levels at the
    target's altitude and path angle needs ``zoom[ZOOM_LEVEL]`` (or the path is steep,
    or the target's altitude reached), then that arc, re-aimed every step until its
    speed change has fallen to ``zoom[ZOOM_REAIM]`` of its start's (thrust and drag do
    not quite balance), then held (near the end the ratio is 0/0).
    Returns (n, the α cap [rad], pushing, the push-over's speed change at its start,
    its load factor)."""
    n_req = rejoin_load_factor(h, V, gamma, zoom[ZOOM_H], zoom[ZOOM_GAMMA], grav)
    dV = _speed_change_to(h, V, zoom[ZOOM_H], grav)
    if not pushing and (n_req <= zoom[ZOOM_LEVEL] or gamma > _ZOOM_STEEPEST or h >= zoom[ZOOM_H]):
        pushing = True
        dV_push = dV
        n_push = n_req
    if not pushing:
        return zoom[ZOOM_PULL], zoom[ZOOM_ALPHA_CAP], pushing, dV_push, n_push
    if dV > zoom[ZOOM_REAIM] * dV_push:
        n_push = n_req
    return min(n_push, 1.0), math.inf, pushing, dV_push, n_push


@kernel
def _track_law(g, atm, p, E, passed, y, gd, scratch, grav, Edot):
    """The tracking law's load factor toward the branch (:func:`track_load_factor`):
    h* (smoothed over ``p.smoothing``, :func:`smoothed_branch`) kept a little above the
    ground (a tracking law undershoots its reference by a metre or so) and within the
    path limits, and γ* = asin(dh*/dE Ė / V). ``gd`` the guidance at the state. [1]"""
    h, V, gamma, m = y[0], y[1], y[2], y[3]
    h_star, slope = gd[0], gd[1]
    if p.smoothing > 0.0:
        h_star, slope = smoothed_branch(g, E, m, passed, p.smoothing, gd[0], gd[1], scratch)
    h_ref = max(h_star, _GROUND_CLEARANCE)
    if p.min_altitude > -1e30:
        h_ref = max(h_ref, p.min_altitude)
    if p.max_mach < 1e30:
        h_ref = _mach_floor_altitude(atm, E, p.max_mach, p.radius, p.flat_earth, h_ref)
    s = min(max(slope * Edot / V, -1.0), 1.0)
    return track_load_factor(h, V, gamma, h_ref, math.asin(s), grav, p)


@kernel
def _step_event(g, p, phase, passed, flying, Ebar_flying, m, E, E_new, E_stop, gamma, gamma_new, zoom, pushing):
    """The earliest event within a step from E to E_new (a step at a time: the
    rejoin's hand-over is taken at the start of the step after it, by
    :func:`_rejoin_law`); ``Ebar_flying`` the Ē of the jump flown. Returns (event, the step's fraction to it, the energy to land
    on for an energy event, the slot departed from)."""
    frac = math.inf
    event = _NO_EVENT
    E_target = E_stop
    slot = -1
    if E < E_stop <= E_new:
        frac = (E_stop - E) / (E_new - E)
        event = _EVENT_END
    if phase == BRANCH and p.fly_transitions:
        s, Ebar, kind, row = next_jump(g, m, passed)
        if s >= 0 and row[PAIR_OK] > 0.5 and E < row[PAIR_DEP] <= E_new and E_new < Ebar:
            f = (row[PAIR_DEP] - E) / (E_new - E)
            if f < frac:
                frac, event, E_target, slot = f, _EVENT_DEPART, row[PAIR_DEP], s
    elif phase == DEPARTURE and not (passed >> flying) & 1:
        if E < Ebar_flying <= E_new:
            f = (Ebar_flying - E) / (E_new - E)
            if f < frac:
                frac, event, E_target = f, _EVENT_EBAR, Ebar_flying
    elif phase == TERMINAL:
        # the end: γ falls through the target's angle in the push-over (not the energy)
        frac, event = math.inf, _NO_EVENT
        d0 = gamma - zoom[ZOOM_GAMMA]
        d1 = gamma_new - zoom[ZOOM_GAMMA]
        if pushing and d0 > 0.0 and d1 <= 0.0:
            frac, event = d0 / (d0 - d1), _EVENT_TERMINAL
    return event, frac, E_target, slot


@kernel
def _jumps_passed(g, p, y, passed):
    """The passed-jumps mask with every jump at or below the state's energy added (a
    jump tracked through). """
    E = energy_height_s(y[0], y[1], p.radius, p.flat_earth)
    while True:
        slot, Ebar, kind, row = next_jump(g, y[3], passed)
        if slot < 0 or E < Ebar:
            return passed
        passed |= 1 << slot


@jit
def fly_segment(g, model, atm, p, y0, t0, phase0, passed0, flying0, alpha0, E_stop, zoom, rec, k0):
    """Fly from a state until E reaches ``E_stop`` (or a failure), recording every step.

    Each step: the stop checks; the guidance at the state (:func:`guide_at`); the
    transition's phase past Ē (:func:`_rejoin_law`); the load factor of the phase
    (:func:`_zoom_law`, :func:`_transition_load_factor` or :func:`_track_law`); α for it
    (:func:`~eclimb.runtime.integrator.alpha_warm`); one RK4 step with the controls held
    (:func:`~eclimb.runtime.integrator._rk4`), recorded at its start; the earliest event
    within the step (:func:`_step_event`), landed on with a partial step; the jumps
    tracked through (:func:`_jumps_passed`).

    Parameters
    ----------
    g : Guide
    model : VehicleModel
    atm : AtmosphereTable
    p : Params
    y0 : ndarray, shape (7,)
        (h, V, γ, m, range, fuel volume, cost). [m, m s-1, rad, kg, m, m3, kg or s]
    t0 : float
        [s]
    phase0 : int
        Phase (:data:`PHASES`).
    passed0 : int
        Bit mask of the jump slots flown (or tracked) through so far; in the phase
        "branch" every jump at or below the start's energy is added.
    flying0 : int
        Slot of the jump whose transition is being flown (phases 1, 2), else −1.
    alpha0 : float
        Angle of attack to start the α search from. [rad]
    E_stop : float
        Stop where the energy reaches this (landing on it with a partial step). [m]
    zoom : ndarray, shape (ZOOM_SIZE,)
        The terminal manoeuvre, flown in phase ``terminal`` (``phase0`` = TERMINAL):
        the target altitude ``zoom[ZOOM_H]`` and path angle
        ``zoom[ZOOM_GAMMA]``, the pull-up's load factor ``zoom[ZOOM_PULL]`` and angle-of-
        attack cap ``zoom[ZOOM_ALPHA_CAP]``, the level ``zoom[ZOOM_LEVEL]`` of the
        push-over's load factor (:func:`rejoin_load_factor` to the target) at which the
        pull-up ends, and the fraction ``zoom[ZOOM_REAIM]`` of the speed change left to
        the target altitude below which the
        push-over's load factor is held (above it re-aimed every step: thrust and drag
        do not quite balance; near the end the ratio is 0/0); it stops where γ falls
        through the target's angle. [m, rad, 1, rad, 1, 1]
    rec : ndarray, shape (n_rec, len(RECORD_COLUMNS))
        Records (:data:`RECORD_COLUMNS`).
    k0 : int
        First record row to write.

    Returns
    -------
    (k, reason, phase, passed, alpha, out_of_table_first, flying)
        Rows written up to (excluding) k; :data:`STOP_REASONS` code; the phase, the
        passed-jumps mask and α at the end; the first row flagged outside the table (−1:
        none); the slot being flown at the end.
    """
    y = y0.copy()
    ynew = np.empty(7)
    k1 = np.empty(7)
    k2 = np.empty(7)
    k3 = np.empty(7)
    k4 = np.empty(7)
    tmp = np.empty(7)
    gd = np.zeros(9)
    gd_branch = np.zeros(9)  # scratch of the laws, so that gd keeps the step's guidance
    t = t0
    phase = phase0
    # a start above jumps not yet marked (a flight starting past them) tracks on from them:
    # else the first step's departure check would look at the lowest of those, not the next
    passed = _jumps_passed(g, p, y0, passed0) if phase0 == BRANCH else passed0
    flying = flying0
    alpha = alpha0
    k = k0
    oot_first = -1
    n_rec = rec.shape[0]
    dt = p.dt
    reason = END
    pushing = False
    dV_rejoin = 0.0
    n_hold = 1.0
    n_push = 1.0
    dV_push = 0.0
    E_best = -math.inf
    t_best = t0
    Edot = math.nan
    have_k1 = False
    Ebar_f, kind_f, row_f = jump_at(g, flying, y[3])  # the jump flown (phases departure, rejoin)
    fo_k1 = forces_s(model, atm, y[0], y[1], y[3], alpha, 0.0, 0.0, p.radius, p.flat_earth)
    while True:
        h, V, gamma, m = y[0], y[1], y[2], y[3]
        E = energy_height_s(h, V, p.radius, p.flat_earth)
        if m < p.mass_min:
            reason = FUEL_EXHAUSTED
            break
        if h < 0.0:
            reason = GROUND
            break
        if t > p.t_max:
            reason = TIME_LIMIT
            break
        if y[6] > p.cost_max:
            reason = COST_BOUND
            break
        if k >= n_rec:
            reason = BUFFER_FULL
            break
        if E > E_best + 1e-3:
            E_best = E
            t_best = t
        elif t - t_best > 120.0:  # no energy gained for two minutes
            reason = CEILING
            break
        if not guide_at(g, E, m, passed, gd):
            reason = ENVELOPE
            break
        if gd[8] > 0.5 and oot_first < 0:
            oot_first = k
        pa = gd[5]
        pr = gd[6]
        if not have_k1:
            fo_k1 = forces_s(model, atm, h, V, m, alpha, pa, pr, p.radius, p.flat_earth)
        grav = gravity_s(h, p.radius, p.flat_earth)
        # the vehicle's own energy rate (at the last step's start), filtered over a few
        # seconds: taken raw, it feeds back through the induced drag of the load factor
        # it commands (a step-to-step oscillation between the load-factor limits)
        Edot_now = V * (fo_k1[4] - fo_k1[3]) / (m * G_STANDARD)
        if math.isnan(Edot):
            Edot = Edot_now
        else:
            Edot += min(dt / _EDOT_TAU, 1.0) * (Edot_now - Edot)
        # the guidance of the phase
        if phase == DEPARTURE or phase == REJOIN:
            Ebar_f, kind_f, row_f = jump_at(g, flying, m)
            phase, n_hold, dV_rejoin = _rejoin_law(g, model, atm, p, y, alpha, phase, passed, flying, kind_f,
                                                   row_f[PAIR_N2], gd, gd_branch, grav, Edot, n_hold, dV_rejoin)
        alpha_cap = math.inf
        if phase == TERMINAL:
            n_cmd, alpha_cap, pushing, dV_push, n_push = _zoom_law(h, V, gamma, zoom, grav, pushing, dV_push, n_push)
        elif phase == DEPARTURE or phase == REJOIN:
            n_cmd = _transition_load_factor(phase, kind_f, row_f[PAIR_N1], row_f[PAIR_N2], n_hold)
        else:
            n_cmd = _track_law(g, atm, p, E, passed, y, gd, gd_branch, grav, Edot)
        n_cmd = min(max(n_cmd, model.load_factor_min), model.load_factor_max)
        alpha = min(alpha_warm(model, atm, h, V, m, pa, pr, n_cmd, alpha, p.radius, p.flat_earth), alpha_cap)
        # one step with the controls held; the state it starts from is the record
        fo_k1 = _rk4(y, alpha, pa, pr, model, atm, p, dt, k1, k2, k3, k4, tmp, ynew)
        have_k1 = True
        _write_row(rec, k, t, y, E, alpha, pa, pr, fo_k1, phase, gd[8], passed, flying)
        k += 1
        # the earliest event within the step is landed on with a partial step
        E_new = energy_height_s(ynew[0], ynew[1], p.radius, p.flat_earth)
        event, frac, E_target, slot = _step_event(g, p, phase, passed, flying, Ebar_f, m, E, E_new, E_stop, gamma,
                                                  ynew[2], zoom, pushing)
        if event == _EVENT_TERMINAL:
            frac = min(max(frac, 0.0), 1.0)
            _rk4(y, alpha, pa, pr, model, atm, p, dt * frac, k1, k2, k3, k4, tmp, ynew)
        elif event != _NO_EVENT:
            frac = land_on_energy(y, alpha, pa, pr, model, atm, p, dt, frac, E, E_target, k1, k2, k3, k4, tmp, ynew)
        t += dt * frac if event != _NO_EVENT else dt
        for q in range(7):
            y[q] = ynew[q]
        if event == _EVENT_END or event == _EVENT_TERMINAL:
            reason = END
            break
        if event == _EVENT_DEPART:
            phase = DEPARTURE
            flying = slot
        elif event == _EVENT_EBAR:  # Ē: the new branch's guidance from here (the rejoin follows)
            passed |= 1 << flying
        elif phase == BRANCH:
            passed = _jumps_passed(g, p, y, passed)
    # the final state as the last record
    if k < n_rec:
        h, V, gamma, m = y[0], y[1], y[2], y[3]
        E = energy_height_s(h, V, p.radius, p.flat_earth)
        ok = guide_at(g, E, m, passed, gd)
        pa = gd[5] if ok else 0.0
        pr = gd[6] if ok else 0.0
        fo = forces_s(model, atm, h, V, m, alpha, pa, pr, p.radius, p.flat_earth)
        _write_row(rec, k, t, y, E, alpha, pa, pr, fo, phase, gd[8] if ok else 1.0, passed, flying)
        k += 1
    return k, reason, phase, passed, alpha, oot_first, flying


@jit
def energy_state_prediction(g, E0, E1, m0, n_steps):
    """Time, fuel and cost along the table's path from E0 to E1 with instantaneous jumps:
    ∫ dE/P, ∫ β dE/P, ∫ Φ dE/P with dm/dE = −β/P (midpoint rule on ``n_steps``).

    Returns (time, fuel, cost, ok); ok is False where the path has no positive P.
    """
    gd = np.zeros(9)
    m = m0
    t = 0.0
    fuel = 0.0
    cost = 0.0
    dE = (E1 - E0) / n_steps
    for i in range(n_steps):
        Ea = E0 + dE * i
        if not guide_at(g, Ea, m, 0, gd) or gd[2] <= 0.0:
            return t, fuel, cost, False
        m_mid = m - 0.5 * dE * gd[4] / gd[2]
        Em = Ea + 0.5 * dE
        if not guide_at(g, Em, m_mid, 0, gd) or gd[2] <= 0.0:
            return t, fuel, cost, False
        t += dE / gd[2]
        fuel += dE * gd[4] / gd[2]
        cost += dE * gd[3] / gd[2]
        m -= dE * gd[4] / gd[2]
    return t, fuel, cost, True
