"""A batch flyout in which some cases are infeasible or refused still completes.

``fly_batch`` flies feasible missions (start mass 186–190 t: status "ok"), infeasible
ones (70 t: the fuel runs out, a stop reason) and refused ones (10 kg, outside the
table's masses; a mission for another vehicle; a missing file: ``"error: ..."``), and
returns every case, in order, with a reason for each failure.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import eclimb
from eclimb.runtime.guidance import STOP_REASONS


@pytest.fixture(scope="module")
def guidance():
    return eclimb.Guidance("ssto")


def _at(mass_kg):
    m = eclimb.default_mission("ssto")
    return m.replace(start=dataclasses.replace(m.start, mass_kg=mass_kg))



def test_batch_with_infeasible_and_refused_cases_completes(guidance):
    cases = [("ok", _at(186e3)), ("stop", _at(70e3)), ("error", _at(10.0)), ("ok", _at(187.5e3)),
             ("error", eclimb.default_mission("f4")), ("ok", _at(190e3)), ("stop", _at(70e3)),
             ("error", "no/such/mission.toml"), ("ok", _at(188e3))]
    out = eclimb.fly_batch(guidance, [m for _, m in cases])
    assert out.sizes["case"] == len(cases)
    status = [str(s) for s in out["status"].values]
    vehicle = eclimb.load_vehicle("ssto")
    for c, ((kind, _), s) in enumerate(zip(cases, status)):
        row = out.isel(case=c)
        if kind == "ok":
            assert s == "ok", (c, s)
            assert 0.0 < float(row.fuel_used) < 190e3 - vehicle.mass_range[0]
            assert float(row.final_time) > 100.0
            n = int(np.isfinite(row.t.values).sum())
            assert n > 10
            assert np.all(np.isfinite(row.h.values[:n])) and np.all(np.isfinite(row.V.values[:n]))
            assert np.all(np.isnan(row.h.values[n:])) and np.all(row.phase.values[n:] == -1)
        elif kind == "stop":
            assert s != "ok" and not s.startswith("error"), (c, s)
            assert s in STOP_REASONS or s in ("terminal_unreachable", "end_missed")
            assert s == "fuel_exhausted"
            n = int(np.isfinite(row.t.values).sum())
            assert n > 1
            last_mass = float(row.m.values[n - 1])
            assert last_mass <= vehicle.mass_range[0] + 1.0  # ran down to the empty mass
            assert float(row.fuel_used) == pytest.approx(70e3 - last_mass)
        else:
            assert s.startswith("error: ") and len(s) > len("error: "), (c, s)
            assert "\n" not in s
            assert math.isnan(float(row.final_time)) and math.isnan(float(row.fuel_used))
            assert np.all(np.isnan(row.t.values)) and np.all(row.phase.values == -1)
    assert "10.0" in status[2] and "outside the table's masses" in status[2]
    assert "'f4'" in status[4]
    assert "no/such/mission.toml" in status[7]
    # the two identical infeasible cases agree (threads do not mix the cases up)
    assert float(out.fuel_used[1]) == float(out.fuel_used[6])
    assert float(out.final_time[1]) == float(out.final_time[6])


def test_batch_cases_match_single_flights(guidance):
    """Each case of a mixed batch is the flight fly() gives alone."""
    masses = [190e3, 70e3, 10.0, 186e3]
    out = eclimb.fly_batch(guidance, [_at(x) for x in masses], workers=2)
    for c, x in enumerate(masses):
        if x == 10.0:
            with pytest.raises(eclimb.MissionError):
                eclimb.fly(guidance, _at(x))
            continue
        one = eclimb.fly(guidance, _at(x))
        assert str(out.status.values[c]) == one.attrs["status"]
        assert float(out.fuel_used[c]) == one.attrs["fuel_used"]
        assert float(out.final_time[c]) == one.attrs["final_time"]
        n = one.sizes["t"]
        np.testing.assert_array_equal(out.h.values[c, :n], one.h.values)


def test_batch_of_only_refused_cases(guidance):
    out = eclimb.fly_batch(guidance, [_at(10.0), _at(5.0)])
    assert [str(s)[:7] for s in out.status.values] == ["error: ", "error: "]
    assert out.sizes["case"] == 2


def test_empty_batch(guidance):
    out = eclimb.fly_batch(guidance, [])
    assert out.sizes["case"] == 0


def test_a_mission_of_the_wrong_type_is_refused_not_a_traceback():
    """Something that is no mission (a list, a number) is a refused case with its reason."""
    ds = eclimb.fly_batch("ssto", [[1, 2], 3.0, eclimb.default_mission("ssto")])
    status = list(ds.status.values)
    assert status[0].startswith("error:") and "expected a Mission" in status[0] and "list" in status[0]
    assert status[1].startswith("error:") and "float" in status[1]
    assert status[2] == "ok"
    with pytest.raises(eclimb.MissionError, match="expected a Mission"):
        eclimb.fly("f4", 42)
