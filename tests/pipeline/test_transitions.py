"""Transitions on the full equations: the departure that crosses Ē at V̄, and the flight on from it that the
table stores (docs/method.md: Jumps, Transitions)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import eclimb
from eclimb.pipeline.energy_state import make_problem
from eclimb.pipeline.transitions import _before_nodes, find_departure, fly_arcs, node_branch_state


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
    names = ("V", "h", "P", "pi_a", "pi_r", "valid")
    values = {k: np.moveaxis(col[k].values, 0, -1)[None] for k in names}  # (1, n_e, 2)

    def branch(L):
        lanes = {k: np.repeat(v, L, axis=0) for k, v in values.items()}
        nodes = _before_nodes(col.energy.values, lanes, np.full(L, jump["E"]))
        return node_branch_state(pb, col.energy.values, nodes, np.full(L, float(col.mass)))

    return pb, jump, branch, float(col.mass)


def test_level_flight_at_n_1_keeps_the_path_angle(f4_dive):
    """n = cos γ on a flat Earth: dγ/dt = 0 (a check of the γ equation flown). As in a
    flight, α is solved for n at each step's start and held over the step: γ drifts only
    by what the held α gains as the aircraft accelerates over a step, to first order in
    the step."""
    pb, _, _, m = f4_dive
    gamma = {}
    for dt in (1.0, 0.1):
        arc = fly_arcs(pb, np.array([9000.0]), np.array([250.0]), np.array([0.0]), np.array([m]), np.array([1.0]),
                       np.array([1.0]), np.array([0.0]), t_max=10.0, dt=dt)
        assert arc.status[0] == 2  # no event asked for: it flies to the time limit
        assert arc.t[0] == pytest.approx(10.0)
        assert 0.0 < m - arc.m[0] < 0.01 * m  # fuel burned
        gamma[dt] = arc.gamma[0]
    assert 0.0 < gamma[1.0] < np.radians(0.5)  # climbing a little: the lift grows with the speed
    assert gamma[0.1] == pytest.approx(0.1 * gamma[1.0], rel=0.05)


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
    # the flight hands over to the tracking law near the joined branch (docs/method.md: the rejoin)
    assert np.all(np.abs(t.rejoin_dh.values[0, :, :, :, 0][ok]) < 300.0)
    assert np.all(t.rejoin_E.values[0, :, :, :, 0][ok] > np.broadcast_to(E_bar, depart.shape)[ok])
    # the paper's finding for its vehicle, held for the F-4: n2 = 2.0 costs less than 2.5 (n1 = 0.5)
    ex = t.excess_time.sel(n1=0.5, K=0.0).values[0]  # (n2, mass)
    both = np.isfinite(ex[1]) & np.isfinite(ex[2])
    assert both.sum() >= 2 and np.all(ex[1][both] < ex[2][both]), ex
    best = t.best_n1.values[0, :, 0], t.best_n2.values[0, :, 0]
    print("\nF-4 dive, excess time [s] over the instantaneous jump (n1 rows 0.3/0.5/0.7, n2 columns 1.5/2.0/2.5):")
    for j, m in enumerate(t.mass.values):
        print(f"  {m:.0f} kg: {np.round(t.excess_time.values[0, :, :, j, 0], 2).tolist()}, best ({best[0][j]}, {best[1][j]})")


PSF = 47.880258  # [Pa]


@pytest.fixture(scope="module")
def ssto_q1000_dive(tmp_path_factory, atmosphere):
    """The ssto with q_max lowered from 2000 to 1000 psf, so that its transonic dive lands
    on the q_max boundary (as the paper's 2000 psf limit catches its own dive, Fig. 10;
    the ssto's own dive lands at about 61 kPa, inside its 95.8 kPa limit). One column,
    190 t, K = 0, around the dive; with the shipped table's column beside it."""
    import re

    from eclimb.pipeline.build import build_table

    ssto = eclimb.load_vehicle("ssto")
    text = Path(ssto.source).read_text()
    text, count = re.subn(r"^q_max = \{ value = [0-9.]+", f"q_max = {{ value = {1000 * PSF}", text, flags=re.M)
    assert count == 1
    path = tmp_path_factory.mktemp("vehicle") / "ssto_q1000.toml"
    path.write_text(text)
    variant = eclimb.load_vehicle(path)
    # two masses: a table with one mass node cannot be flown, nor its transitions (not_flown)
    table = build_table(variant, energy="9000:20000:45", mass="180000,190000", K="0", local_scheduler="synchronous",
                        progress=False)
    shipped = eclimb.open_table("ssto").sel(mass=190000.0, K=0.0)
    return variant, table.isel(mass=1, K=0), shipped


def test_a_dive_onto_q_max_uses_the_constraint_speed(ssto_q1000_dive, atmosphere):
    """docs/method.md: Jumps, Transitions / paper Fig. 10: V2 is the speed where Ē meets the constraint; a lower V2
    lowers V̄ and raises the transition path; the flown transition stays inside q_max and
    levels out above the constraint, the offset left to the tracking law."""
    from eclimb.pipeline.energy_state import CONSTRAINTS

    v, t, shipped = ssto_q1000_dive
    slot = 0
    assert int(t.jump_kind[slot]) == 1
    assert CONSTRAINTS[int(t.jump_constraint1[slot])] == "none"
    assert CONSTRAINTS[int(t.jump_constraint2[slot])] == "q_max"
    # V2 is the q_max speed at (Ē, h2)
    rho = atmosphere(float(t.jump_h2[slot])).density
    q2 = 0.5 * rho * float(t.jump_V2[slot]) ** 2
    assert q2 == pytest.approx(1000 * PSF, rel=1e-3)
    # against the unconstrained dive of the shipped table at the same mass
    s0 = int(np.nanargmin(np.where(shipped.jump_kind.values == 1, shipped.jump_E.values, np.nan)))
    assert float(t.jump_V2[slot]) < float(shipped.jump_V2[s0]) - 10.0
    st = t.transition_status.values[slot]
    ok = (st == 0) & (shipped.transition_status.values[s0] == 0)
    assert ok.sum() >= 2
    assert np.all(t.V_bar.values[slot][ok] < shipped.V_bar.values[s0][ok])
    assert np.all(t.h_bar.values[slot][ok] > shipped.h_bar.values[s0][ok])
    # inside the limit all the way, and above the constraint at rejoin
    fly = st == 0
    assert np.all(t.transition_q_peak.values[slot][fly] <= 1000 * PSF)
    assert np.all(t.rejoin_dh.values[slot][fly] > 0.0)
    print(f"\nssto, q_max 1000 psf, 190 t: E bar {float(t.jump_E[slot]):.0f} m, V2 {float(t.jump_V2[slot]):.1f} m/s "
          f"on q_max (unconstrained {float(shipped.jump_V2[s0]):.1f} m/s)")
    for a, n1 in enumerate(t.n1.values):
        for b, n2 in enumerate(t.n2.values):
            if fly[a, b]:
                print(f"  ({n1:.1f}, {n2:.1f}): V bar {float(t.V_bar[slot, a, b]):.1f} m/s "
                      f"(unconstrained {float(shipped.V_bar[s0, a, b]):.1f}), h bar {float(t.h_bar[slot, a, b]):.0f} m, "
                      f"peak q {float(t.transition_q_peak[slot, a, b]) / 1e3:.1f} kPa, rejoin "
                      f"{float(t.rejoin_dh[slot, a, b]):.0f} m above the constraint")


def test_no_departure_below_the_grid(ssto_q1000_dive):
    """The fixture's grid starts at 9 km, and the n1 = 0.7 arcs would depart lower: below
    the first node the branch state is clamped to that node's, off the path, so those are
    no_departure (as on the shipped table's grid from 1 km), not transitions from nowhere."""
    from eclimb.runtime.schema import TRANSITION_STATUS

    v, t, shipped = ssto_q1000_dive
    st = t.transition_status.values[0]
    i7 = int(np.flatnonzero(np.isclose(t.n1.values, 0.7))[0])
    assert all(TRANSITION_STATUS[s] == "no_departure" for s in st[i7])
    assert all(TRANSITION_STATUS[s] == "no_departure" for s in shipped.transition_status.values[0][i7])
    ok = st == 0
    assert ok.any() and np.all(t.depart_E.values[0][ok] > float(t.energy[0]))


def test_a_path_steeper_than_vertical_is_a_status():
    """The ssto's minimum-time climb (both engines, T/W about 1.7 at 190 t): before its
    transonic dive the energy-state path rises at constant Mach faster than the vehicle
    could fly vertically (sin γ = (dh/dE) P / V > 1). γ1 is NaN, not clipped to 90°, and
    the transition says why it was not flown."""
    from eclimb.pipeline.build import build_table
    from eclimb.runtime.schema import TRANSITION_STATUS

    t = build_table("ssto", objective="time", energy="6500:8500:9", mass="190000", K="0",
                    local_scheduler="synchronous", progress=False).isel(mass=0, K=0)
    assert np.isfinite(t.jump_E.values[0])
    assert np.isnan(t.jump_gamma1.values[0])
    assert np.all(t.transition_status.values[0] == TRANSITION_STATUS.index("steep_path"))
    assert np.all(np.isnan(t.depart_E.values[0]))


def test_a_climb_transition_flies_n1_above_one_then_n2_below():
    """The n1 > 1 > n2 path, on a climb of the shipped ssto table (slot 10 at 168.9 t,
    K = 100: 6.66 -> 8.53 km near Mach 1.7): the pull-up departs below Ē, crosses Ē
    climbing, and the push-over hands over above Ē, inside q_max."""
    table = eclimb.open_table("ssto")
    v = eclimb.load_vehicle("ssto")
    c = table.isel(jump=10, mass=5, K=10)
    assert int(c.jump_kind) == 2
    slot_E = float(c.jump_E)
    ok = c.transition_status.values == 0
    assert ok.sum() >= 3
    assert np.all(c.transition_n1.values[ok] > 1.0) and np.all(c.transition_n2.values[ok] < 1.0)
    assert np.all(c.depart_E.values[ok] < slot_E)
    assert np.all(c.gamma_bar.values[ok] > 0.0)  # climbing through Ē
    assert np.all(c.rejoin_E.values[ok] > slot_E)
    assert np.all(c.transition_q_peak.values[ok] <= v.model.q_max)
    assert np.all(c.transition_n_high.values[ok] > 1.0) and np.all(c.transition_n_low.values[ok] < 1.0)
    print(f"\nssto climb at E bar {slot_E:.0f} m: excess fuel [kg] {np.round(c.excess_fuel.values, 1).tolist()}; "
          f"peak q {np.nanmax(c.transition_q_peak.values) / 1e3:.0f} kPa")


def test_a_table_no_flight_can_fly_keeps_its_departures_as_not_flown():
    """One mass node: no flight can fly the table (a flight burns fuel), so the build
    cannot fly its transitions on from their departures. The departures stay, with the
    status not_flown and no flown numbers; the table names no best pair."""
    from eclimb.pipeline.build import build_table
    from eclimb.runtime.schema import FLOWN_VARIABLES, TRANSITION_STATUS

    t = build_table("ssto", energy="9000:16000:29", mass="190000", K="0", local_scheduler="synchronous",
                    progress=False).isel(mass=0, K=0)
    st = t.transition_status.values[0]
    found = st == TRANSITION_STATUS.index("not_flown")
    assert found.sum() >= 4
    assert set(TRANSITION_STATUS[s] for s in np.unique(st)) == {"not_flown", "no_departure"}
    assert np.all(np.isfinite(t.depart_E.values[0][found])) and np.all(np.isnan(t.depart_E.values[0][~found]))
    for name in FLOWN_VARIABLES:
        assert np.all(np.isnan(t[name].values)), name
    assert np.isnan(t.best_n1.values).all() and np.isnan(t.pair_cost.values).all()
