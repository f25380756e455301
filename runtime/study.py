"""Design studies: a mission's common fields overridden, and flown over grids of them.

:func:`with_overrides` changes a mission's start mass, K, start altitude and speed or its
end (the names of ``eclimb fly``'s options: ``mass``, ``K``, ``altitude``, ``speed``,
``end_energy``, ``end_altitude``, ``end_speed``, ``end_mach``, ``end_orbit_altitude``),
validated by the mission's own rules (:class:`~eclimb.runtime.mission.Mission`); a
refusal names the option and its value (``--mass 1e+09: outside the table's masses
...``), not the mission file, which does not hold it. :func:`fly_study` flies every
combination of grids of them (through :func:`~eclimb.runtime.flight.fly_batch`) into one
Dataset whose dimensions are the swept options.

The cluster path of :func:`~eclimb.runtime.flight.fly_batch` (``scheduler=``) is here
too: :mod:`distributed` is imported only when a scheduler is given (``import eclimb``
pulls in no dask).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import numbers
import os
import re
import threading
from contextlib import contextmanager
from typing import NamedTuple

import numpy as np
import xarray as xr

from .flight import _BATCH_NUMBERS, _as_mission, _prepare, _record, fly_batch
from .guide import Guidance
from .prepared import _guidance
from .errors import MissionError, OptionError, TableError, show_value
from .mission import End, Mission

__all__ = ["OVERRIDES", "with_overrides", "fly_study", "study_points"]


class Override(NamedTuple):
    """A mission field a flight or a study may override."""

    path: str  #: the mission's key path (``start.mass_kg``)
    units: str
    long_name: str


#: The overrides, by their API name (the CLI option is ``--`` and the name with ``-`` for ``_``).
OVERRIDES = {
    "mass": Override("start.mass_kg", "kg", "start mass"),
    "K": Override("K_kg_m3", "kg m-3", "fuel-volume weight K"),
    "altitude": Override("start.altitude_m", "m", "start altitude"),
    "speed": Override("start.speed_m_s", "m s-1", "start speed relative to the Earth"),
    "end_energy": Override("end.energy_m", "m", "end energy height"),
    "end_altitude": Override("end.altitude_m", "m", "target altitude"),
    "end_speed": Override("end.speed_m_s", "m s-1", "target speed relative to the Earth"),
    "end_mach": Override("end.mach", "1", "target Mach number"),
    "end_orbit_altitude": Override("end.orbit_altitude_m", "m", "altitude of the circular orbit"),
}

_POINT_END = ("end_altitude", "end_speed", "end_mach")
_BY_PATH = {o.path: name for name, o in OVERRIDES.items()}


def option(name: str) -> str:
    """The CLI option of an override (``end_energy`` -> ``--end-energy``)."""
    return "--" + name.replace("_", "-")


def _shown(value) -> str:
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return f"{float(value):.10g}"
    return show_value(value)


def _options_text(overrides: dict) -> str:
    return " ".join(f"{option(k)} {_shown(v)}" for k, v in overrides.items())


def _given(overrides: dict) -> dict:
    unknown = [k for k in overrides if k not in OVERRIDES]
    if unknown:
        raise TypeError(f"unknown override {unknown[0]!r}; expected some of {', '.join(OVERRIDES)}")
    return {k: v for k, v in overrides.items() if v is not None}


def _renamed(message: str, source: str, base_source: str, overrides: dict) -> str:
    """A refusal of the mission ``source`` (``base_source`` with ``overrides``) reworded to
    name the options and their values where it names the fields they set."""
    prefix = f"{source}: "
    if not message.startswith(prefix):
        return message
    rest = message[len(prefix):]
    fallback = f"{_options_text(overrides)} (on {base_source}): {rest}"
    head, sep, tail = rest.partition(": ")
    if not sep:
        return fallback
    if head.startswith("end="):
        items = [("end", head[4:])]
    else:
        items = []
        for part in head.split(", "):
            hit = re.fullmatch(r"([A-Za-z_][\w.]*)=(.*)", part)
            if not hit:
                return fallback
            items.append(hit.groups())
    ours, theirs = [], []
    for path, value in items:
        names = ([k for k in overrides if k.startswith("end_")] if path == "end"
                 else [_BY_PATH[path]] if _BY_PATH.get(path) in overrides else [])
        if names:
            ours += [f"{option(k)} {_shown(overrides[k])}" for k in names if f"{option(k)} " not in " ".join(ours)]
        else:
            theirs.append(f"{path}={value}")
    if not ours:
        return fallback
    where = f" of {base_source}" if theirs else ""
    return f"{', '.join(ours + theirs)}{where}: {tail}"


@contextmanager
def naming_options(source: str, base_source: str, overrides: dict):
    """Re-raise a :class:`MissionError` of the mission ``source`` (``base_source`` with
    ``overrides``) naming the options (:func:`_renamed`)."""
    try:
        yield
    except MissionError as exc:
        text = _renamed(str(exc), source, base_source, overrides)
        if text == str(exc):
            raise
        raise MissionError(text) from None


def with_overrides(mission: Mission, **overrides) -> Mission:
    """A copy of ``mission`` with some of its common fields changed, validated again.

    Parameters
    ----------
    mission : Mission
    **overrides : float
        Any of :data:`OVERRIDES` (None: unchanged): ``mass`` [kg] the start mass, ``K``
        [kg m-3], ``altitude`` [m] and ``speed`` [m s-1] of the start; the end, of one
        kind: ``end_energy`` [m]; ``end_orbit_altitude`` [m]; or a target point,
        ``end_altitude`` [m] with ``end_speed`` [m s-1] or ``end_mach`` (each replacing
        that field of a point end, the other fields kept; of another end, the point
        needs its altitude and a speed or Mach).

    Returns
    -------
    Mission
        Its ``source`` is the mission's with the options (``ssto.toml with --mass 180000``).

    Raises
    ------
    MissionError
        As :class:`Mission` for the fields changed, naming the option and its value
        (``--mass -5: expected a mass in kg > 0``).
    TypeError
        An unknown override.
    """
    given = _given(overrides)
    if not isinstance(mission, Mission):
        raise TypeError(f"mission={show_value(mission)}: expected a Mission (got {type(mission).__name__})")
    if not given:
        return mission
    base = mission.source
    source = f"{base} with {_options_text(given)}"
    kinds = [k for k in ("end_energy", "end_orbit_altitude") if k in given] + (
        ["a target point"] if any(k in given for k in _POINT_END) else [])
    if len(kinds) > 1:
        raise MissionError(f"{_options_text({k: v for k, v in given.items() if k.startswith('end_')})}: expected one "
                           "kind of end: --end-energy, --end-orbit-altitude, or a target point (--end-altitude with "
                           "--end-speed or --end-mach)")
    if "end_speed" in given and "end_mach" in given:
        raise MissionError(f"{_options_text({k: given[k] for k in ('end_speed', 'end_mach')})}: expected --end-speed "
                           "or --end-mach, not both")
    start = {"mass": "mass_kg", "altitude": "altitude_m", "speed": "speed_m_s"}
    changes = {"source": source}
    if any(k in given for k in start):
        changes["start"] = dataclasses.replace(mission.start, **{f: given[k] for k, f in start.items() if k in given})
    if "K" in given:
        changes["K_kg_m3"] = given["K"]
    if "end_energy" in given:
        changes["end"] = End("energy", energy_m=given["end_energy"])
    elif "end_orbit_altitude" in given:
        changes["end"] = End("orbit", orbit_altitude_m=given["end_orbit_altitude"])
    elif kinds:
        e = mission.end
        point = dict(altitude_m=e.altitude_m, speed_m_s=e.speed_m_s, mach=e.mach,
                     flight_path_angle_deg=e.flight_path_angle_deg) if e.kind == "point" else {}
        if "end_altitude" in given:
            point["altitude_m"] = given["end_altitude"]
        if "end_speed" in given:
            point.update(speed_m_s=given["end_speed"], mach=None)
        if "end_mach" in given:
            point.update(mach=given["end_mach"], speed_m_s=None)
        point = {k: v for k, v in point.items() if v is not None}
        if "altitude_m" not in point or not ({"speed_m_s", "mach"} & set(point)):
            raise MissionError(f"{_options_text({k: given[k] for k in _POINT_END if k in given})} (on {base}, whose end "
                               f"is {mission.end.kind!r}): a target point needs --end-altitude with --end-speed or "
                               "--end-mach")
        changes["end"] = End("point", **point)
    with naming_options(source, base, given):
        return mission.replace(**changes)


# --------------------------------------------------------------------------------------
# Studies


def _values(name: str, spec) -> tuple[np.ndarray, bool]:
    """An override's values (1-D float array) and whether it is swept (a sequence)."""
    if isinstance(spec, str):
        raise TypeError(f"{name}={spec!r}: expected a number or a sequence of numbers (a grid spec such as "
                        "'170000:190000:5' is the CLI's: parse it with eclimb.pipeline.grids.parse_grid)")
    if isinstance(spec, numbers.Real) and not isinstance(spec, bool):
        return np.array([float(spec)]), False
    try:
        arr = np.asarray(spec, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name}={show_value(spec)}: expected a number or a sequence of numbers") from None
    if arr.ndim == 0:
        return arr.reshape(1), False
    if arr.ndim != 1 or arr.size == 0:
        raise OptionError(f"{name}={show_value(spec)}: expected a number or a non-empty 1-D sequence of numbers")
    if not np.all(np.isfinite(arr)):
        raise OptionError(f"{name}={show_value(spec)}: every value must be finite")
    if np.unique(arr).size != arr.size:
        raise OptionError(f"{name}={show_value(spec)}: values must be distinct (each is a coordinate of the study)")
    return arr, True


