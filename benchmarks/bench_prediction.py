"""Benchmark of the ship-motion predictor (16)-(21): one prediction cycle and whole schedules.

Run ``python benchmarks/bench_prediction.py`` (``--repeat`` to change the repeat count). It times

1. one prediction cycle of one signal: N = 800 noisy samples, order scan up to N/3, refit,
   100-step forecast, for shipland and for statsmodels doing the same
   (``ar_select_order(..., ic="aic", trend="n")``, ``.model.fit()``, ``.forecast(100)``);
2. the whole landing-window schedule of scenarios A and B (every cycle from 80 s, roll and
   pitch, up to the switching time or the 150 s search limit; B also to 300 s), with and
   without noise.

Times are ``time.perf_counter`` medians and minima over the repeats. The machine's BLAS
threading matters (``OPENBLAS_NUM_THREADS=1`` is often faster for these small factorizations).
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np

from shipland.prediction import find_landing_window, fit_ar

TS = 0.1
DEG = np.pi / 180.0
_MOTIONS = {
    "A": ((2.1e-2, 4.3e-2, 2.9e-2, 2.2e-2), (0.46, 0.54, 0.62, 0.7),
          (0.5e-3, 9.64e-3, 7.25e-3, 8.45e-3), (0.46, 0.54, 0.7, 0.82)),
    "B": ((0.102, 0.106, 0.058, 0.024), (0.4, 0.52, 0.6, 0.45),
          (0.18e-2, 3.37e-2, 2.19e-2, 2.96e-2), (0.44, 0.58, 0.7, 0.82)),
}
THRESHOLD_DEG = {"A": 1.0, "B": 1.2}


def ship_signals(
    scenario: str, n_samples: int, noise: str, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scenario roll and pitch (rad) at j * Ts, with U(0, 0.01) rad noise if ``noise='paper'``."""
    t = TS * np.arange(n_samples)
    roll_amp, roll_w, pitch_amp, pitch_w = (np.asarray(v) for v in _MOTIONS[scenario])
    roll = np.sin(t[:, None] * roll_w) @ roll_amp
    pitch = np.sin(t[:, None] * pitch_w) @ pitch_amp
    if noise == "paper":
        rng = np.random.default_rng(seed)
        roll = roll + rng.uniform(0.0, 0.01, n_samples)
        pitch = pitch + rng.uniform(0.0, 0.01, n_samples)
    return t, roll, pitch


def timed(func: Callable[[], object], repeat: int) -> tuple[float, float]:
    """(median, min) wall time of ``func()`` in milliseconds."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times)), 1e3 * float(np.min(times))


def shipland_cycle(y: np.ndarray) -> np.ndarray:
    model = fit_ar(y)
    return model.forecast(y, 100)


def statsmodels_cycle(y: np.ndarray) -> np.ndarray:
    from statsmodels.tsa.ar_model import ar_select_order

    selection = ar_select_order(y, maxlag=y.size // 3, ic="aic", trend="n")
    return np.asarray(selection.model.fit().forecast(100))


def bench_cycle(repeat: int, sm_repeat: int) -> None:
    _t, roll, _pitch = ship_signals("A", 800, "paper", seed=1)
    shipland_cycle(roll)  # compile / load the numba kernels
    ours = timed(lambda: shipland_cycle(roll), repeat)
    model = fit_ar(roll)
    print(f"one cycle, N = 800, kmax = 266 (order {model.order}, scan {model.scan_method}):")
    print(f"  shipland     median {ours[0]:9.3f} ms   min {ours[1]:9.3f} ms   ({repeat} runs)")
    try:
        reference = statsmodels_cycle(roll)
    except ImportError:
        print("  statsmodels  not installed")
        return
    theirs = timed(lambda: statsmodels_cycle(roll), sm_repeat)
    err = np.max(np.abs(reference - shipland_cycle(roll))) / np.max(np.abs(reference))
    print(
        f"  statsmodels  median {theirs[0]:9.3f} ms   min {theirs[1]:9.3f} ms   ({sm_repeat} runs)"
    )
    print(f"  speed-up     median {theirs[0] / ours[0]:9.0f} x   min {theirs[1] / ours[1]:9.0f} x")
    print(f"  forecast max relative difference {err:.1e}")


def bench_schedules(repeat: int) -> None:
    print("whole schedule (t_p = 80, 85, ... s until t0 or the limit; roll and pitch each cycle):")
    for scenario, limit in (("A", 150.0), ("B", 150.0), ("B", 300.0)):
        for noise in ("paper", "none"):
            t, roll, pitch = ship_signals(scenario, 3101, noise, seed=2)
            threshold = THRESHOLD_DEG[scenario] * DEG

            def run(t=t, roll=roll, pitch=pitch, threshold=threshold, limit=limit):
                return find_landing_window(
                    t, roll, pitch, roll_threshold_rad=threshold, pitch_threshold_rad=threshold,
                    search_limit_s=limit,
                )

            result = run()
            med, low = timed(run, repeat)
            t0 = "none" if result.t0_s is None else f"{result.t0_s:g} s"
            print(
                f"  scenario {scenario}, limit {limit:3.0f} s, noise {noise:5s}: t0 = {t0:7s} "
                f"{len(result.predictions):2d} cycles   median {med:8.1f} ms   min {low:8.1f} ms"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30, help="runs of the shipland cycle")
    parser.add_argument("--sm-repeat", type=int, default=3, help="runs of statsmodels")
    parser.add_argument("--schedule-repeat", type=int, default=3, help="runs of each schedule")
    args = parser.parse_args()
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "default")
    print(f"CPU cores: {os.cpu_count()}, OPENBLAS_NUM_THREADS: {threads}")
    bench_cycle(args.repeat, args.sm_repeat)
    bench_schedules(args.schedule_repeat)


if __name__ == "__main__":
    main()
