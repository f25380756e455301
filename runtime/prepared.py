"""Guidances kept between flights: :func:`~eclimb.fly` (and ``fly_batch``, ``fly_study``)
given a table, not a :class:`~eclimb.Guidance`, reuses the Guidance an earlier call
prepared for the same table and vehicle, so that flying a table by name or an opened
table in a loop costs what flying a prepared Guidance costs.

Two calls ask for the same Guidance when

* the table is a file (or a shipped vehicle's name): the same path and the same content,
  its sha256 (:mod:`eclimb.runtime.file_hash`: found from the file's signature, not
  reread, while the file is unchanged; a file changed within
  :data:`~eclimb.runtime.file_hash.SETTLED_NS` is not kept at all);
* the table is a Dataset (opened, or built in memory): the same object, not changed
  since (no variable or attribute replaced: :func:`~eclimb.runtime.table.fingerprint`,
  as :func:`~eclimb.runtime.table.check_table` remembers a table checked). It is held by a
  weak reference: kept Guidances do not keep a table alive. As for ``check_table``,
  values changed in place inside its arrays are not seen: fly a copy, or a Guidance;
* and the vehicle is the same: none given and the files the table's vehicle is found in
  (:func:`~eclimb.runtime.table_vehicle.table_vehicle_files`) unchanged; the same
  :class:`~eclimb.Vehicle` object; or the same vehicle file (or shipped name), unchanged.

Anything else (a vehicle or table of another kind, a file that is changing) is prepared
afresh at each call, as :class:`~eclimb.Guidance` does.
"""

from __future__ import annotations

import os
import threading
import weakref
from collections import OrderedDict
from importlib import resources
from pathlib import Path
from typing import NamedTuple

import xarray as xr

from .errors import OptionError, show_value
from .file_hash import file_sha256, file_signature, settled
from .guide import Guidance, _Resolved
from .table import fingerprint, table_file
from .table_vehicle import table_vehicle_files
from .vehicle import Vehicle, names_a_file, shipped_vehicles

__all__ = ["prepared_guidance", "clear"]

#: Guidances kept for table files, and the prepared state kept for Datasets (the most
#: recently used last; a Guidance holds its resolved tables, a few MB at most).
FILES_KEPT = 8
DATASETS_KEPT = 8


class _FileEntry(NamedTuple):
    guidance: Guidance
    vehicle_files: tuple  #: ((path, signature), ...) of the files the table's vehicle is found in


class _DatasetEntry(NamedTuple):
    table: weakref.ref
    fingerprint: tuple
    resolved: _Resolved
    vehicle_files: tuple


_BY_FILE: "OrderedDict[tuple, _FileEntry]" = OrderedDict()
_BY_DATASET: "OrderedDict[tuple, _DatasetEntry]" = OrderedDict()
_DEAD: list = []  # keys of Datasets collected (appended by weak-reference callbacks, removed under the lock)
_LOCK = threading.Lock()


def clear() -> None:
    """Forget every kept Guidance."""
    with _LOCK:
        _BY_FILE.clear()
        _BY_DATASET.clear()
        _DEAD.clear()


def _guidance(table, vehicle) -> Guidance:
    """The Guidance of :func:`~eclimb.fly` and ``fly_batch``'s ``table`` and ``vehicle``: the
    table itself if it is one, else :func:`prepared_guidance`."""
    if not isinstance(table, Guidance):
        return prepared_guidance(table, vehicle)
    if vehicle is not None:
        raise OptionError(f"vehicle={show_value(vehicle)}: the table is a Guidance, which has its vehicle already; "
                          "pass vehicle= to Guidance(table, vehicle=...) instead")
    return table


def prepared_guidance(table, vehicle: Vehicle | str | os.PathLike | None = None) -> Guidance:
    """``Guidance(table, vehicle)``, or the one kept from an earlier call for the same
    table and vehicle (see the module's notes).

    Raises
    ------
    As :class:`~eclimb.Guidance`.
    """
    vkey = _vehicle_key(vehicle)
    if vkey is not None and isinstance(table, xr.Dataset):
        return _for_dataset(table, vehicle, vkey)
    if vkey is not None and isinstance(table, (str, os.PathLike)):
        return _for_file(table, vehicle, vkey)
    return Guidance(table, vehicle)


