"""Campaign throughput: runs per second in this process, on 1 and 2 local worker processes, and on
a 2-worker Dask ``LocalCluster`` (loopback), all in one invocation on the same machine; and the
default path, where each run predicts its own landing window, beside the fixed-t0 one.

Each run is a 20 s landing of Scenario A, visibility filter on, dt = 1 ms, with the paper's random
disturbances; t0 = 95 s (``--t0 95``) for the executor comparison. For each executor:

- ``end-to-end``: N / wall time of ``run_campaign``, starting the workers (spawn, import,
  numba cache load) or connecting to the cluster included;
- ``startup``: until every worker is warm (the executor reports it);
- ``running``: N / (wall time - startup);
- ``run``: the mean time of one ``simulate`` call, measured inside the worker;
- ``overhead``: ``workers / running rate - run``, worker time per run not spent simulating
  (sending tasks, returning rows, writing Parquet, idle workers at the end).

A hardware baseline comes first: the time of one ``simulate`` call in one bare process, then in
two bare processes at once. Where two at once are slower (shared or throttled cores), the local
2-worker efficiency cannot be better than that ratio, whatever the executor does.

Default path: the same N runs on 2 local workers without a fixed t0 (``simulation.t0_s`` unset:
every run runs the predictor of its own noisy ship samples first, as ``shipland campaign A``
does) beside the fixed-t0 campaign, in landings per second and their ratio (goal: within 5 %),
and the time of 1000 such landings (goal: <= 60 s on 2 cores): measured when N >= 1000 or with
``--thousand``, otherwise projected from the measured rate (start-up + 1000 / running rate).

With ``--paths-only --blocks K`` the two paths run in K alternating pairs of campaigns of N/K
runs, so that a change of the machine's speed during the measurement (a shared host's drifts
reach tens of per cent over minutes) falls on both paths alike.

With ``--paths-only --paired`` the two paths share one campaign of N runs on 2 workers: runs
``2k`` (default path) and ``2k+1`` (t0 = 95 s) form one task and run back to back on the same
worker, so every pair meets the same machine. Each path's campaign cost per landing is its mean
run time (measured in the worker) plus the campaign's overhead per run; their ratio is given
with a 95 % interval from the pairs' differences.

Usage::

    python benchmarks/bench_campaign.py [N] [--chunk-size RUNS] [--skip-dask]
                                        [--paths-only] [--thousand] [--same-t0] [--blocks K]
                                        [--paired]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

from shipland.campaign import run_campaign

#: The default path: no ``simulation.t0_s``, each run predicts its own landing window.
PREDICTED = {"simulation.duration_s": 20.0, "simulation.dt_s": 1e-3,
             "controller.safety.enabled": True}
OVERRIDES = {**PREDICTED, "simulation.t0_s": 95.0}


_BARE_LOOP = """
import time
from shipland.sim.simulate import simulate
o = {overrides!r}
simulate("A", overrides=o)
t = time.perf_counter()
for _ in range({runs}):
    simulate("A", overrides=o)
