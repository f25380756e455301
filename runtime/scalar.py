"""Scalar vehicle physics for the flight integrator: one state at a time, compiled.

The vectorised numpy functions of :mod:`.atmosphere`, :mod:`.vehicle`, :mod:`.earth`
and :mod:`.eom` are the pipeline's. Called on a single state they spend almost all
their time allocating 1-element arrays (about 90 µs per right-hand side, even under
numba), so this module holds the flight's own scalar form of the same arithmetic, in
the same order: compiled with numba (:mod:`.jit`: ``cache=True``, numpy's
floating-point error model, no reference counting), an integrator calls these at every
RK4 stage for well under 1 µs per right-hand side; with ``ECLIMB_NO_JIT`` set they are
plain Python functions, the checking path. The tests hold the two forms together to
1e-12 relative. Table interpolation has one implementation only: the kernels
:func:`~.interpolation.interp1d_s` and :func:`~.interpolation.interp2d_s`, which the
array functions of :mod:`.interpolation` loop over.

These functions do not validate their inputs (V must be positive, the Earth radius
positive; use the array API for checked calls). Every function takes the kernels'
NamedTuples (:class:`~.vehicle.VehicleModel`, :class:`~.interpolation.Table1D`,
:class:`~.interpolation.Table2D`, :class:`~.atmosphere.AtmosphereTable`) and floats,
positionally, and returns floats or tuples of floats.
"""

from __future__ import annotations

import math

import numpy as np

from .atmosphere import AtmosphereTable
from .constants import G_STANDARD
from .vehicle import (
    AERO_TABLE,
    AIRBREATHER_THRUST_TABLE,
    NONE,
    VehicleModel,
)

__all__ = [
    "JIT_ENABLED",
    "ALPHA_SCAN_STEP",
    "ALPHA_TOLERANCE",
    "FORCE_NAMES",
    "jit",
    "atmosphere_s",
    "interp1d_s",
    "interp2d_s",
    "aero_s",
    "airbreather_s",
    "rocket_s",
    "gravity_s",
    "forces_s",
    "rhs_s",
    "rhs_forces_s",
    "alpha_for_load_factor_s",
    "normal_terms_s",
    "lowest_alpha_root_s",
]


from .jit import JIT_ENABLED, jit, kernel as _kernel  # noqa: F401 (re-exported)
from .interpolation import _clip_s, interp1d_s, interp2d_s  # noqa: F401 (interp*_s re-exported)

#: Largest spacing of the coarse scan over [α_min, α_max] in
#: :func:`alpha_for_load_factor_s` (the default of ``pipeline.energy_state.solve_alpha``). [rad]
ALPHA_SCAN_STEP = 0.0873

#: Width of the final bracket of the α root in :func:`alpha_for_load_factor_s`. [rad]
ALPHA_TOLERANCE = 1e-12

_ALPHA_ITERATIONS = 100

#: Names of the elements of the tuple :func:`forces_s` returns (``eom.Forces`` fields).
FORCE_NAMES = ("mach", "q", "lift", "drag", "thrust_along", "thrust_normal", "beta_a", "beta_r", "gravity",
               "load_factor")


# --------------------------------------------------------------------------------------
# Atmosphere

@_kernel
def atmosphere_s(table: AtmosphereTable, h: float) -> tuple:
    """Ambient state at one altitude; scalar form of :func:`.atmosphere.atmosphere_state`.

    Parameters
    ----------
    table : AtmosphereTable
        The tabulated atmosphere (``Atmosphere.table``).
    h : float
        Geometric altitude above the surface. [m]

    Returns
    -------
    temperature : float
        [K]
    pressure : float
        [Pa]
    density : float
        [kg m-3]
    speed_of_sound : float
        [m s-1]

    Notes
    -----
    Linear interpolation of ln p, ln ρ, T and a on the uniform grid; the first cell is
    continued below the grid; above it T and a are held and ln p, ln ρ continue with
    the top cell's slopes (isothermal).
    """
    n = table.temperature.shape[0]
    x = (h - table.h0) / table.dh
    top = float(n - 1)
    xc = top if x > top else x
    i = int(xc) if xc > 0.0 else 0  # floor, xc being in [0, top] here
    if i > n - 2:
        i = n - 2
    w = xc - i
    lp = table.log_pressure[i] * (1.0 - w) + table.log_pressure[i + 1] * w
    lr = table.log_density[i] * (1.0 - w) + table.log_density[i + 1] * w
    t = table.temperature[i] * (1.0 - w) + table.temperature[i + 1] * w
    a = table.speed_of_sound[i] * (1.0 - w) + table.speed_of_sound[i + 1] * w
    extra = x - top if x > top else 0.0
    lp = lp + extra * (table.log_pressure[n - 1] - table.log_pressure[n - 2])
    lr = lr + extra * (table.log_density[n - 1] - table.log_density[n - 2])
    return t, math.exp(lp), math.exp(lr), a


