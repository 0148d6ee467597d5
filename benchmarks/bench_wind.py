"""Wind model speed: what the wind adds to one RK4 step of the closed loop (goal: <= 0.5 us).

Measured in one run: (1) the wind block alone (turbulence interpolated on its grid, airwake,
gusts, aerodynamic force and moment), four evaluations per RK4 step, at positions along a
descent; (2) 10 s of Scenario A, improved profile, t0 = 95 s, as wall time per step: with no
disturbance at all, once as sinusoids of zero amplitude and once through the wind block with no
air (the same trajectory bit for bit, so the difference is the wind code's cost in the loop);
and (3) the sinusoids of Section V against the wind (20 kn over the deck, turbulence, airwake,
one gust), whose trajectories differ (the controller's filter works more in wind).

    python benchmarks/bench_wind.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from numba import njit

from shipland.config import load_scenario
from shipland.sim.simulate import simulate
from shipland.wind.aero import aero_disturbance_into
from shipland.wind.field import wind_at_into, wind_params


@njit
def _wind_steps(w, n_steps, mass_kg):
    wind, gust, rate = np.empty(3), np.empty(3), np.empty(3)
    d_t, d_tau = np.empty(3), np.empty(3)
    position, deck, velocity = np.zeros(3), np.zeros(3), np.zeros(3)
    r = np.eye(3)
    total = 0.0
    for k in range(n_steps):
        tau = (k % 15_000) * 1e-3
        position[0] = -3.0 + 2e-4 * (k % 15_000)
        position[2] = -4.0 + 2.6e-4 * (k % 15_000)
        for stage in range(4):  # the four RK4 stages of one step
            t = tau + (0.0, 5e-4, 5e-4, 1e-3)[stage]
            wind_at_into(t, position, deck, w, wind, gust, rate)
            aero_disturbance_into(wind, rate, velocity, r, mass_kg, w.drag_per_mass_1ps,
                                  w.hub_height_m, w.yaw_stiffness_nm_per_mps,
                                  w.rate_moment_nm_per_radps, d_t, d_tau)
            total += d_t[2] + d_tau[1]
    return total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"machine load (1 min): {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    gust = {"start_s": 4.0, "duration_s": 2.0, "amplitude_mps": 3.0, "direction": [0, 1, 0]}
    over = {"disturbance.model": "wind", "disturbance.wind.gusts": [gust]}
    cfg = load_scenario("A", over)
    w = wind_params(cfg, 20.0)
    n_steps = 1_000_000
    _wind_steps(w, 10, cfg.helicopter.mass_kg)
    best = min(_timed(lambda: _wind_steps(w, n_steps, cfg.helicopter.mass_kg))
               for _ in range(args.repeat))
    print(f"wind block, one RK4 step (4 evaluations): {best / n_steps * 1e6:.3f} us "
          f"(goal <= 0.5 us)")
    base = {"simulation.t0_s": 95.0, "simulation.profile": "improved",
            "simulation.duration_s": 10.0}
    zero = {f"disturbance.{name}": [0.0, 0.0, 0.0] for name in (
        "force_sin_amplitude_mps2", "force_cos_amplitude_mps2", "torque_bias_nm",
        "torque_sin_amplitude_nm", "torque_cos_amplitude_nm")}
    no_air = {"disturbance.model": "wind", "disturbance.wind.turbulence.model": "none",
              "disturbance.wind.airwake.enabled": False,
              "disturbance.wind.aero.drag_per_mass_1ps": [0.0, 0.0, 0.0],
              "disturbance.wind.aero.hub_height_m": 0.0,
              "disturbance.wind.aero.yaw_stiffness_nm_per_mps": 0.0,
              "disturbance.wind.aero.rate_moment_nm_per_radps": [0.0, 0.0, 0.0]}
    runs = {"calm": {**base, **zero}, "no air": {**base, **zero, **no_air},
            "sinusoids": base, "wind": {**base, **over}}
    for o in runs.values():
        simulate("A", overrides=o, stop_at_contact=False)  # compile or load, warm
    per_step: dict[str, list[float]] = {name: [] for name in runs}
    qp_s: dict[str, float] = {}
    for _ in range(args.repeat):
        for name, o in runs.items():
            start = time.perf_counter()
            result = simulate("A", overrides=o, stop_at_contact=False)
            per_step[name].append((time.perf_counter() - start) / result.time.size)
            qp_s[name] = result.metrics["time_qp_active_s"]
    best = {name: min(v) * 1e6 for name, v in per_step.items()}
    print(f"10 s of Scenario A, improved, per step (best of {args.repeat}): no disturbance "
          f"{best['calm']:.2f} us as sinusoids, {best['no air']:.2f} us through the wind block: "
          f"{best['no air'] - best['calm']:+.2f} us (goal <= 0.5 us)")
    print(f"Section V sinusoids {best['sinusoids']:.2f} us (filter active "
          f"{qp_s['sinusoids']:.1f} s), wind {best['wind']:.2f} us (filter active "
          f"{qp_s['wind']:.1f} s): {best['wind'] / best['sinusoids']:.2f}x, the controller's "
          f"work on another trajectory")


def _timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


if __name__ == "__main__":
    main()