print((time.perf_counter() - t) / {runs})
"""


def bare_run_time(processes: int, runs: int = 5) -> float:
    """Mean time of one ``simulate`` call in ``processes`` bare processes running at once."""
    code = _BARE_LOOP.format(overrides=OVERRIDES, runs=runs)
    procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
             for _ in range(processes)]
    return sum(float(p.communicate()[0]) for p in procs) / processes


def measure(label: str, runs: int, out_root: Path, overrides: dict | None = None,
            master_seed: int = 1, **executor) -> dict:
    """One campaign of ``runs`` landings: its rates, start-up and per-run overhead."""
    result = run_campaign("A", runs, out_dir=out_root / label,
                          overrides=OVERRIDES if overrides is None else overrides,
                          master_seed=master_seed, progress=False, plots=False, **executor)
    t = result.summary["timing"]
    running = runs / (t["wall_time_s"] - t["startup_s"])
    return {
        "label": label, "workers": t["workers"], "wall_s": t["wall_time_s"],
        "rate": runs / t["wall_time_s"], "startup_s": t["startup_s"], "running": running,
        "run_s": t["mean_run_wall_time_s"],
        "overhead_s": t["workers"] / running - t["mean_run_wall_time_s"],
    }


def report(t: dict) -> None:
    print(f"{t['label']:<8} {t['workers']:>2} workers  end-to-end {t['rate']:6.2f} runs/s "
          f"({t['wall_s']:6.2f} s)  running {t['running']:6.2f} runs/s  "
          f"startup {t['startup_s']:5.2f} s  run {1e3 * t['run_s']:6.1f} ms  "
          f"overhead {1e3 * t['overhead_s']:+6.1f} ms/run", flush=True)


def alternating_paths(n: int, chunk: int, root: Path, blocks: int) -> None:
    """The default path against fixed t0 = 95 s in ``blocks`` alternating pairs of campaigns of
    ``n // blocks`` runs each (block ``b``: master seed ``1 + b``, the same runs on both paths),
    so that a drift of the machine's speed over the minutes of the measurement falls on both
    alike. The ratio is that of the summed running rates; 1000 landings are projected from the
    default path's running rate and its mean start-up."""
    size = n // blocks
    sums = {"fixed": [0.0, 0.0], "predicted": [0.0, 0.0]}  # running s, startup s
    for b in range(blocks):
        for path, overrides in (("fixed", OVERRIDES), ("predicted", PREDICTED)):
            t = measure(f"{path}-{b}", size, root, overrides, master_seed=1 + b, workers=2,
                        chunk_size=chunk)
            report(t)
            sums[path][0] += t["wall_s"] - t["startup_s"]
            sums[path][1] += t["startup_s"]
    rate = {path: blocks * size / v[0] for path, v in sums.items()}
    startup = sums["predicted"][1] / blocks
    print(f"alternating, {blocks} x {size} runs per path: running {rate['predicted']:.2f} "
          f"(default) vs {rate['fixed']:.2f} (fixed t0) landings/s, ratio "
          f"{rate['predicted'] / rate['fixed']:.1%} (goal >= 95 %); 1000 default-path landings "
          f"projected {startup + 1000 / rate['predicted']:.1f} s (start-up {startup:.2f} s; "
          "goal <= 60 s)")


def paired_chunk(base, tasks):
    """The campaign's chunk function with the fixed t0 on odd run indices (``--paired``)."""
    from shipland.campaign.executors import run_one

    return [run_one(base, index, overrides if index % 2 == 0
                    else {**overrides, "simulation.t0_s": OVERRIDES["simulation.t0_s"]})
            for index, overrides in tasks]


def paired_paths(n: int, root: Path) -> None:
    """Both paths in one campaign of ``n`` runs on 2 workers, a pair of runs per task."""
    import numpy as np
    import pyarrow.parquet as pq

    t = measure("paired", n - n % 2, root, PREDICTED, workers=2, chunk_size=2,
                chunk_fn=paired_chunk)
    report(t)
    rows = pq.read_table(root / "paired" / "runs").to_pydict()
    order = np.argsort(rows["index"])
    source = np.asarray(rows["t0_source"])[order]
    wall = np.asarray(rows["wall_time_s"], dtype=float)[order]
    if not (np.all(source[0::2] == "predicted") and np.all(source[1::2] == "fixed")):
        raise SystemExit("paired campaign: a run did not take its path (failed runs?)")
    predicted, fixed = wall[0::2], wall[1::2]
    overhead = t["overhead_s"]
    cost_predicted, cost_fixed = predicted.mean() + overhead, fixed.mean() + overhead
    difference = predicted - fixed
    half_width = 1.96 * difference.std(ddof=1) / np.sqrt(difference.size)
    ratio = cost_fixed / cost_predicted
    low = cost_fixed / (cost_predicted + half_width)
    high = cost_fixed / (cost_predicted - half_width)
    print(f"paired, {difference.size} pairs: run {1e3 * predicted.mean():.1f} (default) vs "
          f"{1e3 * fixed.mean():.1f} ms (fixed t0), difference {1e3 * difference.mean():.2f} "
          f"+- {1e3 * half_width:.2f} ms, overhead {1e3 * overhead:+.1f} ms/run: default path "
          f"at {ratio:.1%} of the fixed-t0 rate (95 % interval {low:.1%}-{high:.1%}; "
          f"goal >= 95 %); 1000 default-path landings at this campaign's speed "
          f"{t['startup_s'] + 1000 / t['workers'] * cost_predicted:.1f} s (goal <= 60 s)")


