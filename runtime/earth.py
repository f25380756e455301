"""Gravity, energy height and the Coriolis term (docs/method.md: Conventions, Equations of motion; paper Eqs. 1–2).

Every function takes ``flat_earth`` (keyword): the flat-Earth model of validation
problems such as the F-4 minimum-time climb, with R → ∞, g = g_s constant, so that
``E = h + V²/(2 g_s)``.
"""

from __future__ import annotations

import numpy as np

from .constants import EARTH_RADIUS, EARTH_ROTATION_RATE, G_STANDARD
from .jit import flat_inputs, jit, kernel
from .errors import OptionError

__all__ = [
    "gravity_s",
    "gravity",
    "energy_height_s",
    "energy_height",
    "altitude_from_energy",
    "speed_from_energy",
    "coriolis_omega_gamma",
]


def _check_radius(radius: float) -> None:
    if not (np.isfinite(radius) and radius > 0.0):
        raise OptionError(f"radius={radius!r} m must be a positive finite number")


@kernel
def gravity_s(h: float, radius: float, flat_earth: bool) -> float:
    """g [m s-2] at altitude ``h`` [m] for the Earth radius ``radius`` [m] (> 0, not
    checked), or g_s with ``flat_earth``: the kernel of :func:`gravity`."""
    if flat_earth:
        return G_STANDARD
    r = radius / (radius + h)
    return G_STANDARD * (r * r)


@jit
def _gravity_loop(h: np.ndarray, radius: float, flat_earth: bool, out: np.ndarray) -> None:
    for k in range(h.shape[0]):
        out[k] = gravity_s(h[k], radius, flat_earth)


def gravity(h, *, radius: float = EARTH_RADIUS, flat_earth: bool = False) -> np.ndarray:
    """Local gravitational acceleration ``g = g_s (R/(R+h))²``: :func:`gravity_s` at every altitude.

    Parameters
    ----------
    h : array_like
        Altitude. [m]
    radius : float, optional
        Earth radius R. [m]
    flat_earth : bool, optional
        If True, ``g = g_s`` everywhere.

    Returns
    -------
    ndarray
        g. [m s-2]
    """
    if flat_earth:
        radius = EARTH_RADIUS  # not used
    _check_radius(radius)
    shape, (fh,) = flat_inputs(h)
    out = np.empty(fh.shape[0])
    _gravity_loop(fh, float(radius), bool(flat_earth), out)
    return out.reshape(shape)


@kernel
def energy_height_s(h: float, V: float, radius: float, flat_earth: bool) -> float:
    """E = h R/(R+h) + V²/(2 g_s) (h + V²/(2 g_s) with ``flat_earth``) at one state, ``h``
    [m], ``V`` [m s-1], ``radius`` [m] (> 0, not checked): the kernel of
    :func:`energy_height`. [m]"""
    if flat_earth:
        return h + 0.5 * V * V / G_STANDARD
    return h * radius / (radius + h) + 0.5 * V * V / G_STANDARD


@jit
def _energy_loop(h: np.ndarray, V: np.ndarray, radius: float, flat_earth: bool, out: np.ndarray) -> None:
    for k in range(h.shape[0]):
        out[k] = energy_height_s(h[k], V[k], radius, flat_earth)


def energy_height(h, V, *, radius: float = EARTH_RADIUS, flat_earth: bool = False):
    """Specific energy as a height, ``E = h R/(R+h) + V²/(2 g_s)`` (paper Eq. 2):
    :func:`energy_height_s` at every point.

    Parameters
    ----------
    h : array_like
        Altitude. [m]
    V : array_like
        Speed relative to the rotating Earth. [m s-1]
    radius : float, optional
        Earth radius R. [m]
    flat_earth : bool, optional
        If True, ``E = h + V²/(2 g_s)``.

    Returns
    -------
    ndarray
        E. [m]

    Notes
    -----
    ``h R/(R+h)`` is the potential energy per unit weight of inverse-square gravity
    referred to the surface, so ``dE/dt = V (T_V − D)/(m g_s)`` exactly (docs/method.md).
    """
    if flat_earth:
        radius = EARTH_RADIUS  # not used
    _check_radius(radius)
    shape, (fh, fV) = flat_inputs(h, V)
    out = np.empty(fh.shape[0])
    _energy_loop(fh, fV, float(radius), bool(flat_earth), out)
    return out.reshape(shape)


