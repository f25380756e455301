"""A mission whose start or end lies outside its table is refused, and a flight that
stops short of its end is never ``ok`` (issue 17: a flat-Earth F-4 mission from 100 km
used to "fly" for tens of seconds and report ok, with no fuel burned, 50 km short).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import eclimb
from eclimb import cli
from eclimb.runtime import flight
from eclimb.runtime.mission import End


def _start(mission, end=None, **changes):
    """``mission`` with these start fields (and ``end``), changed at once."""
    return mission.replace(start=dataclasses.replace(mission.start, **changes), end=end or mission.end)


F4 = eclimb.default_mission("f4")

#: (mission, fields named, expectation): the f4 table's energies are 500..30000 m.
OUTSIDE = {
    "start far above": (lambda: _start(F4, End("energy", energy_m=150000.0), altitude_m=100000.0),
                        "start.altitude_m=100000.0, start.speed_m_s=135.964",
                        "start energy 100942.5 m is outside the table's energies 500..30000 m"),
    "start just above": (lambda: _start(F4, End("energy", energy_m=31000.0), altitude_m=29000.0,
                                        speed_m_s=150.0),
                         "start.altitude_m=29000.0, start.speed_m_s=150.0", "start energy 30147.18 m is outside"),
    "start below": (lambda: _start(F4, altitude_m=150.0, speed_m_s=50.0),
                    "start.altitude_m=150.0, start.speed_m_s=50.0", "start energy 277.4645 m is outside the table's "
                    "energies 500..30000 m; expected a mission inside it"),
    "energy end above": (lambda: F4.replace(end=End("energy", energy_m=30200.0)), "end.energy_m=30200.0",
                         "end energy 30200 m is outside the table's energies 500..30000 m"),
    "point end above": (lambda: F4.replace(end=End("point", altitude_m=25000.0, speed_m_s=520.0)),
                        "end.altitude_m=25000.0, end.speed_m_s=520.0", "end energy 38786.56 m is outside"),
}


@pytest.mark.parametrize("make, fields, expected", list(OUTSIDE.values()), ids=list(OUTSIDE))
def test_start_or_end_outside_the_table_is_refused(gd_f4, monkeypatch, make, fields, expected):
    monkeypatch.setattr(flight, "_record", lambda job: pytest.fail("flown"))
    mission = make()
    with pytest.raises(eclimb.MissionError) as info:
        eclimb.fly(gd_f4, mission)
    message = str(info.value)
    assert message.splitlines() == [message]
    assert message.startswith(f"{mission.source}: {fields}: ") and expected in message


def test_an_orbit_above_the_table_is_refused(monkeypatch):
    monkeypatch.setattr(flight, "_record", lambda job: pytest.fail("flown"))
    mission = eclimb.default_mission("ssto").replace(end=End("orbit", orbit_altitude_m=600000.0))
    with pytest.raises(eclimb.MissionError, match=r"end\.orbit_altitude_m=600000\.0: end energy \d+ m is outside the "
                                                  r"table's energies 1000\.\.2\.9e\+06 m"):
        eclimb.fly("ssto", mission)


def test_an_orbit_from_a_higher_latitude_can_leave_the_table(monkeypatch):
    """The orbit's energy is relative to the rotating ground: from 30 deg north it is
    2.916e6 m, above the shipped ssto table's 2.9e6 m, so that mission is refused."""
    monkeypatch.setattr(flight, "_record", lambda job: pytest.fail("flown"))
    mission = _start(eclimb.default_mission("ssto"), latitude_deg=30.0)
    with pytest.raises(eclimb.MissionError, match=r"end\.orbit_altitude_m=100000\.0: end energy 2916415 m is outside"):
        with pytest.warns(UserWarning, match="Omega_gamma"):  # the other latitude is said first
            eclimb.fly("ssto", mission)


def test_just_past_the_edges_is_refused_and_on_them_flies(gd_f4, monkeypatch):
    """A tenth of a cell past either edge is outside the table: refused. On the top node
    the flight ends exactly there, ok."""
    e = gd_f4.table.energy.values
    on_top = eclimb.fly(gd_f4, F4.replace(end=End("energy", energy_m=float(e[-1])))).attrs
    assert on_top["status"] == "ok" and abs(on_top["end_error_energy"]) < 0.01
    monkeypatch.setattr(flight, "_record", lambda job: pytest.fail("flown"))
    beyond_top = float(e[-1] + 0.1 * (e[-1] - e[-2]))
    below = _start(F4, altitude_m=150.0, speed_m_s=80.0)  # E = 476 m, the table from 500 m
    assert e[0] - (e[1] - e[0]) < below.start_energy() < e[0]
    for mission in (F4.replace(end=End("energy", energy_m=beyond_top)), below):
        with pytest.raises(eclimb.MissionError, match="is outside the table's energies 500..30000 m"):
            eclimb.fly(gd_f4, mission)


def test_fly_batch_carries_the_refusal(gd_f4):
    b = eclimb.fly_batch(gd_f4, [OUTSIDE["start far above"][0](), F4.replace(end=End("energy", energy_m=6000.0))])
    status = [str(s) for s in b.status.values]
    assert status[0].startswith("error: ") and "start energy 100942.5 m is outside" in status[0]
    assert status[1] == "ok"


def _short_of_the_end(monkeypatch):
    """The climb kernel stops half-way and says it reached the end (the false "ok")."""
    real = flight._climb

    def climb(*args):
        rec, k, reason, oot, guide, choices = real(*args)
        return rec, max(k // 2, 2), reason, oot, guide, choices

    monkeypatch.setattr(flight, "_climb", climb)


def test_a_flight_short_of_its_end_energy_is_end_missed(gd_f4, monkeypatch):
    mission = F4.replace(end=End("energy", energy_m=12000.0))
    assert eclimb.fly(gd_f4, mission).attrs["status"] == "ok"
    _short_of_the_end(monkeypatch)
    a = eclimb.fly(gd_f4, mission).attrs
    assert a["status"] == "end_missed"
    assert a["end_error_energy"] < -1.0
    b = eclimb.fly_batch(gd_f4, [mission])
    assert str(b.status.values[0]) == "end_missed"


def test_the_cli_exits_1_on_a_missed_end(tmp_path, monkeypatch, capsys):
    path = tmp_path / "short.toml"
    path.write_text('vehicle = "f4"\nflat_earth = true\n[start]\naltitude_m = 100.0\nspeed_m_s = 135.964\n'
                    'flight_path_angle_deg = 0.0\nmass_kg = 19030.468\n[end]\nenergy_m = 12000.0\n')
    _short_of_the_end(monkeypatch)
    assert cli.main(["fly", "f4", "--mission", str(path)]) == 1
    out = capsys.readouterr().out
    assert "status      end_missed" in out


def test_the_cli_refuses_a_start_above_the_table_with_one_line(tmp_path, capsys):
    path = tmp_path / "high.toml"
    path.write_text('vehicle = "f4"\nflat_earth = true\n[start]\naltitude_m = 60000.0\nspeed_m_s = 300.0\n'
                    'flight_path_angle_deg = 0.0\nmass_kg = 19030.468\n[end]\nenergy_m = 80000.0\n')
    assert cli.main(["fly", "f4", "--mission", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"eclimb: error: {path}: start.altitude_m=60000.0, "
                                                   "start.speed_m_s=300.0: start energy ")
    assert np.isfinite(float(lines[0].split("start energy ")[1].split(" m")[0]))