# --------------------------------------------------------------------------------------
# Vehicle

@_kernel
def _lift_coefficient_s(model: VehicleModel, mach: float, alpha: float) -> float:
    """CL alone, exactly as :func:`aero_s` computes it."""
    if model.aero_model == AERO_TABLE:
        return interp2d_s(model.lift, mach, alpha)
    return interp1d_s(model.lift_slope, mach) * alpha


@_kernel
def aero_s(model: VehicleModel, mach: float, alpha: float) -> tuple:
    """Lift and drag coefficients; scalar form of :func:`.vehicle.aerodynamic_coefficients`.

    Parameters
    ----------
    model : VehicleModel
    mach : float
        Mach number. [1]
    alpha : float
        Angle of attack. [rad]

    Returns
    -------
    cl, cd : float
        Lift and drag coefficients on the reference area. [1]

    Notes
    -----
    ``table`` model: CL(M, α), CD(M, α) from the 2-D tables. ``polar`` model:
    CL = CLα(M) α, CD = CD0(M) + κ(M) CLα(M) α².
    """
    if model.aero_model == AERO_TABLE:
        return interp2d_s(model.lift, mach, alpha), interp2d_s(model.drag, mach, alpha)
    cla = interp1d_s(model.lift_slope, mach)
    cl = cla * alpha
    cd = interp1d_s(model.zero_lift_drag, mach) + interp1d_s(model.induced_drag, mach) * cla * alpha * alpha
    return cl, cd


@_kernel
def airbreather_s(model: VehicleModel, mach: float, V: float, h: float, alpha: float, temperature: float,
                  pressure: float, density: float, speed_of_sound: float) -> tuple:
    """Air-breather thrust and fuel flow at π_a = 1; scalar form of :func:`.vehicle.airbreather_max_thrust`.

    Parameters
    ----------
    model : VehicleModel
    mach : float
        Mach number. [1]
    V : float
        Airspeed. [m s-1]
    h : float
        Altitude. [m]
    alpha : float
        Angle of attack. [rad]
    temperature, pressure, density, speed_of_sound : float
        Ambient state at ``h`` (:func:`atmosphere_s`). [K, Pa, kg m-3, m s-1]

    Returns
    -------
    max_thrust : float
        Thrust along the engine axis. [N]
    max_fuel_flow : float
        Fuel mass flow at that thrust. [kg s-1]

    Notes
    -----
    ``thrust_table``: T(M, h) clipped at zero, β = T/(g_s Isp). ``capture_area``:
    T = e f_st ṁ_air Isp_a g_s, ṁ_air = ρ V A_c, with the turbojet low-speed blend if the
    vehicle has one. Zero above the engine's Mach limit and for a vehicle without an
    air-breather. ``speed_of_sound`` is not used (kept for a uniform signature).
    """
    if model.ab_model == NONE:
        return 0.0, 0.0
    if model.ab_model == AIRBREATHER_THRUST_TABLE:
        thrust = interp2d_s(model.ab_thrust, mach, h)
        if thrust < 0.0:
            thrust = 0.0
        flow = thrust / (G_STANDARD * model.ab_isp)
    else:
        f_st = model.ab_fuel_air
        isp1 = interp1d_s(model.ab_isp_phi_1, mach)
        capture = (interp1d_s(model.ab_thrust_coefficient, mach) * V
                   * (1.0 + model.ab_alpha_coefficient * alpha) / (2.0 * f_st * isp1 * G_STANDARD))
        if capture < 0.0:
            capture = 0.0
        air = density * V * capture
        flow = interp1d_s(model.ab_equivalence, mach) * f_st * air
        thrust = flow * interp1d_s(model.ab_isp_schedule, mach) * G_STANDARD
        if model.ab_low_speed:
            ram = 1.0 + 0.2 * mach * mach
            delta0 = pressure / model.ls_pressure * ram ** 3.5
            theta0 = temperature / model.ls_temperature * ram
            excess = theta0 - model.ls_throttle_ratio
            if excess < 0.0:
                excess = 0.0
            root_mach = math.sqrt(mach) if mach >= 0.0 else math.nan  # NaN as np.sqrt, not a raise
            lapse = delta0 * (1.0 - 0.3 * (theta0 - 1.0) - 0.1 * root_mach - 1.5 * excess / (1.5 + mach))
            if lapse < 0.0:
                lapse = 0.0
            t_ls = model.ls_thrust * lapse
            s = _clip_s((mach - model.ls_mach_start) / (model.ls_mach_end - model.ls_mach_start), 0.0, 1.0)
            w = s * s * (3.0 - 2.0 * s)
            thrust = (1.0 - w) * t_ls + w * thrust
            flow = (1.0 - w) * t_ls / (G_STANDARD * model.ls_isp) + w * flow
    if mach > model.ab_mach_max:
        return 0.0, 0.0
    return thrust, flow


