"""Flights of the shipped missions with the shipped tables (``eclimb.fly``, ``fly_batch``).

Each default mission is flown once per module (one :class:`eclimb.Guidance` per vehicle)
and the flight is checked against numbers: the F-4's arrival at its target point and its
time against the published optimal-control time, the ssto's orbit energy and its fuel
against the energy-state prediction, the conservation of fuel and cost along the
trajectory (recomputed from the forces at the recorded states), the step-size study, the
compiled kernels against plain Python (``ECLIMB_NO_JIT=1`` in a subprocess), and the
refusals of bad input.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import eclimb
from eclimb.runtime import jit
from eclimb.runtime.constants import EARTH_RADIUS
from eclimb.runtime.flight import TRAJECTORY_VARIABLES
from eclimb.runtime.guidance import STOP_REASONS
from eclimb.runtime.mission import End

#: Minimum time to climb of the F-4 problem by direct optimal control: the Dymos
#: min_time_climb example (github.com/OpenMDAO/dymos, dymos/examples/min_time_climb/test/
#: test_ex_min_time_climb.py) checks 321.0 s within 2 %. [s]
DYMOS_F4_TIME = 321.0

#: How close a flight lands on the end energy (secant steps on the last partial step). [m]
ENERGY_END_TOLERANCE = 0.01


def _with_start(mission, **changes):
    return mission.replace(start=dataclasses.replace(mission.start, **changes))


def _rel(a, b):
    return abs(a - b) / abs(b)


# --------------------------------------------------------------------------------------
# Fixtures: one Guidance per vehicle, each flight flown once


@pytest.fixture(scope="module")
def mission_f4():
    return eclimb.default_mission("f4")


@pytest.fixture(scope="module")
def mission_ssto():
    return eclimb.default_mission("ssto")


@pytest.fixture(scope="module")
def f4_flight(gd_f4, mission_f4):
    return eclimb.fly(gd_f4, mission_f4)


@pytest.fixture(scope="module")
def ssto_flight(gd_ssto, mission_ssto):
    return eclimb.fly(gd_ssto, mission_ssto)


@pytest.fixture(scope="module")
def ssto_k30(gd_ssto, mission_ssto):
    return eclimb.fly(gd_ssto, mission_ssto.replace(K_kg_m3=30.0))


# --------------------------------------------------------------------------------------
# The F-4 standard mission


def test_f4_reaches_its_target(f4_flight, mission_f4):
    a = f4_flight.attrs
    assert a["status"] == "ok"
    assert mission_f4.end.kind == "point"
    assert abs(a["end_error_altitude"]) < 50.0
    assert abs(a["end_error_speed"]) < 2.0
    assert abs(a["end_error_flight_path_angle"]) < math.radians(0.5)
    # the same from the trajectory's last row: 20 km, Mach 1, level
    last = f4_flight.isel(t=-1)
    assert abs(float(last.h) - 20000.0) < 50.0
    assert abs(float(last.mach) - 1.0) < 2.0 / 295.07
    assert abs(math.degrees(float(last.gamma))) < 0.5


def test_f4_time_against_optimal_control(f4_flight):
    a = f4_flight.attrs
    t = a["final_time"]
    over = t / DYMOS_F4_TIME - 1.0
    print(f"\nF-4 time to climb {t:.2f} s: {100 * over:+.2f} % against Dymos's {DYMOS_F4_TIME:g} s; "
          f"energy-state prediction {a['energy_state_time']:.2f} s")
    # within 2 % of the optimal-control time (issue 15: at most 327.4 s); it flies about
    # 327.0 s (the terminal manoeuvre, the rejoin and the departure of docs/method.md §8)
    assert abs(over) < 0.02
    # The energy-state path (instantaneous jumps, no zoom) is a lower bound here.
    assert a["energy_state_time"] < t
    assert 200.0 < a["energy_state_time"] < DYMOS_F4_TIME


def test_f4_transonic_dive_is_a_transition(gd_f4, mission_f4, f4_flight):
    phase = f4_flight.phase.values
    first1 = np.flatnonzero(phase == 1)
    first2 = np.flatnonzero(phase == 2)
    assert first1.size > 0 and first2.size > 0
    assert first1[0] < first2[0]  # departure, then rejoin
    assert f4_flight.attrs["transitions_flown"] == 1
    assert np.any(phase == 3)  # the terminal zoom
    track = eclimb.fly(gd_f4, mission_f4, transitions="track")
    assert track.attrs["status"] == "ok"
    assert not np.any(np.isin(track.phase.values, (1, 2)))
    assert track.attrs["transitions_flown"] == 0
    print(f"\nF-4 transition flown {f4_flight.attrs['final_time']:.2f} s, tracked through "
          f"{track.attrs['final_time']:.2f} s")
    # docs/method.md: Flying: flying the transition beats tracking through the jump
    assert track.attrs["final_time"] > f4_flight.attrs["final_time"]


# --------------------------------------------------------------------------------------
# The ssto ascent


def test_ssto_reaches_orbit_energy(ssto_flight, mission_ssto):
    a = ssto_flight.attrs
    assert a["status"] == "ok"
    err = a["end_error_energy"]
    print(f"\nssto end_error_energy {err:.3f} m (dt 1 s), insertion: altitude remaining "
          f"{a['insertion_altitude_remaining']:.0f} m, speed remaining {a['insertion_speed_remaining']:.1f} m/s")
    assert abs(err) < ENERGY_END_TOLERANCE
    E_end = mission_ssto.end_energy()
    assert float(ssto_flight.E[-1]) >= E_end - ENERGY_END_TOLERANCE
    assert float(ssto_flight.E[-1]) == pytest.approx(E_end + err, rel=1e-12)
    assert 2.8e6 < E_end < 2.9e6  # 100 km orbit relative to the rotating Earth


def test_ssto_transonic_dive_and_fuel(ssto_flight):
    a = ssto_flight.attrs
    phase = ssto_flight.phase.values
    assert np.any(phase == 1) and np.any(phase == 2)
    assert np.flatnonzero(phase == 1)[0] < np.flatnonzero(phase == 2)[0]
    assert a["transitions_flown"] >= 1
    rel = a["fuel_used"] / a["energy_state_fuel"] - 1.0
    print(f"\nssto fuel {a['fuel_used']:.1f} kg, energy-state {a['energy_state_fuel']:.1f} kg ({100 * rel:+.2f} %)")
    assert abs(rel) < 0.03
    assert a["cost"] == pytest.approx(a["fuel_used"], rel=1e-12)  # K = 0
    assert a["out_of_table"] == 0


# --------------------------------------------------------------------------------------
# Conservation along the trajectory


def test_cost_is_fuel_plus_K_volume(ssto_k30):
    ds = ssto_k30
    assert ds.attrs["status"] == "ok"
    assert ds.attrs["K"] == 30.0
    expect = ds.fuel_used.values + 30.0 * ds.fuel_volume_used.values
    cost = ds.cost.values
    assert cost[0] == 0.0 and expect[0] == 0.0
    np.testing.assert_allclose(cost[1:], expect[1:], rtol=1e-9, atol=0)
    assert ds.attrs["cost"] == pytest.approx(ds.attrs["fuel_used"] + 30.0 * ds.attrs["fuel_volume_used"], rel=1e-9)
    assert ds.attrs["fuel_used"] == pytest.approx(float(ds.fuel_used[-1]), rel=1e-12)
    # the fuel-volume term is not negligible at K = 30: it is a real check
    assert 30.0 * ds.attrs["fuel_volume_used"] > 0.1 * ds.attrs["fuel_used"]


def test_fuel_is_the_integral_of_the_fuel_flow(ssto_k30, atmosphere, ssto):
    ds = ssto_k30
    model = ssto.model
    f = eclimb.forces(model, atmosphere.table, ds.h.values, ds.V.values, ds.m.values, ds.alpha.values,
                      ds.pi_a.values, ds.pi_r.values, radius=EARTH_RADIUS, flat_earth=False)
    t = ds.t.values
    fuel = np.trapezoid(f.beta_a + f.beta_r, t)
    volume = np.trapezoid(f.beta_a / model.ab_density + f.beta_r / model.rk_density, t)
    used, vol_used = ds.attrs["fuel_used"], ds.attrs["fuel_volume_used"]
    print(f"\nfuel: trapezoid {fuel:.1f} kg, flown {used:.1f} kg ({100 * (fuel / used - 1):+.4f} %); "
          f"volume {volume:.3f} m^3, flown {vol_used:.3f} m^3 ({100 * (volume / vol_used - 1):+.4f} %)")
    # controls are held over each step, so the trapezoid is approximate
    assert _rel(fuel, used) < 0.005
    assert _rel(volume, vol_used) < 0.005
    # the recorded Mach number and dynamic pressure are those of the recorded states
    np.testing.assert_allclose(ds.mach.values, f.mach, rtol=1e-9)
    np.testing.assert_allclose(ds.q.values, f.q, rtol=1e-9)


@pytest.mark.parametrize("which", ["f4", "ssto"])
def test_time_is_increasing(which, request):
    """No step of zero length: the zoom is spliced onto the climb at its start row, and a
    rejoin is taken at a step's start, not by a partial step of length zero."""
    t = request.getfixturevalue(f"{which}_flight").t.values
    assert np.all(np.diff(t) > 0.0), f"repeated times at rows {np.flatnonzero(np.diff(t) <= 0.0)}"