def fly_study(table, mission=None, n1: float | None = None, n2: float | None = None, *, transitions: str = "auto",
              settings: dict | None = None, vehicle=None, workers: int | None = None, scheduler=None,
              trajectories: bool = False, **grids) -> xr.Dataset:
    """Fly a mission at every combination of values of its common fields.

    Parameters
    ----------
    table, mission, n1, n2, transitions, settings, vehicle
        As for :func:`~eclimb.runtime.flight.fly` (the mission is the base every point
        overrides).
    workers, scheduler
        As for :func:`~eclimb.runtime.flight.fly_batch`: threads here, or a
        dask.distributed cluster (a ``Client`` or its address); the same result.
    trajectories : bool
        Keep each point's trajectory along a ``step`` dimension (``t`` and the
        trajectory variables, NaN and phase −1 after its end).
    **grids : float or sequence of floats
        Overrides (:data:`OVERRIDES`: ``mass``, ``K``, ``altitude``, ``speed``,
        ``end_energy``, ``end_altitude``, ``end_speed``, ``end_mach``,
        ``end_orbit_altitude``). A sequence is swept: a dimension of that name, in the
        order given; a number sets that field at every point (a scalar coordinate).

    Returns
    -------
    xarray.Dataset
        Over the swept dimensions (none: that one point), with units: ``status``
        (fixed-width text: "ok", the reason the flight stopped, or "error: ..." for a
        point refused, naming the option), ``final_time``, ``fuel_used``,
        ``fuel_volume_used``, ``cost``, ``energy_state_time/fuel/cost``, ``end_error_*``
        and the other summary numbers of ``fly_batch``.

    Raises
    ------
    MissionError, TableError
        A base mission or a table that does not fly at all (as :func:`fly`).
    TypeError, ValueError
        An unknown override, or values that are no numbers.
    """
    gd = _guidance(table, vehicle)
    base = _as_mission(mission, gd.table)
    axes, fixed = {}, {}
    for name, spec in _given(grids).items():
        values, swept = _values(name, spec)
        if swept:
            axes[name] = values
        else:
            fixed[name] = float(values[0])
    shape = tuple(v.size for v in axes.values())
    points = [{**fixed, **dict(zip(axes, p))} for p in itertools.product(*(v.tolist() for v in axes.values()))]
    missions, refused = [], {}
    for i, ov in enumerate(points):
        try:
            missions.append(with_overrides(base, **ov))
        except MissionError as exc:
            refused[i] = f"error: {exc}"
            missions.append(None)
    flown_at = [i for i, m in enumerate(missions) if m is not None]
    batch = fly_batch(gd, [missions[i] for i in flown_at], n1, n2, transitions=transitions, settings=settings,
                      workers=workers, scheduler=scheduler)
    n = len(points)
    status = [""] * n
    for i, text in refused.items():
        status[i] = text
    for c, i in enumerate(flown_at):
        s = str(batch["status"].values[c])
        if s.startswith("error: "):
            s = "error: " + _renamed(s[7:], missions[i].source, base.source, _given(points[i]))
        status[i] = s
    dims = tuple(axes)
    variables = {}
    order = [k for k in _BATCH_NUMBERS if k in batch.data_vars]
    order += [k for k in batch.data_vars if k not in order]
    for name, var in ((k, batch[k]) for k in order):
        if var.dims == ("case",):
            pass
        elif var.dims == ("case", "step"):
            if not trajectories:
                continue
        else:
            continue
        if name == "status":
            continue
        fill = -1 if var.dtype.kind == "i" else np.nan
        full = np.full((n,) + var.shape[1:], fill, dtype=var.dtype)
        full[flown_at] = var.values
        variables[name] = (dims + var.dims[1:], full.reshape(shape + var.shape[1:]), dict(var.attrs))
    if trajectories:
        t = batch["t"]
        full = np.full((n,) + t.shape[1:], np.nan)
        full[flown_at] = t.values
        variables["t"] = (dims + ("step",), full.reshape(shape + t.shape[1:]), dict(t.attrs))
    variables = {"status": (dims, np.array(status, dtype=str).reshape(shape), dict(batch["status"].attrs)),
                 **variables}
    coords = {}
    for name, values in axes.items():
        o = OVERRIDES[name]
        coords[name] = (name, values, {"units": o.units, "long_name": o.long_name, "mission_key": o.path})
    for name, value in fixed.items():
        o = OVERRIDES[name]
        coords[name] = ((), value, {"units": o.units, "long_name": o.long_name, "mission_key": o.path})
    ds = xr.Dataset(variables, coords=coords)
    if trajectories:
        ds = ds.set_coords("t")
    from .outputs import cf_attributes

    title = (f"Design study of {base.vehicle}'s mission {base.source} over "
             f"{' x '.join(f'{d} ({axes[d].size})' for d in dims) or 'one point'}")
    ds.attrs = {**cf_attributes(title, "eclimb.fly_study"), **batch.attrs, "mission": base.source,
                "swept": " ".join(dims)}
    return ds


