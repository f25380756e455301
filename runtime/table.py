"""Energy-state tables: open and check a netCDF table, and look the guidance up in it.

The lookup is branch-aware: it never averages across a jump. It runs the kernels of
:mod:`eclimb.runtime.branch`, the flights' own: at a query (E, m, K) it compares the
jumps below E at that mass and K with those below each node around it, and takes at each
node the maximum that belongs to the query's stretch of path (its optimum, or across one
jump its other maximum); with ``method="linear"`` it is then the bilinear guidance a
flight reads, by default cubic where the nodes allow (:func:`lookup`).

Every entry point that takes a table (:func:`open_table`, :func:`lookup`, and through
:func:`check_table` the flights, the sizing closure and the transition arcs) checks it
the same way: :func:`check_table`, done once per Dataset object and remembered.
"""

from __future__ import annotations

import functools
import json
import math
import os
import re
import weakref
from collections import OrderedDict
from pathlib import Path

import numpy as np
import xarray as xr

from .branch import LABEL_VARIABLES, lookup_points
from .eom import OBJECTIVES
from .guidance import GUIDE_VARIABLES
from .errors import OptionError, TableError, show_value
from .schema import (AXES, BRANCH_DIMS, EARTH_MODELS, JUMP_DIMS, JUMP_KINDS, LAYOUT, REQUIRED_ATTRS,
                     REQUIRED_VARIABLES, TABLE_FORMAT, TRANSITION_DIMS)
from .vehicle_file import special_file_kind

__all__ = ["TABLE_FORMAT", "REQUIRED_VARIABLES", "TableError", "open_table", "table_file", "check_table",
           "fingerprint", "lookup", "table_encoding", "recorded_vehicle_file", "recorded_vehicle_source"]

#: A vehicle's name: as a vehicle file's ``name`` (runtime/vehicle_file.py), never a path.
_NAME_RULE = "a vehicle's name (letters, digits, '_' and '-'), not a file's path"
_SHA256 = re.compile(r"[0-9a-f]{64}")

#: The largest vehicle file a table's recorded ``vehicle_source`` is read from. [bytes]
_MAX_VEHICLE_FILE = 1 << 22


def table_encoding(ds: xr.Dataset) -> dict:
    """netCDF encoding of a table: zlib compression on every data variable."""
    return {name: {"zlib": True, "complevel": 4} for name in ds.data_vars}


def open_table(path: str | os.PathLike) -> xr.Dataset:
    """Open an energy-state table and check it.

    Parameters
    ----------
    path : str or path-like
        A netCDF file written by ``eclimb build`` (or a shipped vehicle's name, whose
        table ships in :mod:`eclimb.tables`).

    Returns
    -------
    xarray.Dataset
        The table, loaded into memory (the file is closed).

    Raises
    ------
    TableError
        If the file is missing, is not netCDF, is truncated, or fails
        :func:`check_table`. The message is one line naming the file.
    """
    p = table_file(path)
    if p.is_dir():
        raise TableError(f"{p}: is a directory, not a table file")
    kind = special_file_kind(p)
    if kind is not None:  # never opened: a FIFO would block, a device never end
        raise TableError(f"{p}: is {kind}, not a regular file; expected a table file (netCDF)")
    if not p.is_file():
        raise TableError(f"{p}: no such table file")
    try:
        with xr.open_dataset(p, engine="netcdf4") as src:
            ds = src.load()
    except Exception as exc:  # netCDF4 raises OSError, RuntimeError or ValueError for bad files
        reason = " ".join(str(exc).split())  # one line
        raise TableError(f"{p}: not a readable netCDF table ({type(exc).__name__}: {reason})") from None
    _check_content(str(p), ds)
    ds.attrs["path"] = str(p)
    _remember(ds)
    return ds


