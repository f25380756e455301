"""The flight's integrator, and constant-load-factor arcs flown with it (docs/method.md: Jumps, Transitions, Flying).

One step of a flight (:func:`_rk4`) is fourth-order Runge–Kutta on Eq. 1 with the
controls held over the step: α is solved once, at the step's start, for the commanded
load factor (:func:`alpha_warm`, warm-started from the previous step's α). The table
build flies its transitions' arcs (:func:`fly_arc_lanes`) with exactly this step, so
that the departure, the crossing of Ē and the rejoin it stores are those of a flight.

Everything here works on scalars and plain arrays so that it compiles with numba
(:mod:`.jit`, nogil: builds run these in threads side by side); with ``ECLIMB_NO_JIT``
the same code runs as Python.
"""

from __future__ import annotations

import math

import numpy as np

from .interpolation import Table1D, interp1d_s
from .alpha import alpha_for_load_factor_s, normal_terms_s
from .alpha import normal_residual_s as _normal_residual_s
from .earth import energy_height_s
from .eom import forces_s, rhs_forces_s
from .jit import jit, kernel

__all__ = ["ARC_STATUS", "ARC_COLUMNS", "ARC_RECORD", "alpha_warm", "alpha_warm_found",
           "land_on_energy", "fly_arc", "fly_arc_lanes"]

#: Why an arc stopped: its event, no α reaching the load factor (at a step's start), the
#: time allowed, below the ground.
ARC_STATUS = ("event", "alpha_limit", "time_limit", "ground")

#: Columns of :func:`fly_arc_lanes`' ``out``: the state where each arc stopped, the time,
#: fuel and fuel volume flown, the energy there, and the envelope met along the arc (the
#: largest |α| and dynamic pressure, the load-factor range (L + T_γ)/(m g)).
ARC_COLUMNS = ("h", "V", "gamma", "m", "t", "fuel", "volume", "E", "alpha_max", "q_max", "n_low", "n_high")

#: Columns of an arc's record (one row per step's start, and the end): time, the state
#: (h, V, γ, m, range, fuel volume, cost), energy, α.
ARC_RECORD = ("t", "h", "V", "gamma", "m", "range", "volume", "cost", "E", "alpha")

#: An energy event is landed on within this. [m]
_ENERGY_EVENT_TOLERANCE = 1e-3


@kernel
def _rk4(y, alpha, pa, pr, model, atm, p, dt, k1, k2, k3, k4, tmp, out):
    """One RK4 step with the controls held; returns the forces at its start."""
    f1 = rhs_forces_s(y[0], y[1], y[2], y[3], alpha, pa, pr, model, atm, p.omega_gamma, p.radius, p.flat_earth,
                      p.K, p.objective, k1)
    for q in range(7):
        tmp[q] = y[q] + 0.5 * dt * k1[q]
    rhs_forces_s(tmp[0], tmp[1], tmp[2], tmp[3], alpha, pa, pr, model, atm, p.omega_gamma, p.radius, p.flat_earth,
                 p.K, p.objective, k2)
    for q in range(7):
        tmp[q] = y[q] + 0.5 * dt * k2[q]
    rhs_forces_s(tmp[0], tmp[1], tmp[2], tmp[3], alpha, pa, pr, model, atm, p.omega_gamma, p.radius, p.flat_earth,
                 p.K, p.objective, k3)
    for q in range(7):
        tmp[q] = y[q] + dt * k3[q]
    rhs_forces_s(tmp[0], tmp[1], tmp[2], tmp[3], alpha, pa, pr, model, atm, p.omega_gamma, p.radius, p.flat_earth,
                 p.K, p.objective, k4)
    for q in range(7):
        out[q] = y[q] + dt / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])
    return f1


@kernel
def alpha_warm_found(model, atm, h, V, m, pa, pr, n, alpha0, radius, flat_earth):
    """α for the load factor n by secant iterations from the previous step's α0 (a few
    lift evaluations), falling back to the full bracketed solve
    (:func:`~eclimb.runtime.alpha.alpha_for_load_factor_s`) where they do not converge
    inside [α_min, α_max] on a rising branch of n(α); and whether α reaches n (False:
    saturated at an α limit). [rad], bool"""
    a_lo = model.alpha_min
    a_hi = model.alpha_max
    if a_lo < alpha0 < a_hi:
        mach, q_s, t_a0, t_a1, t_r, need = normal_terms_s(model, atm, h, V, m, pa, pr, n, radius, flat_earth)
        a = alpha0
        b = alpha0 + 1e-4
        fa = _normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, a)
        fb = _normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, b)
        for _ in range(8):
            if fb == fa or (fb - fa) / (b - a) <= 0.0:
                break
            c = b - fb * (b - a) / (fb - fa)
            if not (a_lo <= c <= a_hi):
                break
            a, fa = b, fb
            b = c
            fb = _normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, b)
            if abs(b - a) < 1e-11:
                return b, True
    return alpha_for_load_factor_s(model, atm, h, V, m, pa, pr, n, radius, flat_earth)


