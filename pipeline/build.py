"""The table build: the energy-state optimum over (energy, mass, K), its jumps and their
transitions, on dask.

One task computes a block of energies at one mass for every K; one task per mass joins
its blocks, finds and refines the jumps of each K column (jump detection needs the whole
column) and searches each jump's departures (:mod:`.transitions`). Tasks run on dask's
local process pool by default (threads are about as fast since the numpy stages became
compiled loops: the ssto's default table 7.6 s against 9.1 s on two cores,
``benchmarks/bench_build.py``; the pool's workers are killed with a failed or interrupted
build), or on a dask.distributed cluster given by address or Client. The same graph runs
either way and gives bit-identical tables. Then the build's own process flies every
departure on with the runtime's flight (:mod:`.choice`), so that the table's transitions
are what a flight flies.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

from eclimb.runtime.atmosphere import Atmosphere
from eclimb.runtime.atomic import atomic_write, remove_stale_temporaries, temporary_name_pattern
from eclimb.runtime.earth import coriolis_omega_gamma
from eclimb.runtime.schema import (BRANCH_DIMS, BRANCH_VARIABLES, CHOICE_VARIABLES, CONSTRAINTS, DEPARTURE_VARIABLES,
                                   FLOWN_AXES, FLOWN_VARIABLES, JUMP_DIMS, JUMP_KINDS, JUMP_VARIABLES, TABLE_FORMAT,
                                   TRANSITION_DIMS, TRANSITION_STATUS, flag_attrs)
from eclimb.runtime.table import table_encoding
from eclimb.runtime.vehicle import Vehicle, load_vehicle

from .energy_state import (
    DEFAULT_SETTINGS,
    Problem,
    check_inputs,
    branch_values,
    make_problem,
    maximise,
    speed_range,
    variable_attrs,
)
from .grids import GENERIC_DEFAULTS, VEHICLE_DEFAULTS, grid_from_spec, grid_size, parse_grid
from .jumps import Jumps, align_jump_slots, find_jump_cells, refine_jumps
from .progress import ProgressBar
from .transitions import DIVE_N1, DIVE_N2, column_departures
from eclimb.runtime.errors import OptionError

__all__ = ["build_table", "write_table", "reachable_energy", "default_build", "check_table_path",
           "check_table_size"]


def default_build(vehicle: Vehicle) -> dict:
    """The default build options of a vehicle (:data:`~eclimb.pipeline.grids.VEHICLE_DEFAULTS`)."""
    return VEHICLE_DEFAULTS.get(vehicle.name, GENERIC_DEFAULTS)


def reachable_energy(pb: Problem, mass: float, K: float = 0.0, top: float = 1.0e7) -> float:
    """Largest energy at which any speed is feasible at ``mass`` (a geometric scan). [m]"""
    E = np.geomspace(100.0, top, 161)
    v_lo, v_hi, _ = speed_range(pb, E)
    mx = maximise(pb, E, np.full(E.shape, mass), np.full(E.shape, K), v_lo, v_hi, DEFAULT_SETTINGS, n_grid=81)
    ok = np.flatnonzero(mx.vertex[:, 0] >= 0)
    if ok.size == 0:
        return 0.0
    last = ok[-1]
    return float(E[min(last + 1, E.size - 1)])


def _grid_block(pb: Problem, energy: np.ndarray, mass: float, Ks: np.ndarray, settings: dict) -> dict:
    """Branch values on a block of energies at one mass, for every K: arrays (n_e, nK, 2)."""
    n, nK = energy.size, Ks.size
    m = np.full(n, mass)
    v_lo, v_hi, _ = speed_range(pb, energy)
    mx = maximise(pb, energy, m, np.broadcast_to(Ks, (n, nK)), v_lo, v_hi, settings)
    rows = np.repeat(energy, nK), np.repeat(m, nK), np.tile(Ks, n)
    vals = branch_values(pb, *rows, mx, settings)
    return {name: v.reshape(n, nK, 2) for name, v in vals.items()}


def _mass_column(pb: Problem, energy: np.ndarray, mass: float, Ks: np.ndarray, settings: dict, *blocks):
    """Join one mass's energy blocks, then find and refine the jumps of each K column."""
    vals = {name: np.concatenate([b[name] for b in blocks], axis=0) for name in blocks[0]}
    valid = vals["valid"].transpose(0, 2, 1)  # (n_e, 2, nK)
    h = np.where(valid, vals["h"].transpose(0, 2, 1), np.nan)
    col, cell = find_jump_cells(h, valid)
    jumps = refine_jumps(pb, energy, col, cell, np.full(Ks.size, mass), Ks, vals["V"].transpose(0, 2, 1), settings)
    return vals, jumps, mass_departures(pb, energy, vals, jumps, Ks, mass)


