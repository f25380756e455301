"""open_table's checks: each malformed table is refused with one line naming the file,
the variable or attribute, the value and what was expected.

Each case copies the shipped ``f4.nc`` in memory, breaks one thing and writes it into
``tmp_path``; the untouched copy must still open (the checks refuse nothing valid).
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import eclimb
from eclimb.runtime.table import TableError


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


@pytest.mark.parametrize("value, shown", [(2, "table_format=2;"), ("1", "table_format='1';"),
                                          ("one", "table_format='one';"), (1.5, "table_format=1.5;")])
def test_table_format(f4_table, tmp_path, value, shown):
    ds = f4_table.copy()
    ds.attrs = {**ds.attrs, "table_format": value}
    _refused(_write(ds, tmp_path), shown, "expected 1, the format this eclimb reads")


def test_table_format_as_float_opens(f4_table, tmp_path):
    ds = f4_table.copy()
    ds.attrs = {**ds.attrs, "table_format": 1.0}
    eclimb.open_table(_write(ds, tmp_path))


def test_a_directory(tmp_path):
    folder = tmp_path / "table.nc"
    folder.mkdir()
    _refused(folder, "is a directory, not a table file")
