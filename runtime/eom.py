"""Point-mass equations of motion: paper Eq. 1 with ε1 = ε2 = 1 (docs/method.md: Equations of motion, Thrust).

State (first axis of ``state``, in this order, see :data:`STATE_NAMES`):

====  ===========  ===========================================  ========
 0    h            altitude above the surface                   m
 1    V            speed relative to the rotating Earth          m s-1
 2    gamma        flight-path angle                            rad
 3    m            vehicle mass                                 kg
 4    range        ground range along the great circle          m
 5    fuel_volume  fuel volume used, β_a/ρ_a + β_r/ρ_r          m3
 6    cost         cost ψ: fuel mass + K × fuel volume, or time  kg or s
====  ===========  ===========================================  ========

Controls: angle of attack α [rad], air-breather throttle π_a ∈ {0, 1} (π_a = 1 is the
admissible equivalence ratio e(M)), rocket throttle π_r ∈ [0, 1].

The forces and the right-hand side have one implementation, the compiled kernels
:func:`forces_s`, :func:`rhs_forces_s` and :func:`rhs_s` (one state, on a
:class:`~eclimb.runtime.vehicle_model.VehicleModel` and an
:class:`~eclimb.runtime.atmosphere.AtmosphereTable`), which the flight integrator calls
at every stage; :func:`forces` and :func:`eom_rhs`, which take arrays and check their
options, are compiled loops over them.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .errors import OptionError
from .aerodynamics import aero_s
from .atmosphere import Atmosphere, AtmosphereTable, atmosphere_s
from .constants import EARTH_RADIUS
from .earth import gravity_s
from .jit import flat_inputs, jit, kernel
from .propulsion import airbreather_s, rocket_s
from .vehicle import Vehicle
from .vehicle_model import VehicleModel

__all__ = ["STATE_NAMES", "OBJECTIVES", "Forces", "forces_s", "rhs_forces_s", "rhs_s", "forces", "eom_rhs"]

#: Names of the state components, in order.
STATE_NAMES = ("h", "V", "gamma", "m", "range", "fuel_volume", "cost")

#: Objective codes: "fuel" (ψ = fuel mass + K × fuel volume, Eq. 3) and "time".
OBJECTIVES = {"fuel": 0, "time": 1}


class Forces(NamedTuple):
    """Forces and flows at a state (arrays of the broadcast shape); also the order of the
    tuple :func:`forces_s` returns."""

    mach: np.ndarray  #: [1]
    q: np.ndarray  #: dynamic pressure [Pa]
    lift: np.ndarray  #: L [N]
    drag: np.ndarray  #: D [N]
    thrust_along: np.ndarray  #: T_V, thrust along the velocity [N]
    thrust_normal: np.ndarray  #: T_γ, thrust normal to the velocity in the flight plane [N]
    beta_a: np.ndarray  #: air-breather fuel flow [kg s-1]
    beta_r: np.ndarray  #: rocket propellant flow [kg s-1]
    gravity: np.ndarray  #: local g [m s-2]
    load_factor: np.ndarray  #: n = (L + T_γ)/(m g) [1]


# --------------------------------------------------------------------------------------
# One state (the kernels)

@kernel
def forces_s(model: VehicleModel, atm_table: AtmosphereTable, h: float, V: float, m: float, alpha: float,
             pi_a: float, pi_r: float, radius: float, flat_earth: bool) -> tuple:
    """Forces and flows at one state: the kernel of :func:`forces` (same arguments, as
    floats; ``radius`` and ``flat_earth`` positional). Returns the 10 floats of
    :class:`Forces`, in its order and units."""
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


@kernel
def rhs_forces_s(h: float, V: float, gamma: float, m: float, alpha: float, pi_a: float, pi_r: float,
                 model: VehicleModel, atm_table: AtmosphereTable, omega_gamma: float, radius: float,
                 flat_earth: bool, K: float, objective: int, out: np.ndarray) -> tuple:
    """:func:`rhs_s`, also returning the forces tuple of :func:`forces_s`.

    Parameters and the derivatives written to ``out`` are those of :func:`rhs_s`.

    Returns
    -------
    tuple of 10 floats
        :func:`forces_s` at the state (in the order of :class:`Forces`).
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


