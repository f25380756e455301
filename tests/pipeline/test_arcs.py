"""transition_arcs: a table's transitions flown again, step by step, end where the table says;
and a flight flies what the table stores."""

import math

import numpy as np
import pytest

import eclimb
from eclimb.pipeline.arcs import transition_arcs


@pytest.mark.parametrize("name, j, K", [("ssto", 6, 0.0), ("ssto", 4, 40.0), ("f4", 3, 0.0)])
def test_the_arcs_end_on_the_table(name, j, K):
    """The build flies each pair on from its departure with the runtime's flight
    (pipeline.choice.fly_window) and stores where it hands over; transition_arcs flies
    the same window again, so the end points and costs are the table's exactly. The
    departure and Ē are those at the flight's own mass, which has fallen from the node's
    while tracking to the departure: within 3 % of the stretch below Ē."""
    table = eclimb.open_table(name)
    mass = float(table.mass[j])
    arcs = transition_arcs(table, mass, K)
    c = table.isel(mass=j).sel(K=K)
    slot = int(np.nanargmin(c.jump_E.values))
    E_bar = float(c.jump_E[slot])
    assert arcs.attrs["E_bar"] == E_bar
    assert arcs.sizes["pair"] == int((c.transition_status[slot] == 0).sum()) >= 1
    print()
    for p in range(arcs.sizes["pair"]):
        r = arcs.isel(pair=p)
        arc = r.arc.values
        end = np.flatnonzero(arc > 0)[-1]
        assert np.all(arc[:end + 1] > 0) and np.all(np.diff(arc[:end + 1]) >= 0)  # n1 through Ē, then the rejoin
        assert (arc == 2).sum() >= 2
        span = E_bar - float(r.depart_E)
        assert abs(float(r.E[0]) - float(r.depart_E)) < 0.03 * span
        bar = int(np.flatnonzero(r.h.values == float(r.h_bar))[0])  # the table's h_bar is the flight's at its Ē
        assert abs(float(r.E[bar]) - E_bar) < 0.03 * span
        assert float(r.E[end]) == float(r.rejoin_E) > E_bar
        assert float(r.t[end]) == float(r.transition_time)
        assert float(r.m[0] - r.m[end]) == pytest.approx(float(r.transition_fuel), rel=1e-12)
        assert np.all(np.diff(r.t.values[:end + 1]) > 0)
        n1, n2 = float(r.n1), float(r.n2)
        np.testing.assert_allclose(r.n.values[:bar], n1, atol=1e-6)  # n1 held from the departure to Ē
        print(f"{name} {mass:.0f} kg K {K:g} ({n1}, {n2}): V at E bar {float(r.V[bar]):.1f} m/s against V bar "
              f"{float(r.V_bar):.1f}; hands over at E {float(r.rejoin_E):.0f} m after {float(r.transition_time):.1f} s")


def test_chosen_pairs_and_bad_requests():
    table = eclimb.open_table("ssto")
    arcs = transition_arcs(table, 190_000.0, 0.0, pairs=[(0.5, 2.0), (0.5, 2.5)])
    assert list(arcs.n2.values) == [2.0, 2.5]
    with pytest.raises(ValueError, match=r"mass=1000.0: expected one of the table's nodes 63502.9, "):
        transition_arcs(table, 1000.0, 0.0)
    with pytest.raises(ValueError, match=r"K=5.0: expected one of the table's nodes 0, 10"):
        transition_arcs(table, 190_000.0, 5.0)
    with pytest.raises(ValueError, match=r"jump=3: expected 0..0 \(the column at 190000 kg, K 0 has 1 jump"):
        transition_arcs(table, 190_000.0, 0.0, jump=3)
    with pytest.raises(ValueError, match=r"pairs: \(0.7, 1.5\): the table does not fly it at this jump \(no_departure\)"):
        transition_arcs(table, 190_000.0, 0.0, pairs=[(0.7, 1.5)])
    with pytest.raises(ValueError, match=r"pairs: \(0.4, 1.5\): expected n1 in"):
        transition_arcs(table, 190_000.0, 0.0, pairs=[(0.4, 1.5)])
    with pytest.raises(eclimb.TableError, match=r"vehicle_sha256=.*the sha256 of vehicle 'f4'.*built for another vehicle"):
        transition_arcs(table, 190_000.0, 0.0, vehicle="f4")


