"""Where eclimb's flights lose, segment by segment, against the energy-state prediction and
against the optimal-control solution.

Cases: F-4 climbs to target points (Dymos' standard minimum-time climb to 20 km, Mach 1,
level, other end points, an end path angle of +10 deg, other start masses) and the ssto's
ascent to the energy of a 100 km orbit with two variants (start mass 185 t, start speed
170 m/s), for which no optimal-control solution exists. Each case is flown twice with
``eclimb.fly``: with its run-time searches (departures, terminal manoeuvre) and without
(``settings={"search": False}``, the fixed laws). Each flight is cut into segments by
energy, defined from its own trajectory:

* ``initial``: the start up to where it first climbs 100 m above its start altitude, or
  to 5 % of its energy range, whichever comes first;
* ``subsonic``: to its first departure (phase 1); ``transition``: to the end of that
  transition's rejoin (phase 2 -> 0); ``supersonic``: to the start of the terminal
  manoeuvre (phase 3) or the end; ``terminal``: to the end (``-``: an empty segment).

Per segment it prints the objective flown between its two energies (time [s] for the F-4,
fuel [kg] for the ssto; at the first crossing of each energy, the last at the end), the
energy-state prediction between the same energies (``energy_state_prediction``, jumps
instantaneous, its mass carried on from the start mass: the segments add up to the
flight's ``energy_state_*``), the loss against it and, for the F-4, the optimum's time
between the first crossings of the same energies (its timeseries interpolated in E where
E rises; n/a where its energy does not reach one) and the loss against that. Then per
flight: status, total, optimum and the percentage above it, end errors, ``rejoin_dh_max``,
the phase in which Mach 1 is first crossed, the wall time of the flight (median of 5, the
Guidance prepared); at the end a summary of all cases and the run's wall time.

The optimum is Dymos' F-4 minimum-time-to-climb problem (``min_time_climb_problem``,
scipy's SLSQP, Radau 15 x 3 by default) with the case's end and start mass, seeded with
the searched flight (``eclimb.set_dymos_guess``), or where SLSQP fails from it with the
fixed-law flight; 5-30 s a solve.

    python benchmarks/bench_fidelity.py [--no-dymos] [--write-reference] [--segments N] [--order N]

``--no-dymos`` takes the optima from ``tests/data/f4_min_time_optima.json`` (the tests'
reference for "within 2 % of the optimum") instead of solving; ``--write-reference``
solves and writes that file (per case the end, the start mass, the optimal final time,
the optimum's energy over time, and the provenance). Needs the ``dymos`` extra unless
``--no-dymos``; OpenMDAO's files go to a temporary directory.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import datetime
import io
import json
import math
import os
import re
import statistics
import tempfile
import time
import warnings
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):  # before numpy (SLSQP's small
    os.environ[_var] = "1"                                                   # calls are slower threaded)

import numpy as np  # after the threads are set

from bench_dymos import CONTROLS, QUIET, STATES, _chdir, solve  # benchmarks/ is the script's folder
from eclimb.runtime.guidance import PHASES  # the trajectory's phase flags' names

REFERENCE = Path(__file__).resolve().parents[1] / "tests" / "data" / "f4_min_time_optima.json"
G = 9.80665  # G_STANDARD: the F-4's flat-Earth energy height E = h + V^2/(2 g)
#: OpenMDAO's warning where the guess ends millimetres above the altitude bound (the flight's end error).
BOUNDS_WARNING = "The following design variable initial conditions are out of their specified bounds"
SEGMENTS = ("initial", "subsonic", "transition", "supersonic", "terminal")
#: F-4 cases: name, end altitude [m], end Mach, end path angle [deg], start mass [kg] (None: the
#: mission's), eclimb.fly overrides (none: the mission is built).
F4_CASES = [(*c, {}) for c in [
    ("standard", 20000.0, 1.0, 0.0, None), ("18 km M1.2", 18000.0, 1.2, 0.0, None),
    ("16 km M1.5", 16000.0, 1.5, 0.0, None), ("20 km M1.3", 20000.0, 1.3, 0.0, None),
    ("standard 17.5 t", 20000.0, 1.0, 0.0, 17500.0), ("14 km M0.9", 14000.0, 0.9, 0.0, None),
    ("18 km M1.2 +10 deg", 18000.0, 1.2, 10.0, None), ("12 km M1.4", 12000.0, 1.4, 0.0, None),
    ("16 km M1.5 18 t", 16000.0, 1.5, 0.0, 18000.0)]]
#: ssto cases: name, eclimb.fly overrides.
SSTO_CASES = [("default", {}), ("185 t", {"mass": 185000.0}), ("170 m/s", {"speed": 170.0})]


def f4_mission(eclimb, h, mach, gam, mass):
    from eclimb.runtime.mission import End

    m = eclimb.default_mission("f4")
    m = m.replace(end=End("point", altitude_m=h, mach=mach, flight_path_angle_deg=gam))
    return m if mass is None else m.replace(start=dataclasses.replace(m.start, mass_kg=mass))


def first_crossing(E, q, e):
    """q where E first reaches e (linear between records), NaN where it never does."""
    i = np.flatnonzero(E >= e)
    if i.size == 0:
        return math.nan
    i = i[0]
    if i == 0:
        return float(q[0])
    return float(q[i - 1] + (q[i] - q[i - 1]) * (e - E[i - 1]) / (E[i] - E[i - 1]))


def boundaries(tr):
    """The segments' energies [E0, initial end, departure, rejoin end, terminal start, E_end]."""
    E, h, ph = tr.E.values, tr.h.values, tr.phase.values
    i_term = np.flatnonzero(ph == 3)
    b4 = float(E[i_term[0]]) if i_term.size else float(E[-1])
    dep = np.flatnonzero(ph == 1)
    if dep.size:
        b2 = float(E[dep[0]])
        ends = np.flatnonzero((ph[1:] == 0) & (ph[:-1] == 2)) + 1
        ends = ends[ends > dep[0]]
        b3 = float(E[ends[0]]) if ends.size else b4
    else:
        b2 = b3 = b4
    b1 = E[0] + 0.05 * (E[-1] - E[0])
    off = np.flatnonzero(h >= h[0] + 100.0)
    if off.size:
        b1 = min(b1, float(E[off[0]]))
    return [float(E[0]), min(b1, b2), b2, b3, b4, float(E[-1])]


