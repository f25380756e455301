"""Flying an altitude transition on the full equations (METHOD.md §7).

A transition replaces a jump of the energy-state path by two arcs of constant load
factor, flown with Eq. 1 (ε1 = ε2 = 1): n1 from the departure energy E_d on the branch
before the jump until E = Ē, then n2 until the branch after it can be rejoined. Many
arcs are flown at once, as lanes of one array, by a fixed-step fourth-order
Runge–Kutta scheme; α comes at every stage from ``L + T_γ = n m g``. An arc stops at an
event (an energy reached), located inside the last step by one partial step.

The departure energy is the root of ``V(Ē; E_d) − V̄``: found by a scan of trial
departures below Ē, all flown together, then Illinois iterations on the bracket.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import numpy as np

from eclimb.runtime.earth import energy_height
from eclimb.runtime.eom import forces

from .energy_state import DEFAULT_SETTINGS, Problem, branch_values, solve_alpha
from .jumps import _track

__all__ = ["ARC_STATUS", "ArcResult", "branch_state_on_column", "fly_arcs", "find_departure"]

#: Arc status codes.
ARC_STATUS = ("event", "alpha_limit", "time_limit", "ground")

#: Integrated quantities, in the order of the state vector after (h, V, gamma, m).
_EXTRA = ("t", "fuel", "volume")


class ArcResult(NamedTuple):
    """Lane states where each arc stopped."""

    h: np.ndarray  #: [m]
    V: np.ndarray  #: [m s-1]
    gamma: np.ndarray  #: [rad]
    m: np.ndarray  #: [kg]
    t: np.ndarray  #: time flown [s]
    fuel: np.ndarray  #: fuel burned [kg]
    volume: np.ndarray  #: fuel volume burned [m3]
    E: np.ndarray  #: energy height [m]
    alpha_max: np.ndarray  #: largest |α| flown [rad]
    status: np.ndarray  #: ARC_STATUS code


def _rates(pb: Problem, y, n, pi_a, pi_r):
    """d/dt of (h, V, γ, m, t, fuel, volume) with α such that L + T_γ = n m g."""
    h, V, gamma, m = y[0], y[1], y[2], y[3]
    alpha = solve_alpha(pb, h, V, m, pi_a, pi_r, load_factor=n)
    ok = np.isfinite(alpha)
    a = np.where(ok, alpha, 0.0)
    f = forces(pb.model, pb.atmosphere, h, V, m, a, pi_a, pi_r, radius=pb.radius, flat_earth=pb.flat_earth)
    sin_g, cos_g = np.sin(gamma), np.cos(gamma)
    centrifugal = 0.0 if pb.flat_earth else V / (pb.radius + h)
    out = np.empty_like(y)
    out[0] = V * sin_g
    out[1] = (f.thrust_along - f.drag) / m - f.gravity * sin_g
    out[2] = n * f.gravity / V - (f.gravity / V - centrifugal) * cos_g + 2.0 * pb.omega_gamma
    beta = f.beta_a + f.beta_r
    out[3] = -beta
    out[4] = 1.0
    out[5] = beta
    out[6] = f.beta_a / pb.model.ab_density + f.beta_r / pb.model.rk_density
    return out, ok, a


def _step(pb, y, dt, n, pa, pr):
    k1, ok1, a1 = _rates(pb, y, n, pa, pr)
    k2, ok2, _ = _rates(pb, y + 0.5 * dt * k1, n, pa, pr)
    k3, ok3, _ = _rates(pb, y + 0.5 * dt * k2, n, pa, pr)
    k4, ok4, _ = _rates(pb, y + dt * k3, n, pa, pr)
    return y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4), ok1 & ok2 & ok3 & ok4, a1


def _energy(pb: Problem, h, V):
    return energy_height(h, V, radius=pb.radius, flat_earth=pb.flat_earth)


def fly_arcs(pb: Problem, h, V, gamma, m, n, pi_a, pi_r, *, stop_E=None, dt: float = 0.2,
             t_max: float = 600.0) -> ArcResult:
    """Fly constant-load-factor arcs (lanes) until an event.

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
    """
    L = h.shape[0]
    y = np.zeros((3 + 1 + len(_EXTRA), L))
    y[0], y[1], y[2], y[3] = h, V, gamma, m
    status = np.full(L, -1, dtype=np.int8)
    alpha_max = np.zeros(L)
    active = np.arange(L)
    for _ in range(int(np.ceil(t_max / dt))):
        if active.size == 0:
            break
        ya = y[:, active]
        new, ok, a = _step(pb, ya, dt, n[active], pi_a[active], pi_r[active])
        alpha_max[active] = np.maximum(alpha_max[active], np.abs(a))
        E_old = _energy(pb, ya[0], ya[1])
        E_new = _energy(pb, new[0], new[1])
        frac = np.full(active.size, np.nan)
        if stop_E is not None:
            target = stop_E[active]
            hit = (E_new >= target) & (E_old < target)
            frac = np.where(hit, (target - E_old) / (E_new - E_old), frac)
        done = np.isfinite(frac)
        if done.any():  # land on the event with one partial step from the last state
            idx = np.flatnonzero(done)
            part, ok_p, _ = _step(pb, ya[:, idx], dt * frac[idx], n[active[idx]], pi_a[active[idx]],
                                  pi_r[active[idx]])
            new[:, idx] = part
            ok[idx] &= ok_p
        failed = ~ok
        ground = ok & (new[0] < 0.0)
        y[:, active] = np.where(failed[None, :], ya, new)
        status[active[done & ok]] = 0
        status[active[failed]] = 1
        status[active[ground & ~done]] = 3
        active = active[~(done | failed | ground)]
    status[active] = 2
    E = _energy(pb, y[0], y[1])
    return ArcResult(y[0], y[1], y[2], y[3], y[4], y[5], y[6], E, alpha_max, status)


def find_departure(pb: Problem, branch_state: Callable, E_bar, V_bar, n1, *, trials=(0.002, 0.005, 0.01, 0.02, 0.03,
                   0.04, 0.06, 0.08, 0.12, 0.16, 0.24, 0.32, 0.4), tol: float = 0.05, iterations: int = 30,
                   dt: float = 0.2):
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

    miss, _ = shoot(Ed, rep)
    miss = miss.reshape(L, nt)
    # the first sign change of V(Ē) − V̄, counting departures downwards from Ē
    lo_E = np.full(L, np.nan)  # departure that arrives short of V̄ (nearer Ē)
    hi_E = np.full(L, np.nan)  # departure that overshoots V̄ (farther below)
    f_lo = np.full(L, np.nan)
    f_hi = np.full(L, np.nan)
    E_grid = Ed.reshape(L, nt)
    for i in range(L):
        prev = None
        for j in range(nt):
            if not np.isfinite(miss[i, j]):
                continue
            if prev is not None and np.sign(miss[i, j]) != np.sign(miss[i, prev]):
                lo_E[i], f_lo[i] = E_grid[i, prev], miss[i, prev]
                hi_E[i], f_hi[i] = E_grid[i, j], miss[i, j]
                break
            prev = j
    found = np.isfinite(lo_E)
    E_d = np.full(L, np.nan)
    lanes = np.flatnonzero(found)
    a, b, fa, fb = lo_E[lanes], hi_E[lanes], f_lo[lanes], f_hi[lanes]
    side = np.zeros(lanes.size, dtype=np.int8)
    best_E, best_f = a.copy(), fa.copy()
    for it in range(iterations):
        if lanes.size == 0:
            break
        c = (a * fb - b * fa) / (fb - fa)
        # every third step a bisection: the bracket shrinks even where regula falsi stalls
        c = np.where(np.isfinite(c) & (it % 3 != 2), c, 0.5 * (a + b))
        fc, _ = shoot(c, lanes)
        flown = np.isfinite(fc)
        fc = np.where(flown, fc, fb)  # an arc that failed: treat as beyond the root
        better = flown & (np.abs(fc) < np.abs(best_f))
        best_E = np.where(better, c, best_E)
        best_f = np.where(better, fc, best_f)
        same_as_a = np.sign(fc) == np.sign(fa)
        fb = np.where(same_as_a & (side == 1), 0.5 * fb, fb)
        fa = np.where(~same_as_a & (side == -1), 0.5 * fa, fa)
        a, fa = np.where(same_as_a, c, a), np.where(same_as_a, fc, fa)
        b, fb = np.where(same_as_a, b, c), np.where(same_as_a, fb, fc)
        side = np.where(same_as_a, 1, -1).astype(np.int8)
        if np.all(np.abs(best_f) < tol):
            break
    E_d[lanes] = best_E
    status = np.where(found, 0, 1).astype(np.int8)
    ok_lanes = np.flatnonzero(found)
    arc = None
    if ok_lanes.size:
        _, arc = shoot(E_d[ok_lanes], ok_lanes)
    return E_d, arc, status, ok_lanes


def branch_state_on_column(pb: Problem, energy: np.ndarray, V_nodes: np.ndarray, h_nodes: np.ndarray,
                           P_nodes: np.ndarray, mass: float, K: float, settings: dict | None = None) -> Callable:
    """The state of one branch at any energy, for departures from it.

    Parameters
    ----------
    pb : Problem
    energy, V_nodes, h_nodes, P_nodes : ndarray
        The branch on (part of) a table column's energy grid: speed, altitude and
        excess power at the nodes. [m, m s-1, m, m s-1]
    mass, K : float
        The column's mass [kg] and K [kg m-3].

    Returns
    -------
    callable
        ``(E, lanes) -> (h, V, gamma, m, pi_a, pi_r)``: the branch's maximum tracked
        near the nodes' speed (±40 m/s) with its throttles, and the path angle of the
        branch, sin γ = (dh*/dE) P / V, interpolated from the nodes (a finite difference
        of two refined maxima would carry their last-digit noise into γ, and the
        departure is sensitive to γ).
    """
    s = DEFAULT_SETTINGS if settings is None else settings
    slope = np.gradient(h_nodes, energy) if energy.size > 1 else np.zeros(1)
    gamma_nodes = np.arcsin(np.clip(slope * P_nodes / V_nodes, -1.0, 1.0))

    def state(E, lanes):
        m = np.full(E.shape, float(mass))
        k = np.full(E.shape, float(K))
        mx = _track(pb, E, m, k, np.interp(E, energy, V_nodes), np.full(E.shape, 40.0), s)
        vals = branch_values(pb, E, m, k, mx, s)
        gamma = np.interp(E, energy, gamma_nodes)
        return vals["h"][:, 0], mx.V[:, 0], gamma, m, vals["pi_a"][:, 0], vals["pi_r"][:, 0]

    return state