def _vehicle_key(vehicle) -> tuple | None:
    """What identifies a vehicle argument, or None if it cannot be kept."""
    if vehicle is None:
        return ("table's",)
    if isinstance(vehicle, Vehicle):
        return ("object", id(vehicle))  # the entry holds the object: the id stays its own
    if isinstance(vehicle, (str, os.PathLike)):
        text = os.fspath(vehicle)
        if names_a_file(vehicle):
            path = Path(text)
        elif text in shipped_vehicles():
            path = Path(str(resources.files("eclimb.runtime.vehicles").joinpath(f"{text}.toml")))
        else:
            return None  # refused by Guidance
        sig = file_signature(path)
        return ("file", text, sig) if settled(sig) else None
    return None


def _vehicle_files(table: xr.Dataset, vkey: tuple) -> tuple | None:
    """The files a table's own vehicle may be found in and their signatures (None: no such
    file), for a vehicle not given; None if one of them is changing."""
    if vkey[0] != "table's":
        return ()
    files = tuple((p, file_signature(p)) for p in table_vehicle_files(table))
    return files if all(sig is None or settled(sig) for _, sig in files) else None


def _same_vehicle_files(kept: tuple) -> bool:
    """The files of :func:`_vehicle_files` as they were (none appeared, went or changed)."""
    return all(file_signature(p) == sig for p, sig in kept)


def _kept_vehicle_is(resolved: _Resolved, vehicle, vkey: tuple) -> bool:
    return vkey[0] != "object" or resolved.vehicle is vehicle


def _keep(cache: OrderedDict, key: tuple, entry, kept: int) -> None:
    with _LOCK:
        cache[key] = entry
        cache.move_to_end(key)
        while len(cache) > kept:
            cache.popitem(last=False)


def _for_file(table, vehicle, vkey: tuple) -> Guidance:
    path = table_file(table)
    sig = file_signature(path)
    if not settled(sig):  # missing, not a regular file (Guidance says which), or changing
        return Guidance(table, vehicle)
    key = (str(path), file_sha256(path, sig), vkey)
    with _LOCK:
        entry = _BY_FILE.get(key)
        if entry is not None:
            _BY_FILE.move_to_end(key)
    gd = entry.guidance if entry is not None else None
    if gd is not None and _same_vehicle_files(entry.vehicle_files) and _kept_vehicle_is(gd._resolved, vehicle, vkey):
        return gd
    gd = Guidance(table, vehicle)
    files = _vehicle_files(gd.table, vkey)
    # kept only if the file was not changed while it was read, and the vehicle's files are settled
    if file_signature(path) == sig and files is not None and _vehicle_key(vehicle) == vkey:
        _keep(_BY_FILE, key, _FileEntry(gd, files), FILES_KEPT)
    return gd


def _collected(key: tuple):
    def callback(_ref):
        _DEAD.append(key)  # list.append is atomic: safe from a collection in any thread

    return callback


def _for_dataset(table: xr.Dataset, vehicle, vkey: tuple) -> Guidance:
    key = (id(table), vkey)
    fp = fingerprint(table)
    with _LOCK:
        while _DEAD:
            dead = _DEAD.pop()
            if dead in _BY_DATASET and _BY_DATASET[dead].table() is None:
                del _BY_DATASET[dead]
        entry = _BY_DATASET.get(key)
        if entry is not None:
            _BY_DATASET.move_to_end(key)
    if entry is not None and entry.table() is table and entry.fingerprint == fp \
            and _same_vehicle_files(entry.vehicle_files) and _kept_vehicle_is(entry.resolved, vehicle, vkey):
        return Guidance._sharing(table, entry.resolved)
    gd = Guidance(table, vehicle)
    files = _vehicle_files(table, vkey)
    if files is not None and _vehicle_key(vehicle) == vkey:
        _keep(_BY_DATASET, key, _DatasetEntry(weakref.ref(table, _collected(key)), fp, gd._resolved, files),
              DATASETS_KEPT)
    return gd