def table_file(path: str | os.PathLike) -> Path:
    """The file :func:`open_table` reads for ``path``: the path itself, or for a shipped
    vehicle's name (no such file, no ``/``, no ``.nc``) its shipped table.

    Raises
    ------
    TableError
        A name that is neither a file nor a shipped table.
    """
    p = Path(path)
    if not p.exists() and "/" not in str(path) and not str(path).endswith(".nc"):
        shipped = _shipped_tables() / f"{path}.nc"
        if not shipped.is_file():
            raise TableError(f"{path}: no such table file, and no shipped table of that name")
        p = shipped
    return p


@functools.lru_cache(maxsize=1)
def _shipped_tables() -> Path:
    """The folder of the shipped tables (the package eclimb.tables)."""
    from importlib import resources

    return Path(str(resources.files("eclimb.tables")))


# --------------------------------------------------------------------------------------
# The checks


#: Tables checked: id -> (weak reference, fingerprint), the most recent kept.
_CHECKED: "OrderedDict[int, tuple]" = OrderedDict()
_CHECKED_KEPT = 64


def fingerprint(ds: xr.Dataset) -> tuple:
    """What a check depends on and a change would replace: each variable object and its
    data object, and the attributes. (Values changed in place, inside an array, are not
    seen: call :func:`check_table` with ``again=True`` after such a change.)"""
    variables = tuple((name, id(var), id(getattr(var, "_data", None))) for name, var in ds.variables.items())
    return variables, tuple((k, repr(v)) for k, v in ds.attrs.items())


def _remember(ds: xr.Dataset) -> None:
    _CHECKED[id(ds)] = (weakref.ref(ds), fingerprint(ds))
    _CHECKED.move_to_end(id(ds))
    while len(_CHECKED) > _CHECKED_KEPT:
        _CHECKED.popitem(last=False)


def check_table(table: xr.Dataset, *, again: bool = False) -> xr.Dataset:
    """Check an energy-state table in memory as :func:`open_table` checks a file.

    The check runs once per Dataset object: a table checked (or opened by
    :func:`open_table`) and not changed since (no variable or attribute replaced) is not
    checked again; ``again=True`` forces it.

    Parameters
    ----------
    table : xarray.Dataset
        A table (:func:`open_table`, :func:`eclimb.build_table`).
    again : bool
        Check it even if it was checked before.

    Returns
    -------
    xarray.Dataset
        ``table`` itself.

    Raises
    ------
    TableError
        One line naming the table (its ``path`` attribute, else ``<table>``), the
        attribute, variable or axis, the value and what was expected: a table of another
        format; an attribute missing or of the wrong type or value (``vehicle`` a
        vehicle's name, ``vehicle_sha256`` 64 hexadecimal digits, ``objective`` fuel or
        time, ``earth_model`` flat or spherical, ``omega_gamma`` a finite number,
        ``build_config`` a JSON object that agrees with them); a variable missing, not
        numeric or with other dimensions than the layout's; an energy, mass, K, n1 or n2
        axis missing, empty, not finite or not strictly increasing; load factors off the
        dive convention (n1 < 1 < n2) or other than those the transitions were flown
        with; a flag out of its values; a best pair the table does not fly; a value that
        is not finite at a node whose ``valid`` flag is 1.
    TypeError
        ``table`` is not an xarray.Dataset.
    """
    if not isinstance(table, xr.Dataset):
        raise TypeError(f"table={show_value(table)}: expected an energy-state table (xarray.Dataset; "
                        f"got {type(table).__name__})")
    hit = _CHECKED.get(id(table))
    if not again and hit is not None and hit[0]() is table and hit[1] == fingerprint(table):
        return table
    _check_content(str(table.attrs.get("path", "<table>")), table)
    _remember(table)
    return table


