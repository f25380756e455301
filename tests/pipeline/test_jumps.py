"""Jumps of the energy-state path: both shipped vehicles dive through the transonic region."""

from __future__ import annotations

import numpy as np
import pytest

import eclimb
from eclimb.pipeline.energy_state import DEFAULT_SETTINGS, make_problem
from eclimb.pipeline.jumps import find_jump_cells, refine_jumps
from eclimb.runtime.constants import EARTH_ROTATION_RATE

CASES = {
    # vehicle, objective, flat Earth, Ω_γ, energy grid around the transonic region
    "f4": ("time", True, 0.0, np.linspace(8000.0, 20000.0, 25)),
    "ssto": ("fuel", False, EARTH_ROTATION_RATE, np.linspace(8000.0, 20000.0, 25)),
}


def _jumps(name, atmosphere):
    objective, flat, om, energy = CASES[name]
    v = eclimb.load_vehicle(name)
    m = v.default_mass
    es = eclimb.energy_state(v, energy, m, objective=objective, flat_earth=flat, omega_gamma=om,
                             atmosphere=atmosphere)
    h = es.h.values.T[:, :, None]
    valid = es.valid.values.T[:, :, None]
    col, cell = find_jump_cells(h, valid)
    pb = make_problem(v, objective=objective, flat_earth=flat, omega_gamma=om, atmosphere=atmosphere)
    jumps = refine_jumps(pb, energy, col, cell, np.array([m]), np.array([0.0]), es.V.values.T[:, :, None],
                         DEFAULT_SETTINGS)
    return v, jumps


@pytest.fixture(scope="module")
def transonic_jumps(atmosphere):
    """The transonic jump of each vehicle at its default mass, found once for the module."""
    return {name: _jumps(name, atmosphere) for name in CASES}


@pytest.mark.parametrize("name", sorted(CASES))
def test_transonic_dive_exists_and_its_maxima_are_equal(name, atmosphere, transonic_jumps):
    objective, flat, om, energy = CASES[name]
    v, j = transonic_jumps[name]
    assert j.E.size == 1, f"{name}: expected exactly one jump in the transonic region, got {j.E.size}"
    Ebar = float(j.E[0])
    assert int(j.kind[0]) == 1  # dive
    assert j.h1[0] > j.h2[0] + 2000.0
    # transonic: from below Mach 1 to above it
    atm = atmosphere(np.array([j.h1[0], j.h2[0]]))
    mach = np.array([j.V1[0], j.V2[0]]) / atm.speed_of_sound
    assert mach[0] < 1.0 < mach[1]
    # the two maxima are equal at E bar
    assert abs(j.J1[0] - j.J2[0]) <= 1e-5 * abs(j.J1[0])
    # and E bar is where the best branch switches, to 1e-6 relative
    es = eclimb.energy_state(v, np.array([Ebar * (1 - 1e-6), Ebar * (1 + 1e-6)]), v.default_mass,
                             objective=objective, flat_earth=flat, omega_gamma=om, atmosphere=atmosphere)
    V_best = es.V.sel(branch=0).values
    assert V_best[0] == pytest.approx(j.V1[0], rel=2e-3)
    assert V_best[1] == pytest.approx(j.V2[0], rel=2e-3)
    # the branch path angles are those of a climb on both sides
    assert 0.0 < j.gamma1[0] < np.radians(60.0) and 0.0 < j.gamma2[0] < np.radians(60.0)
    print(f"{name}: E bar = {Ebar:.1f} m, {j.h1[0]:.0f} m at M {mach[0]:.3f} -> {j.h2[0]:.0f} m at M {mach[1]:.3f}, "
          f"gamma {np.degrees(j.gamma1[0]):.2f} / {np.degrees(j.gamma2[0]):.2f} deg")


def test_ssto_dive_matches_the_vehicle_data_check(transonic_jumps):
    """The vehicle README's energy-state check at 190 t: Ē ≈ 12.4 km, from 8.1 km at
    M 0.94 to 4.5 km at M 1.22 (our own implementation of the same model)."""
    _, j = transonic_jumps["ssto"]
    assert j.E[0] == pytest.approx(12.4e3, abs=0.3e3)
    assert j.h1[0] == pytest.approx(8.1e3, abs=0.3e3)
    assert j.h2[0] == pytest.approx(4.5e3, abs=0.3e3)


def test_swap_detection_on_a_synthetic_column():
    """Branch 0 continues smoothly except where it swaps with branch 1 (the old best
    continues as the new second), and where the old second becomes the best."""
    h0 = np.array([1000.0, 2000.0, 3000.0, 500.0, 700.0, 900.0, 7900.0])
    h1 = np.array([np.nan, 6000.0, 5500.0, 3100.0, 8000.0, 8000.0, np.nan])
    h = np.stack([h0, h1], axis=1)[:, :, None]
    valid = np.isfinite(h)
    col, cell = find_jump_cells(h, valid)
    assert list(cell) == [2, 5] and list(col) == [0, 0]


def test_no_jump_cells_in_a_smooth_column():
    h0 = np.linspace(0.0, 10000.0, 20)
    h = np.stack([h0, np.full(20, np.nan)], axis=1)[:, :, None]
    col, cell = find_jump_cells(h, np.isfinite(h))
    assert col.size == 0 and cell.size == 0