def default_path(n: int, chunk: int, root: Path, fixed: dict | None, thousand: bool,
                 same_t0: bool = False) -> None:
    """The predicted-t0 campaign of ``n`` runs on 2 local workers beside the fixed-t0 one (run
    here unless ``fixed`` is given), and the time of 1000 predicted-t0 landings; with
    ``same_t0`` also a campaign fixed at t0 = 100 s, the window the predictor finds in most runs
    of A, so that the difference is the predictor's own cost and not that of another landing."""
    if fixed is None:
        fixed = measure("local-2", n, root, workers=2, chunk_size=chunk)
        report(fixed)
    predicted = measure("predict-2", n, root, PREDICTED, workers=2, chunk_size=chunk)
    report(predicted)
    print(f"default path (t0 predicted per run) vs fixed t0 = 95 s, {n} runs on 2 workers: "
          f"{predicted['rate']:.2f} vs {fixed['rate']:.2f} landings/s end-to-end, ratio "
          f"{predicted['rate'] / fixed['rate']:.1%} (running {predicted['running']:.2f} vs "
          f"{fixed['running']:.2f}: {predicted['running'] / fixed['running']:.1%}; goal >= 95 %)")
    if same_t0:
        at_100 = measure("t0-100-2", n, root, {**PREDICTED, "simulation.t0_s": 100.0},
                         workers=2, chunk_size=chunk)
        report(at_100)
        print(f"default path vs fixed t0 = 100 s: ratio {predicted['rate'] / at_100['rate']:.1%}"
              f" end-to-end; the predictor costs {1e3 * (predicted['run_s'] - at_100['run_s']):.1f}"
              " ms of a run")
    if n >= 1000:
        print(f"1000 default-path landings: {1000 / predicted['rate']:.1f} s "
              f"(measured over {n}; goal <= 60 s)")
        return
    projected = predicted["startup_s"] + 1000 / predicted["running"]
    print(f"1000 default-path landings: {projected:.1f} s projected from {n} (goal <= 60 s)")
    if thousand:
        full = measure("predict-2-1000", 1000, root, PREDICTED, workers=2, chunk_size=chunk)
        report(full)
        print(f"1000 default-path landings: {full['wall_s']:.1f} s measured (goal <= 60 s)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="?", type=int, default=1000, help="landings (default 1000)")
    parser.add_argument("--chunk-size", type=int, default=2, help="runs per task (default 2)")
    parser.add_argument("--skip-dask", action="store_true", help="local executors only")
    parser.add_argument("--paths-only", action="store_true",
                        help="only the default path against fixed t0, on 2 local workers")
    parser.add_argument("--thousand", action="store_true",
                        help="also run 1000 default-path landings when N < 1000")
    parser.add_argument("--same-t0", action="store_true",
                        help="also a campaign fixed at the t0 the predictor finds (100 s)")
    parser.add_argument("--blocks", type=int, default=0, metavar="K",
                        help="with --paths-only: the two paths in K alternating pairs of N/K runs")
    parser.add_argument("--paired", action="store_true",
                        help="with --paths-only: both paths in one campaign, a pair per task")
    args = parser.parse_args()
    n, chunk = args.runs, args.chunk_size
    print(f"N = {n} landings of 20 s (Scenario A, visibility on, dt 1 ms, t0 95 s unless "
          f"predicted), {chunk} runs per task")
    one, two = bare_run_time(1), bare_run_time(2)
    print(f"hardware: bare simulate {1e3 * one:.1f} ms/run alone, {1e3 * two:.1f} ms/run with 2 "
          f"processes at once: at most {one / two:.0%} 2-worker efficiency on this machine")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        if args.paths_only and args.paired:
            paired_paths(n, root)
            return
        if args.paths_only and args.blocks > 1:
            alternating_paths(n, chunk, root, args.blocks)
            return
        if args.paths_only:
            default_path(n, chunk, root, None, args.thousand, args.same_t0)
            return
        report(measure("serial", min(n, 10), root, workers=0, chunk_size=chunk))
        local1 = measure("local-1", n, root, workers=1, chunk_size=chunk)
        report(local1)
        local2 = measure("local-2", n, root, workers=2, chunk_size=chunk)
        report(local2)
        print(f"scaling 1 -> 2 local workers: efficiency end-to-end "
              f"{local2['rate'] / (2 * local1['rate']):.0%}, "
              f"running {local2['running'] / (2 * local1['running']):.0%}")
        default_path(n, chunk, root, local2, args.thousand, args.same_t0)
        if args.skip_dask:
            return
        from dask.distributed import LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None) as cluster:
            dask = measure("dask-2", n, root, scheduler=cluster.scheduler_address,
                           chunk_size=chunk)
        report(dask)
        print(f"dask vs 2 local processes: overhead per run "
              f"{1e3 * (dask['overhead_s'] - local2['overhead_s']):+.1f} ms of worker time, "
              f"startup {dask['startup_s'] - local2['startup_s']:+.2f} s (cluster already up), "
              f"end-to-end {1e3 * (dask['wall_s'] - local2['wall_s']) / n:+.1f} ms/run")


if __name__ == "__main__":
    main()
