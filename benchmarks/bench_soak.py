"""Soak test of the flight runtime: many random ssto missions through ``eclimb.fly_batch``.

Flies N random missions (default 10 000) from the shipped ssto table in chunks, keeping
only each case's status, and reports:

* the failures by reason (counts; refused missions grouped by their message with the
  numbers taken out), separately for the orbit and the energy ends;
* the time per case (wall clock, the batch's threads included);
* after each chunk, the memory high-water mark (``ru_maxrss``) and the resident size
  now, and at the end whether either grew after the first chunks (it must not grow with
  the number of cases flown).

Missions: start mass 150–190 t, start speed 120–200 m/s, start altitude 0–500 m, K
uniform over the table's K range (0–100 kg/m³; ``--k-nodes``: the table's K nodes
only), the shipped mission's launch latitude and azimuth; a fraction
(``--energy-fraction``, default 0.25) ends at a random energy (log-uniform from 10 km
to 2.8e6 m) instead of the 100 km orbit.

Exit status 1 when the memory grew after the first chunks (with at least 3 chunks).

    python benchmarks/bench_soak.py [--cases N] [--chunk N] [--seed S] [--workers N] [--k-nodes]
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import gc
import math
import os
import re
import resource
import sys
import time

import numpy as np


def _rss_now_mb() -> float:
    """Resident set size now [MB] (Linux /proc; NaN elsewhere)."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        return math.nan


def _maxrss_mb() -> float:
    """High-water mark of the resident set size [MB] (ru_maxrss: KiB on Linux, bytes on macOS)."""
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 2**20 if sys.platform == "darwin" else r / 2**10


def _reason(status: str) -> str:
    """A status as a failure class: stop reasons as they are, refusals without numbers or source."""
    if not status.startswith("error:"):
        return status
    message = status[len("error:"):].strip()
    parts = message.split(": ", 1)
    if len(parts) == 2 and ("/" in parts[0] or parts[0].startswith("<")):
        message = parts[1]  # drop the mission's source
    return "error: " + re.sub(r"[-+]?\d+(\.\d+)?(e[-+]?\d+)?", "#", message)