@pytest.mark.parametrize("which", ["f4", "ssto"])
def test_energy_identity(which, request):
    ds = request.getfixturevalue(f"{which}_flight")
    E = eclimb.energy_height(ds.h.values, ds.V.values, flat_earth=which == "f4")
    np.testing.assert_allclose(ds.E.values, E, rtol=1e-9, atol=0)


def test_mass_and_fuel_are_monotonic(ssto_flight):
    assert np.all(np.diff(ssto_flight.m.values) <= 0.0)
    assert np.all(np.diff(ssto_flight.t.values) >= 0.0)  # (strictly: test_time_is_increasing)
    np.testing.assert_allclose(ssto_flight.fuel_used.values,
                               ssto_flight.attrs["fuel_used"] - (ssto_flight.m.values - ssto_flight.m.values[-1]),
                               rtol=1e-12, atol=1e-6)


# --------------------------------------------------------------------------------------
# Step size


@pytest.mark.parametrize("which, dt", [("f4", 0.5), ("ssto", 1.0)])
def test_halving_the_step(which, dt, request):
    gd, mission = request.getfixturevalue(f"gd_{which}"), request.getfixturevalue(f"mission_{which}")
    a = eclimb.fly(gd, mission, settings={"dt": dt}).attrs
    b = eclimb.fly(gd, mission, settings={"dt": dt / 2}).attrs
    assert a["status"] == b["status"] == "ok"
    dtime = _rel(a["final_time"], b["final_time"])
    dfuel = _rel(a["fuel_used"], b["fuel_used"])
    print(f"\n{which} dt {dt:g} -> {dt / 2:g} s: time {a['final_time']:.3f} -> {b['final_time']:.3f} s "
          f"({100 * dtime:.4f} %), fuel {a['fuel_used']:.2f} -> {b['fuel_used']:.2f} kg ({100 * dfuel:.4f} %)")
    # the objective converges; the other quantity of a fuel objective may move more: the
    # run-time searches choose among departures of nearly equal fuel (within ~10 kg of
    # 123.5 t for the ssto), and another step may choose another, of another time
    assert (dtime if which == "f4" else dfuel) < 1e-3
    assert (dfuel if which == "f4" else dtime) < 5e-3


