"""``eclimb fly``: the summary, the trajectory files, the figure and the refusals.

``eclimb.cli.main`` runs in-process (capsys reads its output): faster than a subprocess,
and the same code path as the console script.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import eclimb
from eclimb import cli

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def f4_rows():
    """Rows of the F-4 standard flight, flown with the API."""
    return eclimb.fly("f4").sizes["t"]


@pytest.fixture
def out_dir(tmp_path):
    d = tmp_path / "out"
    d.mkdir()
    return d


def _one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("eclimb: error: "), err
    assert "Traceback" not in err
    return lines[0]


def test_fly_csv(out_dir, capsys, f4_rows):
    path = out_dir / "x.csv"
    assert cli.main(["fly", "f4", "--out", str(path)]) == 0
    out = capsys.readouterr().out
    assert "status      ok" in out
    assert f"wrote       {path}" in out
    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]  # the summary and the phase legend
    header = lines[0].rstrip("\n")
    assert header.startswith("t (s),h (m),")
    names = header.split(",")
    assert names[-1] == "phase" and "V (m/s)" in names and "fuel_used (kg)" in names
    data = np.loadtxt(lines, delimiter=",", skiprows=1, usecols=range(len(names) - 1))  # phase: labels
    assert data.shape == (f4_rows, len(names) - 1)
    assert "# history: " in path.read_text() and f"(eclimb fly f4 --out {path})" in path.read_text()
    assert data[0, 0] == 0.0 and np.all(np.diff(data[:, 0]) >= 0)  # (see test_flight: time_is_increasing)
    assert abs(data[-1, 1] - 20000.0) < 50.0  # arrives at the target altitude
    assert sorted(os.listdir(out_dir)) == ["x.csv"]  # no temporary file left


def test_fly_netcdf(out_dir, capsys, f4_rows):
    path = out_dir / "x.nc"
    assert cli.main(["fly", "f4", "--out", str(path)]) == 0
    assert "status      ok" in capsys.readouterr().out
    with xr.open_dataset(path) as ds:
        assert ds.attrs["status"] == "ok"
        assert ds.sizes["t"] == f4_rows
        assert ds["h"].attrs["units"] == "m"
        assert abs(float(ds.h[-1]) - 20000.0) < 50.0
    assert sorted(os.listdir(out_dir)) == ["x.nc"]


def test_fly_plot(out_dir, capsys):
    pytest.importorskip("matplotlib")
    path = out_dir / "a.png"
    assert cli.main(["fly", "ssto", "--plot", str(path)]) == 0
    assert "status      ok" in capsys.readouterr().out
    assert path.stat().st_size > 1000
    with open(path, "rb") as f:
        assert f.read(8) == PNG_MAGIC
    assert sorted(os.listdir(out_dir)) == ["a.png"]


def test_cost_has_its_units(capsys):
    assert cli.main(["fly", "f4"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("cost "))
    assert line.split()[2] == "s" and line.endswith(" s)")  # the f4 flies for time


def test_n1_n2_with_track_refused(out_dir, capsys):
    assert cli.main(["fly", "f4", "--transitions", "track", "--n1", "0.5", "--n2", "2", "--out",
                     str(out_dir / "x.nc")]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert "--n1/--n2" in line and "--transitions track" in line
    assert os.listdir(out_dir) == []


def test_broken_pipe_is_quiet(capsys, monkeypatch):
    """eclimb ... | head: the reader has gone; no traceback and no error line."""
    class Gone:
        def write(self, text):
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self):
            pass

    monkeypatch.setattr(sys, "stdout", Gone())
    assert cli.main(["vehicles"]) == 141
    assert capsys.readouterr().err == ""


def test_broken_pipe_of_the_console_script():
    proc = subprocess.Popen([sys.executable, "-m", "eclimb.cli", "vehicle", "show", "ssto"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()  # before it writes
    err = proc.stderr.read()
    assert proc.wait(timeout=60) == 141 and err == b""


def test_bad_out_suffix(out_dir, capsys):
    path = out_dir / "x.txt"
    assert cli.main(["fly", "f4", "--out", str(path)]) == 2
    captured = capsys.readouterr()
    line = _one_line_error(captured.err)
    assert "--out" in line and "x.txt" in line
    assert captured.out == ""
    assert not path.exists()
    assert os.listdir(out_dir) == []


def test_n1_without_n2(out_dir, capsys):
    assert cli.main(["fly", "f4", "--n1", "0.5", "--out", str(out_dir / "x.nc")]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert "n1" in line and "n2" in line
    assert os.listdir(out_dir) == []


def test_missing_mission_file(out_dir, tmp_path, capsys):
    missing = tmp_path / "no_such_mission.toml"
    assert cli.main(["fly", "f4", "--mission", str(missing), "--out", str(out_dir / "x.csv")]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert "no_such_mission.toml" in line
    assert os.listdir(out_dir) == []


def test_mission_for_another_vehicle(out_dir, capsys):
    f4_mission = eclimb.default_mission("f4").source
    assert cli.main(["fly", "ssto", "--mission", f4_mission, "--out", str(out_dir / "x.csv")]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert "vehicle" in line and "f4" in line and "ssto" in line
    assert os.listdir(out_dir) == []


def test_write_failure_leaves_no_file(out_dir, capsys, monkeypatch):
    """An error while the trajectory is written: the temporary file is removed, and the
    target is not created."""
    def fail(ds, path):
        with open(path, "w") as f:
            f.write("partial")
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(cli, "_write_csv", fail)
    path = out_dir / "x.csv"
    assert cli.main(["fly", "f4", "--out", str(path)]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert "disk full" in line
    assert os.listdir(out_dir) == []


def test_debug_shows_the_traceback(out_dir):
    with pytest.raises(ValueError, match="--out"):
        cli.main(["--debug", "fly", "f4", "--out", str(out_dir / "x.txt")])
