"""Scalar (one state at a time, numba-compilable) physics against the vectorised reference.

Every function of :mod:`eclimb.runtime.scalar` is compared with its numpy counterpart on
a few hundred random states per vehicle (plus edge values: table ends, clamping, the
atmosphere's top, the α limits), to 1e-12 relative. The module is tested as imported
(compiled when numba is present) and, once, un-jitted in a subprocess with
``ECLIMB_NO_JIT=1`` (the same tests, plain Python).
"""

from __future__ import annotations

import functools
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import eclimb
from eclimb.runtime import scalar as S
from eclimb.runtime.atmosphere import atmosphere_state
from eclimb.runtime.constants import EARTH_RADIUS, EARTH_ROTATION_RATE, G_STANDARD
from eclimb.runtime.earth import energy_height, gravity
from eclimb.runtime.eom import Forces, eom_rhs, forces
from eclimb.runtime.vehicle import (
    NONE,
    aerodynamic_coefficients,
    airbreather_max_thrust,
    rocket_max_thrust,
)

RTOL = 1e-12
R = EARTH_RADIUS
#: Random states per vehicle (plus 81 edge states); fewer in the un-jitted run, which is slow.
N_STATES = 300 if S.JIT_ENABLED else 60
THROTTLES = [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.0, 0.0), (1.0, 0.37), (0.0, 0.63)]
EARTHS = [pytest.param(False, id="spherical"), pytest.param(True, id="flat")]


# --------------------------------------------------------------------------------------
# Vehicles, model variants and states

@functools.lru_cache(maxsize=None)
def _atm():
    return eclimb.Atmosphere.us76()


@functools.lru_cache(maxsize=None)
def _vehicle(name):
    return eclimb.load_vehicle(name)


def _model(variant):
    """Shipped vehicles, plus variants that exercise the other model branches."""
    base = variant.split(":")[0]
    model = _vehicle(base).model
    if variant == "ssto:no_low_speed":
        model = model._replace(ab_low_speed=0)
    elif variant == "ssto:alpha_offsets":
        model = model._replace(ab_alpha_coefficient=0.8, ab_offset=0.05, rk_offset=-0.03, thrust_vector_factor=0.97)
    elif variant == "ssto:no_airbreather":
        model = model._replace(ab_model=NONE)
    elif variant == "f4:mach_limit":
        model = model._replace(ab_mach_max=1.2)
    return model


VARIANTS = ["ssto", "f4", "f4_1969", "ssto:no_low_speed", "ssto:alpha_offsets", "ssto:no_airbreather",
            "f4:mach_limit"]


def _mach_top(model):
    if model.aero_model == 0:
        return float(model.lift.x[-1])
    return float(model.lift_slope.x[-1])


@functools.lru_cache(maxsize=None)
def _states(variant):
    """(h, V, gamma, m, alpha) arrays: random, then edge values."""
    model = _model(variant)
    vehicle = _vehicle(variant.split(":")[0])
    rng = np.random.default_rng(20240611)
    n = N_STATES
    ssto = variant.startswith("ssto")
    h_top = 160_000.0 if ssto else 30_000.0
    mt = _mach_top(model)
    h = rng.uniform(-1_000.0, h_top, n)
    mach = rng.uniform(0.02, 1.2 * mt, n)
    alpha = rng.uniform(model.alpha_min - 0.05, model.alpha_max + 0.05, n)
    lo, hi = vehicle.mass_range
    m = rng.uniform(lo, hi, n)
    gamma = rng.uniform(-0.6, 0.6, n)
    # edge values: the ground, atmosphere nodes and top, thrust-table altitude ends,
    # Mach at and beyond the table ends, α at and beyond its limits
    edge_h = [0.0, -500.0, 25.0, 150_000.0, 150_012.5, 170_000.0, 1524.0, 21_336.0, 25_000.0]
    edge_m = [0.05, 0.3, 0.5 * mt, mt, 1.3 * mt, 1.8, 2.0, 25.0, 30.0]
    edge_a = [model.alpha_min, model.alpha_max, 0.0, model.alpha_min - 0.1, model.alpha_max + 0.1]
    k = len(edge_h) * len(edge_m)
    eh = np.repeat(edge_h, len(edge_m))
    em = np.tile(edge_m, len(edge_h))
    ea = np.resize(edge_a, k)
    h = np.concatenate([h, eh])
    mach = np.concatenate([mach, em])
    alpha = np.concatenate([alpha, ea])
    m = np.concatenate([m, rng.uniform(lo, hi, k)])
    gamma = np.concatenate([gamma, rng.uniform(-0.6, 0.6, k)])
    V = mach * atmosphere_state(_atm().table, h).speed_of_sound
    return h, V, gamma, m, alpha


