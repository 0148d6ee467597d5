"""Spectral sea speed: seconds to generate a 30-minute deck-motion record of the parametric
frigate in a directional JONSWAP sea (1000 components), at 10 Hz and 100 Hz (goal: <= 1 s for
30 minutes); and a 20 s landing in sea state 5 (the deck precomputed on its 100 Hz grid and
interpolated) against one in Scenario A, same profile and t0, in one run (goal: within 10 %).

    python benchmarks/bench_sea.py [--repeat 3] [--components 1000]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
from numba import njit

from shipland.config import load_scenario
from shipland.ship.deck import deck_from_grid_into, deck_grid
from shipland.ship.sea import WaveSystem, deck_motion, sea_components
from shipland.sim.simulate import simulate


@njit
def _interpolate_many(grid, dt, n):
    ship, euler = np.empty(9), np.empty(3)
    total = 0.0
    for k in range(n):
        deck_from_grid_into((k % 19_997) * 1e-3, grid, dt, ship, euler)
        total += ship[0] + euler[0]
    return total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--components", type=int, default=1000)
    args = ap.parse_args()
    system = WaveSystem("jonswap", 3.25, 9.7, 3.3, from_direction_deg=45.0, spreading_s=4.0)
    print(f"machine load (1 min): {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    start = time.perf_counter()
    comp = sea_components([system], args.components, np.random.default_rng(0))
    print(f"components ({args.components}, equal energy, spread): "
          f"{time.perf_counter() - start:.3f} s")
    for rate_hz in (10.0, 100.0):
        t = np.arange(0.0, 1800.0, 1.0 / rate_hz)
        times = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            deck_motion(comp, t, speed_mps=7.7, heading_deg=0.0)
            times.append(time.perf_counter() - start)
        print(f"30-minute record at {rate_hz:5.0f} Hz ({t.size} samples, 6 DOF with velocities "
              f"and accelerations): {statistics.median(times):.3f} s (goal <= 1 s)")
    grid, dt = deck_grid(load_scenario("SS5"), 100.0, 20.0)
    n_calls = 2_000_000
    _interpolate_many(grid, dt, 10)
    start = time.perf_counter()
    _interpolate_many(grid, dt, n_calls)
    per_call = (time.perf_counter() - start) / n_calls
    print(f"ship block in the loop (deck_from_grid_into, one RK4 stage): {per_call * 1e6:.3f} us "
          f"(goal <= 0.2 us, whatever the number of components)")
    over = {"simulation.t0_s": 100.0, "simulation.duration_s": 20.0}
    landing = {}
    for name in ("A", "SS5"):
        simulate(name, overrides=over)  # compile or load, warm
    for name in ("A", "SS5", "A", "SS5", "A", "SS5"):
        start = time.perf_counter()
        simulate(name, overrides=over)
        landing.setdefault(name, []).append(time.perf_counter() - start)
    a, ss5 = min(landing["A"]), min(landing["SS5"])
    print(f"20 s landing, paper profile, t0 = 100 s: Scenario A {a:.3f} s, sea state 5 "
          f"{ss5:.3f} s (grid and {1000} components included): ratio {ss5 / a:.2f} "
          f"(goal <= 1.10)")


if __name__ == "__main__":
    main()
