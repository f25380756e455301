"""Angle of attack for a normal force: a commanded load factor, or Eq. 7 (docs/method.md:
Energy-state optimum, Jumps, Transitions).

The normal-force balance ``L(α) + T_γ(α) = need`` at a state, solved for the lowest α
in the vehicle's [α_min, α_max]: a coarse scan brackets the first crossing from below
and Illinois (modified regula falsi) iterations refine it. Compiled kernels, one state
at a time: the flight's guidance calls :func:`alpha_for_load_factor_s`, the table build
(``pipeline.energy_state.solve_alpha``) loops over :func:`lowest_alpha_root_s`.
"""

from __future__ import annotations

import math

from .aerodynamics import lift_coefficient_s
from .atmosphere import AtmosphereTable, atmosphere_s
from .earth import gravity_s
from .jit import kernel
from .propulsion import airbreather_s, rocket_s
from .vehicle_model import AIRBREATHER_CAPTURE_AREA, VehicleModel

__all__ = [
    "ALPHA_SCAN_STEP",
    "ALPHA_TOLERANCE",
    "normal_residual_s",
    "normal_force_terms_s",
    "normal_terms_s",
    "alpha_for_load_factor_s",
    "lowest_alpha_root_s",
]

#: Largest spacing of the coarse scan over [α_min, α_max] in
#: :func:`alpha_for_load_factor_s` (the default of ``pipeline.energy_state.solve_alpha``). [rad]
ALPHA_SCAN_STEP = 0.0873

#: Width of the final bracket of the α root in :func:`alpha_for_load_factor_s`. [rad]
ALPHA_TOLERANCE = 1e-12

_ALPHA_ITERATIONS = 100


@kernel
def normal_residual_s(model: VehicleModel, mach: float, q_s: float, t_a0: float, t_a1: float, t_r: float,
                       need: float, alpha: float) -> float:
    """(L + T_γ) − need at α [N], with the air-breather thrust affine in α between its
    values ``t_a0`` at α_min and ``t_a1`` at α_max (both engine models are)."""
    a0 = model.alpha_min
    a1 = model.alpha_max
    if t_a0 == t_a1:
        t_a = t_a0
    else:
        t_a = t_a0 + (alpha - a0) / (a1 - a0) * (t_a1 - t_a0)
    cl = lift_coefficient_s(model, mach, alpha)
    normal = model.thrust_vector_factor * (t_a * math.sin(alpha + model.ab_offset)
                                           + t_r * math.sin(alpha + model.rk_offset))
    return q_s * cl + normal - need


@kernel
def normal_force_terms_s(model: VehicleModel, atm_table: AtmosphereTable, h: float, V: float, pi_a: float,
                         pi_r: float) -> tuple:
    """The state's part of :func:`normal_residual_s`: Mach [1], q S [N], and the
    air-breather thrust at α_min and at α_max and the rocket thrust, at the throttles [N]."""
    temperature, pressure, density, sound = atmosphere_s(atm_table, h)
    mach = V / sound
    q_s = 0.5 * density * V * V * model.area
    t_a0 = pi_a * airbreather_s(model, mach, V, h, model.alpha_min, temperature, pressure, density, sound)[0]
    if model.ab_model == AIRBREATHER_CAPTURE_AREA and model.ab_alpha_coefficient != 0.0:
        t_a1 = pi_a * airbreather_s(model, mach, V, h, model.alpha_max, temperature, pressure, density, sound)[0]
    else:  # the thrust does not depend on α
        t_a1 = t_a0
    t_r = pi_r * rocket_s(model, pressure)[0]
    return mach, q_s, t_a0, t_a1, t_r


@kernel
def normal_terms_s(model: VehicleModel, atm_table: AtmosphereTable, h: float, V: float, m: float, pi_a: float,
                   pi_r: float, n: float, radius: float, flat_earth: bool) -> tuple:
    """What the normal-force residual of :func:`alpha_for_load_factor_s` needs at a state:
    :func:`normal_force_terms_s` and the force n m g to reach [N]."""
    mach, q_s, t_a0, t_a1, t_r = normal_force_terms_s(model, atm_table, h, V, pi_a, pi_r)
    return mach, q_s, t_a0, t_a1, t_r, n * m * gravity_s(h, radius, flat_earth)


@kernel
def _illinois_s(model: VehicleModel, mach: float, q_s: float, t_a0: float, t_a1: float, t_r: float, need: float,
                a: float, b: float, fa: float, fb: float, sense: float, iterations: int, tol: float) -> float:
    """Root of ``sense × residual`` in [a, b] where it goes from < 0 (at a) to ≥ 0 (at b):
    Illinois (modified regula falsi) iterations, at most ``iterations``, until the bracket
    is narrower than ``tol`` [rad]."""
    root = 0.5 * (a + b)
    side = 0
    for _ in range(iterations):
        c = (a * fb - b * fa) / (fb - fa)
        if not (math.isfinite(c) and c > a and c < b):
            c = 0.5 * (a + b)
        fc = sense * normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, c)
        root = c
        if fc < 0.0:  # root in [c, b]
            if side == 1:
                fb = 0.5 * fb
            a = c
            fa = fc
            side = 1
        else:  # root in [a, c]
            if side == -1:
                fa = 0.5 * fa
            b = c
            fb = fc
            side = -1
        if fc == 0.0 or b - a < tol:
            break
    return root


