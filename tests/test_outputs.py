"""Files other tools read: CF global attributes, units on every summary number and
variable, and the CSV layout (comments, ``name (units)`` header, phase labels)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

import eclimb
from eclimb.runtime.guidance import PHASES
from eclimb.runtime.outputs import REFERENCES, aviary_units, cf_attributes, with_units, write_csv


@pytest.fixture(scope="module")
def flight():
    return eclimb.fly("f4")


def test_cf_attributes():
    a = cf_attributes("a title", "eclimb fly f4 --out x.nc")
    assert a["Conventions"] == "CF-1.8" and a["title"] == "a title"
    assert a["source"] == f"eclimb {eclimb.__version__}" and a["references"] == REFERENCES
    assert a["history"].endswith(f"Z: written by eclimb {eclimb.__version__} (eclimb fly f4 --out x.nc)")
    assert "Ardema, Bowles, Terjesen & Whittaker" in REFERENCES
    assert "(" not in cf_attributes("t")["history"]


@pytest.mark.parametrize("cf, aviary", [("m", "m"), ("m s-1", "m/s"), ("kg", "kg"), ("s", "s"), ("rad", "rad"),
                                        ("1", "unitless"), (None, "unitless"), ("Pa", "Pa"), ("kg s-1", "kg/s"),
                                        ("m3", "m**3"), ("kg m-3", "kg/m**3"), ("W m-2", "W/m**2"), ("N", "N")])
def test_aviary_units(cf, aviary):
    assert aviary_units(cf) == aviary


def test_with_units_follows_each_number():
    assert list(with_units({"a": 1.0, "b": "x"}, {"a": "m"}).items()) == [("a", 1.0), ("a_units", "m"), ("b", "x")]


def test_flight_attributes_and_units(flight, tmp_path):
    a = flight.attrs
    assert a["Conventions"] == "CF-1.8" and "eclimb.fly" in a["history"] and a["title"].startswith("Trajectory of f4")
    numbers = [k for k, v in a.items() if isinstance(v, (int, float)) and not isinstance(v, bool)]
    assert "final_time" in numbers and "end_error_flight_path_angle" in numbers
    for key in numbers:
        assert isinstance(a.get(f"{key}_units"), str), key
    assert a["cost_units"] == "s" and flight["cost"].attrs["units"] == "s"  # the f4 flies for time
    assert a["end_error_flight_path_angle_units"] == "rad"
    for name in flight.data_vars:
        assert "units" in flight[name].attrs or "flag_meanings" in flight[name].attrs, name
    path = tmp_path / "f.nc"
    flight.to_netcdf(path)
    with xr.open_dataset(path) as ds:
        assert ds.attrs["final_time_units"] == "s" and ds.attrs["Conventions"] == "CF-1.8"


def test_flight_csv(flight, tmp_path):
    path = tmp_path / "f.csv"
    write_csv(flight, path)
    text = path.read_text().splitlines()
    comments = [line for line in text if line.startswith("#")]
    header = text[len(comments)]
    assert text[:len(comments)] == comments  # the comments are above the header
    assert "# Conventions: CF-1.8" in comments and any(c.startswith("# final_time: ") and c.endswith(" s")
                                                       for c in comments)
    assert any(c.startswith("# phase: branch = ") and "terminal = " in c for c in comments)
    names = header.split(",")
    assert names[:3] == ["t (s)", "h (m)", "V (m/s)"] and names[-1] == "phase"
    assert "fuel_volume_used (m**3)" in names and "mach (unitless)" in names and "gamma (rad)" in names
    n_numeric = len(names) - 1
    assert f"# columns: {n_numeric} numeric, then 1 text (phase)" in comments
    lines = [line for line in text if not line.startswith("#")]
    data = np.loadtxt(lines, delimiter=",", skiprows=1, usecols=range(n_numeric))
    assert data.shape == (flight.sizes["t"], n_numeric)
    np.testing.assert_allclose(data[:, 1], flight.h.values, rtol=1e-9)
    phases = [line.rsplit(",", 1)[1] for line in lines[1:]]
    assert set(phases) <= set(PHASES) and {"branch", "departure", "terminal"} <= set(phases)
    pd = pytest.importorskip("pandas")
    frame = pd.read_csv(path, comment="#")
    assert list(frame.columns) == names and len(frame) == flight.sizes["t"]
    assert frame["phase"].iloc[0] == "branch" and math.isclose(frame["h (m)"].iloc[-1], float(flight.h[-1]))


def test_csv_of_a_closure_like_dataset(tmp_path):
    ds = xr.Dataset({"gross_mass": ("K", [1.0, np.nan], {"units": "kg"}), "status": ("K", ["closed", "ascent_failed"],
                     {"flag_meanings": "closed: ok; ascent_failed: no"})},
                    coords={"K": ("K", [0.0, 10.0], {"units": "kg m-3"})},
                    attrs=with_units({"payload_mass": 9000.0}, {"payload_mass": "kg"}))
    path = tmp_path / "c.csv"
    write_csv(ds, path)
    text = path.read_text().splitlines()
    assert "# payload_mass: 9000 kg" in text and "# status: closed: ok; ascent_failed: no" in text
    assert "K (kg/m**3),gross_mass (kg),status" in text
    assert text[-1] == "10,nan,ascent_failed"


def test_csv_refuses_two_dimensions(tmp_path):
    with pytest.raises(ValueError, match="one dimension"):
        write_csv(xr.Dataset({"x": (("a", "b"), np.zeros((2, 2)))}), tmp_path / "x.csv")


def test_dir_shows_the_lazy_names():
    names = dir(eclimb)
    for name in ("fly", "fly_batch", "Guidance", "energy_state", "build_table", "open_table", "__version__"):
        assert name in names