@kernel
def alpha_warm(model, atm, h, V, m, pa, pr, n, alpha0, radius, flat_earth):
    """:func:`alpha_warm_found`'s α (saturated at a limit where n is out of reach). [rad]"""
    return alpha_warm_found(model, atm, h, V, m, pa, pr, n, alpha0, radius, flat_earth)[0]


@kernel
def land_on_energy(y, alpha, pa, pr, model, atm, p, dt, frac, E0, E_target, k1, k2, k3, k4, tmp, out):
    """The partial step from y that ends on the energy ``E_target``: a step of ``dt × frac``
    (frac the linear estimate, clamped to [0, 1]), then secant steps on the fraction
    until E is within 1 mm of the target (at most four). Writes the state to ``out``;
    returns the fraction flown.

    Parameters
    ----------
    y : ndarray, shape (7,)
        The step's start, at energy ``E0``. [m]
    alpha, pa, pr : float
        Controls held over the step. [rad, 1, 1]
    dt : float
        The full step. [s]
    """
    frac = min(max(frac, 0.0), 1.0)
    _rk4(y, alpha, pa, pr, model, atm, p, dt * frac, k1, k2, k3, k4, tmp, out)
    f_prev, E_prev = 0.0, E0
    for _ in range(4):
        E_part = energy_height_s(out[0], out[1], p.radius, p.flat_earth)
        if abs(E_part - E_target) < _ENERGY_EVENT_TOLERANCE or E_part == E_prev:
            break
        f_new = frac + (E_target - E_part) * (frac - f_prev) / (E_part - E_prev)
        f_prev, E_prev = frac, E_part
        frac = min(max(f_new, 0.0), 1.0)
        _rk4(y, alpha, pa, pr, model, atm, p, dt * frac, k1, k2, k3, k4, tmp, out)
    return frac


@kernel
def _write_arc_row(rec, k, t, y, E, alpha):
    if k < rec.shape[0]:
        rec[k, 0] = t
        for q in range(7):
            rec[k, 1 + q] = y[q]
        rec[k, 8] = E
        rec[k, 9] = alpha


@jit
def fly_arc(model, atm, p, y, n, pa, pr, t_max, stop_E, gamma_nodes, rec):
    """Fly one arc at the load factor n with the throttles held, until an event.

    Each step is a flight's (:func:`_rk4`, α from :func:`alpha_warm_found` at the step's
    start, warm-started from the step before, held over the step). The events: the energy
    reaching ``stop_E`` from below, landed on as a flight lands on its energy events
    (:func:`land_on_energy`); γ crossing the path angle of a branch, in either sense
    (rising through it after a dive's pull-up, falling after a climb's push-over), landed
    on with one partial step of the linear fraction. The earlier of the two ends the arc.

    Parameters
    ----------
    model : VehicleModel
    atm : AtmosphereTable
    p : Params
        The flight's constants (:class:`~eclimb.runtime.guidance.Params`): Ω_γ, R, the
        Earth model, K and the objective (the cost rate), and the step ``dt``. [s]
    y : ndarray, shape (7,)
        (h, V, γ, m, range, fuel volume, cost) at the start, overwritten with the state
        where the arc stopped. [m, m s-1, rad, kg, m, m3, kg or s]
    n, pa, pr : float
        Load factor and throttles. [1]
    t_max : float
        Steps allowed: ``ceil(t_max / dt)``; then the status is ``time_limit``. [s]
    stop_E : float
        Energy of the energy event (NaN: none). [m]
    gamma_nodes : Table1D
        The branch's path angle over energy (linear, clamped at the ends); fewer than
        two nodes: no γ event. [m, rad]
    rec : ndarray, shape (n_rec, 10)
        Rows of :data:`ARC_RECORD` at every step's start and at the end, as long as they
        fit (``n_rec`` = 0: none kept).

    Returns
    -------
    (status, t, alpha_max, q_max, n_low, n_high, rows)
        :data:`ARC_STATUS` code, the time flown [s], the largest |α| [rad] and dynamic
        pressure [Pa] and the range of the load factor [1] met at the steps' starts and
        at the end, and the rows of ``rec`` written.
    """
    work = np.empty((6, 7))  # the step's scratch: its end, the four stages, a stage's state
    ynew, k1, k2, k3, k4, tmp = work[0], work[1], work[2], work[3], work[4], work[5]
    dt = p.dt
    use_gamma = gamma_nodes.x.shape[0] >= 2
    alpha = math.nan
    alpha_max = 0.0
    q_max = 0.0
    n_low = math.inf
    n_high = -math.inf
    t = 0.0
    k = 0
    status = 2
    for _ in range(int(math.ceil(t_max / dt))):
        E = energy_height_s(y[0], y[1], p.radius, p.flat_earth)
        alpha, found = alpha_warm_found(model, atm, y[0], y[1], y[3], pa, pr, n, alpha, p.radius, p.flat_earth)
        if not found:
            status = 1
            break
        fo = _rk4(y, alpha, pa, pr, model, atm, p, dt, k1, k2, k3, k4, tmp, ynew)
        alpha_max = max(alpha_max, abs(alpha))
        q_max = max(q_max, fo[1])
        n_low = min(n_low, fo[9])
        n_high = max(n_high, fo[9])
        _write_arc_row(rec, k, t, y, E, alpha)
        k += 1
        E_new = energy_height_s(ynew[0], ynew[1], p.radius, p.flat_earth)
        frac = math.inf
        event = 0  # 1 energy, 2 path angle
        if E < stop_E <= E_new:
            frac = (stop_E - E) / (E_new - E)
            event = 1
        if use_gamma:
            d_old = y[2] - interp1d_s(gamma_nodes, E)
            d_new = ynew[2] - interp1d_s(gamma_nodes, E_new)
            if (d_old < 0.0 and d_new >= 0.0) or (d_old > 0.0 and d_new <= 0.0):
                f = -d_old / (d_new - d_old)
                if f < frac:
                    frac, event = f, 2
        if event == 1:
            frac = land_on_energy(y, alpha, pa, pr, model, atm, p, dt, frac, E, stop_E, k1, k2, k3, k4, tmp, ynew)
        elif event == 2:
            frac = min(max(frac, 0.0), 1.0)
            _rk4(y, alpha, pa, pr, model, atm, p, dt * frac, k1, k2, k3, k4, tmp, ynew)
        t += dt * frac if event > 0 else dt
        for q in range(7):
            y[q] = ynew[q]
        if event > 0:
            status = 0
            break
        if y[0] < 0.0:
            status = 3
            break
    # the end: α for n there (the envelope), and the last record
    E = energy_height_s(y[0], y[1], p.radius, p.flat_earth)
    alpha, found = alpha_warm_found(model, atm, y[0], y[1], y[3], pa, pr, n, alpha, p.radius, p.flat_earth)
    if found:
        fo = forces_s(model, atm, y[0], y[1], y[3], alpha, pa, pr, p.radius, p.flat_earth)
        alpha_max = max(alpha_max, abs(alpha))
        q_max = max(q_max, fo[1])
        n_low = min(n_low, fo[9])
        n_high = max(n_high, fo[9])
    _write_arc_row(rec, k, t, y, E, alpha)
    k = min(k + 1, rec.shape[0])
    return status, t, alpha_max, q_max, n_low, n_high, k