def _close(actual, desired, what=""):
    np.testing.assert_allclose(np.asarray(actual, dtype=float), np.asarray(desired, dtype=float), rtol=RTOL,
                               atol=0.0, err_msg=what)


# --------------------------------------------------------------------------------------
# Mode

def test_jit_mode_matches_environment():
    flag = os.environ.get("ECLIMB_NO_JIT", "")
    if flag not in ("", "0"):
        assert not S.JIT_ENABLED
        assert not hasattr(S.rhs_s, "py_func")
        assert S.jit(len) is len
    else:
        has_numba = importlib.util.find_spec("numba") is not None
        assert S.JIT_ENABLED == has_numba
        assert hasattr(S.rhs_s, "py_func") == has_numba


@pytest.mark.skipif(not S.JIT_ENABLED, reason="already un-jitted (or numba is absent)")
def test_unjitted_in_subprocess():
    """The same tests, plain Python: ECLIMB_NO_JIT=1 in a subprocess."""
    env = dict(os.environ, ECLIMB_NO_JIT="1")
    here = Path(__file__).resolve()
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-n", "0", "-p", "no:cacheprovider",
                           str(here)],
                          cwd=here.parents[2], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    assert "passed" in proc.stdout


# --------------------------------------------------------------------------------------
# Atmosphere, interpolation, gravity

def test_atmosphere():
    table = _atm().table
    rng = np.random.default_rng(1)
    nodes = table.h0 + table.dh * np.arange(table.temperature.shape[0])
    h = np.concatenate([rng.uniform(-3_000.0, 400_000.0, 400), nodes[::97], nodes[-3:], [-1e4, -0.0, 1e6],
                        nodes[1:200:7] + 0.5 * table.dh, np.nextafter(nodes[-1], [-np.inf, np.inf])])
    ref = atmosphere_state(table, h)
    got = np.array([S.atmosphere_s(table, x) for x in h]).T
    for k, name in enumerate(ref._fields):
        _close(got[k], getattr(ref, name), name)


def test_gravity():
    h = np.concatenate([np.linspace(-5_000.0, 500_000.0, 101), [0.0, 1e7]])
    for flat in (False, True):
        for radius in (R, 1.7e6):
            got = np.array([S.gravity_s(x, radius, flat) for x in h])
            _close(got, gravity(h, radius=radius, flat_earth=flat))


# --------------------------------------------------------------------------------------
# Vehicle physics

@pytest.mark.parametrize("variant", VARIANTS)
def test_aero(variant):
    model = _model(variant)
    rng = np.random.default_rng(5)
    mt = _mach_top(model)
    mach = np.concatenate([rng.uniform(0.0, 1.3 * mt, 300), [0.0, mt, 1.5 * mt, np.nextafter(mt, 0.0)] * 3])
    alpha = np.concatenate([rng.uniform(model.alpha_min - 0.1, model.alpha_max + 0.1, 300),
                            np.repeat([model.alpha_min, model.alpha_max, -0.4], 4)])
    if model.aero_model == 0:
        mach = np.concatenate([mach, np.repeat(model.lift.x, model.lift.y.size)])
        alpha = np.concatenate([alpha, np.tile(model.lift.y, model.lift.x.size)])
    cl_ref, cd_ref = aerodynamic_coefficients(model, mach, alpha)
    got = np.array([S.aero_s(model, a, b) for a, b in zip(mach, alpha)]).T
    _close(got[0], cl_ref, "cl")
    _close(got[1], cd_ref, "cd")


@pytest.mark.parametrize("variant", VARIANTS)
def test_airbreather(variant):
    model = _model(variant)
    h, V, _, _, alpha = _states(variant)
    atm = atmosphere_state(_atm().table, h)
    mach = V / atm.speed_of_sound
    t_ref, b_ref = airbreather_max_thrust(model, mach, V, h, alpha, atm)
    got = np.array([S.airbreather_s(model, mach[k], V[k], h[k], alpha[k], atm.temperature[k], atm.pressure[k],
                                    atm.density[k], atm.speed_of_sound[k]) for k in range(h.size)]).T
    _close(got[0], t_ref, "thrust")
    _close(got[1], b_ref, "flow")
    if model.ab_model != NONE:
        assert np.count_nonzero(t_ref) > h.size // 8  # the comparison is not vacuous


