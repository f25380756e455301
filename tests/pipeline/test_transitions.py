"""Transition arcs on the full equations: the departure that crosses Ē at V̄ (METHOD §7)."""

from __future__ import annotations

import numpy as np
import pytest

import eclimb
from eclimb.pipeline.energy_state import make_problem
from eclimb.pipeline.transitions import _side_nodes, find_departure, fly_arcs, node_branch_state


@pytest.fixture(scope="module")
def f4_dive(atmosphere):
    """The F-4's transonic dive at 18 t, from the shipped table: (problem, jump, a factory
    of the branch-1 state for L lanes, mass)."""
    table = eclimb.open_table("f4")
    v = eclimb.load_vehicle("f4")
    pb = make_problem(v, objective="time", flat_earth=True, atmosphere=atmosphere)
    col = table.isel(mass=2, K=0)
    slot = int(np.flatnonzero(np.isfinite(col.jump_E.values))[0])
    jump = {name: float(col[f"jump_{name}"].values[slot]) for name in ("E", "V1", "V2", "gamma1", "gamma2", "h1")}
    names = ("V", "h", "P", "Phi", "fuel_flow", "pi_a", "pi_r", "valid")
    values = {k: np.moveaxis(col[k].values, 0, -1)[None] for k in names}  # (1, n_e, 2)

    def branch(L):
        lanes = {k: np.repeat(v, L, axis=0) for k, v in values.items()}
        nodes = _side_nodes(col.energy.values, lanes, np.full(L, jump["E"]), before=True)
        return node_branch_state(pb, col.energy.values, nodes, np.full(L, float(col.mass)))

    return pb, jump, branch, float(col.mass)


def test_level_flight_at_n_1_keeps_the_path_angle(f4_dive):
    """n = cos γ on a flat Earth: dγ/dt = 0 (a check of the γ equation flown)."""
    pb, _, _, m = f4_dive
    arc = fly_arcs(pb, np.array([9000.0]), np.array([250.0]), np.array([0.0]), np.array([m]), np.array([1.0]),
                   np.array([1.0]), np.array([0.0]), t_max=10.0)
    assert arc.status[0] == 2  # no event asked for: it flies to the time limit
    assert abs(arc.gamma[0]) < 1e-12
    assert arc.t[0] == pytest.approx(10.0)
    assert arc.fuel[0] > 0.0 and arc.m[0] == pytest.approx(m - arc.fuel[0])


def test_departure_crosses_E_bar_at_V_bar(f4_dive):
    pb, jump, branch, _ = f4_dive
    pairs = [(0.3, 1.5), (0.5, 2.0), (0.5, 2.5), (0.7, 2.0)]
    n1 = np.array([p[0] for p in pairs])
    n2 = np.array([p[1] for p in pairs])
    V_bar = eclimb.transition_speed(jump["V1"], jump["V2"], n1, n2, jump["gamma1"], jump["gamma2"])
    L = len(pairs)
    E_d, arc, status, found = find_departure(pb, branch(L), np.full(L, jump["E"]), V_bar, n1)
    ok = status == 0
    # n1 = 0.7 cannot reach V̄ at Ē from any departure (as the issue found for the F-4)
    assert list(ok) == [True, True, True, False]
    assert np.isnan(E_d[3])
    assert np.all(E_d[ok] < jump["E"])
    np.testing.assert_allclose(arc.V, V_bar[found], atol=0.1)
    np.testing.assert_allclose(arc.E, jump["E"], rtol=1e-5)  # the partial last step lands within cm
    assert np.all(arc.gamma < 0.0)  # diving at the crossing
    assert np.all(arc.h < jump["h1"])
    # a later departure for the gentler first arc
    assert E_d[0] > E_d[1]
    for (a, b), e, v, t, g in zip([pairs[i] for i in found], E_d[found], arc.V, arc.t, np.degrees(arc.gamma)):
        print(f"\nn1 {a}, n2 {b}: depart at E {e:.0f} m, cross E bar {jump['E']:.0f} m at {v:.2f} m/s "
              f"after {t:.1f} s, gamma {g:.1f} deg")


@pytest.fixture(scope="module")
def f4_table():
    from eclimb.pipeline.build import build_table

    return build_table("f4", mass="15000,19030.468,25000", local_scheduler="synchronous",
                       progress=False)


def test_table_transitions_of_the_f4_dive(f4_table):
    t = f4_table
    assert t.transition_status.dims == ("jump", "n1", "n2", "mass", "K")
    st = t.transition_status.values[0, :, :, :, 0]  # the one jump, every pair and mass
    ok = st == 0
    assert ok[0].all(), "n1 = 0.3 flies at every mass"
    assert ok[1, :, 1:].all(), "n1 = 0.5 flies from the default mass up"  # at 15 t it finds no departure
    E_bar = t.jump_E.values[0, :, 0]
    depart = t.depart_E.values[0, :, :, :, 0]
    assert np.all(depart[ok] < np.broadcast_to(E_bar, depart.shape)[ok])
    assert np.all(t.transition_time.values[0, :, :, :, 0][ok] > 0)
    # flown load factors inside the vehicle's limits, and the dive grid itself
    n1 = t.transition_n1.values[0, :, :, :, 0]
    n2 = t.transition_n2.values[0, :, :, :, 0]
    assert np.all((n1 < 1) & (n2 > 1))
    v = eclimb.load_vehicle("f4")
    assert np.all((n1 >= v.model.load_factor_min) & (n2 <= v.model.load_factor_max))
    # what failed says why, with no numbers
    assert np.all(np.isnan(depart[~ok]))
    assert set(np.unique(st[~ok])) <= {1, 2, 3, 4}
    # the rejoin sits above the joined branch (METHOD §7: the pull-up levels out above it)
    assert np.all(t.rejoin_dh.values[0, :, :, :, 0][ok] > 0)
    # the paper's finding for its vehicle, held for the F-4: n2 = 2.0 costs less than 2.5 (n1 = 0.5)
    ex = t.excess_time.sel(n1=0.5, K=0.0).values[0]  # (n2, mass)
    both = np.isfinite(ex[1]) & np.isfinite(ex[2])
    assert both.sum() >= 2 and np.all(ex[1][both] < ex[2][both]), ex
    best = t.best_n1.values[0, :, 0], t.best_n2.values[0, :, 0]
    print("\nF-4 dive, excess time [s] over the instantaneous jump (n1 rows 0.3/0.5/0.7, n2 columns 1.5/2.0/2.5):")
    for j, m in enumerate(t.mass.values):
        print(f"  {m:.0f} kg: {np.round(t.excess_time.values[0, :, :, j, 0], 2).tolist()}, best ({best[0][j]}, {best[1][j]})")