@jit
def fly_arc_lanes(model, atm, p, t_max, y0, n, pa, pr, stop_E, gamma_E, gamma, rec, out, status, rows):
    """:func:`fly_arc` for many arcs (lanes), one after the other.

    Parameters
    ----------
    model, atm, p, t_max
        As :func:`fly_arc` (one step and time limit for all lanes).
    y0 : ndarray, shape (L, 7)
        Start states (h, V, γ, m, range, fuel volume, cost).
    n, pa, pr, stop_E : ndarray, shape (L,)
        Each lane's load factor, throttles and energy event (NaN: none).
    gamma_E : ndarray, shape (n_e,)
        Energies of the branch nodes of the γ event (fewer than two: no γ event). [m]
    gamma : ndarray, shape (L, n_e)
        Each lane's branch path angle at those nodes. [rad]
    rec : ndarray, shape (L, n_rec, 10) or (0, n_rec, 10)
        Each lane's record (:data:`ARC_RECORD`); no lanes: none kept.
    out : ndarray, shape (L, 12)
        Receives :data:`ARC_COLUMNS` of each lane.
    status : ndarray of int8, shape (L,)
        Receives the :data:`ARC_STATUS` codes.
    rows : ndarray of int64, shape (L,)
        Receives the rows of ``rec`` written per lane.
    """
    y = np.empty(7)
    none = np.empty((0, rec.shape[2]))
    for i in range(y0.shape[0]):
        for q in range(7):
            y[q] = y0[i, q]
        nodes = Table1D(gamma_E, gamma[i], gamma[i], 0)
        lane_rec = rec[i] if rec.shape[0] > 0 else none
        st, t, a_max, q_max, n_low, n_high, k = fly_arc(model, atm, p, y, n[i], pa[i], pr[i], t_max, stop_E[i],
                                                       nodes, lane_rec)
        out[i, 0] = y[0]
        out[i, 1] = y[1]
        out[i, 2] = y[2]
        out[i, 3] = y[3]
        out[i, 4] = t
        out[i, 5] = y0[i, 3] - y[3]
        out[i, 6] = y[5] - y0[i, 5]
        out[i, 7] = energy_height_s(y[0], y[1], p.radius, p.flat_earth)
        out[i, 8] = a_max
        out[i, 9] = q_max
        out[i, 10] = n_low
        out[i, 11] = n_high
        status[i] = st
        rows[i] = k