def _scalar(value):
    """A netCDF attribute as a Python scalar where it is one value (numpy scalars and
    1-element arrays), else as it is."""
    if isinstance(value, (np.generic, np.ndarray)) and np.size(value) == 1:
        return np.ravel(value)[0].item()
    return value


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_content(p: str, ds: xr.Dataset) -> None:
    fmt = ds.attrs.get("table_format")
    if fmt is None:
        raise TableError(f"{p}: not an eclimb energy-state table (no table_format attribute)")
    fmt = _scalar(fmt)
    if not _is_number(fmt) or fmt != TABLE_FORMAT:
        raise TableError(f"{p}: table_format={show_value(fmt)}; expected {TABLE_FORMAT}, the format this eclimb reads")
    for name in REQUIRED_ATTRS:
        if name not in ds.attrs:
            raise TableError(f"{p}: attribute {name!r} is missing")
    _check_attrs(p, ds)
    for name in REQUIRED_VARIABLES:
        if name not in ds.variables:
            raise TableError(f"{p}: variable {name!r} is missing")
    for axis in AXES:
        _check_axis(p, ds, axis)
    _check_load_factors(p, ds)
    if ds.sizes.get("branch") != 2:
        raise TableError(f"{p}: dimension 'branch' has {ds.sizes.get('branch', 0)} entries; expected 2 (the optimum "
                         "and the second-best maximum)")
    for name, dims in LAYOUT.items():
        if name not in ds.variables:
            continue
        da = ds[name]
        if da.dims != dims:
            raise TableError(f"{p}: variable {name!r} has dimensions {da.dims}; expected {dims}")
        if da.dtype.kind not in "biuf":
            raise TableError(f"{p}: variable {name!r} holds {da.dtype} values; expected numbers")
    _check_flags(p, ds)
    _check_transitions(p, ds)
    _check_finite_where_valid(p, ds)


def _check_attrs(p: str, ds: xr.Dataset) -> None:
    a = ds.attrs
    text = {name: a[name] if isinstance(a[name], str) else None for name in REQUIRED_ATTRS}
    name = text["vehicle"]
    if not name or not all(c.isalnum() or c in "_-" for c in name):
        raise TableError(f"{p}: vehicle={show_value(_scalar(a['vehicle']))}; expected {_NAME_RULE}")
    if text["vehicle_sha256"] is None or not _SHA256.fullmatch(text["vehicle_sha256"]):
        raise TableError(f"{p}: vehicle_sha256={show_value(_scalar(a['vehicle_sha256']))}; expected 64 lowercase "
                         "hexadecimal digits (the sha256 of the vehicle the table was built for)")
    for key, allowed in (("objective", OBJECTIVES), ("earth_model", EARTH_MODELS)):
        if text[key] not in allowed:
            raise TableError(f"{p}: {key}={show_value(_scalar(a[key]))}; expected one of "
                             f"{', '.join(map(repr, allowed))}")
    for key in ("omega_gamma", "latitude_deg", "azimuth_deg"):
        if key in a:
            value = _scalar(a[key])
            if not (_is_number(value) and math.isfinite(value)):
                raise TableError(f"{p}: {key}={show_value(value)}; expected one finite number")
    if "history" in a and not isinstance(a["history"], str):
        raise TableError(f"{p}: history={show_value(_scalar(a['history']))}; expected text")
    if text["build_config"] is None:
        raise TableError(f"{p}: build_config={show_value(_scalar(a['build_config']))}; expected a JSON object (the "
                         "build's settings) as text")
    try:
        config = json.loads(a["build_config"])
    except ValueError as exc:
        raise TableError(f"{p}: build_config={show_value(a['build_config'])} is not JSON ({exc}); expected a JSON "
                         "object (the build's settings)") from None
    if not isinstance(config, dict):
        raise TableError(f"{p}: build_config={show_value(a['build_config'])}; expected a JSON object (the build's "
                         "settings)")
    _check_build_config(p, ds, config)


