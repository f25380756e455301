"""Cost of a whole K sweep of the sizing closure (``eclimb.close_vehicle``), against a
table-free guidance.

Prints:

* the cold sweep: opening the shipped ssto table (``eclimb.Guidance``) and the first
  closure of 11 K values (0..100 kg/m^3), which loads the flight kernels from numba's
  disk cache (or compiles them, once per install);
* the warm sweep on the prepared Guidance: the median of repeated closures of the same
  11 K values (target under 10 s), with the closure's own result (least W0 and its K);
* a table-free guidance for the same sweep: ``eclimb.energy_state`` at single (E, m)
  points of the ascent (median over points early, midway and late in the flight, at
  K 0, 50 and 80) times the guidance evaluations the sweep makes (one per integration
  step of each K's flight; under the similarity of runtime/sizing.py a table-free
  closure also needs one flight per K), as an estimated sweep time and its ratio to the
  table sweep. Flying it would take hours, so it is estimated, not run.

    python benchmarks/bench_close.py [--repeat N]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_fly import _median_time, _ms, _rule  # noqa: E402

#: The issue's target for an 11-K sweep with the shipped table. [s]
TARGET = 10.0


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="warm sweeps timed (median)")
    args = ap.parse_args(argv)

    import eclimb

    sizing = eclimb.load_sizing("ssto")
    payload, volume = sizing.reference_payload_mass, sizing.reference_payload_volume
    K = np.linspace(0.0, 100.0, 11)

    t0 = time.perf_counter()
    gd = eclimb.Guidance("ssto")
    t_open = time.perf_counter() - t0
    t0 = time.perf_counter()
    eclimb.close_vehicle(gd, payload, volume, K, sizing)
    t_cold = time.perf_counter() - t0
    med, ds = _median_time(lambda: eclimb.close_vehicle(gd, payload, volume, K, sizing), args.repeat)

    print(f"sizing closure of the ssto, payload {payload:g} kg / {volume:g} m^3, {K.size} K values "
          f"{K[0]:g}..{K[-1]:g} kg/m^3")
    _rule()
    print(f"open the table (Guidance)      {_ms(t_open):>12}")
    print(f"first sweep (kernels loaded)   {_ms(t_cold):>12}")
    print(f"warm sweep, median of {args.repeat:<3}      {_ms(med):>12}   target {TARGET:g} s: "
          f"{'met' if med < TARGET else 'NOT met'} ({med / K.size * 1e3:.1f} ms per K)")
    W = ds.gross_mass.values
    i = int(np.nanargmin(W))
    print(f"result: {int(ds.converged.sum())} of {K.size} K closed; least W0 {W[i]:.0f} kg at K = {K[i]:g} "
          f"({100 * (1 - W[i] / W[0]):.1f} % below K = 0); iterations {sorted(set(ds.iterations.values.tolist()))}")

    # ------------------------------------------------------------- table-free guidance
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from eclimb import energy_state
    mission = eclimb.default_mission("ssto")
    vehicle = eclimb.load_vehicle("ssto")
    kw = dict(objective=gd.table.attrs["objective"], omega_gamma=mission.omega_gamma, flat_earth=mission.flat_earth)
    steps = 0
    per_point = []
    for k in K:
        flight = gd.fly(mission.replace(K_kg_m3=float(k)))
        steps += flight.sizes["t"]
        if k in (0.0, 50.0, 80.0):
            n = flight.sizes["t"]
            for j in (n // 10, n // 2, 9 * n // 10):
                E, m = float(flight.E[j]), float(flight.m[j])
                energy_state(vehicle, E, m, float(k), **kw)  # warm-up
                per, _ = _median_time(lambda: energy_state(vehicle, E, m, float(k), **kw), 3)
                per_point.append(per)
    per = float(np.median(per_point))
    est = per * steps
    print()
    print("table-free guidance: eclimb.energy_state at one (E, m) per guidance evaluation (one per step)")
    _rule()
    print(f"per point (median of {len(per_point)} points: 10/50/90 % of the flight at K 0, 50, 80) {_ms(per):>12}"
          f"  (range {_ms(min(per_point))} .. {_ms(max(per_point))})")
    print(f"guidance evaluations in the sweep (steps of the {K.size} flights)   {steps:>12}")
    print(f"estimated table-free sweep                                     {est:>10.0f} s ({est / 3600:.2f} h)")
    print(f"ratio to the table sweep                                       {est / med:>10.0f}x")


if __name__ == "__main__":
    main()