def table_column_inputs(table: xr.Dataset, j: int) -> tuple[dict, Jumps]:
    """One mass of a built table as :func:`mass_departures` takes it: the branch
    variables ``(n_e, nK, 2)`` and the mass's jumps (``column`` indexes K)."""
    c = table.isel(mass=j)
    vals = {k: c[k].transpose("energy", "K", "branch").values for k in BRANCH_VARIABLES}
    slot, col = np.nonzero(np.isfinite(c.jump_E.transpose("jump", "K").values))
    f = {k: c[f"jump_{k}"].transpose("jump", "K").values[slot, col] for k in (
        "E", "V1", "V2", "h1", "h2", "gamma1", "gamma2", "P_over_Phi1", "P_over_Phi2", "kind", "constraint1",
        "constraint2")}
    return vals, Jumps(col, f["E"], f["V1"], f["V2"], f["h1"], f["h2"], f["gamma1"], f["gamma2"], f["P_over_Phi1"],
                       f["P_over_Phi2"], f["kind"], f["constraint1"], f["constraint2"])


def mass_departures(pb: Problem, energy: np.ndarray, vals: dict, jumps: Jumps, Ks: np.ndarray, mass: float,
                    dt: float = 1.0) -> dict:
    """The departure of every jump of one mass for every (n1, n2) pair, all its K columns at once.

    Parameters
    ----------
    pb : Problem
    energy : ndarray, shape (n_e,)
        The energy grid. [m]
    vals : dict
        Branch variables of the mass, arrays (n_e, nK, 2).
    jumps : Jumps
        The mass's refined jumps (``column`` indexes ``Ks``).
    Ks : ndarray, shape (nK,)
        [kg m-3]
    mass : float
        [kg]
    dt : float
        RK4 step of the arcs. [s]

    Returns
    -------
    dict
        :func:`~eclimb.pipeline.transitions.column_departures`' arrays, in the order of ``jumps``.
    """
    order = np.lexsort((jumps.E, jumps.column))
    k_of = jumps.column[order]
    E_sorted = jumps.E[order]
    E_prev = np.where(np.r_[False, k_of[1:] == k_of[:-1]], np.r_[-np.inf, E_sorted[:-1]], -np.inf)
    per_jump = {name: v[:, k_of, :].transpose(1, 0, 2) for name, v in vals.items()}  # (J, n_e, 2)
    jdict = {"E": E_sorted, "V1": jumps.V1[order], "V2": jumps.V2[order], "gamma1": jumps.gamma1[order],
             "gamma2": jumps.gamma2[order], "kind": jumps.kind[order], "h1": jumps.h1[order], "h2": jumps.h2[order],
             "E_prev": E_prev}
    trans = column_departures(pb, energy, per_jump, jdict, Ks[k_of], np.full(k_of.size, mass), dt=dt)
    # back to the order of `jumps`
    inverse = np.empty_like(order)
    inverse[order] = np.arange(order.size)
    return {name: v[inverse] for name, v in trans.items()}


def _earth(flat_earth, latitude, azimuth, defaults) -> dict:
    if flat_earth is None:
        flat_earth = defaults["earth"] == "flat" and latitude is None and azimuth is None
    if flat_earth:
        if latitude is not None or azimuth is not None:
            raise OptionError("--flat-earth cannot be combined with --latitude/--azimuth (a flat Earth does not rotate)")
        return {"model": "flat", "latitude_deg": None, "azimuth_deg": None, "omega_gamma": 0.0}
    lat0, az0 = (0.0, 90.0) if defaults["earth"] == "flat" else defaults["earth"]
    lat = lat0 if latitude is None else float(latitude)
    az = az0 if azimuth is None else float(azimuth)
    if not (math.isfinite(lat) and -90.0 <= lat <= 90.0):
        raise OptionError(f"latitude={latitude!r} deg: expected a number from -90 to 90")
    if not math.isfinite(az):
        raise OptionError(f"azimuth={azimuth!r} deg: expected a finite number (degrees from north towards east)")
    omega = float(coriolis_omega_gamma(math.radians(lat), math.radians(az)))
    return {"model": "spherical", "latitude_deg": lat, "azimuth_deg": az, "omega_gamma": omega}


