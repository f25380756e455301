"""Point-mass equations of motion: paper Eq. 1 with ε1 = ε2 = 1 (METHOD.md §3–4).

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

Everything here is array arithmetic on a :class:`~eclimb.runtime.vehicle.VehicleModel`
and an :class:`~eclimb.runtime.atmosphere.AtmosphereTable` (floats and arrays only), so
the whole right-hand side can be compiled by a JIT without rewriting it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .atmosphere import Atmosphere, AtmosphereTable, atmosphere_state
from .constants import EARTH_RADIUS, G_STANDARD
from .vehicle import Vehicle, VehicleModel, aerodynamic_coefficients, airbreather_max_thrust, rocket_max_thrust

__all__ = ["STATE_NAMES", "OBJECTIVES", "Forces", "forces", "eom_rhs"]

#: Names of the state components, in order.
STATE_NAMES = ("h", "V", "gamma", "m", "range", "fuel_volume", "cost")

#: Objective codes: "fuel" (ψ = fuel mass + K × fuel volume, Eq. 3) and "time".
OBJECTIVES = {"fuel": 0, "time": 1}


class Forces(NamedTuple):
    """Forces and flows at a state (arrays of the broadcast shape)."""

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


def forces(model: VehicleModel, atmosphere: AtmosphereTable, h, V, m, alpha, pi_a, pi_r, *,
           radius: float = EARTH_RADIUS, flat_earth: bool = False) -> Forces:
    """Aerodynamic and propulsive forces and flows (paper Eqs. 4; METHOD §4).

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

    Notes
    -----
    ``T_V = f_V [π_a T_Ma cos(α+ζ_a) + π_r T_Mr cos(α+ζ_r)]``, the same with sin for
    T_γ; ``β = π_a β_a,max + π_r β_r,max``.
    """
    h = np.asarray(h, dtype=np.float64)
    V = np.asarray(V, dtype=np.float64)
    atm = atmosphere_state(atmosphere, h)
    mach = V / atm.speed_of_sound
    q = 0.5 * atm.density * V * V
    cl, cd = aerodynamic_coefficients(model, mach, alpha)
    lift = q * model.area * cl
    drag = q * model.area * cd
    t_a, b_a = airbreather_max_thrust(model, mach, V, h, alpha, atm)
    t_r, b_r = rocket_max_thrust(model, atm.pressure)
    t_a = pi_a * t_a
    t_r = pi_r * t_r
    ang_a = alpha + model.ab_offset
    ang_r = alpha + model.rk_offset
    f_v = model.thrust_vector_factor
    along = f_v * (t_a * np.cos(ang_a) + t_r * np.cos(ang_r))
    normal = f_v * (t_a * np.sin(ang_a) + t_r * np.sin(ang_r))
    if flat_earth:
        g = np.full(h.shape, G_STANDARD)
    else:
        g = G_STANDARD * (radius / (radius + h)) ** 2
    n = (lift + normal) / (m * g)
    return Forces(mach, q, lift, drag, along, normal, pi_a * b_a, pi_r * b_r, g, n)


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
        Cost rate Φ = β_a (1 + K/ρ_a) + β_r (1 + K/ρ_r) (METHOD §4, erratum), or 1.

    Returns
    -------
    ndarray, shape of the broadcast state
        d(state)/dt.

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
    Ardema, Bowles, Terjesen & Whittaker, Eq. 1; METHOD.md §3 (ε1 = ε2 = 1).
    """
    if objective not in OBJECTIVES:
        raise ValueError(f"objective={objective!r} is not an objective; expected 'fuel' or 'time'")
    if not (np.isfinite(K) and K >= 0.0):
        raise ValueError(f"K={K!r} kg/m3 must be a finite number >= 0")
    if flat_earth and omega_gamma != 0.0:
        raise ValueError(f"omega_gamma={omega_gamma!r} rad/s must be 0 on a flat Earth")
    model = vehicle.model if isinstance(vehicle, Vehicle) else vehicle
    table = atmosphere.table if isinstance(atmosphere, Atmosphere) else atmosphere
    state = np.asarray(state, dtype=np.float64)
    if state.shape[:1] != (len(STATE_NAMES),):
        raise ValueError(f"state has shape {state.shape}; expected ({len(STATE_NAMES)}, ...) for {STATE_NAMES}")
    return _rhs(state, alpha, pi_a, pi_r, model, table, float(omega_gamma), float(radius), bool(flat_earth),
                float(K), OBJECTIVES[objective])


def _rhs(state, alpha, pi_a, pi_r, model, table, omega_gamma, radius, flat_earth, K, objective):
    """The unchecked kernel of :func:`eom_rhs`."""
    h, V, gamma, m = state[0], state[1], state[2], state[3]
    f = forces(model, table, h, V, m, alpha, pi_a, pi_r, radius=radius, flat_earth=flat_earth)
    sin_g = np.sin(gamma)
    cos_g = np.cos(gamma)
    if flat_earth:
        centrifugal = 0.0
        ground = 1.0
    else:
        centrifugal = V / (radius + h)
        ground = radius / (radius + h)
    out = np.empty(np.broadcast_shapes(state.shape, (len(STATE_NAMES),) + f.mach.shape))
    out[0] = V * sin_g
    out[1] = (f.thrust_along - f.drag) / m - f.gravity * sin_g
    out[2] = (f.thrust_normal + f.lift) / (m * V) - (f.gravity / V - centrifugal) * cos_g + 2.0 * omega_gamma
    out[3] = -(f.beta_a + f.beta_r)
    out[4] = V * cos_g * ground
    out[5] = f.beta_a / model.ab_density + f.beta_r / model.rk_density
    if objective == 0:
        out[6] = f.beta_a * (1.0 + K / model.ab_density) + f.beta_r * (1.0 + K / model.rk_density)
    else:
        out[6] = 1.0
    return out
