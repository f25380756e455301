"""Propulsion of a vehicle: air-breather and rocket at full throttle, duct pressure
(docs/method.md: Thrust, Constraints).

Thrust and flows have one implementation, the compiled kernels :func:`airbreather_s`
and :func:`rocket_s` (one point, on a :class:`~.vehicle_model.VehicleModel`), which the
flight integrator and the α solvers call directly; :func:`airbreather_max_thrust` and
:func:`rocket_max_thrust`, which take arrays, are compiled loops over them; so is
:func:`duct_pressure` over :func:`duct_pressure_s`.
"""

from __future__ import annotations

import math

import numpy as np

from .atmosphere import AtmosphereState
from .constants import G_STANDARD
from .interpolation import _clip_s, interp1d_s, interp2d_s
from .jit import flat_inputs, jit, kernel
from .vehicle_model import AIRBREATHER_THRUST_TABLE, NONE, VehicleModel

__all__ = ["airbreather_s", "rocket_s", "duct_pressure_s", "airbreather_max_thrust", "rocket_max_thrust",
           "duct_pressure"]


@kernel
def airbreather_s(model: VehicleModel, mach: float, V: float, h: float, alpha: float, temperature: float,
                  pressure: float, density: float, speed_of_sound: float) -> tuple:
    """(thrust along the engine axis [N], fuel flow [kg s-1]) of the air-breather at π_a = 1
    at one point: the kernel of :func:`airbreather_max_thrust`, which documents the
    model. ``temperature, pressure, density, speed_of_sound`` are the ambient state at
    ``h`` (:func:`~.atmosphere.atmosphere_s`); the speed of sound is not used.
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


@kernel
def rocket_s(model: VehicleModel, pressure: float) -> tuple:
    """(thrust along the nozzle axis [N], propellant flow [kg s-1]) of the rocket at π_r = 1
    at ambient pressure ``pressure`` [Pa]: the kernel of :func:`rocket_max_thrust`."""
    if model.rk_model == NONE:
        return 0.0, 0.0
    thrust = model.rk_vacuum_thrust - pressure * model.rk_exit_area
    if thrust < 0.0:
        thrust = 0.0
    return thrust, model.rk_vacuum_thrust / (G_STANDARD * model.rk_isp)


@jit
def _airbreather_loop(model, mach, V, h, alpha, temperature, pressure, density, speed_of_sound, out):
    for k in range(mach.shape[0]):
        out[0, k], out[1, k] = airbreather_s(model, mach[k], V[k], h[k], alpha[k], temperature[k], pressure[k],
                                             density[k], speed_of_sound[k])


@jit
def _rocket_loop(model, pressure, out):
    for k in range(pressure.shape[0]):
        out[0, k], out[1, k] = rocket_s(model, pressure[k])


def airbreather_max_thrust(model: VehicleModel, mach, V, h, alpha, atm: AtmosphereState
                           ) -> tuple[np.ndarray, np.ndarray]:
    """Air-breather thrust and fuel flow at π_a = 1: :func:`airbreather_s` at every point.

    Parameters
    ----------
    model : VehicleModel
    mach : array_like
        Mach number. [1]
    V : array_like
        Airspeed. [m s-1]
    h : array_like
        Altitude. [m]
    alpha : array_like
        Angle of attack. [rad]
    atm : AtmosphereState
        Ambient conditions at ``h``.

    Returns
    -------
    T_Ma : ndarray
        Maximum thrust, along the engine axis, of the broadcast shape. [N]
    beta_a : ndarray
        Fuel mass flow at that thrust. [kg s-1]

    Notes
    -----
    ``thrust_table``: T(M, h) from the table (clipped at zero), β = T/(g_s Isp).
    ``capture_area`` (paper's model, docs/method.md: Thrust): T = e(M) f_st ṁ_air Isp_a(M) g_s with
    ṁ_air = ρ V A_c and A_c = CT_φ1(M) V (1 + k_α α) / (2 f_st Isp_φ1(M) g_s); fuel
    flow β = e f_st ṁ_air. With a low-speed mode, below its blend the thrust is the
    turbojet lapse T_SLS·max(0, δ0 [1 − 0.3(θ0 − 1) − 0.1√M − 1.5 max(θ0 − TR, 0)/(1.5 + M)])
    (Mattingly Eq. 2.55a) and both are blended with w = s²(3 − 2s). Above the
    engine's Mach limit there is no thrust and no flow (the duct is closed). Zero for
    a vehicle without an air-breather.
    """
    shape, flat = flat_inputs(mach, V, h, alpha, *atm)
    out = np.empty((2, flat[0].shape[0]))
    _airbreather_loop(model, *flat, out)
    thrust, flow = out.reshape((2,) + shape)
    return thrust, flow


def rocket_max_thrust(model: VehicleModel, pressure) -> tuple[np.ndarray, np.ndarray]:
    """Rocket thrust and propellant flow at π_r = 1: :func:`rocket_s` at every point.

    Parameters
    ----------
    model : VehicleModel
    pressure : array_like
        Ambient pressure. [Pa]

    Returns
    -------
    T_Mr : ndarray
        ``max(T_vac − p A_e, 0)``, along the nozzle axis, of the shape of ``pressure``. [N]
    beta_r : ndarray
        ``T_vac / (g_s Isp_vac)``, independent of altitude. [kg s-1]

    Both are zero for a vehicle without a rocket.
    """
    shape, (fp,) = flat_inputs(pressure)
    out = np.empty((2, fp.shape[0]))
    _rocket_loop(model, fp, out)
    thrust, flow = out.reshape((2,) + shape)
    return thrust, flow


@kernel
def duct_pressure_s(model: VehicleModel, mach: float, pressure: float) -> float:
    """Combustor-entry pressure [Pa] at one (Mach [1], ambient pressure [Pa]): the kernel
    of :func:`duct_pressure`."""
    g = model.duct_gamma
    psi = np.minimum(1.0 + 0.5 * (g - 1.0) * mach * mach, model.duct_psi_max)  # NaN stays NaN
    eta = model.duct_efficiency
    return pressure * (psi / (psi * (1.0 - eta) + eta)) ** (g / (g - 1.0))


@jit
def _duct_loop(model, mach, pressure, out):
    for k in range(mach.shape[0]):
        out[k] = duct_pressure_s(model, mach[k], pressure[k])


def duct_pressure(model: VehicleModel, mach, pressure) -> np.ndarray:
    """Combustor-entry pressure of the air-breather (docs/method.md: Constraints): :func:`duct_pressure_s`
    at every point.

    Parameters
    ----------
    model : VehicleModel
    mach : array_like
        Free-stream Mach number. [1]
    pressure : array_like
        Ambient pressure. [Pa]

    Returns
    -------
    ndarray
        ``p3 = p∞ [ψ/(ψ(1 − η_c) + η_c)]^(γ/(γ−1))``, ``ψ = min(1 + (γ−1)/2 M², ψ_max)``
        (Heiser & Pratt's inlet compression relation). Equal to p∞ for a vehicle
        without a duct-pressure limit (whose limit is then infinite). [Pa]
    """
    shape, (fm, fp) = flat_inputs(mach, pressure)
    out = np.empty(fm.shape[0])
    _duct_loop(model, fm, fp, out)
    return out.reshape(shape)