@kernel
def rhs_s(h: float, V: float, gamma: float, m: float, alpha: float, pi_a: float, pi_r: float,
          model: VehicleModel, atm_table: AtmosphereTable, omega_gamma: float, radius: float, flat_earth: bool,
          K: float, objective: int, out: np.ndarray) -> None:
    """Time derivative of the state at one point: the kernel of :func:`eom_rhs`, unchecked.

    The state (h, V > 0, γ, m), the controls and ``omega_gamma``, ``radius``,
    ``flat_earth``, ``K`` are those of :func:`eom_rhs`, as floats, with the vehicle's
    ``model`` and ``atm_table`` (:class:`~.atmosphere.AtmosphereTable`); ``objective`` is
    the :data:`OBJECTIVES` code. ``out`` (float64, length ≥ 7) receives d/dt of the 7
    components of :data:`STATE_NAMES` in their units per second; the rest is left alone.
    """
    rhs_forces_s(h, V, gamma, m, alpha, pi_a, pi_r, model, atm_table, omega_gamma, radius, flat_earth, K,
                 objective, out)


# --------------------------------------------------------------------------------------
# Arrays (compiled loops over the kernels)

@jit
def _forces_loop(model, atm_table, h, V, m, alpha, pi_a, pi_r, radius, flat_earth, out):
    for k in range(h.shape[0]):
        f = forces_s(model, atm_table, h[k], V[k], m[k], alpha[k], pi_a[k], pi_r[k], radius, flat_earth)
        for i in range(10):
            out[i, k] = f[i]


@jit
def _rhs_loop(h, V, gamma, m, alpha, pi_a, pi_r, model, atm_table, omega_gamma, radius, flat_earth, K, objective,
              out):
    d = np.empty(7)
    for k in range(h.shape[0]):
        rhs_s(h[k], V[k], gamma[k], m[k], alpha[k], pi_a[k], pi_r[k], model, atm_table, omega_gamma, radius,
              flat_earth, K, objective, d)
        for i in range(7):
            out[i, k] = d[i]


def forces(model: VehicleModel, atmosphere: AtmosphereTable, h, V, m, alpha, pi_a, pi_r, *,
           radius: float = EARTH_RADIUS, flat_earth: bool = False) -> Forces:
    """Aerodynamic and propulsive forces and flows (paper Eqs. 4; docs/method.md: Thrust).

    Parameters
    ----------
    model : VehicleModel
    atmosphere : AtmosphereTable
    h : array_like
        Altitude. [m]
    V : array_like
        Speed. [m s-1]
    m : array_like
        Mass. [kg]
    alpha : array_like
        Angle of attack. [rad]
    pi_a, pi_r : array_like
        Air-breather and rocket throttles. [1]
    radius : float, optional
        Earth radius R. [m]
    flat_earth : bool, optional
        Constant g = g_s.

    Returns
    -------
    Forces
        Each field of the broadcast shape of the inputs: :func:`forces_s` at every point.

    Notes
    -----
    ``T_V = f_V [π_a T_Ma cos(α+ζ_a) + π_r T_Mr cos(α+ζ_r)]``, the same with sin for
    T_γ; ``β = π_a β_a,max + π_r β_r,max``.
    """
    shape, flat = flat_inputs(h, V, m, alpha, pi_a, pi_r)
    out = np.empty((len(Forces._fields), flat[0].shape[0]))
    _forces_loop(model, atmosphere, *flat, float(radius), bool(flat_earth), out)
    return Forces(*out.reshape((len(Forces._fields),) + shape))


