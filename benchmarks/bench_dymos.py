"""Dymos' F-4 minimum-time climb solved from Dymos' linear guess and from eclimb's flight.

Bryson's minimum time to climb, as Dymos poses it in its example
(``dymos/examples/min_time_climb/test/test_ex_min_time_climb.py``): its ODE
(``dymos.examples.min_time_climb.min_time_climb_ode.MinTimeClimbODE``, imported, not
copied), states r, h, v, gam, m from h = 100 m, v = 135.964 m/s, level, m = 19 030.468 kg
(fixed), control alpha in [-8, 8] deg, final h = 20 km, Mach 1, gam = 0, path
constraints 100 m <= h <= 20 km and 0.1 <= Mach <= 1.8, minimum final time (Dymos'
verified optimum: about 321 s). Solved with scipy's SLSQP through OpenMDAO's
ScipyOptimizeDriver (Dymos' example uses pyOptSparse), twice:

* from Dymos' example guess: straight lines between its end values over 350 s;
* from ``eclimb.fly("f4")`` (the shipped F-4 table flying its shipped mission, which is
  this problem's start and end: checked below) through ``eclimb.set_dymos_guess``, with
  the run-time searches (the default) and without (``settings={"search": False}``, the
  table's own departure and zoom).

Prints, for each guess, SLSQP's iterations, the driver's model evaluations, the
optimizer's seconds (wall and CPU) and the final time; those that converge must reach the
same optimum.

    python benchmarks/bench_dymos.py [--transcription radau|gauss-lobatto] [--segments N] [--order N]

Needs the ``dymos`` extra (``pip install ".[dymos]"``). OpenMDAO's output folders
(coloring files) go to a temporary directory.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
import time
import warnings


#: OpenMDAO's warnings about this problem that say nothing about the guess: its own
#: deprecation (at import), the model in the optimization iteration, and the path
#: constraints' first node, fixed by the fixed initial state (as in Dymos' example).
QUIET = ("The INF_BOUND sentinel", "The top level group has a nonlinear solver",
         "The following constraints or objectives cannot be impacted")

#: Dymos' example: the start (fixed) and the end (boundary constraints), and its guess's
#: end values (straight lines from the start over 350 s).
START = {"h": 100.0, "v": 135.964, "gam": 0.0, "m": 19030.468}
LINEAR_GUESS = {"duration": 350.0, "r": (0.0, 111319.54), "h": (100.0, 20000.0), "v": (135.964, 283.159),
                "gam": (0.0, 0.0), "m": (19030.468, 16841.431), "alpha": (0.0, 0.0)}
#: Dymos' name -> eclimb's trajectory variable.
STATES = {"r": "range", "h": "h", "v": "V", "gam": "gamma", "m": "m"}
CONTROLS = {"alpha": "alpha"}
#: Dymos' verified optimum. [s]
OPTIMUM = 321.0


def set_linear_guess(phase) -> None:
    """Dymos' example guess."""
    phase.set_time_val(initial=0.0, duration=LINEAR_GUESS["duration"])
    for name in STATES:
        phase.set_state_val(name, list(LINEAR_GUESS[name]))
    phase.set_control_val("alpha", list(LINEAR_GUESS["alpha"]))


def solve(p) -> dict:
    """Run the driver: SLSQP's iterations, the model evaluations, seconds, final time."""
    t0, c0 = time.perf_counter(), time.process_time()
    p.run_driver()
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    res = getattr(p.driver, "_scipy_optimize_result", None)  # scipy's OptimizeResult (OpenMDAO keeps it)
    return {"iterations": getattr(res, "nit", None), "evaluations": p.driver.iter_count, "seconds": seconds, "cpu": cpu,
            "success": bool(getattr(res, "success", not p.driver.fail)), "message": getattr(res, "message", ""),
            "final_time": float(p.get_val("traj.phase0.timeseries.time")[-1, 0])}


def check_mission(mission) -> None:
    """eclimb's f4 mission is this problem: the same start, end and limits."""
    import math

    from eclimb.runtime.dymos_bridge import MIN_TIME_CLIMB_END

    s, e, lim = mission.start, mission.end, mission.limits
    got = {"start h": (s.altitude_m, START["h"]), "start v": (s.speed_m_s, START["v"]),
           "start gam": (math.radians(s.flight_path_angle_deg), START["gam"]), "start m": (s.mass_kg, START["m"]),
           "end h": (e.altitude_m, MIN_TIME_CLIMB_END["h"]), "end Mach": (e.mach, MIN_TIME_CLIMB_END["mach"]),
           "end gam": (math.radians(e.flight_path_angle_deg or 0.0), MIN_TIME_CLIMB_END["gam"]),
           "min h": (lim.min_altitude_m, 100.0), "max Mach": (lim.max_mach, 1.8)}
    bad = {k: v for k, v in got.items() if v[0] is None or not math.isclose(v[0], v[1], abs_tol=1e-9)}
    if bad or not mission.flat_earth or e.kind != "point":
        raise SystemExit(f"eclimb's f4 mission is not Dymos' problem: {bad}, flat_earth={mission.flat_earth}, "
                         f"end kind {e.kind!r}")