def _check_build_config(p: str, ds: xr.Dataset, config: dict) -> None:
    """What build_config records agrees with the attributes flights read."""
    a = ds.attrs
    if "objective" in config and config["objective"] != a["objective"]:
        raise TableError(f"{p}: objective={a['objective']!r}; expected {show_value(config['objective'])}, the "
                         "objective build_config records")
    source = config.get("vehicle_source")
    if source is not None and not isinstance(source, str):
        raise TableError(f"{p}: build_config vehicle_source={show_value(source)}; expected a file's path (text)")
    if "earth" not in config:
        return
    earth = config["earth"]
    if not isinstance(earth, dict):
        raise TableError(f"{p}: build_config earth={show_value(earth)}; expected a JSON object")
    if earth.get("model", a["earth_model"]) != a["earth_model"]:
        raise TableError(f"{p}: earth_model={a['earth_model']!r}; expected {show_value(earth['model'])}, the earth "
                         "model build_config records")
    for key in ("omega_gamma", "latitude_deg", "azimuth_deg"):
        value = earth.get(key)
        if value is None:
            continue
        if not (_is_number(value) and math.isfinite(value)):
            raise TableError(f"{p}: build_config earth {key}={show_value(value)}; expected a finite number or null")
        if key in a and not math.isclose(value, _scalar(a[key]), rel_tol=1e-9, abs_tol=1e-12):
            raise TableError(f"{p}: attribute {key}={show_value(_scalar(a[key]))}; expected {show_value(value)}, "
                             f"the {key} build_config records")


def _check_axis(p: str, ds: xr.Dataset, axis: str) -> None:
    if axis not in ds.variables:  # a dimension without its coordinate would read as 0, 1, 2, ...
        raise TableError(f"{p}: variable {axis!r} (the {axis} axis) is missing")
    if ds[axis].dims != (axis,):
        raise TableError(f"{p}: axis {axis!r} has dimensions {ds[axis].dims}; expected ({axis!r},)")
    if ds[axis].dtype.kind not in "biuf":
        raise TableError(f"{p}: axis {axis!r} holds {ds[axis].dtype} values; expected numbers")
    values = ds[axis].values
    if values.size == 0:
        raise TableError(f"{p}: axis {axis!r} is empty; expected at least one value")
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        i = int(bad[0])
        raise TableError(f"{p}: axis {axis!r} has {show_value(values[i])} at index {i}; expected finite values")
    bad = np.flatnonzero(np.diff(values) <= 0)
    if bad.size:
        i = int(bad[0])
        raise TableError(f"{p}: axis {axis!r} has {show_value(values[i + 1])} at index {i + 1} after "
                         f"{show_value(values[i])}; expected strictly increasing values")


def _check_load_factors(p: str, ds: xr.Dataset) -> None:
    """The dive convention of the transition axes: n1 < 1 < n2 (a climb flies the swapped pair)."""
    for axis, off, side in (("n1", ds["n1"].values >= 1.0, "below"), ("n2", ds["n2"].values <= 1.0, "above")):
        bad = np.flatnonzero(off)
        if bad.size:
            i = int(bad[0])
            raise TableError(f"{p}: axis {axis!r} has {show_value(ds[axis].values[i])} at index {i}; expected load "
                             f"factors {side} 1 (the dive convention n1 < 1 < n2; a climb flies the swapped pair)")


def _where(ds: xr.Dataset, dims, index) -> str:
    return ", ".join(f"{d}={ds[d].values[i]:.6g}" if d in ds.variables else f"{d}[{i}]"
                     for d, i in zip(dims, (int(i) for i in index)))


def _check_flags(p: str, ds: xr.Dataset) -> None:
    for name, allowed, meaning in (("valid", (0, 1), "0 or 1"),
                                   ("jump_kind", tuple(range(len(JUMP_KINDS))), "0 (no jump), 1 (dive) or 2 (climb)")):
        values = ds[name].values
        bad = np.argwhere(~np.isin(values, allowed))
        if bad.size:
            raise TableError(f"{p}: variable {name!r} is {show_value(values[tuple(bad[0])])} at "
                             f"{_where(ds, ds[name].dims, bad[0])}; expected {meaning}")
    kind, jE = ds["jump_kind"].values, ds["jump_E"].values
    bad = np.argwhere(np.isfinite(jE) & (kind == 0))
    if bad.size:
        raise TableError(f"{p}: variable 'jump_kind' is 0 at {_where(ds, JUMP_DIMS, bad[0])}, where jump_E="
                         f"{show_value(jE[tuple(bad[0])])}; expected 1 (dive) or 2 (climb) where there is a jump")


