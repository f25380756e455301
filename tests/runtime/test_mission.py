"""Mission files: the shipped missions, their energies, round trips, and every refusal.

Energies are checked against hand computations (closed forms and the US76 standard's
own definition of the speed of sound), not against the code's own helpers. The bad
cases start from the shipped ``f4.toml`` and ``ssto.toml``: a deep copy of the parsed
document is mutated, then given both to :meth:`Mission.from_dict` and, written back as
TOML into ``tmp_path``, to :func:`load_mission`. Each case asserts the exact key path at
the head of the message, a fragment of what was expected, and a single line.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import subprocess
import sys
import tomllib
from importlib import resources

import pytest

from eclimb.runtime.constants import EARTH_RADIUS, EARTH_ROTATION_RATE, G_STANDARD
from eclimb.runtime.mission import (
    End,
    Limits,
    Mission,
    MissionError,
    Start,
    default_mission,
    load_mission,
    shipped_missions,
)
from eclimb.runtime.vehicle import shipped_vehicles

MISSIONS = resources.files("eclimb.runtime.missions")
BASE = {name: tomllib.loads(MISSIONS.joinpath(f"{name}.toml").read_text(encoding="utf-8")) for name in ("f4", "ssto")}
R = EARTH_RADIUS


# --------------------------------------------------------------------------------------
# A tiny TOML writer: top-level scalars first, then each table as a [section].

def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)  # 'nan', 'inf', '-inf' are TOML literals too
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} as TOML")


def dumps(doc: dict) -> str:
    lines = [f"{k} = {_value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            lines += [f"{kk} = {_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------
# The shipped missions

def test_shipped_missions_are_the_shipped_vehicles():
    assert shipped_missions() == ["f4", "ssto"]
    for name in shipped_missions():
        mission = default_mission(name)
        assert mission.vehicle == name and name in shipped_vehicles()
        assert mission.source.endswith(f"{name}.toml")


def test_f4_mission_is_the_dymos_case(f4, atmosphere):
    m = default_mission("f4")
    # Dymos min_time_climb (Bryson, Desai & Hoffman 1969): h0 100 m, v0 135.964 m/s,
    # gam0 0, m0 19030.468 kg; final h 20 km, Mach 1, gam 0; path 100 m <= h, Mach <= 1.8.
    assert m.start == Start(100.0, 135.964, 0.0, 19030.468)
    assert m.end == End("point", altitude_m=20000.0, mach=1.0, flight_path_angle_deg=0.0)
    assert m.limits == Limits(100.0, 1.8)
    assert m.flat_earth is True and m.K_kg_m3 == 0.0 and m.omega_gamma == 0.0
    assert m.start.mass_kg == f4.default_mass
    lo, hi = f4.mass_range
    assert lo <= m.start.mass_kg <= hi
    # flat Earth: E = h + V^2/(2 g_s)
    assert m.start_energy() == pytest.approx(100.0 + 135.964**2 / (2 * G_STANDARD), rel=1e-15)
    # US76 at 20 km geometric: geopotential 19 937 m lies in the 11-20 km isothermal layer,
    # T = 216.65 K, a = sqrt(gamma R* T / M0) with the standard's R*, M0 = 0.0289644 kg/mol.
    z = 20000.0
    H = 6356766.0 * z / (6356766.0 + z)
    assert 11000.0 < H < 20000.0
    a = math.sqrt(1.4 * 8.31432 * 216.65 / 0.0289644)
    assert a == pytest.approx(295.07, abs=0.005)  # the standard's table: 295.07 m/s
    expected = z + a**2 / (2 * G_STANDARD)
    # The runtime's US76 is the ussa1976 package sampled every 25 m (20 km is a node, so no
    # interpolation error); that package's speed of sound at 20 km is 295.069469 m/s, 4.4e-7
    # below this closed form. rel 1e-6 covers it (in E, whose kinetic part is 18 %, 1.6e-7).
    assert m.end_speed(atmosphere) == pytest.approx(a, rel=1e-6)
    assert m.end_energy() == pytest.approx(expected, rel=1e-6)
    assert m.end_energy(atmosphere) == m.end_energy()
    assert m.end_energy() == pytest.approx(24439.1, abs=0.1)


def test_ssto_mission_is_takeoff_to_orbit(ssto):
    m = default_mission("ssto")
    assert m.start == Start(10.0, 150.0, 0.0, 190000.0, 0.0, 90.0)
    assert m.end == End("orbit", orbit_altitude_m=100000.0)
    assert m.limits == Limits() and m.flat_earth is False and m.K_kg_m3 == 0.0
    assert m.start.mass_kg == ssto.default_mass == ssto.mass_range[1]
    assert m.start_energy() == pytest.approx(10.0 * R / (R + 10.0) + 150.0**2 / (2 * G_STANDARD), rel=1e-15)
    # Circular orbit, speed relative to the Earth turning under an eastward equatorial
    # orbit: V = sqrt(g_s R^2 / r) - omega_E r (E is reckoned with the relative speed).
    h = 100_000.0
    V_rel = math.sqrt(G_STANDARD * R * R / (R + h)) - EARTH_ROTATION_RATE * (R + h)
    assert m.end_speed() == pytest.approx(V_rel, rel=1e-12)
    assert m.end_energy() == pytest.approx(h * R / (R + h) + V_rel**2 / (2 * G_STANDARD), rel=1e-12)
    assert m.end_energy() == pytest.approx(2.869e6, rel=1e-3)
    # inside the shipped ssto table's energy axis (which tops out at 2.9e6 m)
    assert m.end_energy() < 2.9e6


def test_energy_end_and_speed_end():
    m = default_mission("f4").replace(end=End("energy", energy_m=24000.0))
    assert m.end_energy() == 24000.0 and m.end_speed() is None
    m = default_mission("f4").replace(end=End("point", altitude_m=15000.0, speed_m_s=400.0))
    assert m.end.flight_path_angle_deg == 0.0  # a point without a path angle ends level
    assert m.end_energy() == pytest.approx(15000.0 + 400.0**2 / (2 * G_STANDARD), rel=1e-15)


def test_end_energy_uses_the_atmosphere_given():
    import eclimb

    m = default_mission("f4")
    vacuum = eclimb.Atmosphere.vacuum()  # its placeholder speed of sound is 1 m/s
    assert m.end_energy(vacuum) == pytest.approx(20000.0 + 1.0 / (2 * G_STANDARD), rel=1e-15)


# --------------------------------------------------------------------------------------
# Omega_gamma

@pytest.mark.parametrize("lat, az, expected", [
    (0.0, 90.0, EARTH_ROTATION_RATE),          # eastward from the equator: the Earth rate
    (0.0, 270.0, -EARTH_ROTATION_RATE),        # westward: retrograde
    (0.0, 0.0, 0.0),                           # due north: polar plane
    (60.0, 90.0, 0.5 * EARTH_ROTATION_RATE),   # cos 60 deg = 1/2
    (-28.5, 90.0, EARTH_ROTATION_RATE * math.cos(math.radians(28.5))),
    (90.0, 123.0, 0.0),                        # at the pole every plane is polar
])
def test_omega_gamma(lat, az, expected):
    m = default_mission("ssto")
    m = m.replace(start=dataclasses.replace(m.start, latitude_deg=lat, azimuth_deg=az))
    assert m.omega_gamma == pytest.approx(expected, rel=1e-12, abs=1e-20)


def test_omega_gamma_equator_east_is_earth_rate():
    assert default_mission("ssto").omega_gamma == pytest.approx(7.2921e-5, rel=1e-5)


def test_omega_gamma_zero_without_rotation():
    assert default_mission("f4").omega_gamma == 0.0  # flat Earth
    m = default_mission("ssto")
    m = m.replace(start=dataclasses.replace(m.start, latitude_deg=None, azimuth_deg=None))
    assert m.omega_gamma == 0.0  # spherical, but no launch latitude/azimuth given


# --------------------------------------------------------------------------------------
# Round trips, construction, normalisation

VARIANTS = {
    "energy": {"end": {"energy_m": 24000.0}},
    "speed": {"end": {"altitude_m": 15000.0, "speed_m_s": 420.0, "flight_path_angle_deg": 5.0}},
    "no_limits": {"limits": None},
    "K": {"K_kg_m3": 12.5},
}


@pytest.mark.parametrize("name", ["f4", "ssto"])
@pytest.mark.parametrize("variant", [None, *VARIANTS])
def test_round_trip(tmp_path, name, variant):
    doc = copy.deepcopy(BASE[name])
    if variant is not None:
        for key, value in VARIANTS[variant].items():
            if value is None:
                doc.pop(key, None)
            else:
                doc[key] = value
    m = Mission.from_dict(doc, source="x")
    d = m.to_dict()
    assert Mission.from_dict(d) == m
    assert Mission.from_dict(copy.deepcopy(d)).to_dict() == d
    path = tmp_path / "m.toml"
    path.write_text(dumps(d), encoding="utf-8")
    back = load_mission(path)
    assert back == m and back.source == str(path)
    assert all(type(v) in (str, bool, float) for sec in d.values()
               for v in (sec.values() if isinstance(sec, dict) else [sec]))


def test_direct_construction_validates_and_normalises():
    m = Mission("f4", Start(100, 136, 0, 19030), End("point", altitude_m=20000, mach=1), flat_earth=True)
    assert type(m.start.altitude_m) is float and type(m.end.mach) is float
    assert m.end.flight_path_angle_deg == 0.0 and m.source == "<mission>"
    with pytest.raises(MissionError, match=r"^<mission>: start\.mass_kg=-5\.0: expected a mass in kg > 0$"):
        Mission("f4", Start(100.0, 136.0, 0.0, -5.0), End("energy", energy_m=2e4), flat_earth=True)
    with pytest.raises(MissionError, match=r"^<mission>: end\.kind='energy': expected 'point' for the keys given"):
        Mission("f4", Start(100.0, 136.0, 0.0, 1.0), End("energy", altitude_m=2e4, mach=1.0), flat_earth=True)
    with pytest.raises(MissionError, match=r"^<mission>: end\.kind='climb': expected one of 'point', 'energy'"):
        Mission("f4", Start(100.0, 136.0, 0.0, 1.0), End("climb", energy_m=2e4), flat_earth=True)
    with pytest.raises(MissionError, match=r"^here: start=\{'altitude_m': 1\.0\}: expected a Start"):
        Mission("f4", {"altitude_m": 1.0}, End("energy", energy_m=2e4), source="here")
    with pytest.raises(MissionError, match=r"f4\.toml: limits\.max_mach=-1\.0: expected a Mach number > 0$"):
        default_mission("f4").replace(limits=Limits(max_mach=-1.0))
    with pytest.raises(MissionError, match=r"f4\.toml: K_kg_m3=nan: expected a finite number"):
        default_mission("f4").replace(K_kg_m3=float("nan"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.vehicle = "ssto"


def test_replace_keeps_source_and_revalidates():
    m = default_mission("f4")
    r = m.replace(K_kg_m3=3.0)
    assert r.K_kg_m3 == 3.0 and r.source == m.source and m.K_kg_m3 == 0.0
    with pytest.raises(MissionError, match=r"f4\.toml: start\.speed_m_s=0\.0: expected a speed in m/s > 0"):
        m.replace(start=dataclasses.replace(m.start, speed_m_s=0.0))


# --------------------------------------------------------------------------------------
# Files that are not missions

def test_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(MissionError, match=rf"^{path}: no such mission file$"):
        load_mission(path)


def test_directory(tmp_path):
    with pytest.raises(MissionError, match="is a directory"):
        load_mission(tmp_path)


@pytest.mark.parametrize("content, fragment", [
    ("vehicle = \n", "not a TOML file (Invalid value"),
    ("this is not toml at all\n", "not a TOML file"),
    (b"\xff\xfe\x00binary", "not a TOML file (not UTF-8 text"),
    ("[start]\n[start]\n", "not a TOML file"),
])
def test_not_toml(tmp_path, content, fragment):
    path = tmp_path / "bad.toml"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    with pytest.raises(MissionError) as info:
        load_mission(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: ") and fragment in msg and "\n" not in msg


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root reads a file without permissions")
def test_unreadable(tmp_path):
    path = tmp_path / "locked.toml"
    path.write_text(dumps(BASE["f4"]), encoding="utf-8")
    path.chmod(0)
    try:
        with pytest.raises(MissionError, match="cannot read the mission file"):
            load_mission(path)
    finally:
        path.chmod(0o600)


def test_no_shipped_mission():
    with pytest.raises(MissionError, match=r"no shipped mission for vehicle 'f4_1969' \(missions ship for: f4, ssto\)"):
        default_mission("f4_1969")


def test_not_a_table():
    with pytest.raises(MissionError, match=r"^src: mission=\[1, 2\]: expected a table"):
        Mission.from_dict([1, 2], source="src")


# --------------------------------------------------------------------------------------
# Bad missions: (base, mutation, key path, fragment of the message)

def setv(dotted, value):
    def mutate(doc):
        *head, last = dotted.split(".")
        node = doc
        for k in head:
            node = node[k]
        node[last] = value
    return mutate


def delete(dotted):
    def mutate(doc):
        *head, last = dotted.split(".")
        node = doc
        for k in head:
            node = node[k]
        del node[last]
    return mutate


def both(*mutations):
    def mutate(doc):
        for f in mutations:
            f(doc)
    return mutate


def rename(dotted, new):
    def mutate(doc):
        *head, last = dotted.split(".")
        node = doc
        for k in head:
            node = node[k]
        node[new] = node.pop(last)
    return mutate


INF, NAN = float("inf"), float("nan")
MISSING = " is missing"

BAD = [
    # unknown keys, with the closest known key suggested
    ("f4", rename("vehicle", "vehicel"), "vehicel", "unknown key; did you mean 'vehicle'?"),
    ("f4", rename("limits", "limit"), "limit", "unknown key; did you mean 'limits'?"),
    ("f4", rename("start.mass_kg", "mass"), "start.mass", "did you mean 'mass_kg'?"),
    ("f4", setv("end.mach_number", 1.0), "end.mach_number", "unknown key"),
    ("f4", rename("limits.max_mach", "max_mach_number"), "limits.max_mach_number", "did you mean 'max_mach'?"),
    ("ssto", rename("start.azimuth_deg", "azimuth"), "start.azimuth", "did you mean 'azimuth_deg'?"),
    ("f4", setv("flat_earth_model", True), "flat_earth_model", "did you mean 'flat_earth'?"),
    # missing sections and fields
    ("f4", delete("start"), "start" + MISSING, "expected the [start] table"),
    ("f4", delete("end"), "end" + MISSING, "expected the [end] table"),
    ("f4", delete("vehicle"), "vehicle" + MISSING, "expected the name of the vehicle"),
    ("f4", delete("start.mass_kg"), "start.mass_kg" + MISSING, "a [start] needs altitude_m, speed_m_s, mass_kg"),
    ("f4", delete("start.speed_m_s"), "start.speed_m_s" + MISSING, "a [start] needs"),
    ("f4", setv("start", 5), "start", "expected a table ([start] section)"),
    # wrong types
    ("f4", setv("start.altitude_m", "100"), "start.altitude_m", "expected a number: an altitude in m"),
    ("f4", setv("start.speed_m_s", True), "start.speed_m_s", "expected a number: a speed in m/s"),
    ("f4", setv("end.mach", False), "end.mach", "expected a number: a Mach number"),
    ("f4", setv("flat_earth", "yes"), "flat_earth", "expected true or false"),
    ("f4", setv("vehicle", ""), "vehicle", "expected a non-empty string"),
    ("f4", setv("vehicle", 4), "vehicle", "expected a non-empty string"),
    # non-finite numbers
    ("f4", setv("start.mass_kg", NAN), "start.mass_kg", "expected a finite number (no NaN or infinity)"),
    ("ssto", setv("start.azimuth_deg", INF), "start.azimuth_deg", "expected a finite number"),
    ("f4", setv("limits.min_altitude_m", -INF), "limits.min_altitude_m", "expected a finite number"),
    ("f4", setv("end", {"energy_m": NAN}), "end.energy_m", "expected a finite number (no NaN or infinity)"),
    ("f4", setv("end.mach", INF), "end.mach", "expected a finite number"),
    # ranges
    ("f4", setv("start.mass_kg", -1.0), "start.mass_kg", "expected a mass in kg > 0"),
    ("f4", setv("start.mass_kg", 0), "start.mass_kg", "expected a mass in kg > 0"),
    ("f4", setv("start.speed_m_s", 0.0), "start.speed_m_s", "expected a speed in m/s > 0"),
    ("f4", setv("start.altitude_m", -600.0), "start.altitude_m", "expected an altitude from -500 to 1e+06 m"),
    ("f4", setv("end.altitude_m", 2.0e6), "end.altitude_m", "expected an altitude from -500 to 1e+06 m"),
    ("f4", setv("start.flight_path_angle_deg", 90.5), "start.flight_path_angle_deg",
     "expected a flight path angle from -90 to 90 deg"),
    ("f4", setv("end.flight_path_angle_deg", -95.0), "end.flight_path_angle_deg", "from -90 to 90 deg"),
    ("ssto", setv("start.latitude_deg", 91.0), "start.latitude_deg", "expected a latitude from -90 to 90 deg"),
    ("f4", setv("end.mach", 0.0), "end.mach", "expected a Mach number > 0"),
    ("f4", both(delete("end.mach"), setv("end.speed_m_s", -3.0)), "end.speed_m_s", "expected a speed in m/s > 0"),
    ("ssto", setv("end.orbit_altitude_m", 0.0), "end.orbit_altitude_m", "expected an orbit altitude in m > 0"),
    ("ssto", setv("end.orbit_altitude_m", -5.0), "end.orbit_altitude_m", "> 0"),
    ("ssto", setv("end.orbit_altitude_m", 2.0e6), "end.orbit_altitude_m", "at most 1e+06 m"),
    ("f4", setv("limits.max_mach", 0.0), "limits.max_mach", "expected a Mach number > 0"),
    ("f4", setv("K_kg_m3", -1.0), "K_kg_m3", "expected a fuel-volume weight >= 0 kg/m^3"),
    # latitude and azimuth: both or neither, and not on a flat Earth
    ("ssto", delete("start.azimuth_deg"), "start.azimuth_deg" + MISSING, "give both or neither"),
    ("ssto", delete("start.latitude_deg"), "start.latitude_deg" + MISSING, "give both or neither"),
    ("ssto", setv("flat_earth", True), "start.latitude_deg", "a flat Earth does not rotate"),
    ("f4", setv("start.azimuth_deg", 90.0), "start.azimuth_deg", "a flat Earth does not rotate"),
    ("ssto", both(setv("flat_earth", True), delete("start.latitude_deg"), delete("start.azimuth_deg")),
     "end.orbit_altitude_m", "a flat Earth has no orbits"),
    # the kind of end
    ("f4", setv("end", {}), "end", "expected exactly one kind of end"),
    ("ssto", setv("end.energy_m", 3.0e6), "end", "several kinds of end (energy, orbit)"),
    ("f4", setv("end.orbit_altitude_m", 1.0e5), "end", "several kinds of end (point, orbit)"),
    ("f4", setv("end.speed_m_s", 295.0), "end.mach", "expected speed_m_s or mach, not both"),
    ("f4", delete("end.mach"), "end.speed_m_s or end.mach" + MISSING, "a target point needs speed_m_s or mach"),
    ("f4", delete("end.altitude_m"), "end.altitude_m" + MISSING, "a target point needs altitude_m"),
    ("f4", setv("end", {"energy_m": 3.0e4, "flight_path_angle_deg": 0.0}), "end.flight_path_angle_deg",
     "only a target point takes a flight path angle; energy_m stands alone"),
    # the end must lie above the start in energy
    ("f4", setv("end", {"energy_m": 500.0}), "end.energy_m", "end energy 500 m is not above the start energy 1042.534 m"),
    ("f4", setv("end", {"altitude_m": 50.0, "speed_m_s": 100.0}), "end",
     "end energy 559.8581 m is not above the start energy 1042.534 m"),
    ("ssto", setv("start.speed_m_s", 9000.0), "end.orbit_altitude_m", "is not above the start energy"),
    # path limits the start or the end already break (issue 17): both keys and values named
    ("f4", setv("end.altitude_m", 50.0), "end.altitude_m",
     "expected an end at or above limits.min_altitude_m=100.0 m: the flight would have to end below its own altitude limit"),
    ("f4", setv("limits.min_altitude_m", 25000.0), "start.altitude_m",
     "expected a start at or above limits.min_altitude_m=25000.0 m: the flight would start below its own altitude limit"),
    ("f4", setv("limits.min_altitude_m", 100.5), "start.altitude_m", "at or above limits.min_altitude_m=100.5 m"),
    ("ssto", setv("limits", {"min_altitude_m": 5.0e5}), "start.altitude_m", "limits.min_altitude_m=500000.0 m"),
    ("ssto", both(setv("start.altitude_m", 1.2e5), setv("start.speed_m_s", 7000.0), setv("limits", {"min_altitude_m": 1.1e5})),
     "end.orbit_altitude_m", "expected an end at or above limits.min_altitude_m=110000.0 m"),
    ("f4", setv("limits.max_mach", 0.3), "limits.max_mach",
     "expected a Mach limit at or above the start's Mach 0.4 (start.speed_m_s=135.964 at start.altitude_m=100.0, US76): "
     "the flight would start above its own Mach limit"),
    ("f4", setv("limits.max_mach", 0.9), "limits.max_mach",
     "expected a Mach limit at or above the end's Mach 1 (end.mach=1.0): the flight would have to end above its own Mach limit"),
    ("f4", both(delete("end.mach"), setv("end.speed_m_s", 600.0)), "limits.max_mach",
     "at or above the end's Mach 2.033"),
    ("ssto", setv("limits", {"max_mach": 0.2}), "limits.max_mach", "at or above the start's Mach 0.440845 (start.speed_m_s=150.0 at start.altitude_m=10.0, US76)"),
]


@pytest.mark.parametrize("base, mutate, key, fragment", BAD, ids=[f"{b}-{k}-{i}" for i, (b, _, k, _) in enumerate(BAD)])
def test_bad_mission(tmp_path, base, mutate, key, fragment):
    doc = copy.deepcopy(BASE[base])
    mutate(doc)
    path = tmp_path / "bad.toml"
    path.write_text(dumps(doc), encoding="utf-8")
    for source, call in ((str(path), lambda: load_mission(path)),
                         ("dict", lambda: Mission.from_dict(copy.deepcopy(doc), source="dict"))):
        with pytest.raises(MissionError) as info:
            call()
        msg = str(info.value)
        head = f"{source}: {key}"
        assert msg.startswith(head), msg
        assert key.endswith(MISSING) or msg[len(head)] == "=", msg  # the value follows the key path
        assert fragment in msg, msg
        assert "\n" not in msg
        assert isinstance(info.value, ValueError)


def test_enough_bad_cases():
    assert len(BAD) >= 25


@pytest.mark.parametrize("limits", [Limits(min_altitude_m=100.0, max_mach=1.0), Limits(min_altitude_m=100.0),
                                    Limits(max_mach=1.0), Limits(min_altitude_m=-1.0e9, max_mach=1.0e9)])
def test_limits_the_start_and_end_keep_are_accepted(limits):
    """On the limit is not over it: the f4 starts at 100 m (Mach 0.4000) and ends at 20 km, Mach 1."""
    m = default_mission("f4")
    assert m.replace(limits=limits).limits == limits


# --------------------------------------------------------------------------------------
# Input paths that are not regular files, through the command line in a real process


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")
def test_cli_refuses_fifos_and_devices_at_once(tmp_path):
    """``--mission`` or ``--sizing`` naming a FIFO used to wait for a writer for ever, and
    ``/dev/zero`` to be read until memory ran out: one process (a timeout, so that a
    regression fails instead of hanging) runs the commands, each exits 2 with one line."""
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    runs = [["fly", "f4", "--mission", str(fifo)], ["close", "ssto", "--sizing", str(fifo)],
            ["vehicle", "show", str(fifo)], ["fly", "f4", "--mission", "/dev/zero"], ["info", str(fifo)],
            ["fly", "/dev/zero"]]
    script = ("import sys\nfrom eclimb import cli\n"
              f"for argv in {runs!r}:\n"
              "    print(cli.main(argv), flush=True)\n"
              "    print('---', file=sys.stderr, flush=True)\n")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=180, cwd=tmp_path)
    assert result.stdout.split() == ["2"] * len(runs), result.stderr
    errors = result.stderr.split("---\n")[:-1]
    expected = [f"{fifo}: is a FIFO (named pipe), not a regular file; expected a mission file",
                f"{fifo}: is a FIFO (named pipe), not a regular file; expected a sizing file",
                f"{fifo}: is a FIFO (named pipe), not a regular file; expected a vehicle file",
                "/dev/zero: is a character device, not a regular file; expected a mission file"]
    expected = [f"eclimb: error: {text}: a regular file of at most 1 MiB" for text in expected] + [
        f"eclimb: error: {fifo}: is a FIFO (named pipe), not a regular file; expected a table file (netCDF)",
        "eclimb: error: /dev/zero: is a character device, not a regular file; expected a table file (netCDF)"]
    assert [e.strip() for e in errors] == expected
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe.toml"]
