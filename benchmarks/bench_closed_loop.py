"""Closed-loop speed: microseconds per RK4 step and seconds per 20 s landing, compiled (numba)
against the same code run uncompiled as plain numpy (``NUMBA_DISABLE_JIT=1``), in one run.

Also: the cost of the first call in a fresh process (compile or load from numba's on-disk
cache), and the wall time until ``shipland run A --no-plots`` has printed its metrics.

    python benchmarks/bench_closed_loop.py [--repeat 5] [--uncompiled-seconds 0.2]
                                           [--against SRC_DIR [--copies K]
                                            [--only-against]]

``--against`` also measures the step times of another checkout's sources (its ``src``
folder, e.g. a ``git worktree`` of an older commit) in the same run, interleaved with these
chunk by chunk in several processes of each (:func:`_compare`), so that a change is judged on
one machine at one time.

Timings are medians over repeats; the machine's load is printed beside them.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

#: Builds ``run(steps)``, Scenario A's loop from its start for ``steps`` steps, from ``cfg``,
#: ``dt``, ``noise`` and ``n`` (the most steps), for this checkout or one of before the loop was
#: a diagram (``--against``), and runs it once (the compile, or the load from the cache).
RUN_LOOP = r"""
try:  # the loop as a diagram of blocks
    from shipland.sim.wiring import build_loop

    loop = build_loop(cfg, 95.0, False)
    x0 = initial_state(cfg, loop, noise[0])  # compiles (or loads) the loop
    log = np.empty((n + 2, loop.diagram.row_size))

    def run(steps):
        loop.integrate(loop.new_carry(x0), noise, dt, steps, log, 1)
except ImportError:  # a checkout of before (--against)
    from shipland.sim.integrator import integrate
    from shipland.sim.layout import SIGNAL_SIZE
    from shipland.sim.params import build_params

    params = build_params(cfg, 95.0)
    x0 = initial_state(cfg, params, noise[0])
    log = np.empty((n + 2, SIGNAL_SIZE))

    def run(steps):
        integrate(x0, noise, params, dt, steps, False, log, 1)
run(2)
"""

SNIPPET = r"""
import json, sys, time
import numpy as np
from shipland.config import load_scenario
from shipland.sim.noise import step_noise
from shipland.sim.simulate import initial_state, simulate

start = time.perf_counter()
duration, repeat, profile = float(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
over = {"simulation.t0_s": 95.0, "simulation.duration_s": duration,
        "simulation.profile": profile}
cfg = load_scenario("A", over)
dt = cfg.simulation.dt_s
n = int(round(duration / dt))
noise = step_noise(0, "paper", n + 1, 0.01, 0.01)
""" + RUN_LOOP + r"""first_call = time.perf_counter() - start  # from the imports to the first steps
steps = []
for _ in range(repeat):
    t = time.perf_counter()
    run(n)
    steps.append((time.perf_counter() - t) / n)
landing = []
for _ in range(repeat):
    t = time.perf_counter()
    simulate("A", overrides=over)
    landing.append(time.perf_counter() - t)
print(json.dumps({"first_call_s": first_call, "step_s": sorted(steps),
                  "landing_s": sorted(landing), "steps": n}))
"""


def _measure(duration: float, repeat: int, env_extra: dict[str, str],
             profile: str = "paper") -> dict:
    env = {**os.environ, **env_extra}
    out = subprocess.run([sys.executable, "-c", SNIPPET, str(duration), str(repeat), profile],
                         capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _cli_metrics_time() -> float:
    """Wall time of ``shipland run A --t0 95 --no-plots`` until it exits (warm cache)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "shipland.cli", "run", "A", "--no-plots", "--out", tmp]
        subprocess.run(cmd, capture_output=True, check=True)  # warm the cache
        t = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=True)
        return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--uncompiled-seconds", type=float, default=0.2,
                    help="simulated seconds for the uncompiled run (it is slow)")
    ap.add_argument("--against", default=None, metavar="SRC_DIR",
                    help="another checkout's src folder, measured in the same run")
    ap.add_argument("--copies", type=int, default=2,
                    help="with --against: long-lived processes of each checkout and profile")
    ap.add_argument("--only-against", action="store_true",
                    help="with --against: only the interleaved comparison")
    args = ap.parse_args()
    if args.only_against:
        if not args.against:
            ap.error("--only-against: give --against SRC_DIR")
        _compare(args.against, args.repeat, args.copies)
        return
    load = os.getloadavg()[0]

    with tempfile.TemporaryDirectory() as cache:
        cold = _measure(20.0, 1, {"NUMBA_CACHE_DIR": cache})
        warm = _measure(20.0, args.repeat, {"NUMBA_CACHE_DIR": cache})
        improved = _measure(20.0, args.repeat, {"NUMBA_CACHE_DIR": cache}, "improved")
    plain = _measure(args.uncompiled_seconds, 1, {"NUMBA_DISABLE_JIT": "1"})
    cli_s = _cli_metrics_time()

    step_us = statistics.median(warm["step_s"]) * 1e6
    plain_us = statistics.median(plain["step_s"]) * 1e6
    landing_s = statistics.median(warm["landing_s"])
    plain_landing_s = statistics.median(plain["landing_s"]) * 20.0 / args.uncompiled_seconds
    print(f"machine load (1 min): {load:.2f} on {os.cpu_count()} cores")
    print("closed-loop RK4 step, Scenario A, filter on, paper noise, dt = 1 ms")
    print(f"  shipland (numba)          {step_us:9.2f} us/step   "
          f"(best {min(warm['step_s']) * 1e6:.2f})")
    print(f"  same code uncompiled      {plain_us:9.2f} us/step")
    print(f"  ratio                     {plain_us / step_us:9.1f} x")
    improved_us = statistics.median(improved["step_s"]) * 1e6
    print(f"  improved profile          {improved_us:9.2f} us/step   (QP filter, a row per "
          f"point and 48 limit rows; {improved_us / step_us:.2f} x the paper's)")
    print("20 s landing, simulate() with metrics")
    print(f"  shipland (numba)          {landing_s:9.3f} s")
    print(f"  improved profile          {statistics.median(improved['landing_s']):9.3f} s "
          "(ends at touchdown, about 10.4 s)")
    print(f"  same code uncompiled      {plain_landing_s:9.1f} s (extrapolated from "
          f"{args.uncompiled_seconds:g} s)")
    print("start-up")
    print(f"  imports to first steps, empty cache {cold['first_call_s']:6.2f} s (compile)")
    print(f"  imports to first steps, warm cache  {warm['first_call_s']:6.2f} s (load)")
    print(f"  `shipland run A --no-plots` wall time, warm: {cli_s:.2f} s")
    if args.against:
        _compare(args.against, args.repeat, args.copies)