def test_default_step(gd_f4, mission_f4, f4_flight, ssto_flight):
    # dt 0 chooses 0.5 s for a target point and 1 s for an orbit
    assert np.isclose(np.median(np.diff(f4_flight.t.values)), 0.5)
    assert np.isclose(np.median(np.diff(ssto_flight.t.values)), 1.0)
    explicit = eclimb.fly(gd_f4, mission_f4, settings={"dt": 0.5})
    assert explicit.attrs["final_time"] == f4_flight.attrs["final_time"]


# --------------------------------------------------------------------------------------
# Compiled against plain Python

_SHORT = 'eclimb.default_mission("f4").replace(end=End(kind="energy", energy_m=6000.0))'


def _short_mission():
    """The F-4 mission ending at the energy 6 km (about 35 s of climb): ``_SHORT``."""
    return eclimb.default_mission("f4").replace(end=End(kind="energy", energy_m=6000.0))


_NO_JIT_SCRIPT = f"""
import json
import eclimb
from eclimb.runtime import jit
from eclimb.runtime.mission import End
ds = eclimb.fly("f4", {_SHORT})
out = {{"jit": jit.JIT_ENABLED, "status": ds.attrs["status"], "rows": int(ds.sizes["t"]),
        "final_time": ds.attrs["final_time"], "mission": {_SHORT}.to_dict()}}
for name in ("t", "h", "V", "gamma", "m", "cost"):
    out[name] = ds[name].values.tolist()
print(json.dumps(out))
"""

