"""The energy-state optimum at a point: Eq. 7, the vertex enumeration (Eq. 9), brute force."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import eclimb
from eclimb.pipeline.energy_state import (
    CONSTRAINTS,
    VERTICES,
    energy_state,
    make_problem,
    solve_alpha,
    vertex_values,
)
from eclimb.runtime.atmosphere import atmosphere_state
from eclimb.runtime.constants import EARTH_ROTATION_RATE, G_STANDARD
from eclimb.runtime.eom import forces
from eclimb.runtime.interpolation import table1d
from eclimb.runtime.propulsion import airbreather_max_thrust, rocket_max_thrust
from eclimb.runtime.vehicle_model import AERO_POLAR

OMEGA = EARTH_ROTATION_RATE  # eastward at the equator


def test_alpha_balances_the_normal_forces(ssto, atmosphere):
    """Eq. 7 holds at the solved α, checked with the independent force model of the EOM."""
    rng = np.random.default_rng(3)
    pb = make_problem(ssto, omega_gamma=OMEGA, atmosphere=atmosphere)
    h = rng.uniform(0.0, 40e3, 400)
    V = rng.uniform(150.0, 4000.0, 400)
    m = rng.uniform(*ssto.mass_range, 400)
    vert = rng.integers(0, 3, 400)
    pa = np.array(VERTICES)[vert, 0]
    pr = np.array(VERTICES)[vert, 1]
    alpha = solve_alpha(pb, h, V, m, pa, pr)
    ok = np.isfinite(alpha)
    assert 50 < ok.sum() < 400  # both feasible and infeasible points are in the sample
    f = forces(ssto.model, atmosphere.table, h[ok], V[ok], m[ok], alpha[ok], pa[ok], pr[ok])
    R = 6_371_000.0
    need = m[ok] * (f.gravity - V[ok] ** 2 / (R + h[ok]) - 2 * OMEGA * V[ok])
    resid = (f.lift + f.thrust_normal - need) / (m[ok] * G_STANDARD)
    assert np.max(np.abs(resid)) < 1e-6
    assert np.all((alpha[ok] >= ssto.model.alpha_min) & (alpha[ok] <= ssto.model.alpha_max))


def test_no_alpha_where_the_wing_cannot_carry_the_weight(f4, atmosphere):
    """Slow and high: even α_max gives too little lift, so there is no solution (NaN)."""
    pb = make_problem(f4, objective="time", flat_earth=True, atmosphere=atmosphere)
    alpha = solve_alpha(pb, 15000.0, 60.0, f4.default_mass, 1.0, 0.0)
    assert np.isnan(alpha)


def _alpha_free(vehicle):
    """The vehicle with α effects switched off: a huge lift slope (α ~ 1e-6 rad), no
    induced drag, no thrust offsets, no capture-area α term, no envelope limits."""
    m = vehicle.model
    mach = [0.0, 30.0]
    model = m._replace(aero_model=AERO_POLAR, lift_slope=table1d(mach, [1e5, 1e5], "linear"),
                       zero_lift_drag=table1d(mach, [0.03, 0.01], "linear"),
                       induced_drag=table1d(mach, [0.0, 0.0], "linear"),
                       ab_offset=0.0, rk_offset=0.0, thrust_vector_factor=1.0, ab_alpha_coefficient=0.0,
                       q_max=np.inf, q_min=0.0, duct_limit=np.inf, heat_limit=np.inf)
    return dataclasses.replace(vehicle, model=model)


def test_vertex_enumeration_is_eq9_when_alpha_effects_are_off(ssto, atmosphere):
    """With α effects off, the best vertex of the enumeration is Eq. 9's closed form
    (with the erratum's weights w = 1 + K/ρ)."""
    v = _alpha_free(ssto)
    rng = np.random.default_rng(9)
    n = 3000
    h = rng.uniform(0.0, 60e3, n)
    V = rng.uniform(300.0, 7000.0, n)
    m = rng.uniform(*v.mass_range, n)
    K = rng.choice([0.0, 20.0, 48.06, 150.0, 1000.0], n)
    E = eclimb.energy_height(h, V)
    ds = vertex_values(v, E, V, m, K, omega_gamma=OMEGA, atmosphere=atmosphere)
    J = ds.objective_value.values  # (vertex, n)
    atm = atmosphere_state(atmosphere.table, h)
    mach = V / atm.speed_of_sound
    T_a, b_a = airbreather_max_thrust(v.model, mach, V, h, 0.0, atm)
    T_r, b_r = rocket_max_thrust(v.model, atm.pressure)
    D = ds.D.values[0]  # no induced drag: the same at every vertex
    np.testing.assert_allclose(ds.D.values, np.broadcast_to(D, ds.D.shape), rtol=1e-9)
    usable = (T_a > 0) & np.all(np.isfinite(J), axis=0)  # every vertex feasible, both engines running
    assert usable.sum() > 300
    c_a = b_a / T_a * (1 + K / v.model.ab_density)
    c_r = b_r / T_r * (1 + K / v.model.rk_density)
    with np.errstate(divide="ignore", invalid="ignore"):
        rocket_cheaper = c_a >= c_r
        pa = np.where(rocket_cheaper, np.where(1 - D / T_r > c_r / c_a, 0.0, 1.0), 1.0)
        pr = np.where(rocket_cheaper, 1.0, np.where(1 - D / T_a > c_a / c_r, 0.0, 1.0))
    closed = np.array([VERTICES.index((a, r)) for a, r in zip(pa, pr)])
    enumerated = np.asarray(ds.vertex.values)[np.argmax(J, axis=0)]
    # skip near-ties, where the closed form's strict inequality and argmax may differ
    Js = np.sort(J, axis=0)
    clear = usable & (Js[-1] - Js[-2] > 1e-9 * np.abs(Js[-1]))
    assert clear.sum() > 300
    assert np.array_equal(closed[clear], enumerated[clear])
    # the sample exercises every branch of Eq. 9
    assert set(closed[clear]) == {0, 1, 2}


@pytest.mark.parametrize("name, objective, flat", [("f4", "time", True), ("ssto", "fuel", False)])
def test_optimum_beats_a_dense_brute_force_search(name, objective, flat, atmosphere):
    """Branch 0 is at least as good as the best of 4001 speeds x every vertex, and not
    better than the refinement can explain."""
    v = eclimb.load_vehicle(name)
    rng = np.random.default_rng(17)
    n = 25
    if name == "f4":
        E = rng.uniform(600.0, 28000.0, n)
    else:
        E = np.exp(rng.uniform(np.log(1500.0), np.log(2.8e6), n))
    m = rng.uniform(*v.mass_range, n)
    K = 0.0 if objective == "time" else rng.uniform(0.0, 100.0, n)
    om = 0.0 if flat else OMEGA
    es = energy_state(v, E, m, K, objective=objective, flat_earth=flat, omega_gamma=om, atmosphere=atmosphere)
    pb = make_problem(v, objective=objective, flat_earth=flat, omega_gamma=om, atmosphere=atmosphere)
    from eclimb.pipeline.energy_state import speed_range

    v_lo, v_hi, _ = speed_range(pb, E)
    frac = np.linspace(0.0, 1.0, 4001)
    Vg = v_lo[:, None] + (v_hi - v_lo)[:, None] * frac
    brute = vertex_values(v, E[:, None], Vg, np.broadcast_to(m, (n,))[:, None], np.broadcast_to(K, (n,))[:, None],
                          objective=objective, flat_earth=flat, omega_gamma=om, atmosphere=atmosphere)
    Jv = np.where(np.isnan(brute.objective_value.values), -np.inf, brute.objective_value.values)
    Jenv = Jv.max(axis=0)  # envelope over vertices, (n, 4001)
    ib = np.argmax(Jenv, axis=1)
    Jb = Jenv[np.arange(n), ib]
    # the largest step of the envelope next to the brute-force maximum: how much better a
    # maximum between grid points (on a constraint edge, say) can be
    left = Jenv[np.arange(n), np.maximum(ib - 1, 0)]
    right = Jenv[np.arange(n), np.minimum(ib + 1, 4000)]
    with np.errstate(invalid="ignore"):  # -inf - -inf where a point has no feasible speed
        diffs = np.abs(np.stack([Jb - left, Jb - right]))
    step = np.max(diffs, axis=0, initial=0.0, where=np.isfinite(diffs))
    J0 = es.P_over_Phi.sel(branch=0).values
    valid = es.valid.sel(branch=0).values
    assert np.array_equal(valid, np.isfinite(Jb))
    assert valid.sum() >= n - 3
    Jb, J0, step = Jb[valid], J0[valid], step[valid]
    assert np.all(J0 >= Jb * (1 - 1e-9)), "a better speed was found by brute force"
    assert np.all(J0 <= Jb + 2.0 * step + 1e-9 * np.abs(Jb))
    print(f"{name}: max relative gain of the refinement over the 4001-point grid "
          f"{np.max((J0 - Jb) / np.abs(Jb)):.2e}")


def test_branch_1_is_a_separate_and_lesser_maximum(ssto, atmosphere):
    es = energy_state(ssto, np.array([12000.0, 12300.0]), 190000.0, omega_gamma=OMEGA, atmosphere=atmosphere)
    assert es.valid.all()
    J = es.P_over_Phi.values
    assert np.all(J[0] >= J[1])
    assert np.all(np.abs(es.h.values[0] - es.h.values[1]) > 2000.0)  # subsonic climb vs supersonic branch


def test_no_feasible_speed_is_reported_not_invented(f4, atmosphere):
    es = energy_state(f4, [20000.0, 60000.0], f4.default_mass, objective="time", flat_earth=True,
                      atmosphere=atmosphere)
    assert bool(es.valid.sel(branch=0)[0]) and not bool(es.valid.sel(branch=0)[1])
    assert np.all(np.isnan(es.V.sel(branch=0).values[1:]))
    assert np.isnan(float(es.P_over_Phi.sel(branch=0)[1]))


def test_constraints_are_flagged_where_they_bind(ssto, atmosphere):
    """The ssto's path rides q_max at M 3, the duct limit near M 4-7, heating from M 12,
    and the ground at take-off energies (vehicle README)."""
    E = np.array([1800.0, 50e3, 100e3, 1.0e6])
    es = energy_state(ssto, E, 190000.0, omega_gamma=OMEGA, atmosphere=atmosphere).sel(branch=0)
    names = [CONSTRAINTS[int(c)] for c in es.constraint.values]
    assert names == ["ground", "q_max", "duct", "heating"]
    np.testing.assert_allclose(es.q.values[1], ssto.model.q_max, rtol=1e-6)
    assert es.h.values[0] == pytest.approx(0.0, abs=1e-3)


def test_time_objective_has_unit_cost_rate(f4, atmosphere):
    es = energy_state(f4, 10000.0, f4.default_mass, objective="time", flat_earth=True, atmosphere=atmosphere)
    b0 = es.sel(branch=0)
    assert float(b0.Phi) == 1.0
    assert float(b0.P_over_Phi) == pytest.approx(float(b0.P))


def test_dataarray_inputs_keep_their_dims(f4, atmosphere):
    import xarray as xr

    E = xr.DataArray([5000.0, 9000.0], dims="energy")
    m = xr.DataArray([15000.0, 20000.0, 25000.0], dims="mass")
    es = energy_state(f4, E, m, objective="time", flat_earth=True, atmosphere=atmosphere)
    assert es.V.dims == ("branch", "energy", "mass")


@pytest.mark.parametrize("kwargs, match", [
    ({"m": 5000.0}, "outside the mass range"),
    ({"K": -1.0}, "K=-1.0"),
    ({"E": -10.0}, "E=-10.0"),
    ({"E": np.nan}, "finite"),
    ({"objective": "range"}, "objective='range'"),
])
def test_bad_input_is_a_clear_error(f4, kwargs, match):
    args = {"E": 5000.0, "m": f4.default_mass, "K": 0.0, "objective": "time"}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        energy_state(f4, args["E"], args["m"], args["K"], objective=args["objective"], flat_earth=True)


def test_flat_earth_refuses_a_rotation(f4):
    with pytest.raises(ValueError, match="flat Earth"):
        energy_state(f4, 5000.0, f4.default_mass, objective="time", flat_earth=True, omega_gamma=1e-4)