def segment_values(E, q, bounds, q_end):
    """q between the first crossings of consecutive boundaries (the last: q_end)."""
    at = [float(q[0])] + [first_crossing(E, q, e) for e in bounds[1:-1]] + [q_end]
    return [b - a for a, b in zip(at[:-1], at[1:])]


def prediction(esp, guide, bounds, m0, which):
    """The energy-state prediction (time 0 or fuel 1) per segment, mass carried on."""
    out, m = [], m0
    for a, b in zip(bounds[:-1], bounds[1:]):
        if a == b:
            out.append(0.0)
            continue
        n = max(8, int(math.ceil(500 * abs(b - a) / (bounds[-1] - bounds[0]))))
        t, fuel, _, ok = esp(guide, a, b, m, n)
        out.append((t, fuel)[which] if ok else math.nan)
        m -= fuel
    return out


def fly_timed(gd, mission, settings, overrides, eclimb):
    tr = eclimb.fly(gd, mission, settings=settings, **overrides)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        eclimb.fly(gd, mission, settings=settings, **overrides)
        times.append(time.perf_counter() - t0)
    return tr, statistics.median(times)


def solve_optimum(eclimb, flights, h, mach, gam, args):
    """Dymos' problem to this end, seeded with the searched flight, else (where SLSQP fails
    from it) with the fixed-law one: its result, the guess and (t, E) timeseries."""
    from eclimb.runtime.dymos_bridge import min_time_climb_problem

    seconds = 0.0
    for search in (True, False):
        p, phase = min_time_climb_problem(args.transcription, args.segments, args.order, args.maxiter, args.tol,
                                          end={"h": h, "mach": mach, "gam": math.radians(gam)})
        eclimb.set_dymos_guess(phase, flights[search][0], states=STATES, controls=CONTROLS)
        with contextlib.redirect_stdout(io.StringIO()):  # the driver prints its failures: reported below
            r = solve(p)
        seconds += r["seconds"]
        get = {k: p.get_val(f"traj.phase0.timeseries.{k}")[:, 0] for k in ("time", "h", "v")}
        p.cleanup()
        if r["success"]:
            break
    r.update(seconds=seconds, guess=f"the flight with searches {'on' if search else 'off'}", t=get["time"],
             E=get["h"] + get["v"] ** 2 / (2 * G))
    return r


def fmt(x, w=8, d=1):
    return f"{'n/a':>{w}}" if x is None or not math.isfinite(x) else f"{x:>{w}.{d}f}"


