"""Where the compile time of the closed loop goes: numba's compile events of one fresh process
that compiles Scenario A up to its first steps on an empty cache, per function.

    python benchmarks/bench_compile.py [--profile paper] [--top 25]

For each compiled function: its own compile time (``self``: without the functions it made numba
compile while typing it, which have rows of their own), the longest time of one compile of it
with those (``incl``), and the number of signatures compiled (``n``; more than one is a
specialization, for a literal argument or an array layout). Times are CPU seconds of the
process (compiling is single-threaded), so that other work on the machine disturbs them less
than it does wall time; the machine's load is printed beside them. Functions compiled more than
once are listed with the arguments that differ.
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
import subprocess
import sys
import tempfile

SNIPPET = r"""
import gc, json, sys, time
from collections import defaultdict
from numba.core import event
from numba.core.registry import CPUDispatcher

stack, rows = [], []

class Recorder(event.Listener):
    def on_start(self, ev):
        stack.append([time.process_time(), 0.0])

    def on_end(self, ev):
        start, nested = stack.pop()
        total = time.process_time() - start
        if stack:
            stack[-1][1] += total
        func = ev.data["dispatcher"].py_func
        rows.append((total - nested, total, f"{func.__module__}.{func.__qualname__}"))

event.register("numba:compile", Recorder())
start = time.process_time()
import numpy as np
from shipland.config import load_scenario
from shipland.sim.integrator import integrate
from shipland.sim.layout import SIGNAL_SIZE
from shipland.sim.noise import step_noise
from shipland.sim.params import build_params
from shipland.sim.simulate import initial_state

over = {"simulation.t0_s": 95.0, "simulation.duration_s": 1.0, "simulation.profile": sys.argv[1]}
cfg = load_scenario("A", over)
params = build_params(cfg, 95.0)
noise = step_noise(0, "paper", 3, 0.01, 0.01)
x0 = initial_state(cfg, params, noise[0])
integrate(x0, noise, params, cfg.simulation.dt_s, 2, False, np.empty((3, SIGNAL_SIZE)), 1)
total = time.process_time() - start
multi = {}
for d in gc.get_objects():
    if isinstance(d, CPUDispatcher) and len(d.signatures) > 1:
        f = d.py_func
        multi[f"{f.__module__}.{f.__qualname__}"] = [[str(t) for t in s] for s in d.signatures]
print(json.dumps({"total_s": total, "rows": rows, "multi": multi}))
"""


def _differences(signatures: list[list[str]]) -> list[str]:
    """The arguments in which each signature differs from the first, as ``#i: a | b``."""
    out = []
    first = signatures[0]
    for other in signatures[1:]:
        for i, (a, b) in enumerate(zip(first, other, strict=False)):
            if a != b:
                ops = difflib.SequenceMatcher(None, a, b, autojunk=False).get_opcodes()
                for tag, a0, a1, b0, b1 in ops:
                    if tag != "equal":
                        out.append(f"#{i}: ...{a[max(a0 - 20, 0):a1 + 5]} | "
                                   f"...{b[max(b0 - 20, 0):b1 + 5]}")
                        break
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="paper", help="simulation.profile (paper, improved)")
    ap.add_argument("--top", type=int, default=25, help="functions listed")
    args = ap.parse_args()
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = subprocess.run([sys.executable, "-c", SNIPPET, args.profile],
                             capture_output=True, text=True, env=env)
    if out.returncode != 0:
        sys.exit(out.stderr)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    per = {}
    for own, total, name in result["rows"]:
        entry = per.setdefault(name, [0.0, 0.0, 0])
        entry[0] += own
        entry[1] = max(entry[1], total)
        entry[2] += 1
    print(f"machine load (1 min): {load:.2f} -> {os.getloadavg()[0]:.2f} on {os.cpu_count()} "
          "cores")
    print(f"imports to first steps, empty cache: {result['total_s']:.1f} s CPU, of which "
          f"{sum(r[0] for r in result['rows']):.1f} s in numba's compile events")
    print(f"{'self s':>8} {'incl s':>8} {'n':>3}  function")
    ranked = sorted(per.items(), key=lambda kv: -kv[1][0])
    for name, (own, total, count) in ranked[:args.top]:
        print(f"{own:8.2f} {total:8.2f} {count:3d}  {name}")
    if result["multi"]:
        print("compiled for more than one signature:")
        for name, signatures in sorted(result["multi"].items()):
            print(f"  {name} ({len(signatures)}): " + "; ".join(_differences(signatures)))


if __name__ == "__main__":
    main()
