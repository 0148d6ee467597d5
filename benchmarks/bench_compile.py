"""What a fresh machine pays before its first landing: the compile time of the closed loop on an
empty cache, per profile and camera, and the wall time of the first ``shipland run A``.

    python benchmarks/bench_compile.py [--top 15] [--no-cli] [--against SRC_DIR]

Each case runs in a fresh process with an empty numba cache, from the imports to the first steps
of Scenario A (``t0 = 95 s``, a run of no steps); its CPU time (compiling is single-threaded, so
CPU time is what other work on the machine disturbs least) and wall time are printed, with the
blocks of its diagram. For the paper's case the functions that took the most compile time are
listed (``self``: without the functions they made numba compile while typing them; ``incl``:
with them). Then ``shipland run A --out DIR`` (the Quick start's command: the predictor, the
landing, the figures and the report) on an empty cache and again on the warm one.

``--against SRC_DIR`` also measures another checkout's sources (its ``src`` folder) the same
way, in the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

SNIPPET = r"""
import json, sys, time
from numba.core import event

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
cpu, wall = time.process_time(), time.perf_counter()
from shipland.config import load_scenario
from shipland.sim.noise import step_noise
from shipland.sim.simulate import initial_state

over = json.loads(sys.argv[1])
cfg = load_scenario("A", {"simulation.t0_s": 95.0, "simulation.duration_s": 1.0, **over})
noise = step_noise(0, "paper", 3, 0.01, 0.01)
try:
    from shipland.sim.wiring import build_loop, loop_blocks
    loop = build_loop(cfg, 95.0, False)
    blocks = [f"{b.name} ({b.variant})" for b in loop_blocks(cfg)]
    initial_state(cfg, loop, noise[0])
except ImportError:  # a checkout before the loop was a diagram
    from shipland.sim.params import build_params
    blocks = ["(one loop of every block)"]
    initial_state(cfg, build_params(cfg, 95.0), noise[0])
print(json.dumps({"cpu_s": time.process_time() - cpu, "wall_s": time.perf_counter() - wall,
                  "compile_s": sum(r[0] for r in rows), "rows": rows, "blocks": blocks}))
"""

CASES = {
    "paper, gimbal": {},
    "improved, gimbal": {"simulation.profile": "improved"},
    "paper, body-fixed": {"camera.model": "strapdown"},
    "improved, body-fixed": {"simulation.profile": "improved", "camera.model": "strapdown"},
}


def _case(overrides: dict, src: str | None) -> dict:
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        if src:
            env["PYTHONPATH"] = src
        out = subprocess.run([sys.executable, "-c", SNIPPET, json.dumps(overrides)],
                             capture_output=True, text=True, env=env)
    if out.returncode != 0:
        sys.exit(out.stderr[-3000:])
    return json.loads(out.stdout.strip().splitlines()[-1])


def _cli_run(cache: str) -> tuple[float, float]:
    """Wall and CPU seconds (the process and its children) of ``shipland run A``."""
    with tempfile.TemporaryDirectory() as out:
        before = os.times()
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "shipland", "run", "A", "--out", out],
                       capture_output=True, check=True,
                       env={**os.environ, "NUMBA_CACHE_DIR": cache})
        wall = time.perf_counter() - t
        after = os.times()
    return wall, (after.children_user - before.children_user
                  + after.children_system - before.children_system)


def _report(label: str, src: str | None, top: int) -> None:
    print(f"{label}: imports to the first steps of Scenario A, empty cache "
          f"(load {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores)")
    for name, over in CASES.items():
        r = _case(over, src)
        print(f"  {name:<22} {r['cpu_s']:6.1f} s CPU {r['wall_s']:6.1f} s wall, "
              f"{r['compile_s']:5.1f} s in numba's compile events")
        if name == "paper, gimbal":
            paper = r
    print("  blocks of the paper's loop: " + ", ".join(paper["blocks"]))
    per: dict[str, list[float]] = {}
    for own, total, name in paper["rows"]:
        entry = per.setdefault(name, [0.0, 0.0])
        entry[0] += own
        entry[1] = max(entry[1], total)
    print(f"  {'self s':>8} {'incl s':>8}  function (the paper's loop)")
    for name, (own, total) in sorted(per.items(), key=lambda kv: -kv[1][0])[:top]:
        print(f"  {own:8.2f} {total:8.2f}  {name}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=15, help="functions listed")
    ap.add_argument("--no-cli", action="store_true", help="skip the `shipland run A` timing")
    ap.add_argument("--against", default=None, metavar="SRC_DIR",
                    help="another checkout's src folder, measured the same way")
    args = ap.parse_args()
    _report("these sources", None, args.top)
    if args.against:
        _report(args.against, args.against, args.top)
    if not args.no_cli:
        with tempfile.TemporaryDirectory() as cache:
            cold_wall, cold_cpu = _cli_run(cache)
            warm_wall, warm_cpu = _cli_run(cache)
        print("`shipland run A --out DIR` (predictor, landing, 11 figures, report):")
        print(f"  empty cache {cold_wall:6.1f} s wall {cold_cpu:6.1f} s CPU")
        print(f"  warm cache  {warm_wall:6.1f} s wall {warm_cpu:6.1f} s CPU")


if __name__ == "__main__":
    main()
