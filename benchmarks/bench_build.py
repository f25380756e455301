"""Wall time of a table build, per vehicle, on each dask scheduler eclimb supports.

Prints, for each vehicle, the time of its default build (``eclimb.build_table`` with
the vehicle's own grids, or the coarse ``--quick`` grids) on dask's local process pool,
on its thread pool and on a two-worker ``distributed.LocalCluster`` (one thread per
worker process, passed as ``scheduler=client``); the number of grid points (energy x
mass x K) and the time per grid point; and whether the cluster's table equals the
local process pool's (every data variable and coordinate, NaN equal to NaN; the
``history`` attribute, which holds the build time, is left out). This is the
measurement behind the choice of the process pool as the default local scheduler.
It also prints the cost of the build's transition stage (every jump flown with every
(n1, n2) pair): flown again serially from the built table, its wall time, the time per
transition and the number of arc integrations and RK4 steps.

Each build is timed once (the best of ``--repeat`` runs if given); the cluster's
start-up is timed separately and is not part of its build time. After each build it
prints the peak memory so far (``ru_maxrss``, a high-water mark): of this process (the
thread pool's builds run in it) and of the largest child process that has ended (the
local process pool's workers). A full build of the ssto takes a minute or two on two
cores.

    python benchmarks/bench_build.py [--vehicles f4 ssto] [--quick] [--repeat N]
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

import numpy as np
import xarray as xr

import eclimb


def _timed_build(name, repeat, **kwargs):
    best, ds = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        ds = eclimb.build_table(name, progress=False, **kwargs)
        best = min(best, time.perf_counter() - t0)
    return best, ds


def _same_table(a: xr.Dataset, b: xr.Dataset) -> tuple[bool, str]:
    """Whether two tables hold the same data (attributes other than the data ignored)."""
    a = a.copy()
    b = b.copy()
    a.attrs.pop("history", None)
    b.attrs.pop("history", None)
    try:
        xr.testing.assert_equal(a, b)
    except AssertionError as exc:
        first = str(exc).strip().splitlines()
        return False, first[0] if first else "differ"
    return True, ""


def peak_memory_mb() -> tuple[float, float]:
    """High-water marks of the resident set size [MB]: this process, and the largest of its
    children that have ended (ru_maxrss: KiB on Linux, bytes on macOS)."""
    scale = 1.0 / 2**20 if sys.platform == "darwin" else 1.0 / 2**10
    return tuple(resource.getrusage(who).ru_maxrss * scale for who in (resource.RUSAGE_SELF,
                                                                         resource.RUSAGE_CHILDREN))


def transition_stage(table: xr.Dataset) -> dict:
    """Fly the transition stages of a built table again, serially, from the table itself:
    the departure search of every mass's jumps with every (n1, n2) pair
    (:func:`~eclimb.pipeline.build.mass_departures`, in the build's tasks) and the flights
    on from them (:func:`~eclimb.pipeline.choice.flown_transitions`, in the build's own
    process). Counts the departure search's arc integrations (``fly_arcs`` lanes) and their
    RK4 steps. Returns both wall times, the transitions asked for and flown, and the counts."""
    from eclimb.pipeline import transitions
    from eclimb.pipeline.build import mass_departures, table_column_inputs
    from eclimb.pipeline.choice import flown_transitions
    from eclimb.pipeline.energy_state import make_problem

    v = eclimb.load_vehicle(table.attrs["vehicle"])
    pb = make_problem(v, objective=table.attrs["objective"], flat_earth=table.attrs["earth_model"] == "flat",
                      omega_gamma=float(table.attrs["omega_gamma"]))
    counts = {"integrations": 0, "steps": 0}
    fly = transitions.fly_arcs

    def counted(*args, **kwargs):
        arc = fly(*args, **kwargs)
        counts["integrations"] += arc.h.size
        counts["steps"] += int(np.sum(np.ceil(arc.t / kwargs.get("dt", 1.0))))
        return arc

    energy, Ks = table.energy.values, table.K.values
    seconds, asked = 0.0, 0
    transitions.fly_arcs = counted
    try:
        for j, mass in enumerate(table.mass.values):
            vals, jumps = table_column_inputs(table, j)
            t0 = time.perf_counter()
            trans = mass_departures(pb, energy, vals, jumps, Ks, float(mass))
            seconds += time.perf_counter() - t0
            asked += trans["transition_status"].size
    finally:
        transitions.fly_arcs = fly
    flown_transitions(table, vehicle=v)  # once for the numba caches' loading
    t0 = time.perf_counter()
    flown = flown_transitions(table, vehicle=v)
    return {"seconds": seconds, "flown_seconds": time.perf_counter() - t0, "transitions": asked,
            "ok": int(np.sum(flown["status"] == 0)), **counts}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--vehicles", nargs="+", default=eclimb.shipped_vehicles(), metavar="NAME",
                        help="vehicles to build (default: every shipped vehicle)")
    parser.add_argument("--quick", action="store_true", help="the coarse --quick grids instead of the defaults")
    parser.add_argument("--repeat", type=int, default=1, help="builds per scheduler; the best is reported")
    args = parser.parse_args(argv)

    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    print(f"LocalCluster (2 workers x 1 thread, processes) started in {time.perf_counter() - t0:.1f} s")
    try:
        header = (f"{'vehicle':<9} {'grid (E x m x K)':>18} {'points':>7} {'scheduler':<14} "
                  f"{'build':>9} {'per point':>11}")
        print(header)
        for name in args.vehicles:
            runs = {}
            for label, kwargs in (("processes", {"local_scheduler": "processes"}),
                                  ("threads", {"local_scheduler": "threads"}),
                                  ("LocalCluster", {"scheduler": client})):
                runs[label] = _timed_build(name, args.repeat, quick=args.quick, **kwargs)
                seconds, ds = runs[label]
                n_e, n_m, n_k = ds.sizes["energy"], ds.sizes["mass"], ds.sizes["K"]
                points = n_e * n_m * n_k
                own, child = peak_memory_mb()
                print(f"{name:<9} {f'{n_e} x {n_m} x {n_k}':>18} {points:>7} {label:<14} "
                      f"{seconds:>7.2f} s {seconds / points * 1e3:>8.2f} ms   peak memory so far: {own:.0f} MB "
                      f"(this process), {child:.0f} MB (largest ended child)", flush=True)
            stage = transition_stage(runs["processes"][1])
            n = max(stage["transitions"], 1)
            print(f"{name:<9} departure search, again serially from the table: {stage['seconds']:.1f} s for "
                  f"{stage['transitions']} transitions, {1e3 * stage['seconds'] / n:.0f} ms per transition; "
                  f"{stage['integrations']} arc integrations ({stage['integrations'] / n:.0f} per transition), "
                  f"{stage['steps']} RK4 lane-steps; the flights on from the departures: "
                  f"{stage['flown_seconds']:.2f} s ({stage['ok']} flown to the hand-over)", flush=True)
            same, why = _same_table(runs["processes"][1], runs["LocalCluster"][1])
            print(f"{name:<9} LocalCluster table equals the local (processes) table: "
                  f"{'yes' if same else 'NO (' + why + ')'}")
            same, why = _same_table(runs["processes"][1], runs["threads"][1])
            print(f"{name:<9} threads table equals the local (processes) table: "
                  f"{'yes' if same else 'NO (' + why + ')'}")
    finally:
        client.close()
        cluster.close()


if __name__ == "__main__":
    main()