def report(tr, esp, guide, which, opt, wall):
    """Print one flight's segment table and summary; return its total."""
    a = tr.attrs
    E = tr.E.values
    q = tr.t.values if which == 0 else tr.fuel_used.values
    total = float(a["final_time"] if which == 0 else a["fuel_used"])
    bounds = boundaries(tr)
    flown = segment_values(E, q, bounds, total)
    pred = prediction(esp, guide, bounds, float(tr.m.values[0]), which)
    o_seg = segment_values(opt["E"], opt["t"], bounds, opt["final_time"]) if opt and "E" in opt else None
    unit = "s" if which == 0 else "kg"
    print(f"    {'segment':<11} {'E from - to [km]':>17} {'flown':>8} {'E-S':>8} {'lost':>8}"
          + (f" {'optimum':>8} {'lost':>8}" if which == 0 else "") + f"   [{unit}]")
    rows = list(zip(SEGMENTS, bounds[:-1], bounds[1:], flown, pred, o_seg or [None] * 5))
    for name, e0, e1, f, p, o in rows + [("total", bounds[0], bounds[-1], total, sum(pred), None)]:
        if name == "total":
            o = opt["final_time"] if opt else None
        if e0 == e1 and name != "total":
            print(f"    {name:<11} {e0 / 1e3:>8.2f} - {e1 / 1e3:>6.2f} {'-':>8}")
            continue
        line = f"    {name:<11} {e0 / 1e3:>8.2f} - {e1 / 1e3:>6.2f} {fmt(f)} {fmt(p)} {fmt(f - p)}"
        if which == 0:
            line += f" {fmt(o)} {fmt(None if o is None else f - o)}"
        print(line)
    errs = ", ".join(f"{k[10:].replace('flight_path_angle', 'gamma')} "
                     + (f"{math.degrees(v):.3f} deg" if k.endswith("angle") else f"{v:.3g} {a.get(k + '_units', '')}")
                     for k, v in a.items() if k.startswith("end_error_") and not k.endswith("_units"))
    i = np.flatnonzero(tr.mach.values >= 1.0)
    if i.size:
        seg = SEGMENTS[min(4, max(0, int(np.searchsorted(bounds[1:-1], E[i[0]], side="right"))))]
        mach1 = f"phase {int(tr.phase.values[i[0]])} ({PHASES[int(tr.phase.values[i[0]])]}), {seg} segment"
    else:
        mach1 = "never"
    above = f", {100 * (total / opt['final_time'] - 1):+.2f} % against the optimum" if opt else ""
    dh = a.get("rejoin_dh_max")  # absent where no rejoin ended on a branch
    print(f"    status {a['status']}: {total:.2f} {unit}{above}; end errors {errs}")
    print(f"    rejoin_dh_max {'n/a (no rejoin ended)' if dh is None else f'{dh:.1f} m'}; Mach 1 crossed in {mach1}; "
          f"flight {1e3 * wall:.1f} ms (median of 5)")
    return total


