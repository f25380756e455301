"""Cost of ``eclimb.fly`` given a table by name or as an opened Dataset, against a prepared
``eclimb.Guidance``: the Guidance an earlier call prepared is reused
(``runtime/prepared.py``), so after the first call each should cost what the prepared
Guidance costs (target: within 10 %).

Prints, for the F-4 standard mission and the ssto default ascent (preloaded Missions):
the first call of each way (the first by name opens the table and resolves it; the first
with the opened Dataset prepares its own), then the median of ``--repeat`` calls of each,
and the time a flight at a K not seen yet adds (the table resolved at that K),
taken in rounds of one call of each way (each way first in turn), with a fresh Guidance
per call (what every call cost before the cache) for comparison; "vs prepared" is the
median over the rounds of the call's time over the prepared Guidance's (so that a change
in the machine's load falls on both alike).

    python benchmarks/bench_prepared.py [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

#: Largest excess of a kept Guidance's flight over the prepared one's (the issue's target).
TARGET_EXCESS = 0.10


def _seconds(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=20, help="calls of each way after the first (the median is shown)")
    args = parser.parse_args(argv)

    import eclimb
    from eclimb.runtime import jit
    from eclimb.runtime.guide import resolve_guide

    print(f"eclimb {eclimb.__version__}, numba {'on' if jit.JIT_ENABLED else 'OFF (plain Python)'}; load average "
          f"{os.getloadavg()[0]:.2f} before the run; median of {args.repeat} calls after the first [ms]")
    print(f"{'mission':<8} {'way':<16} {'first':>9} {'median':>9} {'vs prepared':>12}")
    print("-" * 58)
    for name in ("f4", "ssto"):
        mission = eclimb.default_mission(name)
        gd = eclimb.Guidance(name)
        table = eclimb.open_table(name)
        ways = {"by name": lambda: eclimb.fly(name, mission),
                "opened table": lambda: eclimb.fly(table, mission),
                "prepared": lambda: eclimb.fly(gd, mission),
                "fresh Guidance": lambda: eclimb.fly(eclimb.Guidance(name), mission)}
        first = {way: _seconds(fn) for way, fn in ways.items()}
        times = {way: [] for way in ways}
        order = list(ways)
        for i in range(args.repeat):
            for way in order[i % len(order):] + order[:i % len(order)]:  # each way first in turn
                times[way].append(_seconds(ways[way]))
        median = {way: float(np.median(t)) for way, t in times.items()}
        for way in ways:
            # the median of each round's ratio: a change of the machine's load falls on both sides
            excess = float(np.median(np.array(times[way]) / np.array(times["prepared"]))) - 1.0
            verdict = "" if way in ("prepared", "fresh Guidance") else ("ok" if excess <= TARGET_EXCESS else "MISSED")
            print(f"{name:<8} {way:<16} {1e3 * first[way]:>9.2f} {1e3 * median[way]:>9.2f} {100 * excess:>+11.1f}% "
                  f"{verdict}")
        # what a flight at a K not seen yet adds: the table resolved at it (resolve_guide)
        Ks = table.K.values
        new_K = [float(Ks[0] + (Ks[-1] - Ks[0]) * f) for f in np.linspace(0.05, 0.95, args.repeat)]
        resolve_guide(table, new_K[0], None, "auto")
        per_K = [_seconds(lambda: resolve_guide(table, k, None, "auto")) for k in new_K]
        print(f"{name:<8} {'a new K':<16} {'':>9} {1e3 * float(np.median(per_K)):>9.2f}  (the table resolved at "
              f"it, once per K)")


if __name__ == "__main__":
    main()
