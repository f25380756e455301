"""``eclimb fly`` with overrides and grids of them: a study, its table, its files, its refusals."""

from __future__ import annotations

import csv

import pytest
import xarray as xr

from eclimb import cli


def _run(capsys, *argv):
    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_an_override_flies_that_mission(capsys):
    rc, out, err = _run(capsys, "fly", "f4", "--mass", "18000", "--K", "0")
    assert rc == 0, err
    assert "with --mass 18000 --K 0" in out and "status      ok" in out


def test_a_refused_override_names_the_option(capsys):
    rc, out, err = _run(capsys, "fly", "f4", "--mass", "1e9")
    assert rc == 2 and out == ""
    assert err.strip() == "eclimb: error: --mass 1000000000: outside the table's masses 13000..28000 kg"
    rc, out, err = _run(capsys, "fly", "f4", "--mass", "17000:19000:x")
    assert rc == 2 and "--mass '17000:19000:x': expected START:STOP:N" in err


def test_a_study_prints_a_line_per_point_and_writes_it(capsys, tmp_path):
    nc, table = tmp_path / "study.nc", tmp_path / "study.csv"
    rc, out, err = _run(capsys, "fly", "f4", "--mass", "17000,19000", "--end-altitude", "15000:20000:2",
                        "--trajectories", "--out", str(nc))
    assert rc == 0, err
    lines = out.splitlines()
    assert "--mass (2) x --end-altitude (2) = 4 points: 4 ok" in out
    rows = [line for line in lines if line.rstrip().endswith("  ok")]
    assert len(rows) == 4 and rows[0].split()[:2] == ["17000", "15000"]
    with xr.open_dataset(nc) as ds:
        assert dict(ds.status.sizes) == {"mass": 2, "end_altitude": 2} and "h" in ds and "t" in ds.coords
        assert ds.mass.attrs["units"] == "kg" and "eclimb fly f4 --mass" in ds.attrs["history"]
    rc, out, err = _run(capsys, "fly", "f4", "--mass", "10,19000", "--out", str(table))
    assert rc == 1, err  # a point refused
    assert "[1] error: --mass 10: outside the table's masses" in out
    with open(table) as f:
        body = list(csv.reader(line for line in f if not line.startswith("#")))
    assert body[0][:2] == ["point (unitless)", "mass (kg)"] and body[0][-1] == "status"
    assert len(body) == 3 and body[2][-1] == "ok" and body[1][-1].startswith("error: --mass 10")


@pytest.mark.parametrize("extra, message", [
    (["--plot", "x.png"], "--plot 'x.png': draws one flight; a study flies 2 points"),
    (["--trajectories", "--out", "x.csv"], "a CSV file holds one row per point"),
])
def test_a_study_refuses_what_needs_one_flight(capsys, tmp_path, monkeypatch, extra, message):
    monkeypatch.chdir(tmp_path)
    rc, out, err = _run(capsys, "fly", "f4", "--mass", "17000,19000", *extra)
    assert rc == 2 and message in err, err
