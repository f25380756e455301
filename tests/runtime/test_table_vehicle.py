"""The vehicle a table is flown with (runtime/table_vehicle.py: ``table_vehicle``; ``Guidance``),
and the axes a table needs to be flown.

A table records the vehicle file it was built from (``build_config["vehicle_source"]``)
and that vehicle's sha256. Flown without an explicit vehicle, it uses that file while it
is unchanged, else the shipped vehicle of the table's name; ``vehicle=`` (CLI
``--vehicle``) gives it one, still checked against the sha256.

The tables are quick F-4 builds on a short grid (800 m to 6 km of energy, no jump; about
2 s each), flown on a short climb from the F-4 standard start (E about 1.04 km) to an
energy of 5 km (about 30 s of flight, 260 kg of fuel, inside the tables' 18 t to 20 t).
"""

from __future__ import annotations

import json
import re
import shutil
import sys
from pathlib import Path

import pytest
import xarray as xr

import eclimb
from eclimb import cli
from eclimb.runtime.guide import Guidance
from eclimb.runtime.table_vehicle import table_vehicle

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

#: The short grid: energies around the short climb, two masses around the start's.
GRID = {"energy": "800:6000:14", "mass": "18000,20000", "K": "0"}

#: The end of the short climb. [m]
END_ENERGY = 5000.0


def _f4_text(**changes: str) -> str:
    """The shipped f4 vehicle file with lines replaced: ``key=new line`` for each
    ``^key = ...`` line (each must occur once)."""
    text = Path(eclimb.load_vehicle("f4").source).read_text()
    for key, line in changes.items():
        text, count = re.subn(rf"^{key} = .*$", line, text, flags=re.M)
        assert count == 1, key
    return text


def _build(path: Path, **grid) -> xr.Dataset:
    """A quick table of the vehicle file ``path`` on the F-4's flat Earth, minimum time,
    written beside it (``<stem>.nc``) and opened again, as a user would fly it."""
    table = eclimb.build_table(str(path), quick=True, objective="time", flat_earth=True,
                               **{**GRID, **grid}, local_scheduler="synchronous", progress=False)
    out = path.with_suffix(".nc")
    eclimb.write_table(table, out)
    return eclimb.open_table(out)


def _mission(vehicle: str, **top) -> dict:
    """The F-4 standard mission as a dict, for ``vehicle``, ending at END_ENERGY."""
    with open(eclimb.default_mission("f4").source, "rb") as f:
        doc = tomllib.load(f)
    doc.update(vehicle=vehicle, end={"energy_m": END_ENERGY}, **top)
    return doc


def _assert_flown(ds, vehicle) -> None:
    assert ds.attrs["status"] == "ok"
    assert ds.attrs["vehicle_sha256"] == vehicle.sha256
    assert ds.attrs["vehicle_source"] == vehicle.source
    assert abs(ds.attrs["end_error_energy"]) < 1.0  # the climb stops on its end energy
    assert ds.attrs["final_time"] > 10.0 and ds.attrs["fuel_used"] > 50.0  # it climbed, burning fuel


# --------------------------------------------------------------------------------------
# Fixtures: each table built once per module


@pytest.fixture(scope="module")
def myf4(tmp_path_factory):
    """A renamed copy of the shipped f4 file ("myf4", not shipped), its table, and a
    second copy of the file elsewhere (the same vehicle: the same sha256)."""
    folder = tmp_path_factory.mktemp("myf4")
    path = folder / "myf4.toml"
    path.write_text(_f4_text(name='name = "myf4"'))
    table = _build(path)
    copy = tmp_path_factory.mktemp("copy") / "another_name.toml"
    shutil.copy(path, copy)
    return path, table, copy


@pytest.fixture(scope="module")
def f4_variant(tmp_path_factory):
    """A copy of the shipped f4 that keeps the name "f4" with a lower Mach limit (1.8 → 1.6,
    far above the short climb's Mach 0.7 or so), and its table."""
    path = tmp_path_factory.mktemp("f4_variant") / "f4.toml"
    path.write_text(_f4_text(mach_max='mach_max = { value = 1.6, units = "1", source = "a test variant" }'))
    return path, _build(path)


# --------------------------------------------------------------------------------------
# (a) A vehicle that is not shipped


