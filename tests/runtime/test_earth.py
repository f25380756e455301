"""Tests of eclimb.runtime.earth: gravity, energy height and the Coriolis term.

Order: closed forms (paper Eq. 2, inverse-square gravity, Ω_γ = ω_E cos φ sin A) first,
then cross-checks (round trips, the energy identity by finite differences), then bad
input.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from eclimb.runtime.constants import EARTH_RADIUS, EARTH_ROTATION_RATE, G_STANDARD
from eclimb.runtime.earth import (
    altitude_from_energy,
    coriolis_omega_gamma,
    energy_height,
    gravity,
    speed_from_energy,
)

R = EARTH_RADIUS


@pytest.fixture
def rng():
    return np.random.default_rng(20240601)


# --------------------------------------------------------------------------------------
# Constants and closed forms

def test_constants_are_the_published_values():
    # Standard gravity (CGPM 1901, exact), the Earth rotation rate 7.292115e-5 rad/s
    # (IERS / WGS-84) and the mean Earth radius 6 371 km (IUGG R1).
    assert G_STANDARD == 9.80665
    assert EARTH_ROTATION_RATE == 7.292115e-5
    assert EARTH_RADIUS == 6_371_000.0


def test_energy_height_at_rest_is_the_potential(rng):
    h = rng.uniform(-1000.0, 2.0e6, 200)
    # E(h, 0) = h R/(R+h); same formula, different evaluation order: 1e-15 is round-off.
    np.testing.assert_allclose(energy_height(h, 0.0), h * R / (R + h), rtol=1e-15, atol=0.0)
    # The potential part is below h for h > 0 (inverse-square gravity weakens).
    pos = h > 0.0
    assert np.all(energy_height(h[pos], 0.0) < h[pos])


def test_energy_height_flat_earth(rng):
    h = rng.uniform(0.0, 30_000.0, 200)
    V = rng.uniform(0.0, 1000.0, 200)
    # Flat Earth: E = h + V^2/(2 g_s) exactly (a few ulp of round-off).
    np.testing.assert_allclose(energy_height(h, V, flat_earth=True), h + V**2 / (2.0 * 9.80665), rtol=1e-15)
    # A worked case: 10 km at 300 m/s has E = 10 000 + 90 000/19.6133 = 14 588.72296 m
    # (7 significant digits of the kinetic part: abs 1e-5 m).
    assert energy_height(10_000.0, 300.0, flat_earth=True) == pytest.approx(14_588.72296, abs=1e-5)


def test_energy_height_spherical_kinetic_part():
    # At h = 0 only the kinetic part remains: V = 1000 m/s gives 1e6/(2 g_s) m.
    assert energy_height(0.0, 1000.0) == pytest.approx(1.0e6 / (2.0 * 9.80665), rel=1e-15)
    # At h = R the potential part is R/2 (half of the energy to escape from the surface).
    assert energy_height(R, 0.0) == pytest.approx(R / 2.0, rel=1e-15)


def test_gravity_closed_forms():
    assert gravity(0.0) == 9.80665
    # Inverse square: twice the distance from the centre, a quarter of the pull.
    assert gravity(R) == pytest.approx(9.80665 / 4.0, rel=1e-15)
    # 400 km: g_s (6371/6771)^2 = 9.80665 * 0.885340... = 8.682209 m s-2 (7 digits, so
    # rel 1e-6 is the precision of the reference figure).
    assert gravity(400_000.0) == pytest.approx(8.682209, rel=1e-6)
    h = np.linspace(-1000.0, 1.0e6, 11)
    np.testing.assert_array_equal(gravity(h, flat_earth=True), np.full(11, 9.80665))
    assert gravity(h, flat_earth=True).shape == h.shape


def test_gravity_custom_radius():
    # A smaller body: R = 1 000 km, g(R) still g_s/4 by construction.
    assert gravity(1.0e6, radius=1.0e6) == pytest.approx(9.80665 / 4.0, rel=1e-15)


def test_coriolis_published_cases():
    omega = 7.292115e-5  # WGS-84 Earth rotation rate [rad/s]
    east, west, north = np.pi / 2, 3 * np.pi / 2, 0.0
    # Eastward at the equator: the whole rotation is normal to the flight plane.
    assert coriolis_omega_gamma(0.0, east) == pytest.approx(omega, rel=1e-15)
    # The gamma equation carries 2 Omega_gamma = 1.458423e-4 rad/s (7 published digits).
    assert 2.0 * coriolis_omega_gamma(0.0, east) == pytest.approx(1.458423e-4, rel=1e-7)
    # Due north: the flight plane contains the rotation axis, sin(0) = 0 exactly.
    assert abs(coriolis_omega_gamma(0.0, north)) < 1e-20
    assert abs(coriolis_omega_gamma(np.radians(45.0), north)) < 1e-20
    # Westward: the sign flips (sin(3 pi/2) = -1 exactly).
    assert coriolis_omega_gamma(0.0, west) == pytest.approx(-omega, rel=1e-15)
    # At 60 degrees the cosine halves it; cos(pi/3) has 1 ulp of round-off.
    assert coriolis_omega_gamma(np.radians(60.0), east) == pytest.approx(omega / 2.0, rel=1e-14)
    # At the pole no azimuth gives a Coriolis term (cos(pi/2) = 6e-17).
    assert abs(coriolis_omega_gamma(np.pi / 2, east)) < 1e-20


def test_coriolis_broadcasts(rng):
    lat = rng.uniform(-np.pi / 2, np.pi / 2, (5, 1))
    az = rng.uniform(0.0, 2 * np.pi, (1, 7))
    out = coriolis_omega_gamma(lat, az)
    assert out.shape == (5, 7)
    np.testing.assert_allclose(out, EARTH_ROTATION_RATE * np.cos(lat) * np.sin(az), rtol=1e-15)
    assert np.all(np.abs(out) <= EARTH_ROTATION_RATE)


# --------------------------------------------------------------------------------------
# Cross-checks

@pytest.mark.parametrize("flat", [False, True])
def test_round_trips_with_broadcasting(rng, flat):
    # h in [1, 100] km and V in [10, 3000] m/s: the subtraction E - V^2/(2 g_s) loses at
    # most log10(4.6e5/1e3) ~ 2.7 digits and E - h R/(R+h) at most log10(1e5/5) ~ 4.3,
    # so 1e-9 relative leaves a margin of > 100 over round-off (~1e-12).
    h = rng.uniform(1_000.0, 100_000.0, (40, 1))
    V = rng.uniform(10.0, 3_000.0, (1, 30))
    E = energy_height(h, V, flat_earth=flat)
    assert E.shape == (40, 30)
    h_back = altitude_from_energy(E, V, flat_earth=flat)
    V_back = speed_from_energy(E, h, flat_earth=flat)
    assert h_back.shape == V_back.shape == (40, 30)
    np.testing.assert_allclose(h_back, np.broadcast_to(h, (40, 30)), rtol=1e-9)
    np.testing.assert_allclose(V_back, np.broadcast_to(V, (40, 30)), rtol=1e-9)


def test_round_trip_far_from_earth():
    # Spherical inversion at large altitude, where h R/(R+h) departs strongly from h.
    h = np.array([1.0e6, 1.0e7, 1.0e8])
    V = np.array([7000.0, 3000.0, 500.0])
    E = energy_height(h, V)
    # Only the division by (R - y) with y close to R amplifies round-off (by R/(R-y),
    # <= 17 here): 1e-9 relative is still 1e5 times round-off.
    np.testing.assert_allclose(altitude_from_energy(E, V), h, rtol=1e-9)
    np.testing.assert_allclose(speed_from_energy(E, h), V, rtol=1e-9)


def test_potential_slope_is_local_gravity():
    # d/dh [h R/(R+h)] = R^2/(R+h)^2 = g/g_s: the energy height is exact for
    # inverse-square gravity. Central differences with step 1 m: truncation error
    # ~ (1/R^2) 1 m^2 ~ 1e-13 and round-off ~ 1e-16 * h / 1 m <= 1e-10 at h = 1e6 m,
    # so 1e-8 relative tests the identity with margin.
    h = np.array([0.0, 1_000.0, 30_000.0, 100_000.0, 400_000.0, 1_000_000.0])
    step = 1.0
    slope = (energy_height(h + step, 0.0) - energy_height(h - step, 0.0)) / (2 * step)
    np.testing.assert_allclose(slope, gravity(h) / 9.80665, rtol=1e-8)
    # Flat Earth: slope 1 everywhere.
    slope_flat = (energy_height(h + step, 0.0, flat_earth=True) - energy_height(h - step, 0.0, flat_earth=True)) / 2
    np.testing.assert_allclose(slope_flat, 1.0, rtol=1e-9)


def test_kinetic_slope():
    # dE/dV = V/g_s: central difference at V = 2000 m/s, step 1 m/s (exact for a
    # quadratic up to round-off ~ 1e-16 * 2e5 m).
    V, dV = 2000.0, 1.0
    slope = (energy_height(5000.0, V + dV) - energy_height(5000.0, V - dV)) / (2 * dV)
    assert slope == pytest.approx(V / 9.80665, rel=1e-9)


# --------------------------------------------------------------------------------------
# Bad input

def test_speed_from_energy_no_solution_reports_E():
    E = np.array([20_000.0, 1234.5, 50_000.0])
    h = np.array([10_000.0, 10_000.0, 10_000.0])  # only the middle point is impossible
    with pytest.raises(ValueError, match="no solution") as info:
        speed_from_energy(E, h)
    assert "1234.5" in str(info.value)
    assert "20000.0" not in str(info.value)
    with pytest.raises(ValueError, match=r"no solution.*1234\.5"):
        speed_from_energy(1234.5, 10_000.0, flat_earth=True)


def test_speed_from_energy_zero_kinetic_is_allowed():
    # E equal to the potential of h is the boundary case V = 0, not an error.
    assert speed_from_energy(energy_height(5000.0, 0.0), 5000.0) == 0.0


@pytest.mark.parametrize("y", [R, 1.5 * R, -R, -2.0 * R])
def test_altitude_from_energy_out_of_range_raises(y):
    # E - V^2/(2 g_s) must lie in (-R, R): at R the altitude would be infinite.
    V = 100.0
    E = y + V**2 / (2.0 * G_STANDARD)
    with pytest.raises(ValueError, match="no solution"):
        altitude_from_energy(E, V)


def test_altitude_from_energy_just_below_R_is_finite():
    h = altitude_from_energy(0.999 * R, 0.0)
    assert np.isfinite(h) and h == pytest.approx(999.0 * R, rel=1e-9)


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")  # inf/inf on purpose
@pytest.mark.parametrize("flat", [False, True])
def test_nan_input_raises(flat):
    with pytest.raises(ValueError, match="no solution"):
        altitude_from_energy(np.nan, 100.0, flat_earth=flat)
    with pytest.raises(ValueError, match="no solution"):
        altitude_from_energy(1000.0, np.array([1.0, np.nan]), flat_earth=flat)
    with pytest.raises(ValueError, match="no solution"):
        speed_from_energy(np.nan, 100.0, flat_earth=flat)
    with pytest.raises(ValueError, match="no solution"):
        speed_from_energy(1000.0, np.inf, flat_earth=flat)


@pytest.mark.parametrize("lat", [np.pi / 2 + 1e-6, -np.pi / 2 - 1e-6, np.radians(91.0), np.nan])
def test_latitude_out_of_range_raises(lat):
    with pytest.raises(ValueError, match="latitude"):
        coriolis_omega_gamma(lat, 0.0)


def test_nan_azimuth_raises():
    with pytest.raises(ValueError, match="azimuth"):
        coriolis_omega_gamma(0.0, np.nan)


@pytest.mark.parametrize("radius", [0.0, -1.0, np.inf, np.nan])
def test_bad_radius_raises(radius):
    for call in (
        lambda: gravity(0.0, radius=radius),
        lambda: energy_height(0.0, 0.0, radius=radius),
        lambda: altitude_from_energy(0.0, 0.0, radius=radius),
        lambda: speed_from_energy(0.0, 0.0, radius=radius),
    ):
        with pytest.raises(ValueError, match=re.escape("radius=")):
            call()