#: Columns compared between the compiled and the plain-Python flight.
_COMPARED = ("t", "h", "V", "gamma", "m", "cost")


def test_compiled_equals_plain_python(gd_f4):
    if not jit.JIT_ENABLED:
        pytest.skip("the kernels are not compiled here (numba absent or ECLIMB_NO_JIT set): nothing to compare")
    env = dict(os.environ, ECLIMB_NO_JIT="1")
    proc = subprocess.run([sys.executable, "-c", _NO_JIT_SCRIPT], env=env, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    py = json.loads(proc.stdout.strip().splitlines()[-1])
    assert py["jit"] is False
    mission = _short_mission()
    assert py["mission"] == mission.to_dict()
    ds = eclimb.fly(gd_f4, mission)
    assert ds.attrs["status"] == py["status"] == "ok"
    assert 20.0 < ds.attrs["final_time"] < 60.0  # a short climb
    assert ds.sizes["t"] == py["rows"]
    assert ds.attrs["final_time"] == pytest.approx(py["final_time"], rel=1e-9)
    for name in _COMPARED:
        jit_values = ds[name].values
        py_values = np.array(py[name])
        assert jit_values[-1] == pytest.approx(py_values[-1], rel=1e-9, abs=1e-12), name
        scale = np.max(np.abs(jit_values))
        np.testing.assert_allclose(jit_values, py_values, rtol=1e-9, atol=1e-9 * scale, err_msg=name)


# --------------------------------------------------------------------------------------
# Bad input


def test_mission_for_another_vehicle(gd_ssto, mission_f4):
    with pytest.raises(eclimb.MissionError, match="f4") as info:
        eclimb.fly(gd_ssto, mission_f4)
    assert "ssto" in str(info.value) and "vehicle" in str(info.value)


def test_flat_earth_mismatch(gd_f4, mission_f4):
    with pytest.raises(eclimb.MissionError, match="flat_earth"):
        eclimb.fly(gd_f4, mission_f4.replace(flat_earth=False))


def test_start_mass_outside_the_table(gd_ssto, mission_ssto):
    with pytest.raises(eclimb.MissionError, match=r"start\.mass_kg"):
        eclimb.fly(gd_ssto, _with_start(mission_ssto, mass_kg=50_000.0))
    with pytest.raises(eclimb.MissionError, match=r"start\.mass_kg"):
        eclimb.fly(gd_ssto, _with_start(mission_ssto, mass_kg=190_001.0))


def test_table_for_another_vehicle_version(mission_f4):
    table = eclimb.open_table("f4").copy()
    table.attrs["vehicle_sha256"] = "0" * 64
    with pytest.raises(eclimb.TableError, match="sha256"):
        eclimb.fly(table, mission_f4)


def test_stale_table_names_the_file_and_both_hashes(mission_f4, f4):
    table = eclimb.open_table("f4").copy()
    table.attrs["vehicle_sha256"] = "0" * 64
    with pytest.raises(eclimb.TableError) as info:
        eclimb.fly(table, mission_f4)
    message = str(info.value)
    assert message.splitlines() == [message]
    assert message.startswith(f"{table.attrs['path']}: vehicle_sha256=0000000000000000...: ")
    assert f"expected {f4.sha256[:16]}..., the sha256 of vehicle 'f4' ({f4.source})" in message


def test_mission_for_an_unknown_vehicle_names_the_mission(gd_f4, mission_f4):
    """The vehicle's name is checked against the table before the vehicle is loaded, so
    the refusal is the mission's (naming its file), not "no such vehicle"."""
    with pytest.raises(eclimb.MissionError) as info:
        eclimb.fly(gd_f4, mission_f4.replace(vehicle="f5"))
    assert str(info.value) == f"{mission_f4.source}: vehicle='f5': the table is for vehicle 'f4'"


def test_omega_gamma_mismatch_warns_and_flies(gd_ssto, mission_ssto):
    # 15 deg north: the orbit's energy relative to the slower ground (2.881e6 m) is still
    # inside the table (to 2.9e6 m); from 30 deg (2.916e6 m) the mission is refused
    mission = _with_start(mission_ssto, latitude_deg=15.0)
    with pytest.warns(UserWarning, match="Omega_gamma"):
        ds = eclimb.fly(gd_ssto, mission)
    assert ds.attrs["status"] == "ok"
    assert ds.sizes["t"] > 100


def test_bad_options(gd_f4, mission_f4):
    with pytest.raises(ValueError, match="n2"):
        eclimb.fly(gd_f4, mission_f4, n1=0.5)
    with pytest.raises(ValueError, match="n1=0.4"):
        eclimb.fly(gd_f4, mission_f4, n1=0.4, n2=2.0)
    with pytest.raises(ValueError, match="transitions"):
        eclimb.fly(gd_f4, mission_f4, transitions="bogus")
    with pytest.raises(ValueError, match="settings"):
        eclimb.fly(gd_f4, mission_f4, settings={"dtt": 0.5})


def test_infeasible_mission_returns_its_trajectory(gd_ssto, mission_ssto):
    ds = eclimb.fly(gd_ssto, _with_start(mission_ssto, mass_kg=70_000.0))
    status = ds.attrs["status"]
    print(f"\nssto from 70 t: status {status!r} at t = {ds.attrs['final_time']:.1f} s, "
          f"E = {float(ds.E[-1]):.0f} m, m = {float(ds.m[-1]):.0f} kg")
    assert status != "ok"
    assert status in STOP_REASONS + ("end_missed", "terminal_unreachable")  # a reason, not an error
    assert ds.sizes["t"] > 1
    assert float(ds.E[-1]) < 0.5 * eclimb.default_mission("ssto").end_energy()


# --------------------------------------------------------------------------------------
# Batches


def test_fly_batch(gd_ssto, mission_ssto):
    masses = np.linspace(186e3, 190e3, 6)
    missions = [_with_start(mission_ssto, mass_kg=float(m)) for m in masses]
    missions += [_with_start(mission_ssto, mass_kg=10.0), _with_start(mission_ssto, mass_kg=70_000.0)]
    b = eclimb.fly_batch(gd_ssto, missions)
    assert b.sizes["case"] == 8
    status = [str(s) for s in b.status.values]
    assert status[:6] == ["ok"] * 6, status
    assert status[6].startswith("error:") and "start.mass_kg" in status[6]
    assert status[7] != "ok" and not status[7].startswith("error:")
    assert np.isnan(float(b.final_time[6]))
    assert np.all(b.phase.values[6] == -1)
    single = eclimb.fly(gd_ssto, missions[0])
    assert float(b.final_time[0]) == pytest.approx(single.attrs["final_time"], rel=1e-12)
    assert float(b.fuel_used[0]) == pytest.approx(single.attrs["fuel_used"], rel=1e-12)
    n = single.sizes["t"]
    np.testing.assert_array_equal(b.h.values[0, :n], single.h.values)
    assert np.all(np.isnan(b.h.values[0, n:]))
    # a heavier start burns more fuel
    assert np.all(np.diff(b.fuel_used.values[:6]) > 0.0)


# --------------------------------------------------------------------------------------
# The result's attributes


def test_attributes(ssto_flight, ssto):
    a = ssto_flight.attrs
    assert a["vehicle_sha256"] == ssto.sha256 == eclimb.load_vehicle("ssto").sha256
    source = eclimb.open_table("ssto").encoding["source"]
    with open(source, "rb") as f:
        assert a["table_sha256"] == hashlib.sha256(f.read()).hexdigest()
    assert a["vehicle"] == "ssto" and a["K"] == 0.0 and a["objective"] == "fuel" and a["transitions"] == "auto"
    for name in list(TRAJECTORY_VARIABLES) + ["t"]:
        attrs = ssto_flight[name].attrs
        assert attrs.get("units"), name
        assert attrs.get("long_name"), name
    # phase is a flag variable: long_name and the flags (CF: no units)
    ph = ssto_flight.phase.attrs
    assert ph["long_name"] and ph["flag_meanings"].split() == ["branch", "departure", "rejoin", "terminal"]
    assert set(ssto_flight.data_vars) == set(TRAJECTORY_VARIABLES) | {"phase"}
