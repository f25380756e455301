"""open_table's checks: each malformed table is refused with one line naming the file,
the variable or attribute, the value and what was expected.

Each case copies the shipped ``f4.nc`` in memory, breaks one thing and writes it into
``tmp_path``; the untouched copy must still open (the checks refuse nothing valid).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

import eclimb
from eclimb.runtime.errors import TableError
from eclimb.runtime.table import check_table


@pytest.fixture(scope="module")
def f4_table():
    return eclimb.open_table("f4")


def _write(ds: xr.Dataset, tmp_path, name: str = "table.nc"):
    path = tmp_path / name
    ds.to_netcdf(path)
    return path


def _refused(path, *fragments: str) -> str:
    with pytest.raises(TableError) as info:
        eclimb.open_table(path)
    message = str(info.value)
    assert message.splitlines() == [message]
    assert message.startswith(f"{path}: ")
    for fragment in fragments:
        assert fragment in message, message
    return message


def _first_valid(ds: xr.Dataset, branch: int) -> tuple:
    return (branch, *np.argwhere(ds["valid"].values[branch] > 0)[0])


def _set(ds: xr.Dataset, name: str, node: tuple, value) -> xr.Dataset:
    out = ds.copy(deep=True)
    values = out[name].values.copy()
    values[node] = value
    out[name] = (out[name].dims, values, out[name].attrs)
    return out


def test_an_unchanged_copy_opens(f4_table, tmp_path):
    table = eclimb.open_table(_write(f4_table, tmp_path))
    assert table.sizes == f4_table.sizes


@pytest.mark.parametrize("name, branch, value", [("V", 0, np.nan), ("alpha", 1, np.nan), ("P_over_Phi", 0, np.inf),
                                                 ("h", 1, -np.inf), ("fuel_flow", 0, np.nan)])
def test_not_finite_where_valid(f4_table, tmp_path, name, branch, value):
    node = _first_valid(f4_table, branch)
    path = _write(_set(f4_table, name, node, value), tmp_path)
    e, m = f4_table.energy.values[node[1]], f4_table.mass.values[node[2]]
    _refused(path, f"variable {name!r} is {value!r} at branch={branch}, energy={e:.6g}, mass={m:.6g}, K=0,",
             "where valid=1; expected a finite value wherever valid is 1")


def test_nan_where_not_valid_is_fine(f4_table, tmp_path):
    """Nodes without an optimum (valid 0) hold NaN: that is the format."""
    invalid = np.argwhere(f4_table["valid"].values == 0)
    assert invalid.size
    assert np.isnan(f4_table["V"].values[tuple(invalid[0])])
    eclimb.open_table(_write(_set(f4_table, "h", tuple(invalid[0]), np.inf), tmp_path))


@pytest.mark.parametrize("axis, index, value, expected", [
    ("energy", 3, np.nan, "axis 'energy' has nan at index 3; expected finite values"),
    ("mass", 0, -np.inf, "axis 'mass' has -inf at index 0; expected finite values"),
    ("energy", 4, 100.0, "axis 'energy' has 100.0 at index 4 after "),
    ("mass", 2, 15500.0, "axis 'mass' has 15500.0 at index 2 after 15500.0; expected strictly increasing values"),
])
def test_bad_axis(f4_table, tmp_path, axis, index, value, expected):
    values = f4_table[axis].values.copy()
    values[index] = value
    _refused(_write(f4_table.assign_coords({axis: values}), tmp_path), expected)


def test_missing_axis_coordinate(f4_table, tmp_path):
    """Without its coordinate a dimension would read as 0, 1, 2, ...: refused."""
    _refused(_write(f4_table.drop_vars("mass"), tmp_path), "variable 'mass' (the mass axis) is missing")


@pytest.mark.parametrize("value, shown", [(1, "table_format=1;"), (3, "table_format=3;"), ("2", "table_format='2';"),
                                          ("one", "table_format='one';"), (1.5, "table_format=1.5;")])
def test_table_format(f4_table, tmp_path, value, shown):
    ds = f4_table.copy()
    ds.attrs = {**ds.attrs, "table_format": value}
    _refused(_write(ds, tmp_path), shown, "expected 2, the format this eclimb reads")


def test_table_format_as_float_opens(f4_table, tmp_path):
    ds = f4_table.copy()
    ds.attrs = {**ds.attrs, "table_format": 2.0}
    eclimb.open_table(_write(ds, tmp_path))


def test_a_directory(tmp_path):
    folder = tmp_path / "table.nc"
    folder.mkdir()
    _refused(folder, "is a directory, not a table file")


# --------------------------------------------------------------------------------------
# Issue 17: the same checks on a table in memory (check_table), variants of the corpus's
# cases (tests/data/bad/cases.toml runs one of each family through the CLI)


def _damaged(f4_table, how: str) -> xr.Dataset:
    """A deep copy of the shipped f4 table without its path, broken one way."""
    ds = f4_table.copy(deep=True)
    del ds.attrs["path"]
    kind, _, arg = how.partition(":")
    if kind == "attr":
        key, value = arg.split("=", 1)
        ds.attrs[key] = json.loads(value)
    elif kind == "config":
        key, value = arg.split("=", 1)
        config = json.loads(ds.attrs["build_config"])
        *outer, last = key.split(".")
        node = config
        for k in outer:
            node = node[k]
        node[last] = json.loads(value)
        ds.attrs["build_config"] = json.dumps(config)
    elif kind == "drop":
        ds = ds.drop_vars(arg)
    elif kind == "reverse":
        ds = ds.assign_coords({arg: ds[arg].values[::-1].copy()})
    elif kind == "axis":
        axis, index, value = arg.split(",")
        values = ds[axis].values.copy()
        values[int(index)] = float(value)
        ds = ds.assign_coords({axis: values})
    elif kind == "transpose":
        name, dims = arg.split("=")
        ds[name] = ds[name].transpose(*dims.split(","))
    elif kind == "fill":
        name, value = arg.split("=")
        ds[name] = ds[name].copy(data=np.full(ds[name].shape, float(value)).astype(ds[name].dtype))
    else:
        raise ValueError(how)
    return ds


_SHA = "50e85d46bad3e05f2418ee700dab73df39e36dc8eabb54c6f78a0d94b9a209ee"


@pytest.mark.parametrize("how, fragments", [
    # the transition axes
    ("drop:n2", ["variable 'n2' (the n2 axis) is missing"]),
    ("reverse:n2", ["axis 'n2' has ", " at index 1 after ", "expected strictly increasing values"]),
    ("axis:n1,0,nan", ["axis 'n1' has nan at index 0; expected finite values"]),
    ("axis:n2,2,inf", ["axis 'n2' has inf at index 2; expected finite values"]),
    ("axis:n1,0,-0.2", ["variable 'transition_n1' is ", "n1=-0.2", "expected -0.2 from the n1, n2 axes"]),
    ("axis:n2,2,2.7", ["variable 'transition_n2' is ", "n2=2.7", "expected 2.7 from the n1, n2 axes"]),
    ("axis:n1,2,1.0", ["axis 'n1' has 1.0 at index 2; expected load factors below 1"]),
    ("axis:n2,0,1.0", ["axis 'n2' has 1.0 at index 0; expected load factors above 1"]),
    # the layout
    ("transpose:transition_n1=jump,n2,n1,mass,K", ["variable 'transition_n1' has dimensions ('jump', 'n2', 'n1', "
                                                   "'mass', 'K'); expected ('jump', 'n1', 'n2', 'mass', 'K')"]),
    ("transpose:jump_E=mass,jump,K", ["variable 'jump_E' has dimensions ('mass', 'jump', 'K')"]),
    ("transpose:jump_count=K,mass", ["variable 'jump_count' has dimensions ('K', 'mass'); expected ('mass', 'K')"]),
    ("transpose:valid=energy,branch,mass,K", ["variable 'valid' has dimensions"]),
    ("fill:h=nan", ["variable 'h' is nan at branch=0, energy=", "where valid=1"]),
    ("fill:valid=2", ["variable 'valid' is 2 at branch=0, energy=", "expected 0 or 1"]),
    ("fill:jump_kind=3", ["variable 'jump_kind' is 3 at jump=0, mass=", "expected 0 (no jump), 1 (dive) or 2 (climb)"]),
    ("fill:jump_kind=0", ["variable 'jump_kind' is 0 at jump=0", "where jump_E=", "expected 1 (dive) or 2 (climb)"]),
    ("fill:best_n1=0.6", ["variable 'best_n1' is 0.6 (best_n2 ", "expected a pair the table flies there"]),
    ("fill:transition_status=1", ["variable 'best_n1' is ", "expected a pair the table flies there"]),
    # attributes of the wrong type or value
    ("attr:objective=\"Fuel\"", ["objective='Fuel'; expected one of 'fuel', 'time'"]),
    ("attr:objective=[1, 2]", ["objective=", "expected one of 'fuel', 'time'"]),
    ("config:objective=\"fuel\"", ["objective='time'; expected 'fuel', the objective build_config records"]),
    ("attr:build_config=\"{energy: 500}\"", ["build_config='{energy: 500}' is not JSON", "expected a JSON object"]),
    ("attr:build_config=\"\\\"a string\\\"\"", ["build_config='\"a string\"'; expected a JSON object"]),
    ("attr:build_config=3", ["build_config=3; expected a JSON object (the build's settings) as text"]),
    ("config:vehicle_source=5", ["build_config vehicle_source=5; expected a file's path (text)"]),
    ("config:earth=\"flat\"", ["build_config earth='flat'; expected a JSON object"]),
    ("config:earth.model=\"spherical\"", ["earth_model='flat'; expected 'spherical', the earth model build_config"]),
    ("config:earth.omega_gamma=\"0\"", ["build_config earth omega_gamma='0'; expected a finite number or null"]),
    ("config:earth.omega_gamma=7.29e-05", ["omega_gamma=0.0; expected 7.29e-05, the omega_gamma build_config records"]),
    ("attr:earth_model=\"Flat\"", ["earth_model='Flat'; expected one of 'flat', 'spherical'"]),
    ("attr:earth_model=0", ["earth_model=0; expected one of 'flat', 'spherical'"]),
    ("attr:omega_gamma=\"7.29e-05\"", ["omega_gamma='7.29e-05'; expected one finite number"]),
    ("attr:omega_gamma=true", ["omega_gamma=True; expected one finite number"]),
    ("attr:latitude_deg=\"north\"", ["latitude_deg='north'; expected one finite number"]),
    ("attr:azimuth_deg=null", ["azimuth_deg=None; expected one finite number"]),
    ("attr:vehicle_sha256=\"" + _SHA.upper() + "\"", ["vehicle_sha256='50E85D46", "expected 64 lowercase hexadecimal"]),
    ("attr:vehicle_sha256=\"" + _SHA + "0\"", ["vehicle_sha256='50e85d46", "expected 64 lowercase hexadecimal"]),
    ("attr:vehicle_sha256=12345", ["vehicle_sha256=12345; expected 64 lowercase hexadecimal digits"]),
    ("attr:vehicle=\"../vehicles/f4.toml\"", ["vehicle='../vehicles/f4.toml'; expected a vehicle's name (letters, "
                                              "digits, '_' and '-'), not a file's path"]),
    ("attr:vehicle=\"f4.toml\"", ["vehicle='f4.toml'; expected a vehicle's name"]),
    ("attr:vehicle=\"\"", ["vehicle=''; expected a vehicle's name"]),
    ("attr:vehicle=4", ["vehicle=4; expected a vehicle's name"]),
    ("attr:vehicle=\"f4\\u001b[2J\"", ["vehicle='f4\\x1b[2J'; expected a vehicle's name"]),
    ("attr:history=5", ["history=5; expected text"]),
    ("attr:table_format=\"2\"", ["table_format='2'; expected 2"]),
])
def test_refused_in_memory(f4_table, how, fragments):
    ds = _damaged(f4_table, how)
    with pytest.raises(TableError) as info:
        check_table(ds)
    message = str(info.value)
    assert message.splitlines() == [message] and message.startswith("<table>: "), message
    for fragment in fragments:
        assert fragment in message, message


def test_a_copy_checks_and_is_remembered(f4_table, monkeypatch):
    """check_table runs once per Dataset: again only when a variable or an attribute is
    replaced (or with again=True)."""
    import eclimb.runtime.table as table_module

    calls = []
    real = table_module._check_content
    monkeypatch.setattr(table_module, "_check_content", lambda p, ds: calls.append(p) or real(p, ds))
    ds = f4_table.copy(deep=True)
    assert check_table(ds) is ds and check_table(ds) is ds
    assert len(calls) == 1
    check_table(f4_table)  # opened by open_table: checked there
    assert len(calls) == 1
    ds["h"] = ds["h"].copy(data=np.full(ds["h"].shape, np.nan))  # a variable replaced: checked again
    with pytest.raises(TableError, match="variable 'h' is nan"):
        check_table(ds)
    ds2 = f4_table.copy(deep=True)
    check_table(ds2)
    ds2.attrs["objective"] = "distance"  # an attribute changed: checked again
    with pytest.raises(TableError, match="objective='distance'"):
        check_table(ds2)
    n = len(calls)
    check_table(f4_table, again=True)
    assert len(calls) == n + 1
    with pytest.raises(TypeError, match=r"^table='f4': expected an energy-state table \(xarray.Dataset; got str\)$"):
        check_table("f4")


@pytest.fixture
def no_flying(monkeypatch):
    """A flight that starts is an error: the table must be refused before."""
    import eclimb.runtime.flight as flight

    def refuse(*args, **kwargs):
        raise AssertionError("started flying: the table was not refused first")

    monkeypatch.setattr(flight, "_record", refuse)


@pytest.mark.parametrize("entry", ["fly", "fly_batch", "Guidance", "Guidance_vehicle", "close_vehicle", "lookup",
                                   "transition_arcs"])
def test_every_entry_point_checks_a_table_in_memory(f4_table, no_flying, entry):
    """h and V NaN everywhere (valid as it was): refused by each entry point that takes a
    Dataset, not flown to finite numbers."""
    ds = f4_table.copy(deep=True)
    for name in ("h", "V"):
        ds[name] = ds[name].copy(data=np.full(ds[name].shape, np.nan))
    calls = {
        "fly": lambda: eclimb.fly(ds),
        "fly_batch": lambda: eclimb.fly_batch(ds, [None, None], workers=1),
        "Guidance": lambda: eclimb.Guidance(ds),
        "Guidance_vehicle": lambda: eclimb.Guidance(ds, vehicle="f4"),
        "close_vehicle": lambda: eclimb.close_vehicle(ds, 1000.0, 1.0, [0.0], sizing=None),
        "lookup": lambda: eclimb.lookup(ds, 5000.0, 20000.0, 0.0),
        "transition_arcs": lambda: eclimb.transition_arcs(ds, float(ds.mass[0]), 0.0),
    }
    with pytest.raises(TableError) as info:
        calls[entry]()
    message = str(info.value)
    assert message.splitlines() == [message]
    assert message.startswith(f"{f4_table.attrs['path']}: variable 'V' is nan at branch=0, energy="), message


def test_fly_refuses_a_reversed_n1_in_memory(f4_table, no_flying):
    """The n1 axis reversed (its data not): --n1 0.3 would fly the 0.7 transitions."""
    ds = f4_table.assign_coords(n1=f4_table.n1.values[::-1].copy())
    with pytest.raises(TableError, match=r"axis 'n1' has .* after .*; expected strictly increasing values"):
        eclimb.fly(ds, None, float(f4_table.n1[0]), float(f4_table.n2[0]))


# --------------------------------------------------------------------------------------
# eclimb info prints a table's text with its control characters escaped


def test_info_escapes_the_tables_text(f4_table, tmp_path, capsys):
    """Escape sequences and line breaks in the history and the build_config grids would
    clear the screen and forge lines: shown escaped, one line each."""
    from eclimb import cli

    plain = _write(f4_table, tmp_path, "plain.nc")
    assert cli.main(["info", str(plain)]) == 0
    n_lines = len(capsys.readouterr().out.splitlines())
    ds = f4_table.copy()
    config = json.loads(ds.attrs["build_config"])
    config["energy"] = "500:30000:235\nvehicle     ssto (forged)"
    config["settings"] = {"note\u2028x": "\x1b]0;title\x07"}
    history = "built\x1b[2J\x1b[H\rvehicle     forged\u202e\u0085end\t."
    ds.attrs = {**ds.attrs, "history": history, "build_config": json.dumps(config, ensure_ascii=False)}
    path = _write(ds, tmp_path, "escapes\x1b[31m.nc")
    assert cli.main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert len(lines) == n_lines
    assert all(c == "\n" or c.isprintable() for c in out), repr(out)
    assert lines[0] == f"table       {tmp_path}/escapes\\x1b[31m.nc"
    assert r"built       built\x1b[2J\x1b[H\rvehicle     forged\u202e\x85end\t." in lines
    assert r"(500:30000:235\nvehicle     ssto (forged))" in out
    assert not any(line.startswith("vehicle     ssto") or line.startswith("vehicle     forged") for line in lines)


def test_printable():
    from eclimb.cli import _printable

    assert _printable("plain text, é, ü, 1 2") == "plain text, é, ü, 1 2"
    assert _printable("a\x1b[2Jb\nc\r\td\x00\x7f") == r"a\x1b[2Jb\nc\r\td\x00\x7f"
    assert _printable("\u202e\u2028\u2029\u00a0\ufeff") == r"\u202e\u2028\u2029\xa0\ufeff"
