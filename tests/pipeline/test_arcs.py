"""transition_arcs: a table's transitions flown again, step by step, end where the table says;
and a flight flies what the table stores."""

import math

import numpy as np
import pytest

import eclimb
from eclimb.pipeline.arcs import transition_arcs


def _refreshed(name: str, j: int, K: float):
    """The shipped table with the transitions of column (mass j, K) flown again by the
    build's own code (pipeline.build.mass_transitions, from the table's branches and
    jumps): what a rebuild stores there, whatever build the shipped table comes from."""
    from eclimb.pipeline.build import _TRANSITION_KEYS, TRANSITION_VARIABLES, mass_transitions, table_column_inputs
    from eclimb.pipeline.energy_state import make_problem

    table = eclimb.open_table(name).copy(deep=True)
    k = int(np.flatnonzero(table.K.values == K)[0])
    v = eclimb.load_vehicle(name)
    pb = make_problem(v, objective=table.attrs["objective"], flat_earth=table.attrs["earth_model"] == "flat",
                      omega_gamma=float(table.attrs["omega_gamma"]))
    vals, jumps = table_column_inputs(table, j)
    slot, column = np.nonzero(np.isfinite(table.isel(mass=j).jump_E.transpose("jump", "K").values))  # jumps' order
    mine = column == k
    jumps = type(jumps)(*(field[mine] for field in jumps))
    trans = mass_transitions(pb, table.energy.values, vals, jumps, table.K.values, float(table.mass[j]))
    for i, s in enumerate(slot[mine]):
        for var in (*TRANSITION_VARIABLES, "transition_status"):
            key = "status" if var == "transition_status" else _TRANSITION_KEYS.get(var, var)
            table[var].values[s, :, :, j, k] = trans[key][i]
    return table


@pytest.mark.parametrize("name, j, K", [("ssto", 6, 0.0), ("ssto", 4, 40.0), ("f4", 3, 0.0)])
def test_the_arcs_end_on_the_table(name, j, K):
    table = _refreshed(name, j, K)
    mass = float(table.mass[j])
    arcs = transition_arcs(table, mass, K)
    c = table.isel(mass=j).sel(K=K)
    slot = int(np.nanargmin(c.jump_E.values))
    assert arcs.attrs["E_bar"] == float(c.jump_E[slot])
    assert arcs.sizes["pair"] == int((c.transition_status[slot] == 0).sum()) >= 1
    for p in range(arcs.sizes["pair"]):
        r = arcs.isel(pair=p)
        arc = r.arc.values
        end = np.flatnonzero(arc > 0)[-1]
        at_bar = np.flatnonzero(arc == 1)[-1]
        assert np.all(arc[:end + 1] > 0) and np.all(np.diff(arc[:end + 1]) >= 0)  # arc 1, then arc 2
        assert float(r.E[0]) == pytest.approx(float(r.depart_E), rel=1e-9)
        assert float(r.E[at_bar]) == pytest.approx(arcs.attrs["E_bar"], rel=2e-5)  # a partial step lands on it
        assert float(r.V[at_bar]) == pytest.approx(float(r.V_bar), abs=0.1)  # the departure's tolerance
        assert float(r.h[at_bar]) == pytest.approx(float(r.h_bar), abs=1e-6)
        assert float(r.E[end]) == pytest.approx(float(r.rejoin_E), abs=1e-6)
        assert float(r.t[end]) == pytest.approx(float(r.transition_time), abs=1e-9)
        assert float(r.m[0] - r.m[end]) == pytest.approx(float(r.transition_fuel), rel=1e-9)
        assert np.all(np.diff(r.t.values[:end + 1]) > 0)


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


def _one_column(table, j: int, k: int):
    """Column (mass j, K node k) as a table of its own, held at two mass nodes 1 t apart:
    a flight through it sees the same guidance, jump and pairs as it burns fuel (between
    the real mass nodes the jump's energy and pairs move with 1/m)."""
    m = float(table.mass[j])
    return table.isel(mass=[j, j], K=[k]).assign_coords(mass=[m - 1000.0, m])