@_kernel
def rocket_s(model: VehicleModel, pressure: float) -> tuple:
    """Rocket thrust and propellant flow at π_r = 1; scalar form of :func:`.vehicle.rocket_max_thrust`.

    Parameters
    ----------
    model : VehicleModel
    pressure : float
        Ambient pressure. [Pa]

    Returns
    -------
    max_thrust : float
        ``max(T_vac − p A_e, 0)``, along the nozzle axis. [N]
    max_flow : float
        ``T_vac / (g_s Isp_vac)``. [kg s-1]

    Both are zero for a vehicle without a rocket.
    """
    if model.rk_model == NONE:
        return 0.0, 0.0
    thrust = model.rk_vacuum_thrust - pressure * model.rk_exit_area
    if thrust < 0.0:
        thrust = 0.0
    return thrust, model.rk_vacuum_thrust / (G_STANDARD * model.rk_isp)


# --------------------------------------------------------------------------------------
# Earth and equations of motion

@_kernel
def gravity_s(h: float, radius: float, flat_earth: bool) -> float:
    """Local gravitational acceleration; scalar form of :func:`.earth.gravity`.

    Parameters
    ----------
    h : float
        Altitude. [m]
    radius : float
        Earth radius R. [m]
    flat_earth : bool
        If True, g = g_s.

    Returns
    -------
    float
        ``g = g_s (R/(R+h))²``. [m s-2]
    """
    if flat_earth:
        return G_STANDARD
    r = radius / (radius + h)
    return G_STANDARD * (r * r)


