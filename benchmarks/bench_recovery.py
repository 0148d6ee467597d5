"""The recovery manager's long runs: the cost per simulated second of the wait, and the memory of
a 10-minute run.

The manager holds station and never descends (``recovery.rule = "hold"``) in sea state 5 with
its 25 kn (the RMAX airframe, which can hover there), for two waits: the difference of their
wall times over the difference of their lengths is the cost of a second of waiting (the loop at
1 ms, the deck grid made as it goes, a forecast every second, the log every 10 ms), whatever the
run's fixed costs. The peak memory is that of a fresh process that runs one 10-minute wait
(600 s and the 60 s after it; goal 500 MB), measured by the kernel (``ru_maxrss``), beside the
memory of the same process after a run of 2 s (Python, numpy, numba and the compiled loop).

    python benchmarks/bench_recovery.py [--repeat 3] [--short 60] [--long 300]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

from shipland.sim.simulate import simulate

HOLD = {"simulation.profile": "improved", "recovery.rule": "hold",
        "helicopter.airframe": "rmax_lift", "recovery.final_s": 1.0}

_CHILD = r"""
import json, resource, sys, time
from shipland.sim.simulate import simulate
overrides = json.loads(sys.argv[1])
simulate("SS5", overrides={**overrides, "recovery.max_wait_s": 2.0})  # load the loop first
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
start = time.perf_counter()
result = simulate("SS5", overrides=overrides)
wall = time.perf_counter() - start
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"before_kib": before, "peak_kib": peak, "wall_s": wall,
                  "rows": int(result.signals["time"].size),
                  "simulated_s": float(result.signals["time"][-1]),
                  "status": str(result.status)}))
"""


def wait_wall(wait_s: float, repeat: int) -> float:
    """The least wall time (s) of ``repeat`` runs of a ``wait_s`` wait (warm)."""
    overrides = {**HOLD, "recovery.max_wait_s": wait_s}
    times = []
    for seed in range(repeat):
        start = time.perf_counter()
        simulate("SS5", overrides={**overrides, "simulation.seed": seed})
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--short", type=float, default=60.0, help="the short wait (s)")
    ap.add_argument("--long", type=float, default=300.0, help="the long wait (s)")
    args = ap.parse_args()
    print(f"machine load (1 min): {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    simulate("SS5", overrides={**HOLD, "recovery.max_wait_s": 2.0})  # compile or load
    short, long = wait_wall(args.short, args.repeat), wait_wall(args.long, args.repeat)
    per_s = (long - short) / (args.long - args.short)
    print(f"wait of {args.short:g} s: {short:.2f} s; of {args.long:g} s: {long:.2f} s (least of "
          f"{args.repeat}); a second of waiting costs {per_s * 1e3:.1f} ms "
          f"({1.0 / per_s:.0f} times real time; a 10-minute wait about {600 * per_s:.1f} s)")
    child = subprocess.run([sys.executable, "-c", _CHILD,
                            json.dumps({**HOLD, "recovery.max_wait_s": 600.0,
                                        "recovery.final_s": 60.0})],
                           capture_output=True, text=True, check=True)
    out = json.loads(child.stdout.strip().splitlines()[-1])
    print(f"10-minute wait in a fresh process: {out['simulated_s']:.0f} s simulated in "
          f"{out['wall_s']:.1f} s, {out['rows']} logged rows, status {out['status']}; peak "
          f"memory {out['peak_kib'] / 1024:.0f} MB ({out['before_kib'] / 1024:.0f} MB before "
          f"the run: Python, numpy, numba and the compiled loop; goal <= 500 MB)")


if __name__ == "__main__":
    main()