def study_points(ds: xr.Dataset) -> xr.Dataset:
    """A study's summary with one row per point: a Dataset over ``point`` whose first
    variables are the swept values (for a CSV file: one line per point)."""
    dims = [d for d in ds.dims if d != "step"]
    summary = ds[[n for n in ds.data_vars if "step" not in ds[n].dims]]
    if "t" in summary.coords:
        summary = summary.drop_vars("t")
    flat = summary.stack(point=dims) if dims else summary.expand_dims("point")
    cols = {}
    for name in dims + [n for n in ds.coords if ds[n].ndim == 0 and n in OVERRIDES]:
        value = flat[name].values if name in dims else np.full(flat.sizes["point"], float(ds[name]))
        cols[name] = ("point", np.asarray(value, dtype=np.float64), dict(ds[name].attrs))
    for name in summary.data_vars:
        cols[name] = ("point", flat[name].values, dict(ds[name].attrs))
    return xr.Dataset(cols, coords={"point": np.arange(flat.sizes["point"])}, attrs=dict(ds.attrs))


# --------------------------------------------------------------------------------------
# Batches on a dask.distributed cluster


def _client(scheduler):
    """(Client, whether it is ours to close) for ``scheduler``: an address or a Client
    (as the table builds take it: :func:`eclimb.pipeline.build._client`)."""
    from distributed import Client

    if isinstance(scheduler, Client):
        return scheduler, False
    if not isinstance(scheduler, str):
        raise OptionError(f"scheduler={show_value(scheduler)}: expected an address such as tcp://host:8786 or a "
                          "distributed.Client")
    try:
        return Client(scheduler, timeout="5s"), True
    except (OSError, TimeoutError) as exc:
        raise OptionError(f"scheduler {scheduler!r} is unreachable: {exc}") from None