def _report(name: str, mask: np.ndarray, E: np.ndarray, other: np.ndarray, other_name: str, unit: str, why: str):
    idx = np.flatnonzero(mask.ravel())[0]
    raise OptionError(
        f"{name}: no solution for E={float(E.ravel()[idx])!r} m with {other_name}={float(other.ravel()[idx])!r} {unit} "
        f"({int(mask.sum())} of {mask.size} points): {why}"
    )


def altitude_from_energy(E, V, *, radius: float = EARTH_RADIUS, flat_earth: bool = False):
    """Altitude at energy ``E`` and speed ``V`` (Eq. 2 solved for h).

    Parameters
    ----------
    E : array_like
        Energy height. [m]
    V : array_like
        Speed. [m s-1]
    radius : float, optional
        Earth radius R. [m]
    flat_earth : bool, optional
        If True, ``h = E − V²/(2 g_s)``.

    Returns
    -------
    ndarray
        h. [m]

    Raises
    ------
    ValueError
        Where ``E − V²/(2 g_s)`` is not below R (no finite altitude has that much
        potential energy) or an input is not finite.
    """
    E, V = np.broadcast_arrays(np.asarray(E, dtype=np.float64), np.asarray(V, dtype=np.float64))
    y = E - V * V / (2.0 * G_STANDARD)
    bad = ~np.isfinite(y)
    if flat_earth:
        if bad.any():
            _report("altitude_from_energy", bad, E, V, "V", "m/s", "inputs must be finite")
        return y
    _check_radius(radius)
    bad |= (y >= radius) | (y <= -radius)
    if bad.any():
        _report("altitude_from_energy", bad, E, V, "V", "m/s",
                f"the potential part E - V^2/(2 g_s) must lie in (-R, R), R = {radius} m")
    return y * radius / (radius - y)


def speed_from_energy(E, h, *, radius: float = EARTH_RADIUS, flat_earth: bool = False):
    """Speed at energy ``E`` and altitude ``h`` (Eq. 2 solved for V ≥ 0).

    Parameters
    ----------
    E : array_like
        Energy height. [m]
    h : array_like
        Altitude. [m]
    radius : float, optional
        Earth radius R. [m]
    flat_earth : bool, optional
        If True, ``V = sqrt(2 g_s (E − h))``.

    Returns
    -------
    ndarray
        V. [m s-1]

    Raises
    ------
    ValueError
        Where the altitude's potential energy exceeds E (no real speed).
    """
    E, h = np.broadcast_arrays(np.asarray(E, dtype=np.float64), np.asarray(h, dtype=np.float64))
    if flat_earth:
        potential = h
    else:
        _check_radius(radius)
        potential = h * radius / (radius + h)
    kinetic = E - potential
    bad = ~np.isfinite(kinetic) | (kinetic < 0.0)
    if not flat_earth:
        bad |= h <= -radius
    if bad.any():
        _report("speed_from_energy", bad, E, h, "h", "m",
                "the altitude's potential energy exceeds E, so no real speed exists")
    return np.sqrt(2.0 * G_STANDARD * kinetic)


def coriolis_omega_gamma(latitude, azimuth):
    """Coriolis term Ω_γ of the flight-path-angle equation (docs/method.md: Equations of motion).

    ``Ω_γ = ω_E cos φ sin A``: the component of the Earth's rotation along the normal of
    the flight plane. On an unturned great circle it is constant, so the launch latitude
    and azimuth fix it for the whole flight (Clairaut).

    Parameters
    ----------
    latitude : array_like
        Latitude φ. [rad]
    azimuth : array_like
        Heading azimuth A, from north towards east. [rad]

    Returns
    -------
    ndarray
        Ω_γ; the γ equation carries ``2 Ω_γ``. [rad s-1]
    """
    latitude = np.asarray(latitude, dtype=np.float64)
    azimuth = np.asarray(azimuth, dtype=np.float64)
    if not (np.all(np.isfinite(latitude)) and np.all(np.abs(latitude) <= np.pi / 2 + 1e-12)):
        raise OptionError(f"latitude={latitude!r} rad must be finite and within [-pi/2, pi/2]")
    if not np.all(np.isfinite(azimuth)):
        raise OptionError(f"azimuth={azimuth!r} rad must be finite")
    return EARTH_ROTATION_RATE * np.cos(latitude) * np.sin(azimuth)
