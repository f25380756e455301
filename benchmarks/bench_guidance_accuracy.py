"""Accuracy of the two methods of ``eclimb.lookup``: cubic (the default) and linear (what
a flight reads: ``tests/runtime/test_table_accuracy.py`` holds it equal to the flights'
guide_at, bit for bit).

This prints, per shipped table, how far each lies from the optimum computed directly
(``eclimb.energy_state``) at random off-grid points (log-uniform in E, uniform in m and
K, seed 2026): the largest relative error of V* and of P/Φ, the share of points with
P/Φ within 0.1 %, the share with the direct optimum's throttles, and the lookup's time
per point (all points in one call). Points are those where both methods and the direct
solve have an optimum, in grid cells whose corners share throttles and active
constraint, with no jump of the cell's corner columns within one energy cell (the
"smooth" points of ``tests/runtime/test_table_accuracy.py``, which also tests the
branch choice near jumps).

    python benchmarks/bench_guidance_accuracy.py [--points N] [--seed S]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import eclimb


def _smooth(table, E, m, K) -> np.ndarray:
    """The query's grid cell has the same throttles and active constraint at all its
    corners, and no jump of its (mass, K) corner columns lies within one energy cell."""
    e = table.energy.values
    u = -1.0 / table.mass.values
    Kg = table.K.values
    j = np.clip(np.searchsorted(u, -1.0 / m) - 1, 0, max(u.size - 2, 0))
    k = np.clip(np.searchsorted(Kg, K) - 1, 0, max(Kg.size - 2, 0))
    i = np.clip(np.searchsorted(e, E) - 1, 0, e.size - 2)
    label = table.constraint.values[0] * 4 + table.pi_a.values[0] * 2 + table.pi_r.values[0]
    label = np.where(table.valid.values[0] > 0, label, -1)
    far = np.ones(E.size, dtype=bool)
    for di in (0, 1):
        for dj in (0, 1):
            for dk in (0, 1):
                far &= label[i + di, np.minimum(j + dj, u.size - 1), np.minimum(k + dk, Kg.size - 1)] == label[i, j, k]
    jE = table.jump_E.values
    for dj in (0, 1):
        for dk in (0, 1):
            col = jE[:, np.minimum(j + dj, u.size - 1), np.minimum(k + dk, Kg.size - 1)]  # (slot, point)
            cell = np.searchsorted(e, np.where(np.isfinite(col), col, np.inf)) - 1
            far &= ~np.any(np.isfinite(col) & (np.abs(cell - i[None, :]) <= 1), axis=0)
    return far


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=240)
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args(argv)
    print(f"{'table':6} {'method':16} {'points':>6} {'worst V*':>9} {'worst P/Phi':>12} "
          f"{'P/Phi < 0.1 %':>14} {'throttles':>10} {'per point':>12}")
    for name in ("f4", "ssto"):
        table = eclimb.open_table(name)
        vehicle = eclimb.load_vehicle(name)
        rng = np.random.default_rng(args.seed)
        e, M, Kg = table.energy.values, table.mass.values, table.K.values
        E = np.exp(rng.uniform(np.log(e[1]), np.log(e[-2]), args.points))
        m = rng.uniform(M[0], M[-1], args.points)
        K = rng.uniform(Kg[0], Kg[-1], args.points)
        direct = eclimb.energy_state(vehicle, E, m, K, objective=table.attrs["objective"],
                                     flat_earth=table.attrs["earth_model"] == "flat",
                                     omega_gamma=table.attrs["omega_gamma"]).sel(branch=0)
        ways = {}
        cost = {}
        for way, method in (("cubic", "cubic"), ("linear (flight)", "linear")):
            eclimb.lookup(table, E[:2], m[:2], K[:2], method=method)  # compiled (or loaded) first
            t0 = time.perf_counter()
            look = eclimb.lookup(table, E, m, K, method=method)
            cost[way] = (time.perf_counter() - t0) / E.size
            ways[way] = np.stack([look[v].values for v in ("V", "P_over_Phi", "pi_a", "pi_r")])
        use = direct.valid.values & _smooth(table, E, m, K)
        for got in ways.values():
            use &= np.isfinite(got[0]) & np.isfinite(got[1])
        for way, (V, J, pa, pr) in ways.items():
            err_V = np.abs(V[use] / direct.V.values[use] - 1.0)
            err_J = np.abs(J[use] / direct.P_over_Phi.values[use] - 1.0)
            same = (pa[use] == direct.pi_a.values[use]) & (pr[use] == direct.pi_r.values[use])
            print(f"{name:6} {way:16} {use.sum():6d} {100 * err_V.max():8.3f}% {100 * err_J.max():11.3f}% "
                  f"{100 * np.mean(err_J < 1e-3):13.1f}% {100 * same.mean():9.1f}% {1e6 * cost[way]:9.1f} us")


if __name__ == "__main__":
    main()