def test_a_table_of_a_vehicle_that_is_not_shipped_flies_with_its_recorded_file(myf4):
    path, table, _ = myf4
    vehicle = eclimb.load_vehicle(path)
    assert json.loads(table.attrs["build_config"])["vehicle_source"] == str(path)
    assert "myf4" not in eclimb.shipped_vehicles()
    assert table_vehicle(table).sha256 == vehicle.sha256
    _assert_flown(eclimb.fly(table, _mission("myf4")), vehicle)


@pytest.mark.parametrize("how", ["Vehicle", "path", "Guidance"])
def test_an_explicit_vehicle_is_used_as_given(myf4, how):
    path, table, copy = myf4
    vehicle = eclimb.load_vehicle(copy)
    if how == "Vehicle":
        ds = eclimb.fly(table, _mission("myf4"), vehicle=vehicle)
    elif how == "path":
        ds = eclimb.fly(table, _mission("myf4"), vehicle=str(copy))
    else:
        ds = Guidance(table, vehicle=copy).fly(_mission("myf4"))
    _assert_flown(ds, vehicle)  # the copy, not the recorded file
    assert ds.attrs["vehicle_source"] == str(copy)


def test_fly_batch_takes_the_vehicle(myf4):
    _, table, copy = myf4
    b = eclimb.fly_batch(table, [_mission("myf4"), _mission("f4")], vehicle=copy, workers=1)
    assert str(b.status.values[0]) == "ok"
    assert str(b.status.values[1]).startswith("error:") and "the table is for vehicle 'myf4'" in str(b.status.values[1])


def test_a_guidance_has_one_vehicle(myf4):
    """The vehicle is found once and kept; a name that is not the table's is refused,
    and so is a second vehicle for a Guidance that has one."""
    path, table, copy = myf4
    gd = Guidance(table)
    assert gd.vehicle() is gd.vehicle("myf4")
    assert gd.vehicle().source == str(path)
    with pytest.raises(eclimb.MissionError, match=r"^vehicle='f4': the table is for vehicle 'myf4'$"):
        gd.vehicle("f4")
    with pytest.raises(ValueError, match=r"the table is a Guidance, which has its vehicle already"):
        eclimb.fly(gd, _mission("myf4"), vehicle=copy)


def test_the_mission_must_name_the_tables_vehicle(myf4):
    _, table, copy = myf4
    with pytest.raises(eclimb.MissionError, match=r"^<mission>: vehicle='f4': the table is for vehicle 'myf4'$"):
        eclimb.fly(table, _mission("f4"), vehicle=copy)


# --------------------------------------------------------------------------------------
# (b) The recorded file gone


def test_a_table_whose_vehicle_file_is_gone(tmp_path, myf4):
    src, _, copy = myf4
    path = tmp_path / "myf4.toml"
    shutil.copy(src, path)
    table = _build(path)
    sha = table.attrs["vehicle_sha256"]
    path.unlink()
    with pytest.raises(eclimb.TableError) as info:
        eclimb.fly(table, _mission("myf4"))
    message = str(info.value)
    assert message == (f"{table.attrs['path']}: vehicle='myf4' is not a shipped vehicle, and the file it was built "
                       f"from, {path}, no longer exists: pass its vehicle file (sha256 {sha[:16]}...) as vehicle= "
                       "(eclimb fly/close: --vehicle)")
    _assert_flown(eclimb.fly(table, _mission("myf4"), vehicle=copy), eclimb.load_vehicle(copy))


def test_a_recorded_file_changed_since(tmp_path, myf4):
    """The recorded file is there but is another vehicle now: named in the message."""
    src, table, _ = myf4
    changed = table.copy()
    path = tmp_path / "myf4.toml"
    path.write_text(src.read_text().replace('name = "myf4"', 'name = "myf5"'))
    config = json.loads(changed.attrs["build_config"])
    changed.attrs["build_config"] = json.dumps({**config, "vehicle_source": str(path)})
    with pytest.raises(eclimb.TableError, match=rf"the file it was built from, {re.escape(str(path))}, is now "
                                                r"vehicle 'myf5' with sha256 [0-9a-f]{16}\.\.\., not the table's"):
        eclimb.fly(changed, _mission("myf4"))


