"""Cost of the transition stage of a table build, its step-size sensitivity, and lookups.

For one column (a vehicle's default mass, K = 0) it prints:

- the wall time of the column's energy-state stage and of the departure search of its
  jumps with every (n1, n2) pair (``pipeline.transitions.column_departures``), serially;
- for the F-4's dive, the departure energy of each pair at RK4 steps of 0.25, 0.5 and
  1 s (the build uses 1 s), so the step's effect can be read off;
- the time of ``eclimb.lookup`` on the shipped table, for 1 point and for 1 000 points.

    python benchmarks/bench_transitions.py [--vehicles f4 ssto]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import eclimb
from eclimb.pipeline.build import mass_departures, table_column_inputs
from eclimb.pipeline.energy_state import make_problem
from eclimb.runtime.schema import TRANSITION_STATUS


def _column(name: str):
    v = eclimb.load_vehicle(name)
    t0 = time.perf_counter()
    tab = eclimb.build_table(name, mass=[v.default_mass], K=[0.0], local_scheduler="synchronous", progress=False)
    build = time.perf_counter() - t0
    pb = make_problem(v, objective=tab.attrs["objective"], flat_earth=tab.attrs["earth_model"] == "flat",
                      omega_gamma=tab.attrs["omega_gamma"])
    vals, jumps = table_column_inputs(tab, 0)

    def fly(dt=1.0):  # the build's own departure search for this column
        return mass_departures(pb, tab.energy.values, vals, jumps, tab.K.values, v.default_mass, dt=dt)

    return v, tab, jumps, fly, build


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicles", nargs="+", default=["f4", "ssto"])
    args = parser.parse_args()
    for name in args.vehicles:
        v, tab, jumps, fly_column, build = _column(name)
        J = jumps.E.size
        t0 = time.perf_counter()
        r = fly_column()
        fly = time.perf_counter() - t0
        ok = int(np.sum(r["transition_status"] == 0))
        print(f"{name}: column at {v.default_mass:g} kg, K = 0: energy-state stage (with its transitions) {build:.1f} s;"
              f" {J} jump(s) x 9 pairs' departures searched again alone in {fly:.1f} s, {ok} found")
        if name == "f4" and J:
            print("  F-4 dive, (n1, n2): departure energy [m] at RK4 steps 0.25 / 0.5 / 1 s")
            runs = {dt: fly_column(dt) for dt in (0.25, 0.5, 1.0)}
            for a in range(3):
                for b in range(3):
                    cells = []
                    for dt, res in runs.items():
                        st = res["transition_status"][0, a, b]
                        cells.append(f"{res['depart_E'][0, a, b]:8.1f}" if st == 0 else f"{TRANSITION_STATUS[st]:>15}")
                    print(f"  ({r['transition_n1'][0, a, b]:.1f}, {r['transition_n2'][0, a, b]:.1f})  "
                          + "  |  ".join(cells))
        table = eclimb.open_table(name)
        E = np.geomspace(float(table.energy[1]), float(table.energy[-2]), 1000)
        for n in (1, 1000):
            best = np.inf
            for _ in range(5):
                t0 = time.perf_counter()
                eclimb.lookup(table, E[:n], v.default_mass, 0.0)
                best = min(best, time.perf_counter() - t0)
            print(f"  lookup on the shipped table, {n} point(s): {1e3 * best:.2f} ms ({1e6 * best / n:.1f} us per point)")


if __name__ == "__main__":
    main()
