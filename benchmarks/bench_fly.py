"""Cost of flying a mission with a table (``eclimb.fly``), against the alternatives.

Prints, as tables:

* the warm-up: opening each table (``eclimb.Guidance``) and the first flight, which
  compiles the kernels or, as here usually, loads them from numba's on-disk cache
  (``cache=True``: the first run after a change to the kernels compiles, later runs load);
* the F-4 standard mission and the ssto default ascent with ``eclimb.fly`` on a prepared
  Guidance and a preloaded Mission, with the run-time searches (the default; targets 20 ms
  and 15 ms) and with the fixed laws (``search=False``; target 8.5 ms): the median and
  the least of repeated runs;
* a batch of ssto missions with random start masses 185–190 t and start speeds
  140–170 m/s through ``eclimb.fly_batch`` (1000 cases, target under 10 s);
* the same single flights on the plain-Python path (a subprocess with
  ``ECLIMB_NO_JIT=1``, one run each; the F-4's can take a minute or more), as a ratio to
  the compiled time;
* a table-free guidance: the time of ``eclimb.energy_state`` at a single (E, m) point
  (median of several) times the number of guidance evaluations a flight makes (its
  steps), as an estimated flight time and its ratio to the compiled table flight;
* the step-size study: final time and fuel at dt 0.25, 0.5, 1 and 2 s for both missions.

    python benchmarks/bench_fly.py [--quick] [--repeat N] [--cases N] [--seed S]

``--quick`` skips the plain-Python runs and flies 100 batch cases.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import time

import numpy as np

#: Targets: a flight with the run-time searches (issue 15), one with the fixed laws
#: (FlightSettings search=False), a batch of 1000. [s]
TARGETS = {"f4": 0.020, "ssto": 0.015, "fixed": 0.0085, "batch": 10.0}

#: The plain-Python flight, timed in a subprocess (ECLIMB_NO_JIT=1): prints JSON.
_NO_JIT = """
import json, sys, time
import eclimb
from eclimb.runtime import jit
name = sys.argv[1]
gd = eclimb.Guidance(name)
mission = eclimb.default_mission(name)
t0 = time.perf_counter()
ds = eclimb.fly(gd, mission)
seconds = time.perf_counter() - t0
print(json.dumps({"jit": jit.JIT_ENABLED, "seconds": seconds, "steps": int(ds.sizes["t"]),
                  "status": ds.attrs["status"], "final_time": ds.attrs["final_time"]}))
