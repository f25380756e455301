"""Cost of one evaluation of the equations of motion (Eq. 1), per vehicle.

Prints, for each shipped vehicle, the time of one right-hand-side evaluation through the
array API (``eclimb.eom_rhs``: checks, broadcasting and a compiled loop over the kernel
``eom.rhs_s``) for a single state, and the time per state in a batch of 10 000.

    python benchmarks/bench_eom.py [--repeat N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import eclimb


def _states(vehicle, n, rng):
    lo, hi = vehicle.mass_range
    return np.array([rng.uniform(0.0, 30_000.0, n), rng.uniform(100.0, 1_500.0, n), rng.uniform(-0.3, 0.3, n),
                     rng.uniform(lo, hi, n), np.zeros(n), np.zeros(n), np.zeros(n)])


def _best(fn, repeat, number):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5, help="repeats; the best is reported")
    args = parser.parse_args(argv)
    atm = eclimb.Atmosphere.us76()
    rng = np.random.default_rng(0)
    print(f"{'vehicle':<9} {'one state':>12} {'batch of 10000, per state':>28}")
    for name in eclimb.shipped_vehicles():
        v = eclimb.load_vehicle(name)
        one = _states(v, 1, rng)[:, 0]
        batch = _states(v, 10_000, rng)
        alpha = rng.uniform(0.0, 0.1, 10_000)
        flat = name.startswith("f4")
        t_one = _best(lambda: eclimb.eom_rhs(one, 0.05, 1.0, 0.5, vehicle=v, atmosphere=atm, flat_earth=flat),
                      args.repeat, 200)
        t_batch = _best(lambda: eclimb.eom_rhs(batch, alpha, 1.0, 0.5, vehicle=v, atmosphere=atm, flat_earth=flat),
                        args.repeat, 5)
        print(f"{name:<9} {t_one * 1e6:>9.1f} us {t_batch / 10_000 * 1e9:>22.1f} ns/state")


if __name__ == "__main__":
    main()
