"""Aerodynamics of a vehicle: lift and drag coefficients, stagnation heating (docs/method.md: Thrust, Constraints).

The coefficients have one implementation, the compiled kernels :func:`aero_s` and
:func:`lift_coefficient_s` (one point, on a :class:`~.vehicle_model.VehicleModel`),
which the flight integrator and the α solvers call directly;
:func:`aerodynamic_coefficients`, which takes arrays, is a compiled loop over
:func:`aero_s`; :func:`stagnation_heating` one over :func:`stagnation_heating_s`.
"""

from __future__ import annotations

import math

import numpy as np

from .interpolation import interp1d_s, interp2d_s
from .jit import flat_inputs, jit, kernel
from .vehicle_model import AERO_TABLE, VehicleModel

__all__ = ["aero_s", "lift_coefficient_s", "stagnation_heating_s", "aerodynamic_coefficients", "stagnation_heating"]


@kernel
def lift_coefficient_s(model: VehicleModel, mach: float, alpha: float) -> float:
    """CL alone at one point, as :func:`aero_s` computes it. [1]"""
    if model.aero_model == AERO_TABLE:
        return interp2d_s(model.lift, mach, alpha)
    return interp1d_s(model.lift_slope, mach) * alpha


@kernel
def aero_s(model: VehicleModel, mach: float, alpha: float) -> tuple:
    """(CL, CD) [1] at one (Mach [1], α [rad]): the kernel of :func:`aerodynamic_coefficients`."""
    if model.aero_model == AERO_TABLE:
        return interp2d_s(model.lift, mach, alpha), interp2d_s(model.drag, mach, alpha)
    cla = interp1d_s(model.lift_slope, mach)
    cl = cla * alpha
    cd = interp1d_s(model.zero_lift_drag, mach) + interp1d_s(model.induced_drag, mach) * cla * alpha * alpha
    return cl, cd


@jit
def _aero_loop(model: VehicleModel, mach: np.ndarray, alpha: np.ndarray, out: np.ndarray) -> None:
    for k in range(mach.shape[0]):
        out[0, k], out[1, k] = aero_s(model, mach[k], alpha[k])


def aerodynamic_coefficients(model: VehicleModel, mach, alpha) -> tuple[np.ndarray, np.ndarray]:
    """Lift and drag coefficients: :func:`aero_s` at every point.

    Parameters
    ----------
    model : VehicleModel
    mach : array_like
        Mach number. [1]
    alpha : array_like
        Angle of attack. [rad]

    Returns
    -------
    CL, CD : ndarray
        Lift and drag coefficients on the reference area, of the broadcast shape. [1]

    Notes
    -----
    ``table`` model: CL(M, α), CD(M, α) interpolated (PCHIP axis by axis by default,
    clamped at the table's edges). ``polar`` model: CL = CLα(M) α and
    CD = CD0(M) + κ(M) CLα(M) α² (Bryson's F-4 form).
    """
    shape, (fm, fa) = flat_inputs(mach, alpha)
    out = np.empty((2, fm.shape[0]))
    _aero_loop(model, fm, fa, out)
    cl, cd = out.reshape((2,) + shape)
    return cl, cd


@kernel
def stagnation_heating_s(model: VehicleModel, density: float, V: float) -> float:
    """Heat flux [W m-2] at one (density [kg m-3], speed [m s-1]): the kernel of
    :func:`stagnation_heating`."""
    return model.heat_constant * math.sqrt(density / model.heat_nose_radius) * V**3


@jit
def _heating_loop(model: VehicleModel, density: np.ndarray, V: np.ndarray, out: np.ndarray) -> None:
    for k in range(density.shape[0]):
        out[k] = stagnation_heating_s(model, density[k], V[k])


def stagnation_heating(model: VehicleModel, density, V) -> np.ndarray:
    """Sutton–Graves stagnation-point convective heat flux ``q̇ = k √(ρ/r_n) V³`` (docs/method.md: Constraints):
    :func:`stagnation_heating_s` at every point.

    Parameters
    ----------
    model : VehicleModel
    density : array_like
        Ambient density. [kg m-3]
    V : array_like
        Speed. [m s-1]

    Returns
    -------
    ndarray
        Heat flux; zero for a vehicle without a heating limit. [W m-2]
    """
    shape, (fd, fv) = flat_inputs(density, V)
    out = np.empty(fd.shape[0])
    _heating_loop(model, fd, fv, out)
    return out.reshape(shape)
