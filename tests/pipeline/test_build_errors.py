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