@pytest.mark.parametrize("name, j, K, pair", [("f4", 3, 0.0, (0.5, 2.0)), ("ssto", 6, 0.0, (0.5, 2.0))])
def test_a_flight_flies_the_stored_transition(name, j, K, pair):
    """The transition a table stores is what eclimb.fly flies from the table's departure
    state with the pair: the build flies its arcs with the flight's own step
    (runtime.integrator: RK4, α solved at each step's start and held), so the departure,
    every step of both arcs and the crossing of Ē are the flight's.

    To rounding: the flight starts 1e-9 m of energy below depart_E (a flight departs
    where its energy crosses it), so it tracks for ~1e-11 s first; the states then agree
    to ~1e-12 relative, scaling with that offset (1e-5 m gives 1e-8). α's warm start
    (the tracking law's α for the flight, a bracketed solve for the arcs) leaves nothing
    visible: both converge far inside 1e-11 rad. Hence 1e-10 relative on the states,
    1e-9 rad on γ, 1e-9 s on the time. V at Ē is V̄ to the departure search's 0.05 m/s
    (the table's V̄ is Eq. 19's).

    The rejoin is not the flight's: the table flies n2 from Ē and ends arc 2 where γ
    crosses the joined branch's path angle from its nodes, sin γ_B = (dh*/dE) P*/V*; a
    flight keeps n1 past Ē until the arc that joins the branch needs n2, then flies that
    arc (docs/method.md, Flying a mission). So both fly the same steps up to Ē, which is
    all this holds. The flight flies the table's departure: its searches are off."""
    table = _refreshed(name, j, K)
    k = int(np.flatnonzero(table.K.values == K)[0])
    arcs = transition_arcs(table, float(table.mass[j]), K, pairs=[pair]).isel(pair=0)
    end = int(np.flatnonzero(arcs.arc.values > 0)[-1])
    at_bar = int(np.flatnonzero(arcs.arc.values == 1)[-1])
    h, V, gamma, m = (float(arcs[x][0]) for x in ("h", "V", "gamma", "m"))
    flat = table.attrs["earth_model"] == "flat"
    start = {"altitude_m": h, "speed_m_s": V - 1e-9 * 9.80665 / V, "flight_path_angle_deg": math.degrees(gamma),
             "mass_kg": m}
    if not flat:
        start |= {"latitude_deg": float(table.attrs["latitude_deg"]), "azimuth_deg": float(table.attrs["azimuth_deg"])}
    E_end = float(arcs.rejoin_E) + 0.5 * (float(arcs.rejoin_E) - float(arcs.depart_E))
    mission = {"vehicle": name, "flat_earth": flat, "K_kg_m3": K, "start": start, "end": {"energy_m": E_end}}
    flight = eclimb.fly(_one_column(table, j, k), mission, *pair, transitions="table",
                        settings={"dt": 1.0, "search": False})
    assert flight.attrs["status"] == "ok"
    phase = flight.phase.values
    dep = int(np.flatnonzero(phase == 1)[0])
    bar = dep + int(np.flatnonzero(flight.E.values[dep:] >= arcs.attrs["E_bar"] - 1e-3)[0])
    t = flight.t.values - flight.t.values[dep]
    assert float(flight.E[dep]) == pytest.approx(float(arcs.depart_E), abs=1e-9)
    # arc 1 step by step, its last (partial) step onto Ē
    assert bar - dep == at_bar
    common = at_bar + 1
    assert end > at_bar
    for x in ("h", "V", "m"):
        np.testing.assert_allclose(flight[x].values[dep:dep + common], arcs[x].values[:common], rtol=1e-10, err_msg=x)
    np.testing.assert_allclose(flight.gamma.values[dep:dep + common], arcs.gamma.values[:common], rtol=0, atol=1e-9)
    np.testing.assert_allclose(t[dep:dep + common], arcs.t.values[:common], rtol=0, atol=1e-9)
    # at Ē: the table's h_bar and gamma_bar, V̄ to the departure's tolerance
    assert float(flight.E[bar]) == pytest.approx(arcs.attrs["E_bar"], abs=1e-3)  # an energy event lands within 1 mm
    sel = dict(jump=int(np.nanargmin(table.isel(mass=j, K=k).jump_E.values)), mass=j, K=k,
               n1=int(np.flatnonzero(table.n1.values == pair[0])[0]), n2=int(np.flatnonzero(table.n2.values == pair[1])[0]))
    assert float(flight.h[bar]) == pytest.approx(float(table.h_bar[sel]), rel=1e-10)
    assert float(flight.gamma[bar]) == pytest.approx(float(table.gamma_bar[sel]), abs=1e-9)
    assert float(flight.V[bar]) == pytest.approx(float(arcs.V_bar), abs=0.05)
    rejoin = bar + int(np.flatnonzero(phase[bar:] == 0)[0])
    print(f"\n{name} {pair}: departs at E {float(arcs.depart_E):.3f} m, crosses E bar at {float(flight.V[bar]):.4f} m/s "
          f"(V bar {float(arcs.V_bar):.4f}); the table rejoins at E {float(arcs.rejoin_E):.1f} m after "
          f"{float(arcs.transition_time):.2f} s, the flight at E {float(flight.E[rejoin]):.1f} m after {t[rejoin]:.2f} s")
