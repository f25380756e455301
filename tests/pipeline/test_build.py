"""The table build: layout, attributes, atomic write, and the same table on a cluster."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import xarray as xr

import eclimb
from eclimb.pipeline.build import build_table, write_table

QUICK = {"energy": "6000:22000:24", "mass": "15000,22000", "local_scheduler": "synchronous", "progress": False}


@pytest.fixture(scope="module")
def f4_table():
    return build_table("f4", **QUICK)


def _data_equal(a: xr.Dataset, b: xr.Dataset) -> None:
    a = a.copy()
    b = b.copy()
    for ds in (a, b):
        ds.attrs.pop("history", None)
        ds.attrs.pop("path", None)
    xr.testing.assert_identical(a, b)


def test_layout_and_cf_attributes(f4_table):
    ds = f4_table
    assert ds.V.dims == ("branch", "energy", "mass", "K")
    assert ds.jump_E.dims == ("jump", "mass", "K")
    assert ds.sizes["branch"] == 2 and ds.sizes["K"] == 1
    for name, var in ds.variables.items():
        assert "long_name" in var.attrs, name
        if var.dtype.kind == "f":
            assert "units" in var.attrs, name
    for key in ("Conventions", "title", "history", "source", "vehicle", "vehicle_sha256", "objective",
                "build_config", "earth_model"):
        assert key in ds.attrs, key
    assert ds.attrs["vehicle_sha256"] == eclimb.load_vehicle("f4").sha256
    assert ds.attrs["earth_model"] == "flat" and ds.attrs["objective"] == "time"
    cfg = json.loads(ds.attrs["build_config"])
    assert cfg["energy"] == QUICK["energy"] and cfg["earth"]["model"] == "flat"
    # one transonic dive per column, padded layout consistent with the count
    assert np.all(ds.jump_count.values == 1)
    assert np.all(ds.jump_kind.values == 1)


def test_jump_table_agrees_with_the_grid(f4_table):
    """Below Ē branch 0 is the high (subsonic) maximum, above it the low one."""
    ds = f4_table.isel(K=0)
    for j in range(ds.sizes["mass"]):
        col = ds.isel(mass=j)
        Ebar = float(col.jump_E[0])
        e = col.energy.values
        i = np.searchsorted(e, Ebar)
        assert float(col.h.sel(branch=0)[i - 1]) > float(col.jump_h2[0]) + 1000.0
        assert float(col.h.sel(branch=0)[i]) < float(col.jump_h1[0]) - 1000.0


def test_written_table_round_trips(f4_table, tmp_path):
    path = write_table(f4_table, tmp_path / "f4.nc")
    assert sorted(os.listdir(tmp_path)) == ["f4.nc"]  # no temporary left behind
    back = eclimb.open_table(path)
    _data_equal(back, f4_table)
    with xr.open_dataset(path, engine="netcdf4") as raw:
        assert raw.V.encoding.get("zlib") is True


def test_failed_write_leaves_nothing(f4_table, tmp_path, monkeypatch):
    def boom(self, *a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        write_table(f4_table, tmp_path / "f4.nc")
    assert os.listdir(tmp_path) == []


def test_local_processes_and_threads_give_the_same_table(f4_table):
    for sched in ("processes", "threads"):
        _data_equal(build_table("f4", **{**QUICK, "local_scheduler": sched}), f4_table)


@pytest.mark.slow
def test_local_cluster_gives_the_identical_table(f4_table):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            on_cluster = build_table("f4", **{**QUICK, "scheduler": client})
            by_address = build_table("f4", **{**QUICK, "scheduler": cluster.scheduler_address})
            assert client.status == "running"  # a Client passed in stays open
    _data_equal(on_cluster, f4_table)
    _data_equal(by_address, f4_table)


def test_spherical_earth_is_stored(tmp_path):
    ds = build_table("f4", energy="6000:9000:3", mass="19030.468", latitude=30.0, azimuth=45.0,
                     local_scheduler="synchronous", progress=False)
    assert ds.attrs["earth_model"] == "spherical"
    assert ds.attrs["latitude_deg"] == 30.0 and ds.attrs["azimuth_deg"] == 45.0
    expected = 7.292115e-5 * np.cos(np.radians(30.0)) * np.sin(np.radians(45.0))
    assert ds.attrs["omega_gamma"] == pytest.approx(expected, rel=1e-12)


def test_cli_build_then_info(tmp_path, capsys):
    from eclimb.cli import main

    out = tmp_path / "f4.nc"
    assert main(["build", "f4", "--energy", "6000:22000:24", "--mass", "15000,22000", "--out", str(out),
                 "--local-scheduler", "synchronous"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f4.nc"]
    assert "wrote" in capsys.readouterr().out
    assert main(["info", str(out)]) == 0
    text = capsys.readouterr().out
    assert "objective   time" in text and "flat Earth" in text and "dive" in text
    assert "command: eclimb build f4" in text
    table = eclimb.open_table(out)
    assert int(table.jump_count.max()) == 1