@_kernel
def forces_s(model: VehicleModel, atm_table: AtmosphereTable, h: float, V: float, m: float, alpha: float,
             pi_a: float, pi_r: float, radius: float, flat_earth: bool) -> tuple:
    """Forces and flows at one state; scalar form of :func:`.eom.forces`.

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
    alpha : float
        Angle of attack. [rad]
    pi_a, pi_r : float
        Air-breather and rocket throttles. [1]
    radius : float
        Earth radius R. [m]
    flat_earth : bool
        Constant g = g_s.

    Returns
    -------
    tuple of 10 floats
        In the order of ``eom.Forces`` (:data:`FORCE_NAMES`): Mach [1], dynamic pressure
        q [Pa], lift L [N], drag D [N], thrust along the velocity T_V [N], thrust normal
        to it T_γ [N], air-breather fuel flow β_a [kg s-1], rocket propellant flow β_r
        [kg s-1], local gravity g [m s-2], load factor n = (L + T_γ)/(m g) [1].
    """
    temperature, pressure, density, sound = atmosphere_s(atm_table, h)
    mach = V / sound
    q = 0.5 * density * V * V
    cl, cd = aero_s(model, mach, alpha)
    lift = q * model.area * cl
    drag = q * model.area * cd
    t_a, b_a = airbreather_s(model, mach, V, h, alpha, temperature, pressure, density, sound)
    t_r, b_r = rocket_s(model, pressure)
    t_a = pi_a * t_a
    t_r = pi_r * t_r
    ang_a = alpha + model.ab_offset
    ang_r = alpha + model.rk_offset
    f_v = model.thrust_vector_factor
    along = f_v * (t_a * math.cos(ang_a) + t_r * math.cos(ang_r))
    normal = f_v * (t_a * math.sin(ang_a) + t_r * math.sin(ang_r))
    g = gravity_s(h, radius, flat_earth)
    n = (lift + normal) / (m * g)
    return mach, q, lift, drag, along, normal, pi_a * b_a, pi_r * b_r, g, n


@_kernel
def rhs_forces_s(h: float, V: float, gamma: float, m: float, alpha: float, pi_a: float, pi_r: float,
                 model: VehicleModel, atm_table: AtmosphereTable, omega_gamma: float, radius: float,
                 flat_earth: bool, K: float, objective: int, out: np.ndarray) -> tuple:
    """:func:`rhs_s`, also returning the forces tuple of :func:`forces_s`.

    Parameters and the derivatives written to ``out`` are those of :func:`rhs_s`.

    Returns
    -------
    tuple of 10 floats
        :func:`forces_s` at the state (order :data:`FORCE_NAMES`).
    """
    f = forces_s(model, atm_table, h, V, m, alpha, pi_a, pi_r, radius, flat_earth)
    lift = f[2]
    drag = f[3]
    along = f[4]
    normal = f[5]
    b_a = f[6]
    b_r = f[7]
    g = f[8]
    sin_g = math.sin(gamma)
    cos_g = math.cos(gamma)
    if flat_earth:
        centrifugal = 0.0
        ground = 1.0
    else:
        centrifugal = V / (radius + h)
        ground = radius / (radius + h)
    out[0] = V * sin_g
    out[1] = (along - drag) / m - g * sin_g
    out[2] = (normal + lift) / (m * V) - (g / V - centrifugal) * cos_g + 2.0 * omega_gamma
    out[3] = -(b_a + b_r)
    out[4] = V * cos_g * ground
    out[5] = b_a / model.ab_density + b_r / model.rk_density
    if objective == 0:
        out[6] = b_a * (1.0 + K / model.ab_density) + b_r * (1.0 + K / model.rk_density)
    else:
        out[6] = 1.0
    return f


@_kernel
def rhs_s(h: float, V: float, gamma: float, m: float, alpha: float, pi_a: float, pi_r: float,
          model: VehicleModel, atm_table: AtmosphereTable, omega_gamma: float, radius: float, flat_earth: bool,
          K: float, objective: int, out: np.ndarray) -> None:
    """Time derivative of the state at one point; scalar form of :func:`.eom.eom_rhs`.

    Parameters
    ----------
    h : float
        Altitude. [m]
    V : float
        Speed relative to the rotating Earth, > 0. [m s-1]
    gamma : float
        Flight-path angle. [rad]
    m : float
        Mass. [kg]
    alpha : float
        Angle of attack. [rad]
    pi_a, pi_r : float
        Air-breather and rocket throttles. [1]
    model : VehicleModel
    atm_table : AtmosphereTable
    omega_gamma : float
        Coriolis term Ω_γ (0 on a flat Earth). [rad s-1]
    radius : float
        Earth radius R. [m]
    flat_earth : bool
        R → ∞, g = g_s.
    K : float
        Fuel-volume weight of the cost, ≥ 0. [kg m-3]
    objective : int
        ``eom.OBJECTIVES`` code: 0 fuel (cost rate β_a (1 + K/ρ_a) + β_r (1 + K/ρ_r)),
        1 time (cost rate 1).
    out : ndarray of float64, length ≥ 7
        Receives d/dt of (h [m], V [m s-1], γ [rad], m [kg], range [m], fuel volume
        [m3], cost [kg or s]), in those units per second.

    Returns
    -------
    None

    Notes
    -----
    Same equations as ``eom._rhs``::

        dh/dt = V sin γ
        dV/dt = (T_V − D)/m − g sin γ
        dγ/dt = (T_γ + L)/(m V) − (g/V − V/(R+h)) cos γ + 2 Ω_γ
        dm/dt = −(β_a + β_r)
        d(range)/dt = V cos γ R/(R+h)
    """
    rhs_forces_s(h, V, gamma, m, alpha, pi_a, pi_r, model, atm_table, omega_gamma, radius, flat_earth, K,
                 objective, out)


