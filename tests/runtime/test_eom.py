"""Equations of motion (Eq. 1, ε1 = ε2 = 1): closed forms, invariants, bad input."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import eclimb
from eclimb.runtime.constants import EARTH_RADIUS, EARTH_ROTATION_RATE, G_STANDARD
from eclimb.runtime.eom import Forces, eom_rhs, forces, rhs_forces_s

R = EARTH_RADIUS


def _random_states(rng, n, vehicle):
    lo, hi = vehicle.mass_range
    return np.array([
        rng.uniform(0.0, 60_000.0, n),   # h
        rng.uniform(50.0, 3_000.0, n),   # V
        rng.uniform(-0.6, 0.6, n),       # γ
        rng.uniform(lo, hi, n),          # m
        rng.uniform(0.0, 1e6, n),        # range
        rng.uniform(0.0, 100.0, n),      # fuel volume
        rng.uniform(0.0, 1e5, n),        # cost
    ])


@pytest.mark.parametrize("flat_earth", [False, True], ids=["spherical", "flat"])
@pytest.mark.parametrize("name", ["ssto", "f4", "f4_1969"])
def test_energy_rate_identity(name, flat_earth, atmosphere):
    """dE/dt implied by dh/dt and dV/dt equals V (T_V − D)/(m g_s) (docs/method.md: Equations of motion)."""
    vehicle = eclimb.load_vehicle(name)
    rng = np.random.default_rng(7)
    n = 500
    s = _random_states(rng, n, vehicle)
    alpha = rng.uniform(vehicle.model.alpha_min, vehicle.model.alpha_max, n)
    pi_a = rng.integers(0, 2, n).astype(float)
    pi_r = rng.uniform(0.0, 1.0, n)
    omega = 0.0 if flat_earth else EARTH_ROTATION_RATE * 0.7
    d = eom_rhs(s, alpha, pi_a, pi_r, vehicle=vehicle, atmosphere=atmosphere, omega_gamma=omega,
                flat_earth=flat_earth, K=30.0)
    h, V, m = s[0], s[1], s[3]
    dpot = 1.0 if flat_earth else (R / (R + h)) ** 2
    edot = d[0] * dpot + V * d[1] / G_STANDARD
    f = forces(vehicle.model, atmosphere.table, h, V, m, alpha, pi_a, pi_r, flat_earth=flat_earth)
    p = V * (f.thrust_along - f.drag) / (m * G_STANDARD)
    # rounding only: both sides are a few products of the same numbers
    np.testing.assert_allclose(edot, p, rtol=1e-11, atol=1e-9 * np.abs(d[1] * V / G_STANDARD).max())


def test_flows_volume_and_cost(ssto, atmosphere):
    """dm/dt, fuel volume rate and cost rate Φ = β_a(1 + K/ρ_a) + β_r(1 + K/ρ_r) (docs/method.md: Thrust erratum)."""
    s = np.array([12_000.0, 900.0, 0.02, 150_000.0, 0.0, 0.0, 0.0])
    K = 48.06  # the paper's 3 lb/ft³
    d = eom_rhs(s, 0.03, 1.0, 0.6, vehicle=ssto, atmosphere=atmosphere, K=K)
    f = forces(ssto.model, atmosphere.table, s[0], s[1], s[3], 0.03, 1.0, 0.6)
    ra, rr = ssto.model.ab_density, ssto.model.rk_density
    assert f.beta_a > 0 and f.beta_r > 0
    assert d[3] == pytest.approx(-(f.beta_a + f.beta_r), rel=1e-15)
    assert d[5] == pytest.approx(f.beta_a / ra + f.beta_r / rr, rel=1e-15)
    assert d[6] == pytest.approx(f.beta_a * (1 + K / ra) + f.beta_r * (1 + K / rr), rel=1e-15)
    # the volume weight charges the low-density LH2 more per kilogram than the rocket propellant
    assert 1 + K / ra > 1 + K / rr
    t = eom_rhs(s, 0.03, 1.0, 0.6, vehicle=ssto, atmosphere=atmosphere, K=K, objective="time")
    assert t[6] == 1.0
    np.testing.assert_array_equal(t[:6], d[:6])


def _vacuum_rhs(vehicle, vacuum, flat_earth=False):
    def rhs(t, y):
        return eom_rhs(y, 0.0, 0.0, 0.0, vehicle=vehicle, atmosphere=vacuum, flat_earth=flat_earth)
    return rhs


def test_unpowered_vacuum_flight_conserves_energy(ssto):
    """No thrust, no air: E is constant along the integrated trajectory."""
    vacuum = eclimb.Atmosphere.vacuum()
    y0 = np.array([80_000.0, 3_000.0, 0.3, 100_000.0, 0.0, 0.0, 0.0])
    sol = solve_ivp(_vacuum_rhs(ssto, vacuum), (0.0, 400.0), y0, rtol=1e-11, atol=1e-9, dense_output=True)
    assert sol.success
    E = eclimb.energy_height(sol.y[0], sol.y[1])
    # rtol 1e-11 per step over ~100 steps: E drifts by far less than 1e-8 of itself
    np.testing.assert_allclose(E, E[0], rtol=1e-8)
    assert np.all(sol.y[3] == y0[3])  # no flow without throttle
    assert sol.y[0].max() > y0[0] + 10_000.0  # it really climbed and fell: the test is not trivial


def test_circular_orbit_keeps_gamma_zero(ssto):
    """At the local circular speed V² = g (R+h) with γ = 0, γ and h stay constant over an orbit."""
    vacuum = eclimb.Atmosphere.vacuum()
    h0 = 200_000.0
    v_circ = np.sqrt(eclimb.gravity(h0) * (R + h0))
    y0 = np.array([h0, v_circ, 0.0, 100_000.0, 0.0, 0.0, 0.0])
    d0 = eom_rhs(y0, 0.0, 0.0, 0.0, vehicle=ssto, atmosphere=vacuum)
    assert abs(d0[2]) < 1e-18 and abs(d0[1]) < 1e-12 and abs(d0[0]) < 1e-12
    period = 2 * np.pi * (R + h0) / v_circ
    sol = solve_ivp(_vacuum_rhs(ssto, vacuum), (0.0, period), y0, rtol=1e-11, atol=1e-9)
    assert np.max(np.abs(sol.y[2])) < 1e-9       # rad: only rounding can move it
    assert np.max(np.abs(sol.y[0] - h0)) < 1e-3  # m
    # one revolution of ground range, R/(R+h) of the orbit's circumference
    assert sol.y[4, -1] == pytest.approx(2 * np.pi * R, rel=1e-9)


def test_flat_earth_cannonball(f4):
    """Flat Earth, no air, no thrust: t = 2 V0 sin γ0 / g, range = V0² sin 2γ0 / g."""
    vacuum = eclimb.Atmosphere.vacuum()
    V0, g0 = 300.0, np.radians(35.0)
    y0 = np.array([0.0, V0, g0, 15_000.0, 0.0, 0.0, 0.0])
    ground = lambda t, y: y[0] if t > 1.0 else 1.0  # noqa: E731
    ground.terminal = True
    sol = solve_ivp(_vacuum_rhs(f4, vacuum, flat_earth=True), (0.0, 100.0), y0, events=ground,
                    rtol=1e-11, atol=1e-9)
    t_f = sol.t_events[0][0]
    assert t_f == pytest.approx(2 * V0 * np.sin(g0) / G_STANDARD, rel=1e-8)
    assert sol.y_events[0][0][4] == pytest.approx(V0**2 * np.sin(2 * g0) / G_STANDARD, rel=1e-8)


def test_coriolis_term_in_gamma_equation(ssto, atmosphere):
    """Eastward at the equator the γ equation gains 2Ω_γ = 2ω_E; due north it gains nothing."""
    s = np.array([20_000.0, 1_500.0, 0.01, 150_000.0, 0.0, 0.0, 0.0])
    base = eom_rhs(s, 0.02, 1.0, 0.0, vehicle=ssto, atmosphere=atmosphere)
    east = eom_rhs(s, 0.02, 1.0, 0.0, vehicle=ssto, atmosphere=atmosphere,
                   omega_gamma=eclimb.coriolis_omega_gamma(0.0, np.pi / 2))
    north = eom_rhs(s, 0.02, 1.0, 0.0, vehicle=ssto, atmosphere=atmosphere,
                    omega_gamma=eclimb.coriolis_omega_gamma(0.0, 0.0))
    assert east[2] - base[2] == pytest.approx(2 * EARTH_ROTATION_RATE, rel=1e-9)
    assert north[2] == base[2]
    np.testing.assert_array_equal(east[[0, 1, 3, 4, 5, 6]], base[[0, 1, 3, 4, 5, 6]])


def test_level_flight_load_factor_and_broadcast(f4, atmosphere):
    """n = (L + T_γ)/(m g); a batch gives the same numbers as single states."""
    rng = np.random.default_rng(3)
    s = _random_states(rng, 50, f4)
    alpha = rng.uniform(-0.1, 0.1, 50)
    batch = eom_rhs(s, alpha, 1.0, 0.0, vehicle=f4, atmosphere=atmosphere, flat_earth=True)
    for k in (0, 17, 49):
        one = eom_rhs(s[:, k], alpha[k], 1.0, 0.0, vehicle=f4, atmosphere=atmosphere, flat_earth=True)
        np.testing.assert_array_equal(one, batch[:, k])
    f = forces(f4.model, atmosphere.table, s[0], s[1], s[3], alpha, 1.0, 0.0, flat_earth=True)
    np.testing.assert_allclose(f.load_factor * s[3] * G_STANDARD, f.lift + f.thrust_normal, rtol=1e-14)


def test_one_state_kernel_for_the_flight(ssto, atmosphere):
    """rhs_forces_s (the flight's call) writes d/dt into out[:7] only and returns the forces
    in the order of Forces."""
    s = np.array([25_000.0, 1_800.0, 0.05, 140_000.0, 0.0, 0.0, 0.0])
    out = np.full(9, np.nan)
    f = rhs_forces_s(s[0], s[1], s[2], s[3], 0.04, 1.0, 0.3, ssto.model, atmosphere.table, 1e-5, R, False, 20.0, 0,
                     out)
    d = eom_rhs(s, 0.04, 1.0, 0.3, vehicle=ssto, atmosphere=atmosphere, omega_gamma=1e-5, K=20.0)
    np.testing.assert_array_equal(out[:7], d)
    assert np.isnan(out[7:]).all()
    assert len(f) == len(Forces._fields)
    ref = forces(ssto.model, atmosphere.table, s[0], s[1], s[3], 0.04, 1.0, 0.3)
    assert f == tuple(float(x) for x in ref)


@pytest.mark.parametrize("kwargs, match", [
    ({"objective": "speed"}, r"objective='speed'.*expected 'fuel' or 'time'"),
    ({"K": -1.0}, r"K=-1.0 kg/m3 must be a finite number >= 0"),
    ({"K": float("nan")}, r"K=nan"),
    ({"flat_earth": True, "omega_gamma": 1e-5}, r"omega_gamma=1e-05 rad/s must be 0 on a flat Earth"),
])
def test_bad_arguments(kwargs, match, ssto, atmosphere):
    s = np.array([1_000.0, 200.0, 0.0, 150_000.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=match):
        eom_rhs(s, 0.0, 1.0, 0.0, vehicle=ssto, atmosphere=atmosphere, **kwargs)


def test_bad_state_shape(ssto, atmosphere):
    with pytest.raises(ValueError, match=r"state has shape \(6,\); expected \(7, \.\.\.\)"):
        eom_rhs(np.zeros(6), 0.0, 1.0, 0.0, vehicle=ssto, atmosphere=atmosphere)
