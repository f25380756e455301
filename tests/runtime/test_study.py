"""Design studies: overrides of a mission's common fields (``fly(..., mass=...)``), grids
of them (``fly_study``), the labelled ``fly_batch``, and both on a dask.distributed cluster."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import xarray as xr

import eclimb
from eclimb.runtime.errors import MissionError
from eclimb.runtime.study import study_points, with_overrides

MASSES = [17000.0, 19000.0]
TARGETS = [15000.0, 20000.0]


@pytest.fixture(scope="module")
def gd(gd_f4):
    return gd_f4


@pytest.fixture(scope="module")
def base():
    return eclimb.default_mission("f4")


@pytest.fixture(scope="module")
def study(gd):
    return eclimb.fly_study(gd, mass=MASSES, end_altitude=TARGETS, trajectories=True)


def test_an_override_is_the_mission_with_that_field(gd, base):
    ds = eclimb.fly(gd, mass=18000.0)
    same = eclimb.fly(gd, base.replace(start=dataclasses.replace(base.start, mass_kg=18000.0)))
    assert ds.attrs["status"] == "ok"
    assert ds.attrs["final_time"] == same.attrs["final_time"] and ds.attrs["fuel_used"] == same.attrs["fuel_used"]
    assert ds.attrs["mission"].endswith("f4.toml with --mass 18000")


def test_with_overrides_sets_each_end_kind(base):
    m = with_overrides(base, end_altitude=15000.0, speed=150.0, K=0)
    assert (m.end.kind, m.end.altitude_m, m.end.mach, m.start.speed_m_s) == ("point", 15000.0, 1.0, 150.0)
    assert with_overrides(base, end_speed=300.0).end.mach is None
    assert with_overrides(base, end_energy=20000.0).end.kind == "energy"
    assert with_overrides(base) is base
    with pytest.raises(TypeError, match="unknown override 'weight'"):
        with_overrides(base, weight=1.0)


@pytest.mark.parametrize("overrides, message", [
    ({"mass": 1e9}, "--mass 1000000000: outside the table's masses 13000..28000 kg"),
    ({"mass": -5}, "--mass -5: expected a mass in kg > 0"),
    ({"K": 3}, "--K 3: outside the table's K 0..0"),
    ({"end_energy": 3.0}, "--end-energy 3: end energy 3 m is not above the start energy"),
    ({"end_energy": 1e6}, "--end-energy 1000000: end energy 1000000 m is outside the table's energies"),
    ({"end_energy": 3.0, "end_mach": 2.0}, "--end-energy 3 --end-mach 2: expected one kind of end"),
    ({"altitude": 30000.0}, "--altitude 30000 (on "),
])
def test_a_refused_override_names_the_option(gd, overrides, message):
    with pytest.raises(MissionError) as exc:
        eclimb.fly(gd, **overrides)
    text = str(exc.value)
    assert text.startswith(message), text
    assert "start.mass_kg=" not in text and "\n" not in text


def test_a_study_is_every_combination(gd, base, study):
    assert dict(study.sizes) == {"mass": 2, "end_altitude": 2, "step": study.sizes["step"]}
    assert study.status.dims == ("mass", "end_altitude") and study.status.dtype.kind == "U"
    assert (study.status.values == "ok").all()
    assert study.mass.attrs["units"] == "kg" and study.end_altitude.attrs["units"] == "m"
    for name in ("final_time", "fuel_used", "fuel_volume_used", "cost", "energy_state_time", "energy_state_fuel",
                 "energy_state_cost", "end_error_altitude", "end_error_speed", "end_error_flight_path_angle"):
        assert study[name].dims == ("mass", "end_altitude") and "units" in study[name].attrs, name
    assert study.cost.attrs["units"] == "s" and study.t.attrs["units"] == "s"  # the F-4's objective is time
    one = eclimb.fly(gd, mass=MASSES[1], end_altitude=TARGETS[0])
    point = study.sel(mass=MASSES[1], end_altitude=TARGETS[0])
    assert float(point.final_time) == one.attrs["final_time"] and float(point.cost) == one.attrs["cost"]
    n = one.sizes["t"]
    np.testing.assert_array_equal(point.h.values[:n], one.h.values)
    np.testing.assert_array_equal(point.t.values[:n], one.t.values)
    assert np.isnan(point.h.values[n:]).all()
    # a higher target takes longer; a heavier F-4 too
    assert (study.final_time.diff("end_altitude") > 0).all() and (study.final_time.diff("mass") > 0).all()


def test_a_study_without_trajectories_and_its_rows(gd, study):
    summary = eclimb.fly_study(gd, mass=MASSES, end_altitude=TARGETS)
    assert "step" not in summary.dims and "h" not in summary
    xr.testing.assert_identical(summary.drop_attrs(), study[list(summary.data_vars)].drop_attrs())
    rows = study_points(summary)
    assert rows.sizes["point"] == 4 and list(rows.data_vars)[:3] == ["mass", "end_altitude", "status"]
    assert rows.final_time.values[1] == float(summary.final_time[0, 1])


def test_one_value_per_option_is_that_point(gd):
    ds = eclimb.fly_study(gd, mass=18000.0, K=0)
    assert ds.status.dims == () and str(ds.status.values) == "ok"
    assert float(ds.mass) == 18000.0 and ds.mass.attrs["units"] == "kg"
    assert float(ds.final_time) == eclimb.fly(gd, mass=18000.0).attrs["final_time"]


def test_a_refused_point_is_its_status(gd):
    ds = eclimb.fly_study(gd, mass=[10.0, 19000.0])
    status = [str(s) for s in ds.status.values]
    assert status[0] == "error: --mass 10: outside the table's masses 13000..28000 kg", status[0]
    assert status[1] == "ok" and np.isnan(float(ds.final_time[0]))
    with pytest.raises(TypeError, match="grid spec"):
        eclimb.fly_study(gd, mass="17000:19000:3")
    with pytest.raises(ValueError, match="distinct"):
        eclimb.fly_study(gd, mass=[17000.0, 17000.0])


def test_fly_batch_is_labelled(gd, base):
    b = eclimb.fly_batch(gd, [base, with_overrides(base, mass=18000.0), "no/such/mission.toml"], workers=1)
    assert b.t.dims == ("case", "step") and b.t.attrs["units"] == "s" and "time" not in b
    np.testing.assert_array_equal(b.mass.values[:2], [base.start.mass_kg, 18000.0])
    assert np.isnan(b.mass.values[2]) and str(b.mission.values[2]) == ""
    assert b.mass.attrs["units"] == "kg" and b.end_energy.attrs["units"] == "m"
    assert b.K.values[0] == 0.0 and b.altitude.values[0] == base.start.altitude_m
    assert b.speed.values[0] == base.start.speed_m_s and str(b.mission.values[0]) == base.source
    assert b.end_energy.values[0] == pytest.approx(base.end_energy(), rel=1e-3)
    assert b.status.dtype.kind == "U" and list(b.status.values[:2]) == ["ok", "ok"]
    assert b.final_time.attrs["units"] == "s" and b.fuel_volume_used.attrs["units"] == "m3"
    assert b.h.attrs["units"] == "m" and b.cost.attrs["units"] == "s"
    assert np.isfinite(b.end_error_speed.values[:2]).all() and "end_error_energy" not in b


def test_on_a_cluster_the_same_result(gd, base):
    """fly_batch and fly_study on a dask.distributed cluster (a Client, and an address)."""
    distributed = pytest.importorskip("distributed")
    missions = [base, with_overrides(base, mass=18000.0), with_overrides(base, mass=5.0)]
    local = eclimb.fly_batch(gd, missions)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            remote = eclimb.fly_batch(gd, missions, scheduler=client)
            xr.testing.assert_identical(remote, local)
            grid = dict(mass=MASSES, end_altitude=[20000.0])
            on_cluster = eclimb.fly_study(gd, scheduler=cluster.scheduler_address, **grid)
    here = eclimb.fly_study(gd, **grid)
    drop = ["history"]  # the time of writing
    xr.testing.assert_identical(on_cluster.drop_attrs(), here.drop_attrs())
    assert {k: v for k, v in on_cluster.attrs.items() if k not in drop} == \
        {k: v for k, v in here.attrs.items() if k not in drop}