@kernel
def _alpha_scan_s(model: VehicleModel, scan_step: float) -> tuple:
    """Points and spacing of the scan of [α_min, α_max] that brackets an α root: spacing
    at most ``scan_step`` [rad], at least 3 points, the k-th at α_min + k·step (the last
    at α_max), as ``np.linspace``."""
    points = int(math.ceil((model.alpha_max - model.alpha_min) / scan_step)) + 1
    if points < 3:
        points = 3
    return points, (model.alpha_max - model.alpha_min) / (points - 1)


@kernel
def alpha_for_load_factor_s(model: VehicleModel, atm_table: AtmosphereTable, h: float, V: float, m: float,
                            pi_a: float, pi_r: float, n: float, radius: float, flat_earth: bool) -> tuple:
    """Angle of attack at which the load factor (L + T_γ)/(m g) equals ``n``.

    Parameters
    ----------
    model : VehicleModel
    atm_table : AtmosphereTable
    h : float
        Altitude. [m]
    V : float
        Speed. [m s-1]
    m : float
        Mass. [kg]
    pi_a, pi_r : float
        Air-breather and rocket throttles. [1]
    n : float
        Commanded load factor. [1]
    radius : float
        Earth radius R. [m]
    flat_earth : bool
        Constant g = g_s.

    Returns
    -------
    alpha : float
        The lowest root in [α_min, α_max] (to :data:`ALPHA_TOLERANCE`), or, where ``n``
        is out of reach, the α limit whose load factor comes closest to ``n``. [rad]
    achieved : bool
        Whether ``alpha`` is a root (False: saturated at a limit).

    Notes
    -----
    As ``pipeline.energy_state.solve_alpha(..., load_factor=n)``: a scan of
    [α_min, α_max] at spacing at most :data:`ALPHA_SCAN_STEP` (at least 3 points)
    brackets the first crossing of n from below, which Illinois iterations refine; the
    air-breather thrust, affine in α in both engine models, is evaluated at the two
    limits and interpolated. Where the scan has no crossing from below but one from
    above (n(α) decreasing through n, which the shipped vehicles never do), that one is
    refined instead. With no crossing at all, the limit with the smaller |n(α) − n|
    is returned, i.e. α_max when n lies above n(α) everywhere and n(α) increases, α_min
    when below.
    """
    mach, q_s, t_a0, t_a1, t_r, need = normal_terms_s(model, atm_table, h, V, m, pi_a, pi_r, n, radius, flat_earth)
    a0 = model.alpha_min
    a1 = model.alpha_max
    points, step = _alpha_scan_s(model, ALPHA_SCAN_STEP)
    f_first = normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, a0)
    if f_first == 0.0:
        return a0, True
    prev_a = a0
    prev_f = f_first
    down = False  # a crossing from above was seen (fallback)
    d_lo = 0.0
    d_hi = 0.0
    fd_lo = 0.0
    fd_hi = 0.0
    f_last = f_first
    for k in range(1, points):
        a = a1 if k == points - 1 else k * step + a0  # as np.linspace
        f = normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, a)
        if prev_f < 0.0 and f >= 0.0:
            return _illinois_s(model, mach, q_s, t_a0, t_a1, t_r, need, prev_a, a, prev_f, f, 1.0, _ALPHA_ITERATIONS,
                               ALPHA_TOLERANCE), True
        if not down and prev_f > 0.0 and f <= 0.0:
            down = True
            d_lo = prev_a
            d_hi = a
            fd_lo = prev_f
            fd_hi = f
        prev_a = a
        prev_f = f
        f_last = f
    if down:
        return _illinois_s(model, mach, q_s, t_a0, t_a1, t_r, need, d_lo, d_hi, -fd_lo, -fd_hi, -1.0,
                           _ALPHA_ITERATIONS, ALPHA_TOLERANCE), True
    if abs(f_last) < abs(f_first) or (abs(f_last) == abs(f_first) and f_last < 0.0):
        return a1, False
    return a0, False


@kernel
def lowest_alpha_root_s(model: VehicleModel, mach: float, q_s: float, t_a0: float, t_a1: float, t_r: float,
                        need: float, scan_step: float, iterations: int, tol: float) -> float:
    """The lowest α in [α_min, α_max] at which L + T_γ reaches ``need`` from below, or NaN.

    The normal-force balance of the energy-state solve (Eq. 7, or a commanded load
    factor): a scan at spacing at most ``scan_step`` [rad] (at least 3 points, as
    ``np.linspace``) brackets the first crossing from below, which :func:`_illinois_s`
    refines (``iterations``, ``tol`` [rad]). Unlike :func:`alpha_for_load_factor_s` there
    is no fallback: no crossing from below is no solution (NaN).

    Parameters
    ----------
    model : VehicleModel
    mach, q_s : float
        Mach number [1] and dynamic pressure times the reference area [N].
    t_a0, t_a1, t_r : float
        Air-breather thrust at α_min and at α_max, rocket thrust, at their throttles. [N]
    need : float
        The normal force to reach. [N]
    """
    a0 = model.alpha_min
    a1 = model.alpha_max
    points, step = _alpha_scan_s(model, scan_step)
    prev_a = a0
    prev_f = normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, a0)
    if prev_f == 0.0:
        return a0
    for k in range(1, points):
        a = a1 if k == points - 1 else k * step + a0
        f = normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, a)
        if prev_f < 0.0 and f >= 0.0:
            return _illinois_s(model, mach, q_s, t_a0, t_a1, t_r, need, prev_a, a, prev_f, f, 1.0, iterations, tol)
        prev_a = a
        prev_f = f
    return math.nan