def test_a_kept_guidance_sees_its_vehicle_file_change(tmp_path, monkeypatch):
    """fly() keeps the Guidance of a table between calls (runtime/prepared.py) with the
    vehicle it found, only while the file it found it in is unchanged: edited into another
    vehicle after a flight, the table is refused, by its file and as a Dataset, as a fresh
    Guidance refuses it."""
    from eclimb.runtime import file_hash
    from eclimb.runtime.prepared import prepared_guidance

    monkeypatch.setattr(file_hash, "SETTLED_NS", 0)  # kept at once (in use: after 2 s unchanged)
    path = tmp_path / "myf4.toml"
    path.write_text(_f4_text(name='name = "myf4"'))
    table = _build(path)
    vehicle = eclimb.load_vehicle(path)
    for arg in (table.attrs["path"], table):
        _assert_flown(eclimb.fly(arg, _mission("myf4")), vehicle)
        assert prepared_guidance(arg)._resolved is prepared_guidance(arg)._resolved  # kept
    path.write_text(_f4_text(name='name = "myf4"', mach_max='mach_max = { value = 1.6, units = "1", source = "x" }'))
    for arg in (table.attrs["path"], table):
        with pytest.raises(eclimb.TableError, match=r"is now vehicle 'myf4' with sha256 [0-9a-f]{16}\.\.\., not the"):
            eclimb.fly(arg, _mission("myf4"))


# --------------------------------------------------------------------------------------
# (c) A modified copy of a shipped vehicle that keeps its name


def test_a_modified_copy_with_the_shipped_name_flies_from_its_file(f4_variant):
    path, table = f4_variant
    variant, shipped = eclimb.load_vehicle(path), eclimb.load_vehicle("f4")
    assert variant.name == "f4" and variant.sha256 != shipped.sha256
    _assert_flown(eclimb.fly(table, _mission("f4")), variant)


# --------------------------------------------------------------------------------------
# (d) A vehicle that is not the table's


@pytest.mark.parametrize("given", ["f4", "variant"])
def test_a_vehicle_that_is_not_the_tables_is_refused(myf4, f4_variant, given):
    _, table, _ = myf4
    vehicle = eclimb.load_vehicle("f4" if given == "f4" else f4_variant[0])
    with pytest.raises(eclimb.TableError) as info:
        eclimb.fly(table, _mission("myf4"), vehicle=vehicle)
    message = str(info.value)
    assert message == (f"{table.attrs['path']}: vehicle_sha256={table.attrs['vehicle_sha256'][:16]}...: expected "
                       f"{vehicle.sha256[:16]}..., the sha256 of vehicle 'f4' ({vehicle.source}); the table was "
                       "built for another vehicle, or another version of it: rebuild the table")
    # refused as soon as it is given, before any mission: a batch is refused whole
    with pytest.raises(eclimb.TableError, match="the sha256 of vehicle 'f4'"):
        Guidance(table, vehicle=vehicle)
    with pytest.raises(eclimb.TableError, match="the sha256 of vehicle 'f4'"):
        eclimb.fly_batch(table, [_mission("myf4")], vehicle=vehicle)


def test_a_vehicle_of_another_kind_is_refused(myf4):
    _, table, _ = myf4
    with pytest.raises(TypeError, match=r"^vehicle=3: expected a Vehicle, a vehicle file's path or a shipped "
                                        r"vehicle's name \(got int\)$"):
        Guidance(table, vehicle=3)
    with pytest.raises(eclimb.VehicleFileError, match="vehicle 'myf5' is neither a shipped vehicle"):
        Guidance(table, vehicle="myf5")


def test_a_shipped_name_whose_file_changed_is_stale(f4_variant, tmp_path):
    """The variant's table after its file is gone: the shipped f4 of the same name is
    another version, refused as stale (as a shipped table built for an older f4)."""
    src, _ = f4_variant
    path = tmp_path / "f4.toml"
    shutil.copy(src, path)
    table = _build(path)
    path.unlink()
    with pytest.raises(eclimb.TableError, match=r"the sha256 of vehicle 'f4' .*: rebuild the table$"):
        eclimb.fly(table, _mission("f4"))
    _assert_flown(eclimb.fly(table, _mission("f4"), vehicle=src), eclimb.load_vehicle(src))


# --------------------------------------------------------------------------------------
# (e) The command line