@contextlib.contextmanager
def _chdir(path):
    """contextlib.chdir (Python 3.11)."""
    here = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(here)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--transcription", choices=("radau", "gauss-lobatto"), default="radau")
    parser.add_argument("--segments", type=int, default=15, help="segments (Dymos' Radau example: 15)")
    parser.add_argument("--order", type=int, default=3, help="transcription order (Dymos' example: 3)")
    parser.add_argument("--maxiter", type=int, default=500, help="SLSQP's iteration limit")
    parser.add_argument("--blas-threads", type=int, default=1,
                        help="BLAS threads (default 1: SLSQP's small dense calls are 10-20 times slower with "
                             "OpenBLAS' threads on a busy machine; 0 leaves the environment's)")
    args = parser.parse_args(argv)
    if args.blas_threads > 0:  # before numpy is imported
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ[var] = str(args.blas_threads)

    with warnings.catch_warnings():  # Dymos' import warns (INF_BOUND): OpenMDAO's import puts its filters first
        import openmdao.api  # its filters
        warnings.simplefilter("ignore")
        import dymos
    for message in QUIET:
        warnings.filterwarnings("ignore", message=message)
    import scipy

    import eclimb
    from eclimb.runtime.dymos_bridge import min_time_climb_problem

    print(f"eclimb {eclimb.__version__}, dymos {dymos.__version__}, openmdao {openmdao.__version__}, "
          f"scipy {scipy.__version__}, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}, BLAS threads "
          f"{os.environ.get('OPENBLAS_NUM_THREADS', 'default')}")
    mission = eclimb.default_mission("f4")
    check_mission(mission)
    gd = eclimb.Guidance("f4")
    gd.fly(mission)  # loads (or compiles) the kernels
    flights = {}
    for guess, settings in (("eclimb", None), ("fixed", {"search": False})):
        t0 = time.perf_counter()
        trajectory = gd.fly(mission, settings=settings)
        t_fly = time.perf_counter() - t0
        end = trajectory.isel(t=-1)
        print(f"eclimb.fly('f4'{'' if settings is None else ', settings=' + repr(settings)}): {1e3 * t_fly:.1f} ms, "
              f"status {trajectory.attrs['status']}, final time {trajectory.attrs['final_time']:.1f} s, end h "
              f"{float(end.h):.3f} m, Mach {float(end.mach):.4f}, gamma {float(end.gamma):.2e} rad (the mission's "
              f"start and end are Dymos' problem's)")
        flights[guess] = trajectory
    print(f"{args.transcription}, {args.segments} segments of order {args.order}; SLSQP (scipy, through "
          f"OpenMDAO's ScipyOptimizeDriver), tol 1e-6")
    print()
    rows = {}
    with tempfile.TemporaryDirectory(prefix="bench_dymos_") as work, _chdir(work):
        for guess in ("linear", *flights):
            p, phase = min_time_climb_problem(args.transcription, args.segments, args.order, args.maxiter)
            if guess == "linear":
                set_linear_guess(phase)
                guess_time = LINEAR_GUESS["duration"]
            else:
                eclimb.set_dymos_guess(phase, flights[guess], states=STATES, controls=CONTROLS)
                guess_time = float(flights[guess]["t"][-1])
            rows[guess] = dict(solve(p), guess_time=guess_time)
            p.cleanup()
    print(f"{'guess':<8} {'guess t_f':>10} {'iterations':>11} {'evaluations':>12} {'seconds':>9} {'CPU s':>7} {'final time':>11}"
          f"  result")
    print("-" * 88)
    for guess, r in rows.items():
        print(f"{guess:<8} {r['guess_time']:>8.1f} s {r['iterations']!s:>11} {r['evaluations']:>12} "
              f"{r['seconds']:>9.1f} {r['cpu']:>7.1f} {r['final_time']:>9.2f} s  {'converged' if r['success'] else r['message']}")
    done = {guess: r["final_time"] for guess, r in rows.items() if r["success"]}
    print(f"\nconverged from {', '.join(done) or 'none'}", end="")
    if done:
        spread = max(done.values()) - min(done.values())
        print(f": final times within {spread:.3g} s ({'the same optimum' if spread < 0.1 else 'NOT the same optimum'}); "
              f"{(min(done.values()) / OPTIMUM - 1) * 100:+.2f} % from Dymos' verified {OPTIMUM:.0f} s")
    else:
        print()


if __name__ == "__main__":
    main()