#: A worker's Guidance per (table, vehicle) it was sent (kept: the table opened once).
_WORKER_GUIDANCE: dict = {}
_WORKER_LOCK = threading.Lock()


def _fly_chunk(table, vehicle, missions, n1, n2, transitions, settings, table_sha256):
    """On a worker: fly prepared missions, returning their records (as ``_record``)."""
    key = (table if isinstance(table, str) else id(table), id(vehicle))
    with _WORKER_LOCK:  # a Guidance keeps its resolved tables in a dict: prepared one at a time
        if key not in _WORKER_GUIDANCE:
            while len(_WORKER_GUIDANCE) >= 4:
                _WORKER_GUIDANCE.pop(next(iter(_WORKER_GUIDANCE)))
            _WORKER_GUIDANCE[key] = (table, vehicle, Guidance(table, vehicle=vehicle))
        gd = _WORKER_GUIDANCE[key][2]
        if gd.table_sha256 != table_sha256:
            raise TableError(f"{table if isinstance(table, str) else '<table>'}: the worker's table has sha256 "
                             f"{gd.table_sha256[:16]}..., not the client's {table_sha256[:16]}...: the same path "
                             "holds another table on the worker")
        jobs = [_prepare(gd, m, n1, n2, transitions, settings) for m in missions]
    return [_record(job) for job in jobs]


def scheduled_records(gd: Guidance, jobs: list, n1, n2, transitions, settings, scheduler) -> list:
    """:func:`fly_batch`'s flights (``_record`` of each prepared job, in order) on a
    dask.distributed cluster: the table is sent by its path where it is a file (each
    worker opens it once), else as the Dataset; the missions in chunks."""
    client, ours = _client(scheduler)
    try:
        if not jobs:
            return []
        src = gd.table.encoding.get("source")
        table = src if src and os.path.isfile(src) else gd.table
        table_f, vehicle_f = client.scatter([table, jobs[0].vehicle], broadcast=True)
        threads = sum(client.nthreads().values()) or 1
        size = max(1, math.ceil(len(jobs) / (4 * threads)))
        futures = [client.submit(_fly_chunk, table_f, vehicle_f, [j.mission for j in jobs[i:i + size]], n1, n2,
                                 transitions, settings, gd.table_sha256, pure=False)
                   for i in range(0, len(jobs), size)]
        out = []
        for part in client.gather(futures):
            out.extend(part)
        return out
    finally:
        if ours:
            client.close()
