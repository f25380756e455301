"""The bad-input corpus: every case of ``tests/data/bad/cases.toml``, through the CLI and the API.

Per case and per entry point of its kind (``[uses.<kind>]`` in the manifest):

* the API raises exactly the class the manifest names, with a message of one line that
  contains the file's path and every fragment listed (field, value, expectation);
* the CLI (``eclimb.cli.main`` in-process; capfd, so text written by C code, such as
  HDF5 diagnostics, would show too) exits 2 with exactly one line on stderr, starting
  ``eclimb: error:``, nothing on stdout and no traceback; with ``--debug`` the same
  exception propagates; and the ``--out`` folder is left empty (no output, no
  temporary file);
* ``build`` and ``fly`` are made to refuse to start (an AssertionError, which the CLI
  does not catch), so each refusal is shown to come before any building or flying.

Entry points a case lists under ``passes`` must succeed instead. A few cases
(``subprocess = true``) also run as real processes, one through the console script.
The table cases are generated from the shipped ``f4.nc`` into a temporary folder: no
binary file is committed.
"""

from __future__ import annotations

import functools
import os
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import eclimb
from eclimb import cli

DATA = Path(__file__).resolve().parent / "data" / "bad"
MANIFEST = tomllib.loads((DATA / "cases.toml").read_text(encoding="utf-8"))
CASES = MANIFEST["case"]
USES = MANIFEST["uses"]
KINDS = ("vehicle", "mission", "table")
ERRORS = {"VehicleFileError": eclimb.VehicleFileError, "MissionError": eclimb.MissionError,
          "TableError": eclimb.TableError}
API = {"load_vehicle": eclimb.load_vehicle, "load_mission": eclimb.load_mission, "open_table": eclimb.open_table,
       "fly": lambda *args: eclimb.fly(*args)}  # eclimb.fly is imported on first use (numba)
PREFIX = "eclimb: error: "
STARTED = "started building or flying"


def _uses(case: dict) -> list[tuple[str, str]]:
    uses = USES[case["kind"]]
    return [("cli", use) for use in uses["cli"]] + [("api", use) for use in uses["api"]]


def _short(use: str) -> str:
    return use.split("(")[0] if "(" in use else "-".join(w for w in use.split() if not w.startswith(("{", "-")))


def _params():
    for case in CASES:
        passes = set(case.get("passes", ()))
        for how, use in _uses(case):
            ok = use in passes
            yield pytest.param(case, how, use, ok, id=f"{case['id']}|{how}:{_short(use)}{'|passes' if ok else ''}")


# --------------------------------------------------------------------------------------
# Fixtures


@pytest.fixture(autouse=True)
def refuse_to_start(monkeypatch):
    """Building and flying fail loudly: a bad input must be refused before either starts."""
    import eclimb.pipeline.build as build
    import eclimb.runtime.flight as flight

    def refuse(*args, **kwargs):
        raise AssertionError(f"{STARTED}: the input was not refused first")

    monkeypatch.setattr(build, "default_build", refuse)
    monkeypatch.setattr(flight, "_record", refuse)


@functools.lru_cache(maxsize=1)
def _source_table(src: Path) -> xr.Dataset:
    """The shipped table the cases are made from, read once (each case copies it)."""
    with xr.open_dataset(src) as f:
        return f.load()


