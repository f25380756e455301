"""transition_arcs: a table's transitions flown again, step by step, end where the table says."""

import numpy as np
import pytest

import eclimb
from eclimb.pipeline.arcs import transition_arcs


@pytest.mark.parametrize("name, j, K", [("ssto", 6, 0.0), ("ssto", 4, 40.0), ("f4", 3, 0.0)])
def test_the_arcs_end_on_the_table(name, j, K):
    table = eclimb.open_table(name)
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