WORKER = r"""
import sys, time
import numpy as np
from shipland.config import load_scenario
from shipland.sim.noise import step_noise
from shipland.sim.simulate import initial_state

profile, chunk = sys.argv[1], int(sys.argv[2])
cfg = load_scenario("A", {"simulation.t0_s": 95.0, "simulation.duration_s": 20.0,
                          "simulation.profile": profile})
dt = cfg.simulation.dt_s
n = 20000
noise = step_noise(0, "paper", n + 1, 0.01, 0.01)
""" + RUN_LOOP + r"""print("ready", flush=True)
for line in sys.stdin:  # one chunk per line: warm the caches, then time the same steps
    run(300)
    t = time.perf_counter()
    run(chunk)
    print((time.perf_counter() - t) / chunk, flush=True)
"""


def _compare(src_dir: str, repeat: int, copies: int = 2, chunk: int = 3000) -> None:
    """Step times of these sources and of ``src_dir``, finely interleaved: ``copies`` long-lived
    processes of each checkout and profile, each running chunks of ``chunk`` steps on request,
    in a random order every round (``100 * repeat`` rounds). On a shared host the time of a
    step varies by more than the difference of two checkouts from one second to the next, and
    by about 6 % from one process to another of the same code (where its code and data land),
    so the rounds alternate at the scale of milliseconds and each checkout runs in several
    processes; the least and the 10th percentile of each are printed, with the spread of the
    processes' least."""
    import random

    rng = random.Random(0)
    with tempfile.TemporaryDirectory() as cache_this, tempfile.TemporaryDirectory() as cache_that:
        envs = {"this": {"NUMBA_CACHE_DIR": cache_this},
                "against": {"NUMBA_CACHE_DIR": cache_that, "PYTHONPATH": src_dir}}
        for profile in ("paper", "improved"):
            workers = []
            for name, extra in envs.items():
                for _ in range(copies):
                    proc = subprocess.Popen(
                        [sys.executable, "-c", WORKER, profile, str(chunk)], text=True,
                        stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                        env={**os.environ, **extra})
                    if proc.stdout.readline().strip() != "ready":
                        raise RuntimeError(f"{name}: the worker did not start")
                    workers.append((name, proc, []))
            for _ in range(100 * repeat):
                rng.shuffle(workers)
                for _, proc, times in workers:
                    proc.stdin.write("go\n")
                    proc.stdin.flush()
                    times.append(float(proc.stdout.readline()) * 1e6)
            summary = {}
            for name, proc, times in workers:
                proc.stdin.close()
                proc.wait()
                summary.setdefault(name, []).append(times)
            this, that = (np.array(summary[k]) for k in ("this", "against"))
            print(f"against {src_dir}, {profile} ({copies} processes each, "
                  f"{100 * repeat} interleaved chunks of {chunk} steps)")
            for label, t in (("this", this), ("against", that)):
                mins = t.min(axis=1)
                print(f"  {label:<8} least {t.min():6.2f} us/step, 10th percentile "
                      f"{np.percentile(t, 10):6.2f}; processes' least {mins.min():.2f}-"
                      f"{mins.max():.2f}")
            print(f"  ratio of the 10th percentiles "
                  f"{np.percentile(this, 10) / np.percentile(that, 10) - 1:+.1%}")


if __name__ == "__main__":
    main()