def _make_table(spec: dict, src: Path, path: Path) -> None:
    """One generated table case (the `make` methods listed in the manifest's header)."""
    how = spec["how"]
    if how == "truncate":
        data = src.read_bytes()
        path.write_bytes(data[: len(data) // 2])
        return
    if how == "empty":
        path.write_bytes(b"")
        return
    if how == "directory":
        path.mkdir()
        return
    ds = _source_table(src).copy(deep=True)
    if how == "drop":
        ds = ds.drop_vars(spec["variable"])
    elif how == "drop_attr":
        del ds.attrs[spec["attr"]]
    elif how == "set_attr":
        ds.attrs[spec["attr"]] = spec["value"]
    elif how == "set_axis":
        values = ds[spec["axis"]].values.copy()
        values[spec["index"]] = spec["value"]
        ds = ds.assign_coords({spec["axis"]: values})
    elif how == "where_valid":
        da = ds[spec["variable"]]
        assert da.dims == ds["valid"].dims == ("branch", "energy", "mass", "K")
        node = (spec["branch"], *np.argwhere(ds["valid"].values[spec["branch"]] > 0)[0])
        values = da.values.copy()
        values[node] = spec["value"]
        ds[spec["variable"]] = (da.dims, values, da.attrs)
    elif how == "reverse":  # the coordinate's values in reverse order, the data as it was
        ds = ds.assign_coords({spec["axis"]: ds[spec["axis"]].values[::-1].copy()})
    elif how == "transpose":
        ds[spec["variable"]] = ds[spec["variable"]].transpose(*spec["dims"])
    elif how == "fill":  # every value of each variable
        for name in ([spec["variable"]] if isinstance(spec["variable"], str) else spec["variable"]):
            ds[name] = ds[name].copy(data=np.full(ds[name].shape, spec["value"], dtype=ds[name].dtype))
    elif how == "rename_dim":
        ds = ds.rename_dims({spec["dim"]: spec["to"]})
    elif how == "set_config":  # build_config (JSON) with `key` (dotted: earth.model) set to `value`
        import json

        config = json.loads(ds.attrs["build_config"])
        *outer, last = spec["key"].split(".")
        node = config
        for key in outer:
            node = node[key]
        node[last] = spec["value"]
        ds.attrs["build_config"] = json.dumps(config, sort_keys=True)
    else:
        raise ValueError(f"cases.toml: unknown make method {how!r}")
    ds.to_netcdf(path)


@pytest.fixture(scope="session")
def case_files(tmp_path_factory) -> dict[str, Path]:
    """Case id -> the path its entry points are given (generated tables in a temporary folder)."""
    folder = tmp_path_factory.mktemp("bad_tables")
    src = Path(str(resources.files("eclimb.tables").joinpath("f4.nc")))
    files = {}
    for case in CASES:
        if "make" in case:
            files[case["id"]] = folder / Path(case["file"]).name
            _make_table(case["make"], src, files[case["id"]])
        else:
            files[case["id"]] = DATA / case["file"]
    return files


@pytest.fixture
def out(tmp_path) -> Path:
    folder = tmp_path / "out"
    folder.mkdir()
    return folder


# --------------------------------------------------------------------------------------
# Helpers


def _fill(word: str, case: dict, path: Path, out: Path | None) -> str:
    return word.format(file=str(path), table=case.get("table", ""), out=str(out))


def _argv(use: str, case: dict, path: Path, out: Path) -> list[str]:
    return [_fill(word, case, path, out) for word in shlex.split(use)]


def _call(use: str, case: dict, path: Path):
    name, args = re.fullmatch(r"(\w+)\((.*)\)", use).groups()
    return API[name](*(_fill(a.strip(), case, path, None) for a in args.split(",")))


def _check_message(message: str, case: dict, path: Path) -> None:
    assert message.splitlines() == [message] and message.strip() == message, f"not one line: {message!r}"
    assert str(path) in message, f"the message does not name the file {path}: {message!r}"
    for fragment in case["fragments"]:
        assert fragment in message, f"{fragment!r} not in {message!r}"


def _one_error_line(err: str) -> str:
    assert "Traceback" not in err, err
    lines = err.splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {err!r}"
    assert lines[0].startswith(PREFIX), err
    return lines[0][len(PREFIX):]


# --------------------------------------------------------------------------------------
# The manifest itself


def test_manifest_is_complete_and_consistent():
    ids = [c["id"] for c in CASES]
    assert len(ids) == len(set(ids)), "duplicate case ids"
    assert len(CASES) >= 40
    for kind in KINDS:
        assert sum(c["kind"] == kind for c in CASES) >= 10, kind
    listed = set()
    for c in CASES:
        assert c["kind"] in KINDS and c["error"] in ERRORS, c["id"]
        assert c["id"] == f"{c['kind']}/{Path(c['file']).stem}", c["id"]
        assert c["fragments"] and Path(c["file"]).name in c["fragments"], c["id"]
        known = {use for _, use in _uses(c)}
        assert set(c.get("passes", ())) < known, f"{c['id']}: passes must name some, not all, of {sorted(known)}"
        path = DATA / c["file"]
        if "make" in c:
            assert c["kind"] == "table" and not path.exists(), c["id"]
        elif c.get("missing"):
            assert not path.exists(), f"{c['id']}: {path} must not exist"
        else:
            assert path.is_file(), f"{c['id']}: {path} is missing"
            listed.add(path)
        if "base" in c:
            listed.add(DATA / c["base"])
        if c["kind"] == "mission":
            assert c["table"] in ("f4", "ssto"), c["id"]
    committed = {p for p in DATA.rglob("*") if p.is_file() and p.name != "cases.toml"}
    assert committed == listed, f"files not in the manifest: {sorted(map(str, committed - listed))}"
    assert not any(p.read_bytes().startswith((b"CDF", b"\x89HDF")) for p in committed), "a netCDF file is committed"


@pytest.mark.parametrize("base", sorted({c["base"] for c in CASES if c["kind"] == "vehicle" and "base" in c}))
def test_vehicle_bases_are_valid(base, out):
    """Each vehicle case is its base with one fault: the base itself loads and reaches the build."""
    eclimb.load_vehicle(DATA / base)
    with pytest.raises(AssertionError, match=STARTED):  # past every check, into the build
        cli.main(["build", str(DATA / base), "--quick", "--out", str(out / "table.nc")])


@pytest.mark.parametrize("base, table", sorted({(c["base"], c["table"]) for c in CASES
                                                 if c["kind"] == "mission" and "base" in c}))
def test_mission_bases_are_valid(base, table):
    """The mission bases load and pass every check against their table (the flight is not flown)."""
    assert eclimb.load_mission(DATA / base).vehicle == table
    with pytest.raises(AssertionError, match=STARTED):
        eclimb.fly(table, DATA / base)


# --------------------------------------------------------------------------------------
# Every case, every entry point


@pytest.mark.parametrize("case, how, use, passes", list(_params()))
def test_bad_input(case, how, use, passes, case_files, out, capfd):
    path = case_files[case["id"]]
    error = ERRORS[case["error"]]
    if how == "api":
        if passes:
            _call(use, case, path)
            return
        with pytest.raises(error) as info:
            _call(use, case, path)
        assert type(info.value) is error, f"{type(info.value).__name__}: {info.value}"
        _check_message(str(info.value), case, path)
        return

    argv = _argv(use, case, path, out)
    status = cli.main(argv)
    captured = capfd.readouterr()
    assert "Traceback" not in captured.out + captured.err
    if passes:
        assert status == 0, captured.err
        assert captured.err == "" and str(path) in captured.out
        return
    assert status == 2
    _check_message(_one_error_line(captured.err), case, path)
    assert captured.out == ""
    assert os.listdir(out) == []

    with pytest.raises(error) as info:  # --debug: the exception itself, with its traceback
        cli.main(["--debug", *argv])
    assert type(info.value) is error
    _check_message(str(info.value), case, path)
    assert os.listdir(out) == []


# --------------------------------------------------------------------------------------
# Real processes, for a few representative cases


SUBPROCESS_CASES = [c for c in CASES if c.get("subprocess")]


def _first_failing_cli_use(case: dict) -> str:
    return next(use for how, use in _uses(case) if how == "cli" and use not in case.get("passes", ()))


def _run(command: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=DATA)


@pytest.mark.parametrize("case", SUBPROCESS_CASES, ids=[c["id"] for c in SUBPROCESS_CASES])
def test_bad_input_in_a_process(case, case_files, out):
    path = case_files[case["id"]]
    argv = _argv(_first_failing_cli_use(case), case, path, out)
    result = _run([sys.executable, "-m", "eclimb.cli", *argv])
    assert result.returncode == 2, result.stderr
    _check_message(_one_error_line(result.stderr), case, path)
    assert result.stdout == ""
    assert os.listdir(out) == []


def test_console_script_and_debug(case_files, out):
    """The ``eclimb`` console script: one line without ``--debug``, the traceback with it."""
    script = Path(sys.executable).with_name("eclimb")
    script = str(script) if script.is_file() else shutil.which("eclimb")
    if script is None:
        pytest.skip("the eclimb console script is not installed")
    case = SUBPROCESS_CASES[0]
    path = case_files[case["id"]]
    argv = _argv(_first_failing_cli_use(case), case, path, out)
    result = _run([script, *argv])
    assert result.returncode == 2, result.stderr
    _check_message(_one_error_line(result.stderr), case, path)
    result = _run([script, "--debug", *argv])
    assert result.returncode == 1
    assert "Traceback (most recent call last)" in result.stderr
    assert f"{case['error']}: " in result.stderr.splitlines()[-1]
    assert os.listdir(out) == []
