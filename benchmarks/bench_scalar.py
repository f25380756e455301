"""Cost of the compiled one-state kernels (``eom.rhs_s``, ``alpha.alpha_for_load_factor_s``).

Prints, for each shipped vehicle (ssto on the spherical Earth, the F-4s on the flat one):

* the compile time: the first calls of ``rhs_s`` and ``alpha_for_load_factor_s``
  (by default with an empty numba cache, in a temporary ``NUMBA_CACHE_DIR``, so this is
  the real compile time; ``--use-cache`` times loading the project's cache instead);
* the time per call of ``rhs_s`` and ``alpha_for_load_factor_s`` compiled, both called
  from inside a compiled loop (what the flight integrator does) and from Python (which
  adds numba's unboxing of the vehicle's NamedTuple at every call);
* the array API on a single state (a compiled loop over the same kernels, behind the
  checks and the broadcasting): ``eom.eom_rhs`` and
  ``pipeline.energy_state.solve_alpha(..., load_factor=n)``.

    python benchmarks/bench_scalar.py [--repeat N] [--use-cache]
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time

import numpy as np


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5, help="repeats; the best is reported")
    parser.add_argument("--use-cache", action="store_true", help="time loading numba's cache, not compiling")
    args = parser.parse_args(argv)
    cache_dir = None
    if not args.use_cache:
        if "numba" in sys.modules:
            raise RuntimeError("numba was imported before the cache directory could be set")
        cache_dir = tempfile.mkdtemp(prefix="eclimb-numba-")
        os.environ["NUMBA_CACHE_DIR"] = cache_dir
    try:
        _run(args)
    finally:
        if cache_dir is not None:
            shutil.rmtree(cache_dir, ignore_errors=True)


def _loops():
    """Compiled loops that call the kernels, as the flight integrator does."""
    from eclimb.runtime.alpha import alpha_for_load_factor_s
    from eclimb.runtime.eom import rhs_s
    from eclimb.runtime.jit import jit

    @jit
    def loop_rhs(n, h, V, gamma, m, model, atm_table, radius, flat_earth, out):
        acc = 0.0
        for i in range(n):  # the altitude varies so that nothing is hoisted out of the loop
            rhs_s(h + 1e-3 * i, V, gamma, m, 0.05, 1.0, 0.5, model, atm_table, 0.0, radius, flat_earth, 0.0, 0, out)
            acc += out[1]
        return acc

    @jit
    def loop_alpha(n, h, V, m, model, atm_table, radius, flat_earth):
        acc = 0.0
        for i in range(n):
            a, ok = alpha_for_load_factor_s(model, atm_table, h + 1e-3 * i, V, m, 1.0, 0.5, 1.2, radius, flat_earth)
            acc += a
        return acc

    return loop_rhs, loop_alpha


def _run(args) -> None:
    # imported here, after NUMBA_CACHE_DIR is set (eclimb imports numba)
    from bench_eom import _best  # the same timer (run as a script, benchmarks/ is on sys.path)

    import eclimb
    from eclimb.pipeline.energy_state import make_problem, solve_alpha
    from eclimb.runtime.alpha import alpha_for_load_factor_s
    from eclimb.runtime.constants import EARTH_RADIUS
    from eclimb.runtime.eom import rhs_s
    from eclimb.runtime.jit import JIT_ENABLED

    if not JIT_ENABLED:
        print("numba is absent or ECLIMB_NO_JIT is set: timing plain Python")
    atm = eclimb.Atmosphere.us76()
    table = atm.table
    R = EARTH_RADIUS
    out = np.empty(7)
    state = (12_000.0, 900.0, 0.05)  # h [m], V [m s-1], γ [rad]

    # first calls: compilation (or cache load)
    v = eclimb.load_vehicle("ssto")
    m0 = v.default_mass
    t0 = time.perf_counter()
    rhs_s(state[0], state[1], state[2], m0, 0.05, 1.0, 0.5, v.model, table, 0.0, R, False, 0.0, 0, out)
    t_rhs = time.perf_counter() - t0
    t0 = time.perf_counter()
    alpha_for_load_factor_s(v.model, table, state[0], state[1], m0, 1.0, 0.5, 1.2, R, False)
    t_alpha = time.perf_counter() - t0
    what = "cache load" if args.use_cache else "compile, empty cache"
    print(f"first call ({what}): rhs_s {t_rhs:.2f} s, then alpha_for_load_factor_s {t_alpha:.2f} s")

    loop_rhs, loop_alpha = _loops() if JIT_ENABLED else (None, None)

    print(f"{'vehicle':<9} {'function':<26} {'in a jitted loop':>17} {'from Python':>12} {'array API, 1 state':>19}")
    for name in eclimb.shipped_vehicles():
        v = eclimb.load_vehicle(name)
        model = v.model
        flat = name.startswith("f4")
        m = v.default_mass
        h, V, gamma = state
        pb = make_problem(v, flat_earth=flat, atmosphere=atm)
        y = np.array([h, V, gamma, m, 0.0, 0.0, 0.0])
        number = 20_000
        if loop_rhs is not None:
            loop_rhs(1, h, V, gamma, m, model, table, R, flat, out)
            loop_alpha(1, h, V, m, model, table, R, flat)
            t_in = _best(lambda: loop_rhs(number, h, V, gamma, m, model, table, R, flat, out), args.repeat, 1) / number
            t_in_a = _best(lambda: loop_alpha(number, h, V, m, model, table, R, flat), args.repeat, 1) / number
        else:
            t_in = t_in_a = np.nan
        t_py = _best(lambda: rhs_s(h, V, gamma, m, 0.05, 1.0, 0.5, model, table, 0.0, R, flat, 0.0, 0, out),
                     args.repeat, 1000)
        t_py_a = _best(lambda: alpha_for_load_factor_s(model, table, h, V, m, 1.0, 0.5, 1.2, R, flat),
                       args.repeat, 1000)
        t_ref = _best(lambda: eclimb.eom_rhs(y, 0.05, 1.0, 0.5, vehicle=model, atmosphere=table, flat_earth=flat),
                      args.repeat, 200)
        t_ref_a = _best(lambda: solve_alpha(pb, h, V, m, 1.0, 0.5, load_factor=1.2), args.repeat, 50)
        print(f"{name:<9} {'rhs_s / eom_rhs':<26} {t_in * 1e6:>14.2f} us {t_py * 1e6:>9.2f} us {t_ref * 1e6:>16.1f} us")
        print(f"{'':<9} {'alpha_for_load_factor_s':<26} {t_in_a * 1e6:>14.2f} us {t_py_a * 1e6:>9.2f} us "
              f"{t_ref_a * 1e6:>16.1f} us")


if __name__ == "__main__":
    main()