def _client(scheduler):
    """A distributed Client for ``scheduler`` (an address or a Client), or None."""
    if scheduler is None:
        return None
    from distributed import Client

    if isinstance(scheduler, Client):
        return scheduler
    if not isinstance(scheduler, str):
        raise OptionError(f"scheduler={scheduler!r}: expected an address such as tcp://host:8786 or a distributed.Client")
    try:
        return Client(scheduler, timeout="5s")
    except (OSError, TimeoutError) as exc:
        raise OptionError(f"scheduler {scheduler!r} is unreachable: {exc}") from None


#: Points of the energy grid of a vehicle without default grids (geometric, up to what it reaches).
_GENERIC_ENERGY_POINTS = 200

#: Bytes of a table per (energy, mass, K) node: its branch variables (float64, the
#: constraint and valid flags one byte each) at the two branches. The jump and transition
#: variables are over (jump, n1, n2, mass, K), a few jumps: small beside them.
TABLE_BYTES_PER_NODE = 2 * (8 * (len(BRANCH_VARIABLES) - 2) + 2)

#: How many times over a build holds its table at its peak: the columns computed, the
#: table assembled from them, the table resolved for the flights of the transition choice,
#: the netCDF write's buffers (an estimate, rounded up).
BUILD_MEMORY_FACTOR = 4

#: Memory assumed where the operating system does not say (os.sysconf). [bytes]
_FALLBACK_MEMORY = 16 * 2**30

def memory_bytes() -> int:
    """The machine's physical memory (``os.sysconf``), or 16 GiB where it does not say. [bytes]"""
    try:
        n = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, OSError, ValueError):
        return _FALLBACK_MEMORY
    return int(n) if n > 0 else _FALLBACK_MEMORY


def _blame(name: str, text: str, given: dict, v: Vehicle) -> str:
    """The grid a message is about: the option as given, or the vehicle's default."""
    if given[name]:
        return f"--{name} {text!r}"
    return f"the default {name} grid of vehicle {v.name!r}, {text!r} (set --{name} to choose another)"


def _blamed(exc: ValueError, name: str, spec, given: dict, v: Vehicle) -> OptionError:
    """A grid's error about a default spec, reworded not to look given."""
    message = str(exc)
    prefix = f"--{name} {spec!r}: "
    if given[name]:
        return exc
    return OptionError(f"{_blame(name, str(spec), given, v)}: {message[len(prefix):] if message.startswith(prefix) else message}")


def _grid_size(spec, name: str, given: dict, v: Vehicle) -> int:
    try:
        return grid_size(spec, name)
    except ValueError as exc:
        raise _blamed(exc, name, spec, given, v) from None


def _grid(spec, name: str, given: dict, v: Vehicle) -> tuple[np.ndarray, str]:
    try:
        return grid_from_spec(spec, name)
    except ValueError as exc:
        raise _blamed(exc, name, spec, given, v) from None


def _spec_text(spec) -> str:
    if isinstance(spec, str):
        return spec
    arr = np.atleast_1d(np.asarray(spec, dtype=np.float64))
    return ",".join(f"{x:g}" for x in arr) if arr.size <= 4 else f"{arr.size} values {arr[0]:g}..{arr[-1]:g}"


