"""The angle of attack for a commanded load factor (runtime/alpha.py), as the flight solves it.

At random states of the shipped vehicles (and variants that exercise the other engine
branches): the α returned is within the limits and is a root of ``n(α) = n`` to
:data:`~eclimb.runtime.alpha.ALPHA_TOLERANCE` where one exists, the same root as the table
build's solver finds; where ``n`` is out of reach, the limit on the side of ``n`` is
returned, flagged as not achieved.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

import eclimb
from eclimb.runtime.alpha import ALPHA_TOLERANCE, alpha_for_load_factor_s
from eclimb.runtime.constants import EARTH_RADIUS
from eclimb.runtime.eom import forces_s

R = EARTH_RADIUS
N_STATES = 150
THROTTLES = [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.0, 0.0), (1.0, 0.37)]
EARTHS = [pytest.param(False, id="spherical"), pytest.param(True, id="flat")]
VARIANTS = ["ssto", "f4", "f4_1969", "ssto:alpha_offsets"]


@functools.lru_cache(maxsize=None)
def _atm():
    return eclimb.Atmosphere.us76()


@functools.lru_cache(maxsize=None)
def _vehicle(name):
    return eclimb.load_vehicle(name)


def _model(variant):
    """A shipped vehicle, or one with capture-area α dependence and thrust offsets."""
    model = _vehicle(variant.split(":")[0]).model
    if variant == "ssto:alpha_offsets":
        model = model._replace(ab_alpha_coefficient=0.8, ab_offset=0.05, rk_offset=-0.03, thrust_vector_factor=0.97)
    return model


@functools.lru_cache(maxsize=None)
def _states(variant):
    """(h, V, m) at random altitudes, Mach numbers and masses of the vehicle's range."""
    vehicle = _vehicle(variant.split(":")[0])
    rng = np.random.default_rng(20240611)
    h = rng.uniform(-500.0, 60_000.0 if variant.startswith("ssto") else 25_000.0, N_STATES)
    mach_top = min(last for _, axis, _, last, _ in vehicle.table_ranges() if axis == "mach")
    mach = rng.uniform(0.1, mach_top, N_STATES)
    m = rng.uniform(*vehicle.mass_range, N_STATES)
    V = mach * _atm()(h).speed_of_sound
    return h, V, m


def _n(model, table, h, V, m, a, pi_a, pi_r, flat):
    return forces_s(model, table, h, V, m, a, pi_a, pi_r, R, flat)[9]


@pytest.mark.parametrize("flat_earth", EARTHS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_alpha_for_load_factor(variant, flat_earth):
    from eclimb.pipeline.energy_state import make_problem, solve_alpha

    model = _model(variant)
    table = _atm().table
    pb = make_problem(_vehicle(variant.split(":")[0]), flat_earth=flat_earth, atmosphere=_atm())._replace(model=model)
    h, V, m = _states(variant)
    rng = np.random.default_rng(6)
    n = rng.uniform(-2.0, 6.0, h.size)
    n[::17] = 1.0
    for pi_a, pi_r in THROTTLES:
        ref = solve_alpha(pb, h, V, m, pi_a, pi_r, load_factor=n)
        found = 0
        for k in range(h.size):
            a, ok = alpha_for_load_factor_s(model, table, h[k], V[k], m[k], pi_a, pi_r, n[k], R, flat_earth)
            assert model.alpha_min <= a <= model.alpha_max
            nf = _n(model, table, h[k], V[k], m[k], a, pi_a, pi_r, flat_earth)
            if np.isfinite(ref[k]):  # the table build's solver finds the same (lowest) root
                found += 1
                assert ok, (k, ref[k], a)
                assert abs(a - ref[k]) <= 1e-9, (k, ref[k], a)
            if ok:
                # the load factor flown is the one commanded: α is a root to ALPHA_TOLERANCE
                if abs(nf - n[k]) > 1e-12 * (1.0 + abs(n[k])):
                    tol = 2.0 * ALPHA_TOLERANCE
                    lo, hi = (_n(model, table, h[k], V[k], m[k], a + d, pi_a, pi_r, flat_earth) - n[k]
                              for d in (-tol, tol))
                    assert lo * hi <= 0.0, (k, nf, n[k], lo, hi)
            else:
                assert a in (model.alpha_min, model.alpha_max)
                n0 = _n(model, table, h[k], V[k], m[k], model.alpha_min, pi_a, pi_r, flat_earth)
                n1 = _n(model, table, h[k], V[k], m[k], model.alpha_max, pi_a, pi_r, flat_earth)
                # out of reach on the side of the limit returned
                if n0 <= n1:
                    assert (a == model.alpha_max and n[k] > n1) or (a == model.alpha_min and n[k] < n0)
                assert abs(nf - n[k]) <= min(abs(n0 - n[k]), abs(n1 - n[k])) * (1 + 1e-12)
        assert found > h.size // 4  # the comparison is not vacuous


@pytest.mark.parametrize("variant", ["ssto", "f4_1969"])
def test_alpha_for_load_factor_saturates(variant):
    model = _model(variant)
    table = _atm().table
    h, V, m = _states(variant)
    for k in range(0, h.size, 5):
        a, ok = alpha_for_load_factor_s(model, table, h[k], V[k], m[k], 1.0, 1.0, 1e5, R, False)
        assert (a, ok) == (model.alpha_max, False)
        a, ok = alpha_for_load_factor_s(model, table, h[k], V[k], m[k], 1.0, 1.0, -1e5, R, False)
        assert (a, ok) == (model.alpha_min, False)
    # the load factor at a limit is reached there (as a root or, by round-off, saturated)
    for k in range(0, h.size, 11):
        for lim in (model.alpha_min, model.alpha_max):
            n_lim = _n(model, table, h[k], V[k], m[k], lim, 1.0, 0.0, False)
            a, ok = alpha_for_load_factor_s(model, table, h[k], V[k], m[k], 1.0, 0.0, n_lim, R, False)
            assert abs(a - lim) <= 1e-9 * (1.0 + abs(n_lim)), (k, lim, a, ok)