def load_reference():
    if not REFERENCE.exists():
        return {}
    return {(c["end_altitude_m"], c["end_mach"], c["end_flight_path_angle_deg"], c["mass_kg"]): c
            for c in json.loads(REFERENCE.read_text())["cases"]}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--no-dymos", action="store_true", help="take the optima from the reference file")
    parser.add_argument("--write-reference", action="store_true", help=f"solve and write {REFERENCE.name}")
    parser.add_argument("--transcription", choices=("radau", "gauss-lobatto"), default="radau")
    parser.add_argument("--segments", type=int, default=15)
    parser.add_argument("--order", type=int, default=3)
    parser.add_argument("--maxiter", type=int, default=500)
    parser.add_argument("--tol", type=float, default=1e-6)
    args = parser.parse_args(argv)
    if args.no_dymos and args.write_reference:
        parser.error("--write-reference solves with Dymos: not with --no-dymos")
    t_run = time.perf_counter()
    import scipy

    import eclimb
    from eclimb.runtime.guidance import energy_state_prediction as esp

    versions = {"eclimb": eclimb.__version__, "scipy": scipy.__version__}
    if not args.no_dymos:
        with warnings.catch_warnings():  # as bench_dymos: Dymos' import warns, OpenMDAO's filters first
            import openmdao
            import openmdao.api  # noqa: F401  (its warning filters)
            warnings.simplefilter("ignore")
            import dymos
        for message in QUIET + (BOUNDS_WARNING,):
            warnings.filterwarnings("ignore", message=message)
        versions.update(dymos=dymos.__version__, openmdao=openmdao.__version__)
    reference = load_reference()
    print(", ".join(f"{k} {v}" for k, v in versions.items()) + f"; {os.cpu_count()} CPUs, load average "
          f"{os.getloadavg()[0]:.2f}; optima: " + (f"{REFERENCE.name}" if args.no_dymos else
          f"Dymos {args.transcription} {args.segments} x {args.order}, SLSQP tol {args.tol:g}"))
    summary, written = [], []
    with tempfile.TemporaryDirectory(prefix="bench_fidelity_") as work, _chdir(work):
        for vehicle in ("f4", "ssto"):
            gd = eclimb.Guidance(vehicle)
            which = 0 if gd.table.attrs["objective"] == "time" else 1
            cases = F4_CASES if vehicle == "f4" else [(n, None, None, None, None, o) for n, o in SSTO_CASES]
            for name, h, mach, gam, mass, over in cases:
                mission = f4_mission(eclimb, h, mach, gam, mass) if vehicle == "f4" else eclimb.default_mission(vehicle)
                guide = gd.guide(mission.K_kg_m3, None, "auto")
                flights = {s: fly_timed(gd, mission, None if s else {"search": False}, over, eclimb)
                           for s in (True, False)}
                m0 = float(flights[True][0].m.values[0])
                opt = None
                if vehicle == "f4" and args.no_dymos:
                    ref = reference.get((h, mach, gam, round(m0, 3)))
                    opt = ref and {"final_time": ref["optimal_time_s"], "t": np.array(ref["optimum"]["t_s"]),
                                   "E": np.array(ref["optimum"]["E_m"]), "success": ref["converged"]}
                elif vehicle == "f4":
                    opt = solve_optimum(eclimb, flights, h, mach, gam, args)
                    written.append({"name": name, "end_altitude_m": h, "end_mach": mach,
                                    "end_flight_path_angle_deg": gam, "mass_kg": round(m0, 3),
                                    "optimal_time_s": round(opt["final_time"], 3), "converged": opt["success"],
                                    "slsqp_iterations": opt["iterations"], "guess": opt["guess"],
                                    "optimum": {"t_s": [round(float(x), 3) for x in opt["t"]],
                                                "E_m": [round(float(x), 1) for x in opt["E"]]}})
                end = f"end {h / 1e3:g} km, Mach {mach:g}, gamma {gam:+g} deg, " if vehicle == "f4" else ""
                solved = "" if not opt else f"; optimum {opt['final_time']:.2f} s" + (
                    "" if opt["success"] else " (NOT CONVERGED)") + (
                    "" if args.no_dymos else f", solved in {opt['seconds']:.1f} s from {opt['guess']}")
                print(f"\n== {vehicle} {name}: {end}start mass {m0:.1f} kg{solved}")
                row = [f"{vehicle} {name}"]
                for s, (tr, wall) in flights.items():
                    print(f"  searches {'on' if s else 'off'}:")
                    row.append(report(tr, esp, guide, which, opt, wall))
                    row.append(tr.attrs["status"])
                summary.append(row + [opt["final_time"] if opt else None])
    if args.write_reference:
        prov = {**versions, "numpy": np.__version__, "optimizer": "SLSQP (scipy, through OpenMDAO's "
                "ScipyOptimizeDriver)", "transcription": args.transcription, "segments": args.segments,
                "order": args.order, "tol": args.tol, "maxiter": args.maxiter,
                "guess": "eclimb.fly with its searches, else (SLSQP failing from it) without; eclimb.set_dymos_guess",
                "date": datetime.date.today().isoformat(), "script": "benchmarks/bench_fidelity.py --write-reference"}
        doc = {"description": "Minimum times to climb of the F-4 (Dymos' min_time_climb problem: its ODE, start "
               "h 100 m, v 135.964 m/s, level, path constraints 100 m <= h, Mach <= 1.8) to each case's end, "
               "from each start mass; 'optimum' is its energy height E = h + v^2/(2 g0) over time at the "
               "transcription's nodes.", "provenance": prov, "cases": written}
        text = json.dumps(doc, indent=1)  # each list of numbers on one line
        text = re.sub(r"\[\s+([^][{}]*?)\s+\]", lambda m: f"[{' '.join(m.group(1).split())}]", text)
        REFERENCE.write_text(text + "\n")
    print(f"\n{'case':<24} {'on':>10} {'off':>10} {'optimum':>9} {'on %':>7} {'off %':>7}  status on/off")
    for name, on, s_on, off, s_off, o in summary:
        pct = (f"{100 * (on / o - 1):>+7.2f} {100 * (off / o - 1):>+7.2f}" if o else f"{'':>7} {'':>7}")
        print(f"{name:<24} {on:>10.2f} {off:>10.2f} {fmt(o, 9, 2)} {pct}  {s_on}/{s_off}")
    if args.write_reference:
        print(f"\nwrote {REFERENCE}")
    print(f"\nrun: {time.perf_counter() - t_run:.0f} s wall")


if __name__ == "__main__":
    main()
