"""The flight's integrator, and constant-load-factor arcs flown with it (docs/method.md: Jumps, Transitions, Flying).

One step of a flight (:func:`_rk4`) is fourth-order Runge–Kutta on Eq. 1 with the
controls held over the step: α is solved once, at the step's start, for the commanded
load factor (:func:`alpha_warm`, warm-started from the previous step's α). The table
build's departure search flies its arcs up to Ē (:func:`fly_arc_lanes`) with exactly
this step, so that the departure it stores is where a flight's n1 arc crosses Ē at V̄.

Everything here works on scalars and plain arrays so that it compiles with numba
(:mod:`.jit`, nogil: builds run these in threads side by side); with ``ECLIMB_NO_JIT``
the same code runs as Python.
"""

from __future__ import annotations

import math

import numpy as np

from .alpha import alpha_for_load_factor_s, normal_terms_s
from .alpha import normal_residual_s as _normal_residual_s
from .earth import energy_height_s
from .eom import rhs_forces_s
from .jit import jit, kernel

__all__ = ["ARC_STATUS", "ARC_COLUMNS", "alpha_warm", "alpha_warm_found",
           "land_on_energy", "fly_arc", "fly_arc_lanes"]

#: Why an arc stopped: its event, no α reaching the load factor (at a step's start), the
#: time allowed, below the ground.
ARC_STATUS = ("event", "alpha_limit", "time_limit", "ground")

#: Columns of :func:`fly_arc_lanes`' ``out``: the state where each arc stopped, the time
#: flown and the energy there.
ARC_COLUMNS = ("h", "V", "gamma", "m", "t", "E")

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


@jit
def fly_arc(model, atm, p, y, n, pa, pr, t_max, stop_E):
    """Fly one arc at the load factor n with the throttles held, until the energy reaches
    ``stop_E`` from below (the departure search's arc up to Ē).

    Each step is a flight's (:func:`_rk4`, α from :func:`alpha_warm_found` at the step's
    start, warm-started from the step before, held over the step), and the event is landed
    on as a flight lands on its energy events (:func:`land_on_energy`).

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
        Energy of the event (NaN: none). [m]

    Returns
    -------
    (status, t)
        :data:`ARC_STATUS` code and the time flown. [s]
    """
    work = np.empty((6, 7))  # the step's scratch: its end, the four stages, a stage's state
    ynew, k1, k2, k3, k4, tmp = work[0], work[1], work[2], work[3], work[4], work[5]
    dt = p.dt
    alpha = math.nan
    t = 0.0
    for _ in range(int(math.ceil(t_max / dt))):
        E = energy_height_s(y[0], y[1], p.radius, p.flat_earth)
        alpha, found = alpha_warm_found(model, atm, y[0], y[1], y[3], pa, pr, n, alpha, p.radius, p.flat_earth)
        if not found:
            return 1, t
        _rk4(y, alpha, pa, pr, model, atm, p, dt, k1, k2, k3, k4, tmp, ynew)
        E_new = energy_height_s(ynew[0], ynew[1], p.radius, p.flat_earth)
        event = E < stop_E <= E_new
        if event:
            frac = land_on_energy(y, alpha, pa, pr, model, atm, p, dt, (stop_E - E) / (E_new - E), E, stop_E, k1,
                                  k2, k3, k4, tmp, ynew)
            t += dt * frac
        else:
            t += dt
        for q in range(7):
            y[q] = ynew[q]
        if event:
            return 0, t
        if y[0] < 0.0:
            return 3, t
    return 2, t


@jit
def fly_arc_lanes(model, atm, p, t_max, y0, n, pa, pr, stop_E, out, status):
    """:func:`fly_arc` for many arcs (lanes), one after the other.

    Parameters
    ----------
    model, atm, p, t_max
        As :func:`fly_arc` (one step and time limit for all lanes).
    y0 : ndarray, shape (L, 7)
        Start states (h, V, γ, m, range, fuel volume, cost).
    n, pa, pr, stop_E : ndarray, shape (L,)
        Each lane's load factor, throttles and energy event (NaN: none).
    out : ndarray, shape (L, 6)
        Receives :data:`ARC_COLUMNS` of each lane.
    status : ndarray of int8, shape (L,)
        Receives the :data:`ARC_STATUS` codes.
    """
    y = np.empty(7)
    for i in range(y0.shape[0]):
        for q in range(7):
            y[q] = y0[i, q]
        st, t = fly_arc(model, atm, p, y, n[i], pa[i], pr[i], t_max, stop_E[i])
        for q in range(4):
            out[i, q] = y[q]
        out[i, 4] = t
        out[i, 5] = energy_height_s(y[0], y[1], p.radius, p.flat_earth)
        status[i] = st