def _check_transitions(p: str, ds: xr.Dataset) -> None:
    """The transitions were flown with the pairs of the n1, n2 axes (a dive (n1, n2), a
    climb the swapped pair), and each best pair is one the table flies there."""
    n1, n2 = ds["n1"].values, ds["n2"].values
    kind = ds["jump_kind"].values[:, None, None]
    dive, climb = kind == 1, kind == 2
    grid1, grid2 = n1[None, :, None, None, None], n2[None, None, :, None, None]
    expected = {"transition_n1": np.where(dive, grid1, np.where(climb, grid2, np.nan)),
                "transition_n2": np.where(dive, grid2, np.where(climb, grid1, np.nan))}
    for name, want in expected.items():
        got = ds[name].values
        bad = np.argwhere(np.isfinite(got) & ~np.isclose(got, want, rtol=0.0, atol=1e-9))
        if bad.size:
            i = tuple(bad[0])
            how = {1: "a dive flies (n1, n2)", 2: "a climb flies the swapped pair (n2, n1)"}.get(
                int(kind[i[0], 0, 0, i[3], i[4]]), "no jump in this slot")
            raise TableError(f"{p}: variable {name!r} is {show_value(got[i])} at {_where(ds, TRANSITION_DIMS, i)}; "
                             f"expected {show_value(want[i])} from the n1, n2 axes ({how})")
    b1, b2 = ds["best_n1"].values, ds["best_n2"].values
    flown = ((ds["transition_n1"].values == b1[:, None, None]) & (ds["transition_n2"].values == b2[:, None, None])
             & (ds["transition_status"].values == 0)).any(axis=(1, 2))
    bad = np.argwhere((np.isfinite(b1) | np.isfinite(b2)) & ~flown)
    if bad.size:
        i = tuple(bad[0])
        raise TableError(f"{p}: variable 'best_n1' is {show_value(b1[i])} (best_n2 {show_value(b2[i])}) at "
                         f"{_where(ds, JUMP_DIMS, i)}; expected a pair the table flies there (transition_status 0)")


def _check_finite_where_valid(p: str, ds: xr.Dataset) -> None:
    """Every float branch variable is finite wherever ``valid`` says the node has an optimum."""
    dims = ds["valid"].dims
    valid = ds["valid"].values > 0
    for name in REQUIRED_VARIABLES:
        da = ds[name]
        if da.dims != dims or da.dtype.kind != "f":
            continue
        bad = np.argwhere(valid & ~np.isfinite(da.values))
        if bad.size:
            raise TableError(f"{p}: variable {name!r} is {show_value(da.values[tuple(bad[0])])} at "
                             f"{_where(ds, dims, bad[0])}, where valid=1; expected a finite value wherever valid is 1")


def recorded_vehicle_source(table: xr.Dataset) -> str | None:
    """The vehicle file a table records it was built from (``build_config["vehicle_source"]``),
    as recorded (not checked: :func:`recorded_vehicle_file` says whether it may be read),
    or None."""
    try:
        source = json.loads(table.attrs["build_config"]).get("vehicle_source")
    except (KeyError, TypeError, ValueError, AttributeError):
        return None
    return source if isinstance(source, str) and source else None