def missions(rng: np.random.Generator, n: int, base, Ks: np.ndarray, energy_fraction: float, k_nodes: bool = False):
    """n random missions (a list) and which of them end at an energy (a bool array).
    ``k_nodes``: K drawn from the table's K nodes instead of uniformly over their range."""
    from eclimb.runtime.mission import End

    mass = rng.uniform(150e3, 190e3, n)
    speed = rng.uniform(120.0, 200.0, n)
    altitude = rng.uniform(0.0, 500.0, n)
    if k_nodes:
        K = Ks[rng.integers(0, Ks.size, n)].astype(float)
    else:
        K = rng.uniform(float(Ks[0]), float(Ks[-1]), n) if Ks.size > 1 else np.full(n, float(Ks[0]))
    energy_end = rng.random(n) < energy_fraction
    E_end = np.exp(rng.uniform(math.log(1.0e4), math.log(2.8e6), n))
    out = []
    for i in range(n):
        start = dataclasses.replace(base.start, altitude_m=float(altitude[i]), speed_m_s=float(speed[i]),
                                    mass_kg=float(mass[i]))
        changes = {"start": start, "K_kg_m3": float(K[i])}
        if energy_end[i]:
            changes["end"] = End(kind="energy", energy_m=float(E_end[i]))
        out.append(base.replace(**changes))
    return out, energy_end


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=10_000, help="missions to fly (default 10000)")
    ap.add_argument("--chunk", type=int, default=500, help="missions per fly_batch call (default 500)")
    ap.add_argument("--seed", type=int, default=20240611)
    ap.add_argument("--workers", type=int, default=None, help="fly_batch threads (default: the CPU count)")
    ap.add_argument("--energy-fraction", type=float, default=0.25,
                    help="fraction of the missions that end at a random energy instead of the orbit")
    ap.add_argument("--k-nodes", action="store_true",
                    help="draw K from the table's K nodes only (default: uniform over the K range)")
    ap.add_argument("--growth-tolerance-mb", type=float, default=50.0,
                    help="memory growth after the first chunks that counts as growth (default 50 MB)")
    args = ap.parse_args(argv)
    if args.cases < 1 or args.chunk < 1:
        ap.error("--cases and --chunk must be >= 1")

    import eclimb

    t0 = time.perf_counter()
    gd = eclimb.Guidance("ssto")
    base = eclimb.default_mission("ssto")
    Ks = gd.table["K"].values
    eclimb.fly(gd, base)  # the kernels: compiled or loaded from numba's cache
    warm = time.perf_counter() - t0
    rng = np.random.default_rng(args.seed)
    print(f"ssto table {gd.table.attrs.get('path', '')}; K {Ks[0]:g}..{Ks[-1]:g} kg/m3 "
          f"({'the K nodes' if args.k_nodes else 'uniform'}); {args.cases} cases in "
          f"chunks of {args.chunk}, workers {args.workers or os.cpu_count()}, seed {args.seed}; "
          f"warm-up {warm:.2f} s, RSS {_rss_now_mb():.0f} MB")
    print(f"{'chunk':>5} {'cases':>7} {'s':>7} {'ms/case':>8} {'not ok':>7} {'maxrss MB':>10} {'rss MB':>8}")
    by_end = {"orbit": collections.Counter(), "energy": collections.Counter()}
    steps = 0
    flown = 0
    total_time = 0.0
    maxrss, rss = [], []
    chunk_no = 0
    while flown < args.cases:
        n = min(args.chunk, args.cases - flown)
        ms, energy_end = missions(rng, n, base, Ks, args.energy_fraction, args.k_nodes)
        t1 = time.perf_counter()
        ds = eclimb.fly_batch(gd, ms, workers=args.workers)
        dt = time.perf_counter() - t1
        status = [str(s) for s in ds["status"].values]
        steps += int(np.isfinite(ds["t"].values).sum())
        del ds, ms
        gc.collect()
        not_ok = 0
        for s, e in zip(status, energy_end):
            by_end["energy" if e else "orbit"][_reason(s)] += 1
            not_ok += s != "ok"
        flown += n
        total_time += dt
        chunk_no += 1
        maxrss.append(_maxrss_mb())
        rss.append(_rss_now_mb())
        print(f"{chunk_no:>5} {flown:>7} {dt:>7.2f} {1e3 * dt / n:>8.2f} {not_ok:>7} {maxrss[-1]:>10.0f} {rss[-1]:>8.0f}",
              flush=True)

    print(f"\n{flown} cases in {total_time:.1f} s: {1e3 * total_time / flown:.2f} ms per case "
          f"({steps / flown:.0f} steps per case on average)")
    for end, counts in by_end.items():
        total = sum(counts.values())
        if not total:
            continue
        ok = counts.get("ok", 0)
        print(f"\n{end} end: {total} cases, {ok} ok, {total - ok} not ok")
        for reason, count in counts.most_common():
            if reason != "ok":
                print(f"  {count:>7}  {reason}")
    all_counts = by_end["orbit"] + by_end["energy"]
    failures = {r: c for r, c in all_counts.items() if r != "ok"}
    print(f"\nfailures by reason: {failures if failures else 'none'}")
    print(f"table resolutions kept by the Guidance (one per distinct K): {len(getattr(gd, '_guides', {}))}")

    # memory: compare the end with the state after the first chunks (the warm-up of the
    # first batch allocates the thread pool, the record buffers and xarray's caches)
    settle = min(2, len(maxrss)) - 1
    grew_max = maxrss[-1] - maxrss[settle]
    grew_now = rss[-1] - rss[settle]
    grew = grew_max > args.growth_tolerance_mb or grew_now > args.growth_tolerance_mb
    print(f"memory: maxrss {maxrss[0]:.0f} MB after chunk 1, {maxrss[settle]:.0f} MB after chunk {settle + 1}, "
          f"{maxrss[-1]:.0f} MB at the end ({grew_max:+.0f} MB); RSS now {rss[-1]:.0f} MB "
          f"({grew_now:+.0f} MB since chunk {settle + 1})")
    if len(maxrss) < 3:
        print("memory growth: too few chunks to tell (use more --cases or a smaller --chunk)")
    else:
        print(f"memory grew after the first chunks: {'YES' if grew else 'no'} "
              f"(tolerance {args.growth_tolerance_mb:g} MB)")
    return 1 if grew and len(maxrss) >= 3 else 0


if __name__ == "__main__":
    raise SystemExit(main())