# --------------------------------------------------------------------------------------
# Angle of attack for a commanded load factor

@_kernel
def _normal_residual_s(model: VehicleModel, mach: float, q_s: float, t_a0: float, t_a1: float, t_r: float,
                       need: float, alpha: float) -> float:
    """(L + T_γ) − n m g at α, with the air-breather thrust affine in α between the limits."""
    a0 = model.alpha_min
    a1 = model.alpha_max
    if t_a0 == t_a1:
        t_a = t_a0
    else:
        t_a = t_a0 + (alpha - a0) / (a1 - a0) * (t_a1 - t_a0)
    cl = _lift_coefficient_s(model, mach, alpha)
    normal = model.thrust_vector_factor * (t_a * math.sin(alpha + model.ab_offset)
                                           + t_r * math.sin(alpha + model.rk_offset))
    return q_s * cl + normal - need


@_kernel
def normal_terms_s(model: VehicleModel, atm_table: AtmosphereTable, h: float, V: float, m: float, pi_a: float,
                   pi_r: float, n: float, radius: float, flat_earth: bool) -> tuple:
    """What the normal-force residual of :func:`alpha_for_load_factor_s` needs at a state:
    Mach [1], q S [N], the air-breather thrust at α_min and at α_max and the rocket
    thrust at the throttles [N], and the force n m g to reach [N]."""
    temperature, pressure, density, sound = atmosphere_s(atm_table, h)
    mach = V / sound
    q_s = 0.5 * density * V * V * model.area
    t_a0 = pi_a * airbreather_s(model, mach, V, h, model.alpha_min, temperature, pressure, density, sound)[0]
    t_a1 = pi_a * airbreather_s(model, mach, V, h, model.alpha_max, temperature, pressure, density, sound)[0]
    t_r = pi_r * rocket_s(model, pressure)[0]
    return mach, q_s, t_a0, t_a1, t_r, n * m * gravity_s(h, radius, flat_earth)


@_kernel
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
        fc = sense * _normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, c)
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


@_kernel
def _alpha_scan_s(model: VehicleModel, scan_step: float) -> tuple:
    """Points and spacing of the scan of [α_min, α_max] that brackets an α root: spacing
    at most ``scan_step`` [rad], at least 3 points, the k-th at α_min + k·step (the last
    at α_max), as ``np.linspace``."""
    points = int(math.ceil((model.alpha_max - model.alpha_min) / scan_step)) + 1
    if points < 3:
        points = 3
    return points, (model.alpha_max - model.alpha_min) / (points - 1)


@_kernel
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
    f_first = _normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, a0)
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
        f = _normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, a)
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


@_kernel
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
    prev_f = _normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, a0)
    if prev_f == 0.0:
        return a0
    for k in range(1, points):
        a = a1 if k == points - 1 else k * step + a0
        f = _normal_residual_s(model, mach, q_s, t_a0, t_a1, t_r, need, a)
        if prev_f < 0.0 and f >= 0.0:
            return _illinois_s(model, mach, q_s, t_a0, t_a1, t_r, need, prev_a, a, prev_f, f, 1.0, iterations, tol)
        prev_a = a
        prev_f = f
    return math.nan

