"""Flight time against another version of eclimb, on the same machine at the same time.

A flight's wall time on a shared machine moves by tens of per cent from one minute to
the next, and a target set in milliseconds on one machine says little on another. This
benchmark times this checkout's flights beside those of a baseline installation (another
checkout installed in its own virtual environment), in alternating subprocesses, and
prints the ratios: what "no slower than before" can be checked by.

    git worktree add --detach ../eclimb-base <commit>
    python -m venv /tmp/venv-base && /tmp/venv-base/bin/pip install -e ../eclimb-base
    python benchmarks/bench_baseline.py --baseline-python /tmp/venv-base/bin/python [--rounds 3] [--repeat 20]

Each subprocess opens the vehicle's Guidance, flies the default mission once (warm-up:
numba's cache, the table), then times ``--repeat`` flights and reports the least and the
median. This checkout flies with the run-time searches (``searched``) and without
(``fixed``, ``settings={"search": False}``); the baseline flies its default, with no
settings (an older version may know neither). Printed per vehicle and mode: the least
over the rounds, the median of the rounds' medians, and their ratios to the baseline's.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

#: The child: prints the least and median wall time of N flights [ms].
_CHILD = """
import json, sys, time
import eclimb
name, mode, repeat = sys.argv[1], sys.argv[2], int(sys.argv[3])
gd = eclimb.Guidance(name)
mission = eclimb.default_mission(name)
kw = {} if mode == "baseline" else {"settings": {"search": mode == "searched"}}
eclimb.fly(gd, mission, **kw)
times = []
for _ in range(repeat):
    t0 = time.perf_counter()
    eclimb.fly(gd, mission, **kw)
    times.append(time.perf_counter() - t0)
times.sort()
print(json.dumps({"least": 1e3 * times[0], "median": 1e3 * times[len(times) // 2]}))
"""


def _time(python: str, name: str, mode: str, repeat: int) -> dict:
    proc = subprocess.run([python, "-c", _CHILD, name, mode, str(repeat)], capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{python} {name} {mode}: {proc.stderr.strip().splitlines()[-1:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline-python", required=True, help="an interpreter with the baseline eclimb installed")
    parser.add_argument("--vehicles", nargs="+", default=["f4", "ssto"])
    parser.add_argument("--rounds", type=int, default=3, help="alternations of baseline and this checkout")
    parser.add_argument("--repeat", type=int, default=20, help="timed flights per subprocess")
    args = parser.parse_args(argv)
    runs = [(args.baseline_python, "baseline"), (sys.executable, "searched"), (sys.executable, "fixed")]
    results: dict = {}
    for r in range(args.rounds):
        for name in args.vehicles:
            for python, mode in runs:
                t = _time(python, name, mode, args.repeat)
                results.setdefault((name, mode), []).append(t)
                print(f"round {r + 1} {name:<5} {mode:<9} least {t['least']:8.2f} ms  median {t['median']:8.2f} ms",
                      flush=True)
    print()
    print(f"{'vehicle':<8} {'mode':<9} {'least':>10} {'median':>10} {'least/base':>11} {'median/base':>12}")
    for name in args.vehicles:
        base = results[(name, "baseline")]
        b_least = min(t["least"] for t in base)
        b_med = statistics.median(t["median"] for t in base)
        for _, mode in runs:
            ts = results[(name, mode)]
            least = min(t["least"] for t in ts)
            med = statistics.median(t["median"] for t in ts)
            print(f"{name:<8} {mode:<9} {least:7.2f} ms {med:7.2f} ms {least / b_least:11.2f} {med / b_med:12.2f}")


if __name__ == "__main__":
    main()
