"""Arguments of the wrong kind to the public API: one line naming the argument, what it
got and what was expected (issue 17), never a TypeError or AttributeError from deep
inside, nor a string flown as its characters."""

from __future__ import annotations

from pathlib import Path

import pytest

import eclimb


def _one_line(exc: BaseException) -> str:
    message = str(exc)
    assert message.splitlines() == [message], message
    return message


@pytest.mark.parametrize("table, got", [(None, "NoneType"), (3, "int"), (["f4"], "list")])
def test_fly_and_guidance_name_a_bad_table(table, got):
    for call in (lambda: eclimb.fly(table), lambda: eclimb.Guidance(table), lambda: eclimb.fly_batch(table, [])):
        with pytest.raises(TypeError) as info:
            call()
        message = _one_line(info.value)
        assert message.startswith(f"table={table!r}: expected a table file's path") and f"(got {got})" in message


@pytest.mark.parametrize("n1, n2, bad", [([0.5], None, "n1"), ([0.5], [2.0], "n1"), (0.5, "2", "n2"),
                                         (True, 2.0, "n1"), (None, {"n": 2}, "n2")])
def test_fly_names_a_bad_load_factor(n1, n2, bad):
    with pytest.raises(TypeError) as info:
        eclimb.fly("f4", None, n1, n2)
    message = _one_line(info.value)
    value = n1 if bad == "n1" else n2
    assert message.startswith(f"{bad}={value!r}: expected a load factor (a number) or None")


def test_fly_names_bad_settings():
    with pytest.raises(TypeError, match=r"^settings=\[\('dt', 0\.5\)\]: expected a dict"):
        eclimb.fly("f4", settings=[("dt", 0.5)])


@pytest.mark.parametrize("missions", ["f4.toml", Path("f4.toml"), {"vehicle": "f4"}, 5, None])
def test_fly_batch_refuses_one_mission_or_a_non_iterable(missions):
    got = type(missions).__name__
    with pytest.raises(TypeError) as info:
        eclimb.fly_batch("f4", missions)
    message = _one_line(info.value)
    assert message.startswith("missions=") and f"expected a list (an iterable) of missions, got {got}" in message


def test_fly_batch_refuses_a_mission_object():
    with pytest.raises(TypeError, match=r"got Mission \(one mission; fly one mission with fly\(\)"):
        eclimb.fly_batch("f4", eclimb.default_mission("f4"))


def test_fly_batch_takes_a_generator():
    b = eclimb.fly_batch("f4", (m for m in [eclimb.default_mission("f4").replace(vehicle="ssto")]))
    assert b.sizes["case"] == 1 and str(b.status.values[0]).startswith("error: ")


# --------------------------------------------------------------------------------------
# energy_state


def test_energy_state_takes_a_shipped_name_as_load_vehicle_would():
    by_name = eclimb.energy_state("f4", 1.0e4, 2.0e4, objective="time", flat_earth=True)
    by_vehicle = eclimb.energy_state(eclimb.load_vehicle("f4"), 1.0e4, 2.0e4, objective="time", flat_earth=True)
    assert float(by_name.h[0]) == float(by_vehicle.h[0])
    # the energies asked for are a coordinate of the answer, with their units
    many = eclimb.energy_state("f4", [9.0e3, 1.0e4, 1.1e4], 2.0e4, objective="time", flat_earth=True)
    assert "energy" in many.coords and many["energy"].attrs["units"] == "m"
    assert many["energy"].values.tolist() == [9.0e3, 1.0e4, 1.1e4]


@pytest.mark.parametrize("vehicle, got", [(None, "NoneType"), (3.0, "float"), ({"name": "f4"}, "dict")])
def test_energy_state_names_a_bad_vehicle(vehicle, got):
    with pytest.raises(TypeError) as info:
        eclimb.energy_state(vehicle, 1.0e4, 2.0e4)
    message = _one_line(info.value)
    assert message.startswith(f"vehicle={vehicle!r}: expected a Vehicle (eclimb.load_vehicle)")
    assert f"(got {got})" in message


def test_energy_state_unknown_vehicle_name():
    with pytest.raises(eclimb.VehicleFileError, match="nosuch"):
        eclimb.energy_state("nosuch", 1.0e4, 2.0e4)


def test_energy_state_refuses_unknown_settings_and_merges_known_ones():
    f4 = eclimb.load_vehicle("f4")
    with pytest.raises(ValueError) as info:
        eclimb.energy_state(f4, 1.0e4, 2.0e4, settings={"speed_point": 101})
    message = _one_line(info.value)
    assert message.startswith("settings: unknown keys ['speed_point']; expected some of [") and "'speed_points'" in message
    with pytest.raises(TypeError, match=r"^settings=101: expected a dict"):
        eclimb.energy_state(f4, 1.0e4, 2.0e4, settings=101)
    # one key changed, the others the defaults (no KeyError)
    ds = eclimb.energy_state(f4, 1.0e4, 2.0e4, objective="time", flat_earth=True, settings={"speed_points": 101})
    assert bool(ds.valid[0])