def eom_rhs(state, alpha, pi_a, pi_r, *, vehicle: VehicleModel | Vehicle, atmosphere: AtmosphereTable | Atmosphere,
            omega_gamma: float = 0.0, radius: float = EARTH_RADIUS, flat_earth: bool = False,
            K: float = 0.0, objective: str = "fuel") -> np.ndarray:
    """Time derivative of the state (paper Eq. 1 with ε1 = ε2 = 1).

    Parameters
    ----------
    state : array_like, shape (7, ...)
        (h [m], V [m s-1], γ [rad], m [kg], range [m], fuel volume [m3], cost [kg or s]).
    alpha : array_like
        Angle of attack. [rad]
    pi_a : array_like
        Air-breather throttle, 0 (duct closed) or 1 (admissible e(M)). [1]
    pi_r : array_like
        Rocket throttle in [0, 1]. [1]
    vehicle : VehicleModel or Vehicle
    atmosphere : AtmosphereTable or Atmosphere
    omega_gamma : float, optional
        Coriolis term Ω_γ (:func:`~eclimb.runtime.earth.coriolis_omega_gamma`). [rad s-1]
    radius : float, optional
        Earth radius R. [m]
    flat_earth : bool, optional
        R → ∞, g = g_s, Ω_γ must be 0: the model of flat-Earth validation problems.
    K : float, optional
        Fuel-volume weight of the cost (Eq. 3), ≥ 0. [kg m-3]
    objective : {"fuel", "time"}, optional
        Cost rate Φ = β_a (1 + K/ρ_a) + β_r (1 + K/ρ_r) (docs/method.md: Thrust, erratum), or 1.

    Returns
    -------
    ndarray, shape (7,) + the broadcast shape of ``state[0]``, ``alpha``, ``pi_a``, ``pi_r``
        d(state)/dt: :func:`rhs_s` at every point.

    Notes
    -----
    ::

        dh/dt = V sin γ
        dV/dt = (T_V − D)/m − g sin γ
        dγ/dt = (T_γ + L)/(m V) − (g/V − V/(R+h)) cos γ + 2 Ω_γ
        dm/dt = −(β_a + β_r)
        d(range)/dt = V cos γ R/(R+h)

    so that ``dE/dt = V (T_V − D)/(m g_s)`` exactly for ``E = h R/(R+h) + V²/(2 g_s)``.
    V must be positive (the γ equation divides by it).

    References
    ----------
    Ardema, Bowles, Terjesen & Whittaker, Eq. 1; docs/method.md: Equations of motion (ε1 = ε2 = 1).
    """
    if objective not in OBJECTIVES:
        raise OptionError(f"objective={objective!r} is not an objective; expected 'fuel' or 'time'")
    if not (np.isfinite(K) and K >= 0.0):
        raise OptionError(f"K={K!r} kg/m3 must be a finite number >= 0")
    if flat_earth and omega_gamma != 0.0:
        raise OptionError(f"omega_gamma={omega_gamma!r} rad/s must be 0 on a flat Earth")
    model = vehicle.model if isinstance(vehicle, Vehicle) else vehicle
    table = atmosphere.table if isinstance(atmosphere, Atmosphere) else atmosphere
    state = np.asarray(state, dtype=np.float64)
    if state.shape[:1] != (len(STATE_NAMES),):
        raise OptionError(f"state has shape {state.shape}; expected ({len(STATE_NAMES)}, ...) for {STATE_NAMES}")
    shape, flat = flat_inputs(state[0], state[1], state[2], state[3], alpha, pi_a, pi_r)
    out = np.empty((len(STATE_NAMES), flat[0].shape[0]))
    _rhs_loop(*flat, model, table, float(omega_gamma), float(radius), bool(flat_earth), float(K),
              OBJECTIVES[objective], out)
    return out.reshape((len(STATE_NAMES),) + shape)