def recorded_vehicle_file(table: xr.Dataset) -> tuple[Path | None, str]:
    """The vehicle file a table records it was built from (``build_config["vehicle_source"]``),
    if it may be read: an absolute path to an existing regular ``.toml`` file (of at most
    4 MiB). A table names its vehicle; it does not choose which files are read: a
    relative path (which would resolve against the working directory), a device, a
    folder or a file of another kind is never opened.

    Returns
    -------
    (Path or None, str)
        The file, or None and why not (for a message: "the table records no vehicle
        file ...", "the file it was built from, PATH, no longer exists", ...). Whether it
        is the table's vehicle (its name and sha256) is for the caller to check.
    """
    source = recorded_vehicle_source(table)
    if source is None:
        return None, "the table records no vehicle file (build_config has no vehicle_source)"
    shown = show_value(source) if any(not c.isprintable() for c in source) else source
    path = Path(source)
    if not path.is_absolute():
        return None, (f"the file it records, {shown}, is not an absolute path (a table's recorded file is read only "
                      "from an absolute path)")
    if path.suffix != ".toml":
        return None, f"the file it records, {shown}, is not a .toml vehicle file"
    try:
        exists = path.exists()
        regular = path.is_file()
        size = path.stat().st_size if regular else 0
    except (OSError, ValueError):
        exists = regular = False
    if not exists:
        return None, f"the file it was built from, {shown}, no longer exists"
    if not regular:
        return None, f"the file it records, {shown}, is not a regular file"
    if size > _MAX_VEHICLE_FILE:
        return None, f"the file it records, {shown}, is {size} bytes, too large for a vehicle file"
    return path, ""