def check_table_size(sizes: dict, specs: dict, given: dict, v: Vehicle) -> None:
    """Refuse, before any work, grids whose table would not fit in this machine's memory
    (:data:`TABLE_BYTES_PER_NODE` per node, :data:`BUILD_MEMORY_FACTOR` times over,
    against :func:`memory_bytes`)."""
    nodes = sizes["energy"] * sizes["mass"] * sizes["K"]
    table = nodes * TABLE_BYTES_PER_NODE
    memory = memory_bytes()
    if table * BUILD_MEMORY_FACTOR <= memory:
        return
    grids = " x ".join(f"{'' if given[n] else 'default '}--{n} {_spec_text(specs[n])!r}"
                       for n in ("energy", "mass", "K") if specs[n] is not None)
    gib = 2.0**30
    raise OptionError(f"{grids}: {sizes['energy']} x {sizes['mass']} x {sizes['K']} = {nodes:.4g} (energy, mass, K) "
                      f"nodes, a table of {table / gib:.4g} GiB (a build holds it about {BUILD_MEMORY_FACTOR} times "
                      f"over): expected at most {memory / BUILD_MEMORY_FACTOR / gib:.4g} GiB of table on this machine "
                      f"({memory / gib:.4g} GiB of memory); use coarser grids")


def _check_flyable(axis: str, n: int, spec, given: dict, v: Vehicle) -> None:
    """Refuse a one-node energy or mass grid: the table could not be flown."""
    if n >= 2:
        return
    unit = "m" if axis == "energy" else "kg"
    value = float(parse_grid(spec, axis)[0])
    raise OptionError(f"{_blame(axis, _spec_text(spec), given, v)}: axis {axis!r} has 1 node ({value:g} {unit}); "
                      f"expected at least 2 to fly ({FLOWN_AXES[axis]})")