def _write_mission(folder: Path, vehicle: str) -> Path:
    lines = [f'vehicle = "{vehicle}"', "flat_earth = true", "K_kg_m3 = 0.0", "[start]", "altitude_m = 100.0",
             "speed_m_s = 135.964", "mass_kg = 19030.468", "[end]", f"energy_m = {END_ENERGY}"]
    path = folder / f"{vehicle}_short.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_cli_fly_vehicle(tmp_path, myf4, capsys):
    src, _, copy = myf4
    path = tmp_path / "myf4.toml"
    shutil.copy(src, path)
    table_path = _build(path).attrs["path"]
    mission = _write_mission(tmp_path, "myf4")
    assert cli.main(["fly", table_path, "--mission", str(mission)]) == 0  # from the recorded file
    assert "status      ok" in capsys.readouterr().out
    path.unlink()
    assert cli.main(["fly", table_path, "--mission", str(mission)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [err] and err.startswith("eclimb: error: ") and "--vehicle" in err
    out = tmp_path / "flight.nc"
    assert cli.main(["fly", table_path, "--mission", str(mission), "--vehicle", str(copy), "--out", str(out)]) == 0
    assert "status      ok" in capsys.readouterr().out
    with xr.open_dataset(out) as ds:
        assert ds.attrs["vehicle_source"] == str(copy)
    assert cli.main(["fly", table_path, "--mission", str(mission), "--vehicle", "f4"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [err] and "the sha256 of vehicle 'f4'" in err
    assert cli.main(["fly", table_path, "--vehicle", str(tmp_path / "none.toml")]) == 2
    assert "none.toml: no such vehicle file" in capsys.readouterr().err


def test_cli_close_vehicle(tmp_path, capsys):
    """``eclimb close --vehicle``: the shipped ssto table closed with a copy of its file."""
    copy = tmp_path / "ssto_copy.toml"
    shutil.copy(eclimb.load_vehicle("ssto").source, copy)
    assert cli.main(["close", "ssto", "--K", "0", "--vehicle", str(copy)]) == 0
    assert "closed" in capsys.readouterr().out
    assert cli.main(["close", "ssto", "--K", "0", "--vehicle", "f4"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [err] and "the sha256 of vehicle 'f4'" in err


# --------------------------------------------------------------------------------------
# Tables with one node on an axis


def test_a_table_with_one_mass_is_refused(myf4):
    """A flight burns fuel: with one mass node every lookup would fall outside the table."""
    src, _, _ = myf4
    table = eclimb.build_table(str(src), quick=True, objective="time", flat_earth=True,
                               **{**GRID, "mass": "19030.468"}, local_scheduler="synchronous", progress=False)
    expected = r"^<table>: axis 'mass' has 1 node \(19030\.5\); expected at least 2 to fly \(a flight burns fuel\)$"
    with pytest.raises(eclimb.TableError, match=expected):
        eclimb.fly(table, _mission("myf4"))
    with pytest.raises(eclimb.TableError, match=expected):
        Guidance(table)


def test_a_table_with_one_energy_is_refused(myf4):
    _, table, _ = myf4
    with pytest.raises(eclimb.TableError, match=r"axis 'energy' has 1 node \(800\); expected at least 2 to fly"):
        Guidance(table.isel(energy=[0]))


def test_a_table_with_one_K_flies_that_K(tmp_path, myf4):
    """One K node (as the shipped f4's K = 0): the table is that K's; another K is refused."""
    src, _, _ = myf4
    path = tmp_path / "myf4.toml"
    shutil.copy(src, path)
    table = _build(path, K="5")
    _assert_flown(eclimb.fly(table, _mission("myf4", K_kg_m3=5.0)), eclimb.load_vehicle(path))
    with pytest.raises(eclimb.MissionError) as info:
        eclimb.fly(table, _mission("myf4", K_kg_m3=0.0))
    assert str(info.value) == ("<mission>: K_kg_m3=0.0: outside the table's K 5..5 kg/m3 (the table's one K node: "
                               "it flies that K only)")


def test_a_relative_vehicle_path_is_recorded_absolute(tmp_path, monkeypatch):
    """`eclimb build myplane.toml` in the vehicle's folder: the table records the file's
    absolute path, so it flies from any working directory."""
    (tmp_path / "myf4.toml").write_text(_f4_text(name='name = "myf4"'))
    monkeypatch.chdir(tmp_path)
    table = eclimb.build_table("myf4.toml", quick=True, objective="time", flat_earth=True, **GRID,
                               local_scheduler="synchronous", progress=False)
    source = json.loads(table.attrs["build_config"])["vehicle_source"]
    assert source == str((tmp_path / "myf4.toml").resolve())
    monkeypatch.chdir(Path(eclimb.__file__).parent)
    assert table_vehicle(table).source == source


# --------------------------------------------------------------------------------------
# A table names its vehicle; it does not choose which files are read (issue 17)


@pytest.fixture
def loads(monkeypatch):
    """The arguments of every load_vehicle call of runtime/table_vehicle.py."""
    import eclimb.runtime.table_vehicle as table_vehicle_module

    calls = []
    real = table_vehicle_module.load_vehicle
    monkeypatch.setattr(table_vehicle_module, "load_vehicle", lambda arg: calls.append(str(arg)) or real(arg))
    return calls


def _with_source(table: xr.Dataset, source) -> xr.Dataset:
    out = table.copy()
    out.attrs = {**table.attrs, "build_config": json.dumps({**json.loads(table.attrs["build_config"]),
                                                            "vehicle_source": source})}
    return out


@pytest.mark.parametrize("source", ["/etc/passwd", "f4.toml", "./f4.toml", "folder.toml", "/dev/null",
                                    "/nonexistent/f4.toml"])
def test_a_recorded_source_that_is_not_an_absolute_vehicle_file_is_not_read(tmp_path, monkeypatch, loads, source):
    """The shipped f4 table recording another file: never opened (a relative path would
    resolve against the working directory, where a valid copy of f4 waits); the shipped
    f4 flies it."""
    shutil.copy(eclimb.load_vehicle("f4").source, tmp_path / "f4.toml")
    (tmp_path / "folder.toml").mkdir()
    monkeypatch.chdir(tmp_path)
    shipped = eclimb.load_vehicle("f4").source
    loads.clear()
    v = table_vehicle(_with_source(eclimb.open_table("f4"), source))
    assert v.source == shipped
    assert loads == [shipped]


def test_a_shipped_name_is_not_a_file_of_the_working_directory(tmp_path, monkeypatch, loads):
    """A table of vehicle 'f4' in a folder holding files named f4 and f4.toml: the
    shipped f4 is loaded from eclimb's folder (load_vehicle("f4") would take ./f4)."""
    table = eclimb.open_table("f4").copy()
    config = json.loads(table.attrs["build_config"])
    del config["vehicle_source"]
    table.attrs = {**table.attrs, "build_config": json.dumps(config)}
    shipped = eclimb.load_vehicle("f4").source
    (tmp_path / "f4").write_text("not a vehicle\n")
    (tmp_path / "f4.toml").write_text("not a vehicle either\n")
    monkeypatch.chdir(tmp_path)
    loads.clear()
    assert table_vehicle(table).source == shipped
    assert loads == [shipped]


def test_a_relative_recorded_source_of_a_vehicle_not_shipped_is_refused(myf4, tmp_path, monkeypatch, loads):
    """The file sits right there in the working directory, under the relative name the
    table records: still not read; the message says why and to pass --vehicle."""
    path, table, _ = myf4
    shutil.copy(path, tmp_path / "myf4.toml")
    monkeypatch.chdir(tmp_path)
    loads.clear()
    with pytest.raises(eclimb.TableError) as info:
        table_vehicle(_with_source(table, "myf4.toml"))
    message = str(info.value)
    assert message.splitlines() == [message]
    assert ("vehicle='myf4' is not a shipped vehicle, and the file it records, myf4.toml, is not an absolute path"
            in message and "as vehicle= (eclimb fly/close: --vehicle)" in message), message
    assert loads == []


def test_cli_close_refuses_a_table_naming_a_path(tmp_path, capsys):
    """`eclimb close` used to open the table's vehicle attribute as a file (/etc/passwd)."""
    table = eclimb.open_table("f4")
    table.attrs = {**table.attrs, "vehicle": "/etc/passwd"}
    del table.attrs["path"]
    path = tmp_path / "passwd_table.nc"
    table.to_netcdf(path)
    assert cli.main(["close", str(path), "--K", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [err]
    assert err == (f"eclimb: error: {path}: vehicle='/etc/passwd'; expected a vehicle's name (letters, digits, '_' "
                   "and '-'), not a file's path")
