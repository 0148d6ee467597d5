"""Spectral sea speed: seconds to generate a 30-minute deck-motion record of the parametric
frigate in a directional JONSWAP sea (1000 components), at 10 Hz and 100 Hz, in one run
(goal: <= 1 s for 30 minutes).

    python benchmarks/bench_sea.py [--repeat 3] [--components 1000]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from shipland.ship.sea import WaveSystem, deck_motion, sea_components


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


if __name__ == "__main__":
    main()