"""


def _median_time(fn, repeat: int) -> tuple[float, object]:
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def _ms(seconds: float) -> str:
    return f"{1e3 * seconds:9.2f} ms" if seconds < 10.0 else f"{seconds:9.1f} s "


def _rule(width: int = 96) -> None:
    print("-" * width)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="skip the plain-Python runs; 100 batch cases")
    parser.add_argument("--repeat", type=int, default=20, help="runs of each single flight (the median is shown)")
    parser.add_argument("--cases", type=int, default=None, help="batch cases (default 1000, 100 with --quick)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the batch's random starts")
    args = parser.parse_args(argv)
    n_cases = args.cases or (100 if args.quick else 1000)

    t0 = time.perf_counter()
    import eclimb
    from eclimb.runtime import jit
    from eclimb.runtime.flight import fly, fly_batch
    from eclimb.runtime.guide import Guidance
    t_import = time.perf_counter() - t0
    print(f"eclimb {eclimb.__version__}, numba {'on' if jit.JIT_ENABLED else 'OFF (plain Python)'}, "
          f"{os.cpu_count()} CPUs; importing the flight runtime {t_import:.2f} s")
    load = os.getloadavg()[0]
    print(f"load average {load:.2f} before the run (the timings assume idle CPUs; other work slows them, "
          f"the batch most)")
    if not jit.JIT_ENABLED:
        print("warning: the kernels are not compiled; the timings below are of plain Python")

    names = ("f4", "ssto")
    gds, missions, first = {}, {}, {}
    # ---------------------------------------------------------------- warm-up
    print()
    print("warm-up (numba caches the compiled kernels on disk: the first run after a kernel change compiles,")
    print("         later runs load the cache)")
    _rule()
    print(f"{'mission':<8} {'Guidance(table)':>16} {'first fly':>12} {'second fly':>12}")
    for name in names:
        t0 = time.perf_counter()
        gds[name] = Guidance(name)
        t_open = time.perf_counter() - t0
        missions[name] = eclimb.default_mission(name)
        t0 = time.perf_counter()
        fly(gds[name], missions[name])
        t_first = time.perf_counter() - t0
        t0 = time.perf_counter()
        first[name] = fly(gds[name], missions[name])
        t_second = time.perf_counter() - t0
        print(f"{name:<8} {_ms(t_open):>16} {_ms(t_first):>12} {_ms(t_second):>12}")

    # ---------------------------------------------------------------- single flights
    print()
    print(f"single flights: eclimb.fly on a prepared Guidance and a preloaded Mission, median (least) of "
          f"{args.repeat}; rows: the trajectory's (the searches' trial flights are not in it)")
    _rule()
    print(f"{'mission':<8} {'laws':<9} {'status':<8} {'rows':>6} {'flight time':>12} {'fuel':>11} {'wall':>12} "
          f"{'(least)':>11} {'target':>10}")
    single = {}
    for name in names:
        for search in (True, False):
            settings = {"search": search}
            times = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                ds = fly(gds[name], missions[name], settings=settings)
                times.append(time.perf_counter() - t0)
            med, least = float(np.median(times)), float(np.min(times))
            if search:
                single[name] = (med, ds)
            target = TARGETS[name] if search else TARGETS["fixed"]
            ok = "ok" if med < target else ("ok at least" if least < target else "MISSED")
            print(f"{name:<8} {'searched' if search else 'fixed':<9} {ds.attrs['status']:<8} {ds.sizes['t']:>6} "
                  f"{ds.attrs['final_time']:>10.2f} s {ds.attrs['fuel_used']:>8.0f} kg {_ms(med):>12} "
                  f"{_ms(least):>11} {_ms(target):>10}  {ok}")

    # ---------------------------------------------------------------- batch
    print()
    rng = np.random.default_rng(args.seed)
    base = missions["ssto"]
    masses = rng.uniform(185e3, 190e3, n_cases)
    speeds = rng.uniform(140.0, 170.0, n_cases)
    batch_missions = [base.replace(start=dataclasses.replace(base.start, mass_kg=float(m), speed_m_s=float(v)))
                      for m, v in zip(masses, speeds)]
    print(f"batch: eclimb.fly_batch of {n_cases} ssto missions (start mass 185-190 t, speed 140-170 m/s), "
          f"{os.cpu_count()} threads")
    _rule()
    t0 = time.perf_counter()
    b = fly_batch(gds["ssto"], batch_missions)
    t_batch = time.perf_counter() - t0
    status, counts = np.unique(b.status.values.astype(str), return_counts=True)
    target = TARGETS["batch"] * n_cases / 1000
    print(f"wall {t_batch:.2f} s ({1e3 * t_batch / n_cases:.2f} ms per case; target {target:.1f} s for "
          f"{n_cases} cases: {'ok' if t_batch < target else 'MISSED'}); "
          f"{single['ssto'][0] * n_cases:.2f} s one after another")
    print("status   " + ", ".join(f"{s}: {c}" for s, c in zip(status, counts)))
    ft = b.final_time.values
    fu = b.fuel_used.values
    print(f"final time {np.nanmin(ft):.1f} .. {np.nanmax(ft):.1f} s; fuel {np.nanmin(fu):.0f} .. {np.nanmax(fu):.0f} kg;"
          f" padded arrays {b.sizes['case']} x {b.sizes['step']}")

    # ---------------------------------------------------------------- plain Python
    print()
    print("plain Python (ECLIMB_NO_JIT=1, a subprocess, one run each; wall of the fly call only)")
    _rule()
    if args.quick:
        print("skipped (--quick)")
    else:
        print(f"{'mission':<8} {'steps':>6} {'plain Python':>14} {'compiled':>12} {'ratio':>9}  final time py / jit")
        env = dict(os.environ, ECLIMB_NO_JIT="1")
        for name in names:
            t0 = time.perf_counter()
            proc = subprocess.run([sys.executable, "-c", _NO_JIT, name], env=env, capture_output=True, text=True)
            t_proc = time.perf_counter() - t0
            if proc.returncode != 0:
                print(f"{name:<8} failed: {proc.stderr.strip().splitlines()[-1:]}")
                continue
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            med, ds = single[name]
            print(f"{name:<8} {r['steps']:>6} {r['seconds']:>12.1f} s {_ms(med):>12} {r['seconds'] / med:>8.0f}x  "
                  f"{r['final_time']:.6f} / {ds.attrs['final_time']:.6f} s  (subprocess {t_proc:.1f} s, "
                  f"jit {r['jit']})")

    # ---------------------------------------------------------------- table-free guidance
    print()
    print("table-free guidance: eclimb.energy_state at one (E, m) per guidance evaluation (one per step)")
    _rule()
    print(f"{'mission':<8} {'(E, m) point':>22} {'per point':>12} {'steps':>6} {'est. flight':>12} {'table flight':>13}"
          f" {'ratio':>9}")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from eclimb import energy_state
    for name in names:
        med, ds = single[name]
        mission = missions[name]
        vehicle = eclimb.load_vehicle(name)
        mid = ds.sizes["t"] // 2
        E, m = float(ds.E[mid]), float(ds.m[mid])
        kw = dict(objective=gds[name].table.attrs["objective"], omega_gamma=mission.omega_gamma,
                  flat_earth=mission.flat_earth)
        energy_state(vehicle, E, m, mission.K_kg_m3, **kw)  # warm-up
        per, _ = _median_time(lambda: energy_state(vehicle, E, m, mission.K_kg_m3, **kw), 7)
        steps = ds.sizes["t"]
        est = per * steps
        print(f"{name:<8} {E / 1e3:>9.1f} km, {m / 1e3:>6.2f} t {_ms(per):>12} {steps:>6} {_ms(est):>12} "
              f"{_ms(med):>13} {est / med:>8.0f}x")

    # ---------------------------------------------------------------- dt study
    print()
    print("step size: final time and fuel against dt (relative to dt 0.25 s); the default dt is 0.5 s for a")
    print("target point (the F-4) and 1 s otherwise (the ssto)")
    _rule()
    print(f"{'mission':<8} {'dt':>5} {'status':<8} {'steps':>6} {'final time':>12} {'d time':>9} {'fuel':>12}"
          f" {'d fuel':>9} {'wall':>11}")
    for name in names:
        rows = []
        for dt in (0.25, 0.5, 1.0, 2.0):
            t0 = time.perf_counter()
            ds = fly(gds[name], missions[name], settings={"dt": dt})
            rows.append((dt, ds, time.perf_counter() - t0))
        ref = rows[0][1].attrs
        for dt, ds, wall in rows:
            a = ds.attrs
            print(f"{name:<8} {dt:>5.2f} {a['status']:<8} {ds.sizes['t']:>6} {a['final_time']:>10.3f} s "
                  f"{100 * (a['final_time'] / ref['final_time'] - 1):>+8.3f}% {a['fuel_used']:>9.1f} kg "
                  f"{100 * (a['fuel_used'] / ref['fuel_used'] - 1):>+8.3f}% {_ms(wall):>11}")


if __name__ == "__main__":
    main()