def test_jump_slots_follow_each_jump_across_columns():
    """A jump present only at some masses gets its own slot instead of shifting the others."""
    from eclimb.pipeline.jumps import align_jump_slots

    f = {  # (E, h1, h2, kind) per (mass, K) column, sorted by E
        (0, 0): (np.array([12.3e3, 15.0e3, 24.2e3]), np.array([8.1e3, 5.7e3, 7.2e3]),
                 np.array([4.4e3, 3.9e3, 8.7e3]), np.array([1, 1, 2])),
        (1, 0): (np.array([12.9e3]), np.array([8.7e3]), np.array([5.1e3]), np.array([1])),
        (0, 1): (np.array([12.4e3, 1.37e6]), np.array([8.1e3, 45e3]), np.array([4.5e3, 58e3]), np.array([1, 2])),
    }
    slots, n = align_jump_slots([(0, 0), (1, 0), (0, 1)], f)
    assert n == 4
    assert slots[(0, 0)] == [0, 1, 2]
    assert slots[(1, 0)] == [0]  # the main dive keeps slot 0
    assert slots[(0, 1)] == [0, 3]  # the climb near orbit energy is a slot of its own, last by energy


def _slope_at_jump(name, jumps, atmosphere, side, V_shift=0.0):
    """dh*/dE on one side of the transonic jump (the branch's own side), by the build's
    _branch_slope, with the tracked maximum's speed shifted by V_shift."""
    from eclimb.pipeline.jumps import _branch_slope, _track

    objective, flat, om, _ = CASES[name]
    v, j = jumps[name]
    pb = make_problem(v, objective=objective, flat_earth=flat, omega_gamma=om, atmosphere=atmosphere)
    E = j.E[:1]
    V0 = (j.V1 if side < 0 else j.V2)[:1]
    m, K, half = np.array([v.default_mass]), np.zeros(1), np.array([20.0])
    mx = _track(pb, E, m, K, V0, half, DEFAULT_SETTINGS)
    mx = mx._replace(V=mx.V + V_shift)
    return float(_branch_slope(pb, E, m, K, mx, side, V0, np.zeros(1), half, DEFAULT_SETTINGS)[0])


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("side", [-1, 1])
def test_branch_slope_is_the_smooth_atmospheres(name, side, transonic_jumps, atmosphere):
    """γ at a jump comes from dh*/dE of the branch. The tabulated atmosphere (linear in
    log ρ every 25 m) puts a kink in P/Φ at every node; the slope must be the one of the
    physical, smooth atmosphere: a 2 m tabulation, 12 times finer, agrees to 1 %."""
    coarse = _slope_at_jump(name, transonic_jumps, atmosphere, side)
    fine = _slope_at_jump(name, transonic_jumps, eclimb.Atmosphere.us76(step=2.0), side)
    assert coarse == pytest.approx(fine, rel=1e-2), (coarse, fine)


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("side", [-1, 1])
def test_branch_slope_is_well_conditioned(name, side, transonic_jumps, atmosphere):
    """Golden section leaves V* uncertain at about √ε of the speed (1e-5 m/s on these
    branches), and CPUs whose vector maths differ in the last bit land anywhere inside
    that: the slope, and so γ1, γ2, must not notice (1e-7 relative for a 1e-5 m/s shift;
    the old finite difference of two maxima 6 m of energy apart moved 1e-4 for less)."""
    base = _slope_at_jump(name, transonic_jumps, atmosphere, side)
    for shift in (-1e-5, 1e-5):
        assert _slope_at_jump(name, transonic_jumps, atmosphere, side, V_shift=shift) == pytest.approx(base, rel=1e-7)


def _counted(f):
    """``f(E, lane)`` that also counts the points it is asked for, per lane."""
    calls = []

    def g(E, lane):
        calls.append(np.bincount(lane, minlength=3))
        return f(E, lane)

    return g, calls


def test_bracketed_root_converges_superlinearly_to_the_bracket_width():
    """Three smooth lanes (roots near either end and in the middle): each bracket closes
    to ``rtol |b|`` around its root in a handful of points, where bisection from a
    126 m cell at 1e4 m needs 16."""
    from eclimb.pipeline.jumps import _bracketed_root

    root = np.array([10000.3, 10063.0, 10125.9])
    f, calls = _counted(lambda E, lane: np.tanh((root[lane] - E) / 40.0) + 0.01 * (root[lane] - E))
    a, b = _bracketed_root(f, np.full(3, 10000.0), np.full(3, 10126.0), 2e-7)
    assert np.all(b - a <= 2e-7 * b) and np.all((a <= root) & (root <= b))
    assert np.sum(calls, axis=0).max() <= 8


def test_bracketed_root_treats_a_missing_maximum_as_bisection_did():
    """Above 10 050 m the first maximum does not exist (its J is −inf: the gap is −inf,
    or NaN where both are missing): those points are upper ends, and the bracket
    closes on where it ends, as with plain bisection."""
    from eclimb.pipeline.jumps import _bracketed_root

    def gap(E, lane):
        g = np.where(E > 10050.0, -np.inf, 1.0 + 1e-3 * (10100.0 - E))
        return np.where((lane == 1) & (E > 10050.0), np.nan, g)

    a, b = _bracketed_root(gap, np.full(3, 10000.0), np.full(3, 10126.0), 2e-7)
    assert np.all(b - a <= 2e-7 * b)
    assert np.all((a <= 10050.0) & (10050.0 <= b))