@pytest.mark.parametrize("name, j, K, pair", [("f4", 3, 0.0, (0.5, 2.0)), ("ssto", 6, 0.0, (0.5, 2.0))])
def test_a_flight_flies_the_stored_transition(name, j, K, pair):
    """What a table says a transition costs is what eclimb.fly flies: a mission from the
    start of the jump's window (on the path at choice_E0) to its end (choice_E1), with the
    pair and the searches off, flies the stored transition step for step, to rounding
    (the mission's start passes through degrees and the Mission's fields)."""
    from eclimb.pipeline.choice import fly_window, pair_guide, window_params
    from eclimb.runtime.atmosphere import Atmosphere
    from eclimb.runtime.guide import resolve_guide

    table = eclimb.open_table(name)
    k = int(np.flatnonzero(table.K.values == K)[0])
    c = table.isel(mass=j, K=k)
    slot = int(np.nanargmin(c.jump_E.values))
    a = int(np.flatnonzero(table.n1.values == pair[0])[0])
    b = int(np.flatnonzero(table.n2.values == pair[1])[0])
    arcs = transition_arcs(table, float(table.mass[j]), K, pairs=[pair]).isel(pair=0)
    vehicle = eclimb.load_vehicle(name)
    guide = pair_guide(resolve_guide(table, K, None, "track"), table, k, slot, a, b)
    window, _ = fly_window(guide, vehicle, Atmosphere.us76(), window_params(table, K), float(c.choice_E0[slot]),
                           float(c.choice_E1[slot]), float(table.mass[j]))
    h, V, gamma, m = window[0, 1:5]
    flat = table.attrs["earth_model"] == "flat"
    start = {"altitude_m": h, "speed_m_s": V, "flight_path_angle_deg": math.degrees(gamma), "mass_kg": m}
    if not flat:
        start |= {"latitude_deg": float(table.attrs["latitude_deg"]), "azimuth_deg": float(table.attrs["azimuth_deg"])}
    mission = {"vehicle": name, "flat_earth": flat, "K_kg_m3": K, "start": start,
               "end": {"energy_m": float(c.choice_E1[slot])}}
    flight = eclimb.fly(table, mission, *pair, transitions="table", settings={"dt": 1.0, "search": False})
    assert flight.attrs["status"] == "ok"
    phase = flight.phase.values
    dep = int(np.flatnonzero(phase == 1)[0])
    n = arcs.sizes["step"] - int((arcs.arc.values < 0).sum())
    for x in ("h", "V", "m", "E"):
        np.testing.assert_allclose(flight[x].values[dep:dep + n], arcs[x].values[:n], rtol=1e-9, err_msg=x)
    np.testing.assert_allclose(flight.gamma.values[dep:dep + n], arcs.gamma.values[:n], rtol=0, atol=1e-9)
    t = flight.t.values - flight.t.values[dep]
    np.testing.assert_allclose(t[dep:dep + n], arcs.t.values[:n], rtol=0, atol=1e-9)
    assert phase[dep + n - 1] == 0 and np.all(phase[dep:dep + n - 1] > 0)  # the hand-over ends it
    assert float(flight.E[dep + n - 1]) == pytest.approx(float(arcs.rejoin_E), rel=1e-9)
    assert t[dep + n - 1] == pytest.approx(float(arcs.transition_time), abs=1e-9)
    print(f"\n{name} {pair}: departs at E {float(flight.E[dep]):.1f} m (table {float(arcs.depart_E):.1f}), hands over "
          f"at E {float(arcs.rejoin_E):.1f} m after {float(arcs.transition_time):.2f} s, as the table says")
