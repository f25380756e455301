"""Which vehicle flies a table: the one given, else the file the table was built from,
else the shipped vehicle of the table's name; and the check that it is the table's
(its content's sha256, the table's ``vehicle_sha256``).
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

import xarray as xr

from .errors import TableError, VehicleFileError, show_value
from .table import check_table, recorded_vehicle_file, recorded_vehicle_source
from .vehicle import Vehicle, load_vehicle, shipped_vehicles

__all__ = ["table_vehicle", "checked_table_vehicle", "check_vehicle_sha256", "table_vehicle_files"]


def _shipped_file(name) -> Path | None:
    """The shipped vehicle file of a table's vehicle name, from eclimb's own folder (never
    a file of that name in the working directory), or None."""
    if isinstance(name, str) and name in shipped_vehicles():
        return Path(str(resources.files("eclimb.runtime.vehicles").joinpath(f"{name}.toml")))
    return None


def table_vehicle(table: xr.Dataset, vehicle: Vehicle | str | os.PathLike | None = None) -> Vehicle:
    """The vehicle a table is flown with.

    Parameters
    ----------
    table : xarray.Dataset
        An energy-state table (:func:`~eclimb.open_table`).
    vehicle : Vehicle, str or path, optional
        The vehicle to use as given: a :class:`~eclimb.Vehicle`, a vehicle file or a
        shipped vehicle's name. Whether it is the table's (the table's
        ``vehicle_sha256``) is checked by the callers (:class:`~eclimb.Guidance`, a
        flight), not here.

    Returns
    -------
    Vehicle
        ``vehicle`` if given; else the file the table was built from
        (``build_config["vehicle_source"]``) where it is an absolute path to a regular
        ``.toml`` file (:func:`~eclimb.runtime.table.recorded_vehicle_file`: a table
        names its vehicle, it never chooses a file to read) that loads and is the
        table's vehicle (its name and sha256); else the shipped vehicle of the table's
        name, loaded from eclimb's own folder (never a file of that name in the working
        directory; a different version of it is refused when flown).

    Raises
    ------
    TableError
        Without ``vehicle``: neither the recorded file nor a shipped vehicle of the
        table's name is the table's vehicle; the message names both and says to pass
        ``vehicle=``.
    VehicleFileError
        A ``vehicle`` file or name that does not load.
    TypeError
        A ``vehicle`` of another kind.
    """
    if vehicle is not None:
        if isinstance(vehicle, Vehicle):
            return vehicle
        if isinstance(vehicle, (str, os.PathLike)):
            return load_vehicle(vehicle)
        raise TypeError(f"vehicle={show_value(vehicle)}: expected a Vehicle, a vehicle file's path or a shipped "
                        f"vehicle's name (got {type(vehicle).__name__})")
    name, sha = table.attrs["vehicle"], table.attrs["vehicle_sha256"]
    path, why = recorded_vehicle_file(table)
    if path is not None:
        source = str(path)
        try:
            recorded = load_vehicle(path)
        except VehicleFileError as exc:
            why = f"the file it was built from no longer loads ({exc})"
        else:
            if recorded.name == name and recorded.sha256 == sha:
                return recorded
            if recorded.sha256 == sha:  # a table whose vehicle attribute was changed
                why = f"the file it was built from, {source}, is vehicle {recorded.name!r}"
            else:
                why = (f"the file it was built from, {source}, is now vehicle {recorded.name!r} with sha256 "
                       f"{recorded.sha256[:16]}..., not the table's {sha[:16]}...")
    shipped = _shipped_file(name)
    if shipped is not None:
        return load_vehicle(shipped)
    raise TableError(f"{table.attrs.get('path', '<table>')}: vehicle={name!r} is not a shipped vehicle, and {why}: "
                     f"pass its vehicle file (sha256 {sha[:16]}...) as vehicle= (eclimb fly/close: --vehicle)")


def table_vehicle_files(table: xr.Dataset) -> tuple[Path, ...]:
    """The files :func:`table_vehicle` may read for ``table`` without a vehicle given: the
    file the table records (whether it may be read or not) and the shipped vehicle of the
    table's name. While none of them changes (appears, goes or is edited), it finds the
    same vehicle."""
    recorded = recorded_vehicle_source(table)
    files = (None if recorded is None else Path(recorded), _shipped_file(table.attrs["vehicle"]))
    return tuple(p for p in files if p is not None)


def checked_table_vehicle(table: xr.Dataset, vehicle: Vehicle | str | os.PathLike | None = None) -> Vehicle:
    """:func:`table_vehicle` of a table that passes :func:`~eclimb.runtime.table.check_table`
    (once per Dataset), refused (:class:`TableError`) unless its sha256 is the table's."""
    check_table(table)
    v = table_vehicle(table, vehicle)
    check_vehicle_sha256(table, v)
    return v


def check_vehicle_sha256(table: xr.Dataset, vehicle: Vehicle) -> None:
    """The vehicle is the one the table was built for (its content's sha256), else a
    :class:`TableError`."""
    sha = table.attrs["vehicle_sha256"]
    if vehicle.sha256 != sha:
        raise TableError(f"{table.attrs.get('path', '<table>')}: vehicle_sha256={sha[:16]}...: expected "
                         f"{vehicle.sha256[:16]}..., the sha256 of vehicle {vehicle.name!r} ({vehicle.source}); "
                         "the table was built for another vehicle, or another version of it: rebuild the table")