@pytest.mark.parametrize("variant", ["ssto", "f4"])
def test_rocket(variant):
    model = _model(variant)
    p = np.concatenate([np.geomspace(1e-9, 2e6, 200), [0.0, 101_325.0]])
    if model.rk_exit_area > 0:
        p = np.concatenate([p, [model.rk_vacuum_thrust / model.rk_exit_area]])
    t_ref, b_ref = rocket_max_thrust(model, p)
    got = np.array([S.rocket_s(model, x) for x in p]).T
    _close(got[0], t_ref, "thrust")
    _close(got[1], b_ref, "flow")


# --------------------------------------------------------------------------------------
# Forces and the right-hand side

@pytest.mark.parametrize("flat_earth", EARTHS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_forces(variant, flat_earth):
    model = _model(variant)
    table = _atm().table
    h, V, _, m, alpha = _states(variant)
    for pi_a, pi_r in THROTTLES:
        ref = forces(model, table, h, V, m, alpha, pi_a, pi_r, radius=R, flat_earth=flat_earth)
        got = np.array([S.forces_s(model, table, h[k], V[k], m[k], alpha[k], pi_a, pi_r, R, flat_earth)
                        for k in range(h.size)]).T
        assert got.shape[0] == len(Forces._fields) == len(S.FORCE_NAMES)
        assert S.FORCE_NAMES == Forces._fields
        for k, name in enumerate(Forces._fields):
            _close(got[k], np.broadcast_to(getattr(ref, name), h.shape), f"{name} at {(pi_a, pi_r)}")


@pytest.mark.parametrize("flat_earth", EARTHS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_rhs(variant, flat_earth):
    model = _model(variant)
    table = _atm().table
    h, V, gamma, m, alpha = _states(variant)
    state = np.array([h, V, gamma, m, np.zeros_like(h), np.zeros_like(h), np.zeros_like(h)])
    omega = 0.0 if flat_earth else 0.6 * EARTH_ROTATION_RATE
    out = np.empty(7)
    out_f = np.full(9, np.nan)
    cases = [(pa, pr, K, obj) for (pa, pr) in THROTTLES for K, obj in ((0.0, "fuel"), (350.0, "fuel"), (0.0, "time"))]
    for pi_a, pi_r, K, objective in cases:
        code = 0 if objective == "fuel" else 1
        ref = eom_rhs(state, alpha, pi_a, pi_r, vehicle=model, atmosphere=table, omega_gamma=omega, radius=R,
                      flat_earth=flat_earth, K=K, objective=objective)
        got = np.empty_like(ref)
        for k in range(h.size):
            assert S.rhs_s(h[k], V[k], gamma[k], m[k], alpha[k], pi_a, pi_r, model, table, omega, R, flat_earth, K,
                           code, out) is None
            got[:, k] = out
        for i in range(7):
            _close(got[i], ref[i], f"d{eclimb.STATE_NAMES[i]}/dt at {(pi_a, pi_r, K, objective)}")
    # rhs_forces_s: the same derivatives (into a longer array) and forces_s's tuple
    for k in range(0, h.size, 7):
        f = S.rhs_forces_s(h[k], V[k], gamma[k], m[k], alpha[k], 1.0, 0.37, model, table, omega, R, flat_earth,
                           10.0, 0, out_f)
        S.rhs_s(h[k], V[k], gamma[k], m[k], alpha[k], 1.0, 0.37, model, table, omega, R, flat_earth, 10.0, 0, out)
        assert np.array_equal(out_f[:7], out) and np.isnan(out_f[7:]).all()
        assert tuple(f) == tuple(S.forces_s(model, table, h[k], V[k], m[k], alpha[k], 1.0, 0.37, R, flat_earth))


@pytest.mark.parametrize("flat_earth", EARTHS)
@pytest.mark.parametrize("variant", ["ssto", "f4", "f4_1969", "ssto:alpha_offsets"])
def test_energy_identity(variant, flat_earth):
    """dE/dt from dh/dt and dV/dt equals V (T_V − D)/(m g_s), E = h R/(R+h) + V²/(2 g_s)."""
    model = _model(variant)
    table = _atm().table
    h, V, gamma, m, alpha = _states(variant)
    omega = 0.0 if flat_earth else EARTH_ROTATION_RATE
    out = np.empty(7)
    for pi_a, pi_r in THROTTLES:
        for k in range(h.size):
            f = S.rhs_forces_s(h[k], V[k], gamma[k], m[k], alpha[k], pi_a, pi_r, model, table, omega, R, flat_earth,
                               0.0, 0, out)
            dEdh = 1.0 if flat_earth else (R / (R + h[k])) ** 2
            potential = dEdh * out[0]
            kinetic = V[k] * out[1] / G_STANDARD
            expect = V[k] * (f[4] - f[3]) / (m[k] * G_STANDARD)
            scale = abs(potential) + abs(kinetic) + abs(expect)
            assert abs(potential + kinetic - expect) <= 1e-9 * scale, (k, pi_a, pi_r)
    # and E itself is the reference's energy height
    e = energy_height(h, V, radius=R, flat_earth=flat_earth)
    e_s = h + V * V / (2 * G_STANDARD) if flat_earth else h * R / (R + h) + V * V / (2 * G_STANDARD)
    _close(e_s, e)


# --------------------------------------------------------------------------------------
# Angle of attack for a load factor

def _problem(variant, flat_earth, omega):
    from eclimb.pipeline.energy_state import make_problem

    pb = make_problem(_vehicle(variant.split(":")[0]), objective="fuel", flat_earth=flat_earth, omega_gamma=omega,
                      atmosphere=_atm())
    return pb._replace(model=_model(variant))


@pytest.mark.parametrize("flat_earth", EARTHS)
@pytest.mark.parametrize("variant", ["ssto", "f4", "f4_1969", "ssto:alpha_offsets"])
def test_alpha_for_load_factor(variant, flat_earth):
    from eclimb.pipeline.energy_state import solve_alpha

    model = _model(variant)
    table = _atm().table
    pb = _problem(variant, flat_earth, 0.0 if flat_earth else 3e-5)
    h, V, _, m, _ = _states(variant)
    rng = np.random.default_rng(6)
    n = rng.uniform(-2.0, 6.0, h.size)
    n[::17] = 1.0
    for pi_a, pi_r in THROTTLES[:4] + [(1.0, 0.37)]:
        ref = solve_alpha(pb, h, V, m, pi_a, pi_r, load_factor=n)
        found = 0
        for k in range(h.size):
            a, ok = S.alpha_for_load_factor_s(model, table, h[k], V[k], m[k], pi_a, pi_r, n[k], R, flat_earth)
            assert model.alpha_min <= a <= model.alpha_max
            nf = S.forces_s(model, table, h[k], V[k], m[k], a, pi_a, pi_r, R, flat_earth)[9]
            if np.isfinite(ref[k]):
                found += 1
                assert ok, (k, ref[k], a)
                assert abs(a - ref[k]) <= 1e-9, (k, ref[k], a)
            if ok:
                # the load factor flown is the one commanded: α is a root to ALPHA_TOLERANCE
                if abs(nf - n[k]) > 1e-12 * (1.0 + abs(n[k])):
                    tol = 2.0 * S.ALPHA_TOLERANCE
                    lo, hi = (S.forces_s(model, table, h[k], V[k], m[k], a + d, pi_a, pi_r, R, flat_earth)[9] - n[k]
                              for d in (-tol, tol))
                    assert lo * hi <= 0.0, (k, nf, n[k], lo, hi)
            else:
                assert a in (model.alpha_min, model.alpha_max)
                n0 = S.forces_s(model, table, h[k], V[k], m[k], model.alpha_min, pi_a, pi_r, R, flat_earth)[9]
                n1 = S.forces_s(model, table, h[k], V[k], m[k], model.alpha_max, pi_a, pi_r, R, flat_earth)[9]
                # out of reach on the side of the limit returned
                if n0 <= n1:
                    assert (a == model.alpha_max and n[k] > n1) or (a == model.alpha_min and n[k] < n0)
                assert abs(nf - n[k]) <= min(abs(n0 - n[k]), abs(n1 - n[k])) * (1 + 1e-12)
        assert found > h.size // 4  # the comparison is not vacuous


@pytest.mark.parametrize("variant", ["ssto", "f4_1969"])
def test_alpha_for_load_factor_saturates(variant):
    model = _model(variant)
    table = _atm().table
    h, V, _, m, _ = _states(variant)
    for k in range(0, h.size, 5):
        a, ok = S.alpha_for_load_factor_s(model, table, h[k], V[k], m[k], 1.0, 1.0, 1e5, R, False)
        assert (a, ok) == (model.alpha_max, False)
        a, ok = S.alpha_for_load_factor_s(model, table, h[k], V[k], m[k], 1.0, 1.0, -1e5, R, False)
        assert (a, ok) == (model.alpha_min, False)
    # the load factor at a limit is reached there (as a root or, by round-off, saturated)
    for k in range(0, h.size, 11):
        for lim in (model.alpha_min, model.alpha_max):
            n_lim = S.forces_s(model, table, h[k], V[k], m[k], lim, 1.0, 0.0, R, False)[9]
            a, ok = S.alpha_for_load_factor_s(model, table, h[k], V[k], m[k], 1.0, 0.0, n_lim, R, False)
            assert abs(a - lim) <= 1e-9 * (1.0 + abs(n_lim)), (k, lim, a, ok)