def _worker_dies_with(parent: int) -> None:
    """Initializer of a build's worker process: die with the build. On Linux the kernel
    sends SIGKILL when the parent dies (prctl PR_SET_PDEATHSIG), even by SIGKILL; a parent
    already gone by then ends the worker at once. Ctrl-C is the parent's to handle (it
    ends the workers): the workers ignore SIGINT, which the terminal sends to them too."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            PR_SET_PDEATHSIG = 1
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the parent's cleanup still ends the workers
            pass
    if os.getppid() != parent:
        os._exit(1)


class _worker_pool:
    """The process pool of a local build, whose workers die with it: on any exception
    (an error, Ctrl-C, the CLI's SIGTERM) they are killed at once rather than left to
    finish their tasks, and on Linux the kernel kills them if the build process dies
    (:func:`_worker_dies_with`). Fork where the platform has it: spawned workers would
    re-import the caller's ``__main__``, which breaks scripts without an ``if __name__ ==
    "__main__"`` guard."""

    def __enter__(self):
        import functools
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        import dask
        from dask.multiprocessing import initialize_worker_process

        # as dask's own pool: the same string hashes in every worker
        if os.environ.get("PYTHONHASHSEED") in (None, "0"):
            os.environ["PYTHONHASHSEED"] = "6640"
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        workers = dask.config.get("num_workers", None) or os.cpu_count() or 1
        init = functools.partial(initialize_worker_process,
                                 user_initializer=functools.partial(_worker_dies_with, os.getpid()))
        self.pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context(method), initializer=init)
        return self.pool

    def __exit__(self, kind, exc, tb):
        if kind is None:
            self.pool.shutdown(wait=True)
            return False
        processes = list((getattr(self.pool, "_processes", None) or {}).values())
        for p in processes:
            try:
                p.kill()
            except (OSError, ValueError):
                pass
        self.pool.shutdown(wait=False, cancel_futures=True)
        for p in processes:
            try:
                p.join(timeout=5)
            except (OSError, ValueError, AssertionError):
                pass
        return False


def build_table(vehicle: Vehicle | str, *, objective: str | None = None, energy=None, mass=None, K=None,
                flat_earth: bool | None = None, latitude: float | None = None, azimuth: float | None = None,
                quick: bool = False, scheduler=None, local_scheduler: str = "processes",
                progress: bool | None = None, settings: dict | None = None,
                require_flyable: bool = False) -> xr.Dataset:
    """Build the energy-state table of a vehicle (the pipeline's product).

    Parameters
    ----------
    vehicle : Vehicle or str
        A vehicle, a shipped vehicle's name or a vehicle file.
    objective : {"fuel", "time"}, optional
        Default per vehicle (:data:`~eclimb.pipeline.grids.VEHICLE_DEFAULTS`).
    energy, mass, K : str or array_like, optional
        Grids (:func:`~eclimb.pipeline.grids.parse_grid` specs or arrays): energy [m],
        mass [kg], fuel-volume weight [kg m-3]. Defaults per vehicle.
    flat_earth : bool, optional
        Flat Earth (R → ∞, g = g_s); default per vehicle.
    latitude, azimuth : float, optional
        Launch latitude and heading azimuth [deg] of the spherical, rotating Earth
        (Ω_γ = ω_E cos φ sin A). Default 0 and 90 (eastward from the equator).
    quick : bool
        A coarse grid for tests and demos (explicit grids still win).
    scheduler : str or distributed.Client, optional
        Run on this dask.distributed cluster instead of the local pool.
    local_scheduler : {"processes", "threads", "synchronous"}
        The local dask scheduler.
    progress : bool, optional
        Show a progress bar (default: when stderr is a terminal).
    settings : dict, optional
        Numerical settings (:data:`~eclimb.pipeline.energy_state.DEFAULT_SETTINGS`).
    require_flyable : bool
        Refuse, before any work, an energy or mass grid of one node: the table could
        not be flown (:class:`~eclimb.Guidance` refuses it). ``eclimb build`` sets it; a
        one-column table for a study is built without.

    Returns
    -------
    xarray.Dataset
        Branch variables over (branch, energy, mass, K), the jump table over
        (jump, mass, K), CF attributes, and the build configuration as JSON.

    Raises
    ------
    ValueError
        For bad options or grids (named in the message; a default grid is named as the
        vehicle's default), grids whose table would not fit in this machine's memory
        (:func:`check_table_size`, before any work), or an unreachable scheduler.
    """
    import dask

    v = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
    defaults = default_build(v)
    grid_defaults = defaults["quick"] if quick else defaults
    objective = defaults["objective"] if objective is None else objective
    s = dict(DEFAULT_SETTINGS)
    if settings:
        unknown = sorted(set(settings) - set(DEFAULT_SETTINGS))
        if unknown:
            raise OptionError(f"settings: unknown keys {unknown}; expected some of {sorted(DEFAULT_SETTINGS)}")
        s.update(settings)
    earth = _earth(flat_earth, latitude, azimuth, defaults)
    # the grids' specs, each as given or the vehicle's default (messages say which)
    m_spec = mass if mass is not None else grid_defaults["mass"]
    if m_spec is None:
        lo, hi = v.mass_range
        m_spec = f"{lo!r}:{hi!r}:5" if hi > lo else repr(lo)
    K_spec = K if K is not None else grid_defaults["K"]
    e_spec = energy if energy is not None else grid_defaults["energy"]
    given = {"energy": energy is not None, "mass": mass is not None, "K": K is not None}
    sizes = {"energy": _GENERIC_ENERGY_POINTS if e_spec is None else _grid_size(e_spec, "energy", given, v),
             "mass": _grid_size(m_spec, "mass", given, v), "K": _grid_size(K_spec, "K", given, v)}
    check_table_size(sizes, {"energy": e_spec, "mass": m_spec, "K": K_spec}, given, v)
    masses, m_text = _grid(m_spec, "mass", given, v)
    Ks, K_text = _grid(K_spec, "K", given, v)
    lightest = np.array([v.mass_range[0]])
    for name, text, m_check, K_check in (("mass", m_text, masses, np.zeros(1)), ("K", K_text, lightest, Ks)):
        try:
            check_inputs(v, np.ones(1), m_check, K_check)
        except ValueError as exc:
            raise OptionError(f"{_blame(name, text, given, v)}: {exc}") from None
    if require_flyable:
        for axis in FLOWN_AXES:
            if axis != "energy" or e_spec is not None:
                _check_flyable(axis, sizes[axis], (e_spec if axis == "energy" else m_spec), given, v)
    atm = Atmosphere.us76()
    pb = make_problem(v, objective=objective, omega_gamma=earth["omega_gamma"], flat_earth=earth["model"] == "flat",
                      atmosphere=atm)
    if e_spec is None:
        top = reachable_energy(pb, float(masses[0]))
        if top <= 0:
            raise OptionError(f"vehicle {v.name!r} has no feasible speed at any energy at {masses[0]:g} kg "
                              f"({_blame('mass', m_text, given, v)})")
        e_spec = f"{min(500.0, top / 4)!r}:{top / 1.06!r}:{_GENERIC_ENERGY_POINTS}:log"
    energies, e_text = _grid(e_spec, "energy", given, v)
    what = _blame("energy", e_text, given, v)
    if energies[0] <= 0:
        raise OptionError(f"{what}: energies must be > 0 m")
    top = reachable_energy(pb, float(masses[0]), float(Ks[0]), top=max(1.0e7, 2 * energies[-1]))
    if energies[-1] > top:
        raise OptionError(f"{what}: the grid reaches {energies[-1]:.6g} m, beyond what vehicle "
                          f"{v.name!r} can reach (no feasible speed above about {top:.4g} m at {masses[0]:g} kg"
                          f"{'' if given['mass'] else ', the lightest mass of its default mass grid'})")
    client = _client(scheduler)
    pb_d = dask.delayed(pb, pure=True, traverse=False)
    e_d = dask.delayed(energies, pure=True, traverse=False)
    s_d = dask.delayed(s, pure=True, traverse=False)
    K_d = dask.delayed(Ks, pure=True, traverse=False)
    # Chunks: a block of energies at one mass, all K (the speed grid is shared by the K);
    # then one task per mass joins its blocks and refines that mass's jumps.
    block = int(s["energy_block"])
    starts = range(0, energies.size, block)
    tasks = []
    for j in range(masses.size):
        blocks = [dask.delayed(_grid_block, pure=True)(pb_d, energies[i:i + block], float(masses[j]), K_d, s_d)
                  for i in starts]
        tasks.append(dask.delayed(_mass_column, pure=True)(pb_d, e_d, float(masses[j]), K_d, s_d, *blocks))
    show = sys.stderr.isatty() if progress is None else bool(progress)
    bar = ProgressBar(len(tasks) * (len(starts) + 1), "tasks", enabled=show)
    if client is None:
        if local_scheduler not in ("processes", "threads", "synchronous"):
            raise OptionError(f"local_scheduler={local_scheduler!r}: expected 'processes', 'threads' or 'synchronous'")
        with bar.dask_callback(("_grid_block", "_mass_column")):
            if local_scheduler == "processes":
                with _worker_pool() as pool:
                    results = dask.compute(*tasks, scheduler="processes", pool=pool)
            else:
                results = dask.compute(*tasks, scheduler=local_scheduler)
    else:
        from distributed import as_completed

        futures = client.compute(tasks)
        for _ in as_completed(futures):
            bar.update(len(starts) + 1)
        results = client.gather(futures)
        if isinstance(scheduler, str):  # our own connection; a Client passed in stays open
            client.close()
    bar.close()
    # the file's absolute path: a flight finds the vehicle by it (runtime.table_vehicle)
    source = str(Path(v.source).resolve()) if Path(v.source).is_file() else v.source
    config = {"vehicle": v.name, "vehicle_source": source, "objective": objective, "energy": e_text,
              "mass": m_text, "K": K_text, "quick": bool(quick), "earth": earth, "settings": s,
              "atmosphere": "US 1976 (ussa1976), 25 m grid to 150 km"}
    ds = _assemble(v, objective, earth, energies, masses, Ks, results, config)
    return _add_flown_transitions(ds, v)


def _add_flown_transitions(ds: xr.Dataset, vehicle: Vehicle) -> xr.Dataset:
    """Each departure flown on by the runtime's own flight, and each jump tracked straight
    through, with the vehicle being built (:func:`~eclimb.pipeline.choice.flown_transitions`):
    the transitions' rejoins, costs and envelope, the best pair and the lookup of
    ``transitions="auto"``."""
    from .choice import flown_transitions  # imports the flight runtime (numba): on this path only

    flown = flown_transitions(ds, vehicle=vehicle)
    ds["transition_status"].values[...] = flown["status"]
    for name, (units, long_name) in FLOWN_VARIABLES.items():
        ds[name] = (TRANSITION_DIMS, flown[name], {"units": units, "long_name": long_name})
    for name, what in (("best_n1", "first arc"), ("best_n2", "rejoin arc")):
        ds[name] = (JUMP_DIMS, flown[name], {"units": "1", "long_name": f"load factor of the {what} of the best "
                                                                      "transition (least excess_cost)"})
    for name, (units, long_name) in CHOICE_VARIABLES.items():
        ds[name] = (JUMP_DIMS, flown[name], {"units": units, "long_name": long_name})
    return ds


def _assemble(v, objective, earth, energies, masses, Ks, results, config) -> xr.Dataset:
    shape = (2, energies.size, masses.size, Ks.size)
    data = {name: np.full(shape, np.nan) for name in BRANCH_VARIABLES}
    data["constraint"] = np.zeros(shape, dtype=np.int8)
    data["valid"] = np.zeros(shape, dtype=bool)
    names = {"jump_E": "E", "jump_V1": "V1", "jump_V2": "V2", "jump_h1": "h1", "jump_h2": "h2",
             "jump_gamma1": "gamma1", "jump_gamma2": "gamma2", "jump_P_over_Phi1": "J1", "jump_P_over_Phi2": "J2"}
    picks, features = {}, {}
    for j, (vals, jumps, trans) in enumerate(results):
        for name in data:
            data[name][:, :, j, :] = vals[name].transpose(2, 0, 1)
        for k in range(Ks.size):
            sel = np.flatnonzero(jumps.column == k)
            sel = sel[np.argsort(jumps.E[sel], kind="stable")]
            picks[(j, k)] = (jumps, sel, trans)
            features[(j, k)] = (jumps.E[sel], jumps.h1[sel], jumps.h2[sel], jumps.kind[sel])
    # one slot of the jump dimension is one physical jump across masses and K
    order = [(j, k) for k in range(Ks.size) for j in range(masses.size)]
    slots, n_slots = align_jump_slots(order, features)
    jshape = (n_slots, masses.size, Ks.size)
    jdata = {name: np.full(jshape, np.nan) for name in JUMP_VARIABLES}
    jkind = np.zeros(jshape, dtype=np.int8)
    jcon = np.zeros((2,) + jshape, dtype=np.int8)
    jcount = np.zeros((masses.size, Ks.size), dtype=np.int32)
    tshape = (n_slots, len(DIVE_N1), len(DIVE_N2), masses.size, Ks.size)
    tdata = {name: np.full(tshape, np.nan) for name in DEPARTURE_VARIABLES}
    tstatus = np.full(tshape, -1, dtype=np.int8)
    for (j, k), (jumps, sel, trans) in picks.items():
        jcount[j, k] = sel.size
        for slot, i in zip(slots[(j, k)], sel):
            for name, field in names.items():
                jdata[name][slot, j, k] = getattr(jumps, field)[i]
            jkind[slot, j, k] = jumps.kind[i]
            jcon[:, slot, j, k] = jumps.constraint1[i], jumps.constraint2[i]
            for name in DEPARTURE_VARIABLES:
                tdata[name][slot, :, :, j, k] = trans[name][i]
            tstatus[slot, :, :, j, k] = trans["transition_status"][i]
    dims, jdims, tdims = BRANCH_DIMS, JUMP_DIMS, TRANSITION_DIMS
    out = {}
    for name, (units, long_name) in BRANCH_VARIABLES.items():
        arr = data[name].astype(np.int8) if name == "valid" else data[name]
        out[name] = (dims, arr, variable_attrs(name, units, long_name))
    for name, (units, long_name) in JUMP_VARIABLES.items():
        out[name] = (jdims, jdata[name], {"units": units, "long_name": long_name})
    out["jump_kind"] = (jdims, jkind, {"long_name": "kind of jump (0: no jump in this slot)",
                                       **flag_attrs(JUMP_KINDS)})
    for b, when in ((0, "before"), (1, "after")):
        out[f"jump_constraint{b + 1}"] = (jdims, jcon[b], {
            "long_name": f"edge of the feasible set the branch {when} the jump sits on at E bar (its speed is "
                         "the constraint speed there)",
            **flag_attrs(CONSTRAINTS)})
    out["jump_count"] = (("mass", "K"), jcount, {"long_name": "number of jumps at this mass and K"})
    for name, (units, long_name) in DEPARTURE_VARIABLES.items():
        out[name] = (tdims, tdata[name], {"units": units, "long_name": long_name})
    out["transition_status"] = (tdims, tstatus, {
        "long_name": "whether the transition was flown (0), or why not; -1: no jump in this slot",
        **flag_attrs(TRANSITION_STATUS)})
    coords = {
        "branch": ("branch", np.array([0, 1], dtype=np.int8),
                   {"long_name": "maximum of the objective over V: 0 global, 1 second-best separated"}),
        "energy": ("energy", energies, {"units": "m", "long_name": "energy height E = h R/(R+h) + V^2/(2 g_s)"}),
        "mass": ("mass", masses, {"units": "kg", "long_name": "vehicle mass"}),
        "K": ("K", Ks, {"units": "kg m-3", "long_name": "fuel-volume weight of the cost (Eq. 3)"}),
        "n1": ("n1", np.asarray(DIVE_N1), {"units": "1", "long_name": "load factor of a dive's first arc "
                                                                   "(a climb flies the swapped pair: n1 from n2)"}),
        "n2": ("n2", np.asarray(DIVE_N2), {"units": "1", "long_name": "load factor of a dive's second arc "
                                                                   "(a climb flies n2 from n1)"}),
        "jump": ("jump", np.arange(jshape[0], dtype=np.int32),
                 {"long_name": "jump slot: the same physical jump at every mass and K (NaN where a column lacks it), "
                               "slots in order of their median energy"}),
    }
    from eclimb import __version__

    ds = xr.Dataset(out, coords=coords)
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    ds.attrs = {
        "Conventions": "CF-1.8",
        "title": f"Energy-state guidance table of {v.name} ({objective} objective)",
        "history": f"{now}: built by eclimb {__version__} (eclimb.build_table)",
        "source": f"eclimb {__version__}",
        "references": "Ardema, Bowles, Terjesen & Whittaker, Approximate Altitude Transitions for High-Speed Aircraft",
        "table_format": TABLE_FORMAT,
        "vehicle": v.name,
        "vehicle_sha256": v.sha256,
        "objective": objective,
        "earth_model": earth["model"],
        "omega_gamma": earth["omega_gamma"],
        "build_config": json.dumps(config, sort_keys=True),
    }
    if earth["model"] == "spherical":
        ds.attrs["latitude_deg"] = earth["latitude_deg"]
        ds.attrs["azimuth_deg"] = earth["azimuth_deg"]
    return ds


def check_table_path(path: str | os.PathLike, option: str = "--out") -> Path:
    """Refuse, before a build, a table path that cannot be written: not a ``.nc`` file, a
    directory, or in a folder that does not exist or is not writable.

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    shown = f"{option} {str(path)!r}" if option.startswith("-") else f"{option}={str(path)!r}"
    if path.is_dir():
        raise OptionError(f"{shown}: is a directory; expected a table file's path (such as {str(path / 'table.nc')!r})")
    if path.suffix != ".nc":
        raise OptionError(f"{shown}: expected a .nc file (a table is netCDF), got "
                          f"{repr(path.suffix) if path.suffix else 'no'} suffix")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OptionError(f"{shown}: folder {str(folder)!r} does not exist")
    # a probe, as the write will do it (permissions, a read-only file system, root's own rules)
    prefix, suffix = temporary_name_pattern(path)
    try:
        fd, probe = tempfile.mkstemp(prefix=f"{prefix}probe.", suffix=suffix, dir=folder)
    except OSError as exc:
        raise OptionError(f"{shown}: folder {str(folder)!r} is not writable ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)
    return path


def write_table(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write a table to netCDF (netCDF4, compressed) atomically.

    The file is written under a temporary name in the destination folder and renamed
    into place only when complete, so an interrupted write leaves no file that looks
    like a table (at most a ``.*.tmp`` file, removed on ordinary errors). A temporary
    file of an earlier write to the same path whose process is gone (one killed) is
    removed first (:func:`~eclimb.runtime.atomic.remove_stale_temporaries`: the name
    records the writer's host and pid; those of a live writer, or of another host, stay).

    Raises
    ------
    ValueError
        For a path :func:`check_table_path` refuses (not ``.nc``, a directory, a folder
        that does not exist or is not writable).
    """
    path = check_table_path(path, "path")
    remove_stale_temporaries(path)
    encoding = table_encoding(ds)
    atomic_write(path, lambda tmp: ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=encoding))
    return path