def lookup(table: xr.Dataset, E, m, K=0.0,
           variables=("V", "h", "P_over_Phi", "pi_a", "pi_r", "alpha"), method: str = "cubic") -> xr.Dataset:
    """Branch-aware guidance at (E, m, K), never averaging across a jump.

    Parameters
    ----------
    table : xarray.Dataset
        From :func:`open_table`.
    E, m, K : array_like
        Energy [m], mass [kg] and fuel-volume weight [kg m-3], broadcast together.
    variables : sequence of str
        Branch variables to return.
    method : {"cubic", "linear"}
        Between the nodes: ``"linear"`` is a flight's guidance (bilinear in E and 1/m:
        the h*, P, Φ and throttles a flight at that K reads there); ``"cubic"`` (the
        default, closer to the optimum computed directly) is cubic where the 4 x 4 nodes
        around the query are all on its maximum with the same throttles and active
        constraint, bilinear elsewhere.

    Returns
    -------
    xarray.Dataset
        The variables (with the table's units) over the broadcast shape of the query
        (dimension ``point`` for 1-D queries, ``dim_0``… otherwise, none for scalars),
        with ``energy``, ``mass`` and ``K`` as coordinates; also ``jumps_below``, the
        number of jumps below E on the query's path. NaN where no node around the query
        holds its maximum.

    Raises
    ------
    ValueError
        A query outside the table is refused, not clamped nor extrapolated (as
        :func:`~eclimb.fly` refuses a mission outside it): an E, m or K that is NaN,
        infinite, or outside the table's energy, mass or K axis (a table with one K node
        answers at that K only); a name in ``variables`` that is not a branch variable;
        another ``method``. One line naming the argument (with its index for an array),
        the value and the table's range.
    TableError
        A table that fails :func:`check_table` (checked once per Dataset).

    Notes
    -----
    The one branch-aware interpolation of the project (:mod:`eclimb.runtime.branch`), the
    flights' too: each node around the query is first resolved at K (linear in K on the
    maximum on the same stretch of path), then each contributes the maximum on the
    query's stretch (its optimum, or across one jump its other maximum), in E and 1/m
    (P = V (T_V − D)/(m g_s) is about ∝ 1/m). P/Φ is the ratio of the interpolated P
    (nearly independent of K at fixed V) and Φ (linear in K at fixed V) where the nodes
    used share the throttle vertex, far closer than interpolating the ratio. Throttles
    and the constraint flag are labels from the nearest node, never averaged.
    """
    check_table(table)
    wanted = [variables] if isinstance(variables, str) else list(variables)
    for name in wanted:
        if not (isinstance(name, str) and LAYOUT.get(name) == BRANCH_DIMS):
            raise OptionError(f"lookup: variables: {show_value(name)} is not a branch variable of the table; expected "
                              f"some of {', '.join(n for n, d in LAYOUT.items() if d == BRANCH_DIMS)}")
    if method not in ("cubic", "linear"):
        raise OptionError(f"lookup: method={show_value(method)}: expected 'cubic' or 'linear'")
    E, m, K = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (E, m, K)))
    shape = E.shape
    where = table.attrs.get("path", "<table>")
    for arg, q, axis, what, unit in (("E", E, "energy", "energies", "m"), ("m", m, "mass", "masses", "kg"),
                                     ("K", K, "K", "K", "kg/m3")):
        _check_query(arg, q, table[axis].values, what, unit, where)
    names = list(dict.fromkeys(list(GUIDE_VARIABLES) + ["constraint"] + wanted))
    raw = np.stack([table[n].values.astype(np.float64) for n in names])  # (var, branch, E, mass, K)
    out = np.empty((len(names), E.size))
    below = np.empty(E.size, dtype=np.int64)
    one_vertex = np.empty(E.size, dtype=np.bool_)
    lookup_points(raw, np.array([n in LABEL_VARIABLES for n in names]),
                  np.ascontiguousarray(table["jump_E"].values, dtype=np.float64),
                  table["energy"].values.astype(np.float64), (1.0 / table["mass"].values)[::-1].astype(np.float64),
                  table["K"].values.astype(np.float64), np.ascontiguousarray(E.ravel()),
                  np.ascontiguousarray(m.ravel()), np.ascontiguousarray(K.ravel()), method == "cubic", out, below,
                  one_vertex)
    got = dict(zip(names, out))
    if "P_over_Phi" in wanted:
        # where a throttle vertex changes among the nodes Phi jumps: interpolate the ratio
        with np.errstate(invalid="ignore", divide="ignore"):
            got["P_over_Phi"] = np.where(one_vertex, got["P"] / got["Phi"], got["P_over_Phi"])
    dims = ("point",) if len(shape) == 1 else tuple(f"dim_{i}" for i in range(len(shape)))
    data = {name: (dims, got[name].reshape(shape), dict(table[name].attrs)) for name in wanted}
    data["jumps_below"] = (dims, below.reshape(shape),
                           {"units": "1", "long_name": "jumps of the path below E at the query's mass and K"})
    coords = {"energy": (dims, E.reshape(shape), dict(table["energy"].attrs)),
              "mass": (dims, m.reshape(shape), dict(table["mass"].attrs)),
              "K": (dims, K.reshape(shape), dict(table["K"].attrs))}
    return xr.Dataset(data, coords=coords, attrs={"table": str(where)})


def _check_query(arg: str, q: np.ndarray, axis: np.ndarray, what: str, unit: str, where: str) -> None:
    """A lookup argument finite and within its axis (to 1e-9 of the axis' scale)."""
    flat = q.ravel()

    def label(i):
        return arg if q.ndim == 0 else f"{arg}[{', '.join(str(int(x)) for x in np.unravel_index(i, q.shape))}]"

    bad = np.flatnonzero(~np.isfinite(flat))
    if bad.size:
        i = int(bad[0])
        raise OptionError(f"lookup: {label(i)}={show_value(flat[i])}: expected a finite value within the table's "
                          f"{what} {axis[0]:g}..{axis[-1]:g} {unit} ({where})")
    tol = 1e-9 * max(abs(axis[0]), abs(axis[-1]), 1.0)
    bad = np.flatnonzero((flat < axis[0] - tol) | (flat > axis[-1] + tol))
    if bad.size:
        i = int(bad[0])
        only = " (the table's one node: it answers there only)" if axis.size == 1 else ""
        raise OptionError(f"lookup: {label(i)}={show_value(flat[i])}: outside the table's {what} "
                          f"{axis[0]:g}..{axis[-1]:g} {unit}{only} ({where})")
