"""User-input errors of ``eclimb build`` and ``eclimb info``: one line, exit 2, no file left.

Every bad input must print exactly one line ``eclimb: error: ...`` on stderr (no
traceback), return exit status 2 and leave nothing in the output folder (neither the
table nor a ``.*.tmp`` file of an interrupted write). Most cases run ``eclimb.cli.main``
in-process; one runs the command in a subprocess to prove that no traceback escapes.
Where a vehicle is needed it is f4 with ``--quick``, so that a case that builds by
mistake stays fast.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

import eclimb
from eclimb.cli import main


def _one_error_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}:\n{err}"
    assert lines[0].startswith("eclimb: error: "), err
    assert "Traceback" not in err
    return lines[0]


# (arguments after "build", a substring the message must contain)
BAD_BUILDS = {
    "unknown vehicle": (["nosuch"], "vehicle 'nosuch' is neither a shipped vehicle"),
    "missing vehicle file": (["{tmp}/no_such_dir/vehicle.toml"], "no_such_dir/vehicle.toml: no such vehicle file"),
    "negative K": (["f4", "--K", "-1"], "K=-1.0 kg/m3 must be a finite number >= 0"),
    "negative K grid": (["f4", "--K=-5:10:3"], "K=-5.0 kg/m3 must be a finite number >= 0"),
    "mass out of range": (["f4", "--mass", "1000"],
                          "m=1000.0 kg is outside the mass range of vehicle 'f4': expected 13000 to 28000 kg"),
    "empty energy grid": (["f4", "--energy", "1000:2000:0"], "--energy '1000:2000:0': N=0 must be at least 1"),
    "reversed energy grid": (["f4", "--energy", "2000:1000:5"],
                             "--energy '2000:1000:5': STOP must be greater than START"),
    "non-numeric energy grid": (["f4", "--energy", "a:b:c"], "--energy 'a:b:c': expected START:STOP:N"),
    "unreachable energy": (["f4", "--energy", "1000:500000:5"],
                           "--energy '1000:500000:5': the grid reaches 500000 m, beyond what vehicle 'f4' can reach"),
    "non-positive energy": (["f4", "--energy", "0:1000:3"], "--energy '0:1000:3': energies must be > 0 m"),
    "energy list not increasing": (["f4", "--energy", "3000,2000"],
                                   "--energy '3000,2000': values must be strictly increasing"),
    "latitude beyond the pole": (["f4", "--latitude", "95"], "latitude=95.0 deg: expected a number from -90 to 90"),
    "flat Earth with latitude": (["f4", "--flat-earth", "--latitude", "10"],
                                 "--flat-earth cannot be combined with --latitude"),
    # issue 17: grids that cannot be held, or a table that could not be flown
    "grid too large to hold": (["f4", "--energy", "500:30000:1000000000"],
                               "--energy '500:30000:1000000000' x default --mass '13000:28000:3' x default --K '0': "
                               "1000000000 x 3 x 1 = 3e+09 (energy, mass, K) nodes, a table of 592.3 GiB"),
    "mass grid too large to hold": (["f4", "--energy", "6000:9000:3", "--mass", "13000:28000:2000000000"],
                                    "= 6e+09 (energy, mass, K) nodes, a table of 1185 GiB"),
    "one energy": (["f4", "--energy", "12000"],
                   "--energy '12000': axis 'energy' has 1 node (12000 m); expected at least 2 to fly "
                   "(a flight changes its energy)"),
    "one energy of a range": (["f4", "--energy", "6000:9000:1"], "--energy '6000:9000:1': axis 'energy' has 1 node"),
    "one mass": (["f4", "--energy", "6000:9000:3", "--mass", "19030"],
                 "--mass '19030': axis 'mass' has 1 node (19030 kg); expected at least 2 to fly (a flight burns fuel)"),
    "mass out of range names --mass": (["f4", "--mass", "13000,99000"], "--mass '13000,99000': m=99000.0 kg is outside"),
    "default energy beyond the given masses": (
        ["f4", "--mass", "27000,28000"],
        "the default energy grid of vehicle 'f4', '500:30000:60' (set --energy to choose another): the grid reaches "
        "30000 m, beyond what vehicle 'f4' can reach"),
}


@pytest.mark.parametrize("args, message", list(BAD_BUILDS.values()), ids=list(BAD_BUILDS))
def test_bad_build_input_is_one_line_and_leaves_no_file(tmp_path, capsys, args, message):
    argv = ["build"] + [a.replace("{tmp}", str(tmp_path)) for a in args] + ["--quick", "--out", str(tmp_path / "t.nc")]
    assert main(argv) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert message in line
    assert os.listdir(tmp_path) == []


def test_unreachable_scheduler_fails_fast(tmp_path, capsys):
    t0 = time.perf_counter()
    status = main(["build", "f4", "--quick", "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path / "t.nc")])
    elapsed = time.perf_counter() - t0
    assert status == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "scheduler 'tcp://127.0.0.1:1' is unreachable" in line
    assert elapsed < 10.0, f"took {elapsed:.1f} s to give up on the scheduler"
    assert os.listdir(tmp_path) == []


def test_out_folder_that_does_not_exist(tmp_path, capsys):
    out = tmp_path / "no_such_folder" / "t.nc"
    assert main(["build", "f4", "--quick", "--out", str(out)]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert f"folder {str(out.parent)!r} does not exist" in line
    assert os.listdir(tmp_path) == []


def test_objective_choice_is_rejected_by_argparse(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        main(["build", "f4", "--quick", "--objective", "speed", "--out", str(tmp_path / "t.nc")])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "objective" in err
    assert "Traceback" not in err
    assert os.listdir(tmp_path) == []


def test_no_traceback_from_the_command(tmp_path):
    """The real command line: one error line on stderr, nothing on stdout, exit 2, no file."""
    proc = subprocess.run([sys.executable, "-m", "eclimb.cli", "build", "f4", "--quick", "--energy", "a:b:c",
                           "--out", str(tmp_path / "t.nc")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    line = _one_error_line(proc.stderr)
    assert "--energy 'a:b:c'" in line
    assert proc.stdout == ""
    assert os.listdir(tmp_path) == []


# --------------------------------------------------------------------------------------
# eclimb info and open_table on bad files

@pytest.fixture(scope="module")
def small_table():
    return eclimb.build_table("f4", quick=True, local_scheduler="synchronous", energy="500:30000:20")


def test_info_on_a_file_that_is_not_netcdf(tmp_path, capfd):
    path = tmp_path / "x.nc"
    path.write_text("this is not a netCDF file\n")
    assert main(["info", str(path)]) == 2
    out, err = capfd.readouterr()
    line = _one_error_line(err)
    assert f"{path}: not a readable netCDF table" in line
    assert out == ""


def test_info_on_a_missing_file(tmp_path, capfd):
    path = tmp_path / "missing.nc"
    assert main(["info", str(path)]) == 2
    out, err = capfd.readouterr()
    line = _one_error_line(err)
    assert f"{path}: no such table file" in line
    assert out == ""


@pytest.mark.slow
def test_info_on_a_truncated_table(tmp_path, capfd, small_table):
    path = eclimb.write_table(small_table, tmp_path / "full.nc")
    assert main(["info", str(path)]) == 0  # the whole file is a good table
    capfd.readouterr()
    data = path.read_bytes()
    cut = tmp_path / "cut.nc"
    cut.write_bytes(data[: len(data) // 2])
    assert main(["info", str(cut)]) == 2
    out, err = capfd.readouterr()  # capfd: HDF5 diagnostics written by C code would show here too
    line = _one_error_line(err)
    assert f"{cut}: not a readable netCDF table" in line
    assert out == ""


@pytest.mark.slow
def test_open_table_names_a_missing_variable(tmp_path, small_table):
    path = tmp_path / "no_jump_E.nc"
    small_table.drop_vars("jump_E").to_netcdf(path)
    with pytest.raises(eclimb.TableError, match="variable 'jump_E' is missing"):
        eclimb.open_table(path)


# --------------------------------------------------------------------------------------
# Issue 17: the defaults blamed as defaults, the memory cap, --out checked first


def _narrow_f4(tmp_path):
    """A modified copy of the shipped f4 (the same name, so the f4 default grids) whose
    mass range ends at 22 t: the default mass grid (to 28 t) does not fit it."""
    src = eclimb.load_vehicle("f4").source
    text = open(src, encoding="utf-8").read()
    old = 'maximum = { value = 28000.0'
    assert text.count(old) == 1
    path = tmp_path / "narrow" / "f4.toml"
    path.parent.mkdir()
    path.write_text(text.replace(old, 'maximum = { value = 22000.0'), encoding="utf-8")
    return path


def test_a_default_grid_is_blamed_as_the_vehicles_default(tmp_path, capsys):
    vehicle = _narrow_f4(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    assert main(["build", str(vehicle), "--quick", "--energy", "6000:9000:3", "--out", str(out / "t.nc")]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert line == ("eclimb: error: the default mass grid of vehicle 'f4', '13000:28000:3' (set --mass to choose "
                    "another): m=28000.0 kg is outside the mass range of vehicle 'f4': expected 13000 to 22000 kg")
    assert "--mass '" not in line
    assert os.listdir(out) == []


def test_the_memory_cap_follows_the_machine(tmp_path, capsys, monkeypatch):
    """A grid that fits a large machine is refused on a small one, before any work."""
    import eclimb.pipeline.build as build

    monkeypatch.setattr(build, "memory_bytes", lambda: 2**30)  # a 1 GiB machine
    monkeypatch.setattr(build, "reachable_energy", lambda *a, **k: pytest.fail("work started"))
    n = (2**30 // build.BUILD_MEMORY_FACTOR) // build.TABLE_BYTES_PER_NODE // 3 + 1  # just over, with 3 masses
    argv = ["build", "f4", "--quick", "--energy", f"500:30000:{n}", "--out", str(tmp_path / "t.nc")]
    assert main(argv) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert f"{n} x 3 x 1 = " in line and "expected at most 0.25 GiB of table on this machine (1 GiB of memory)" in line
    with pytest.raises(ValueError, match=r"use coarser grids"):
        eclimb.build_table("f4", quick=True, energy=f"500:30000:{n}")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("name, message", [
    ("t.txt", "--out '{out}': expected a .nc file (a table is netCDF), got '.txt' suffix"),
    ("table", "--out '{out}': expected a .nc file (a table is netCDF), got no suffix"),
    ("t.nc.tmp", "got '.tmp' suffix"),
])
def test_out_must_be_a_nc_file(tmp_path, capsys, monkeypatch, name, message):
    import eclimb.pipeline.build as build

    monkeypatch.setattr(build, "default_build", lambda v: pytest.fail("the build started"))
    out = tmp_path / name
    assert main(["build", "f4", "--quick", "--out", str(out)]) == 2
    assert message.format(out=out) in _one_error_line(capsys.readouterr().err)
    assert os.listdir(tmp_path) == []


def test_out_that_is_a_directory(tmp_path, capsys, monkeypatch):
    import eclimb.pipeline.build as build

    monkeypatch.setattr(build, "default_build", lambda v: pytest.fail("the build started"))
    folder = tmp_path / "tables.nc"
    folder.mkdir()
    for out in (folder, tmp_path):
        assert main(["build", "f4", "--quick", "--out", str(out)]) == 2
        assert f"--out {str(out)!r}: is a directory; expected a table file's path" in \
            _one_error_line(capsys.readouterr().err)
    assert os.listdir(folder) == []


def test_out_in_a_folder_that_cannot_be_written(tmp_path, capsys, monkeypatch):
    import eclimb.pipeline.build as build

    monkeypatch.setattr(build, "default_build", lambda v: pytest.fail("the build started"))
    ro = tmp_path / "read_only"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        writable = os.access(ro, os.W_OK)  # root writes anyway: then the probe is made to fail
        if writable:
            def refuse(*args, **kwargs):
                raise PermissionError(13, "Permission denied")

            monkeypatch.setattr(build.tempfile, "mkstemp", refuse)
        out = ro / "t.nc"
        assert main(["build", "f4", "--quick", "--out", str(out)]) == 2
        line = _one_error_line(capsys.readouterr().err)
        assert line == f"eclimb: error: --out {str(out)!r}: folder {str(ro)!r} is not writable (Permission denied)"
        assert os.listdir(ro) == []
    finally:
        ro.chmod(0o755)


def test_write_table_checks_its_path(tmp_path):
    table = eclimb.open_table("f4")
    with pytest.raises(ValueError, match=r"^path='.*t\.txt': expected a \.nc file"):
        eclimb.write_table(table, tmp_path / "t.txt")
    with pytest.raises(ValueError, match=r"^path='.*': is a directory"):
        eclimb.write_table(table, tmp_path)
    assert os.listdir(tmp_path) == []
