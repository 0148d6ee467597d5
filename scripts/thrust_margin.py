"""The rotor's thrust margin along the hover over the deck, by wind over the deck and airframe.

The recovery manager holds station at its hover height and never descends (``recovery.rule =
"hold"``) for ``--hover`` seconds after arrival; the thrust margin ``1 - T_demand / T_max`` is
taken along the hover (the station and wait phases, after the approach). For each wind and
airframe: the steady margin of the mean air at the hover point (the mean wind over the deck and
the hangar's airwake, no turbulence: ``1 - m |g e3 + d_t| / T_max``), the median and the 5th
percentile of the margin along the hover, the share of the hover within 10 % of the limit and
at it, and the runs whose gear met the deck while hovering. The strongest wind the airframe
holds with a 10 % margin is the largest whose 5th percentile is at least 0.10 (95 % of the
hover with a tenth of the thrust in reserve).

    python scripts/thrust_margin.py [--scenario SS5] [--runs 4] [--hover 60] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from shipland.config import load_scenario
from shipland.sim.simulate import simulate

WINDS_KN = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0)
AIRFRAMES = ("paper", "rmax_lift")
HOVER_PHASES = (2.0, 3.0)  # station, wait
RESERVE = 0.10


def steady_margin(cfg) -> float:
    """``1 - m |g e3 + d_t| / T_max`` of the mean air at the hover point over the deck's centre
    (no turbulence, no gusts)."""
    from shipland.wind.aero import aero_disturbance_into
    from shipland.wind.field import wind_at_into, wind_params

    calm = load_scenario(cfg, {"disturbance.wind.turbulence.model": "none"})
    w = wind_params(calm, 1.0)
    height = cfg.recovery.hover_height_m + cfg.camera.desired_depth_m
    position = np.array([0.0, 0.0, -height])
    deck = np.zeros(3)
    wind, gust, rate = np.zeros(3), np.zeros(3), np.zeros(3)
    wind_at_into(0.5, position, deck, w, wind, gust, rate)
    velocity = np.array([cfg.ship.spectral.speed_kn * 1852.0 / 3600.0, 0.0, 0.0])
    d_t, d_tau = np.zeros(3), np.zeros(3)
    aero_disturbance_into(wind, rate, velocity, np.eye(3), cfg.helicopter.mass_kg,
                          w.drag_per_mass_1ps, w.hub_height_m, w.yaw_stiffness_nm_per_mps,
                          w.rate_moment_nm_per_radps, d_t, d_tau)
    g = cfg.helicopter.gravity_mps2
    need = cfg.helicopter.mass_kg * math.sqrt(d_t[0] ** 2 + d_t[1] ** 2 + (g + d_t[2]) ** 2)
    return 1.0 - need / cfg.helicopter.thrust_max_n


def hover(scenario: str, airframe: str, wind_kn: float, runs: int, hover_s: float) -> dict:
    """The margins of ``runs`` hovers (seeds 0 .. runs - 1) in ``scenario`` with this wind."""
    overrides = {"simulation.profile": "improved", "recovery.enabled": True,
                 "recovery.rule": "hold", "recovery.max_wait_s": hover_s,
                 "recovery.final_s": 1.0, "helicopter.airframe": airframe,
                 "disturbance.wind.over_deck_kn": wind_kn}
    margins, contacts = [], 0
    cfg = load_scenario(scenario, overrides)
    for seed in range(runs):
        result = simulate(scenario, overrides={**overrides, "simulation.seed": seed})
        phase = result.signals["recovery_phase"]
        on = np.isin(phase, HOVER_PHASES)
        margins.append(1.0 - result.signals["thrust_demand"][on] / cfg.helicopter.thrust_max_n)
        contacts += result.metrics["contact"] is not None
    m = np.concatenate(margins) if margins else np.empty(0)
    return {"airframe": airframe, "wind_kn": wind_kn, "thrust_max_n": cfg.helicopter.thrust_max_n,
            "steady_margin": steady_margin(cfg),
            "margin_p50": float(np.percentile(m, 50)) if m.size else None,
            "margin_p5": float(np.percentile(m, 5)) if m.size else None,
            "within_10_percent": float(np.mean(m < RESERVE)) if m.size else None,
            "at_limit": float(np.mean(m <= 1e-3)) if m.size else None,
            "hover_samples": int(m.size), "runs": runs, "runs_with_contact": contacts}


def strongest_wind(rows: list[dict], airframe: str) -> float | None:
    """The largest wind whose hover keeps a 10 % margin 95 % of the time (and every weaker
    wind too)."""
    best = None
    for row in sorted((r for r in rows if r["airframe"] == airframe), key=lambda r: r["wind_kn"]):
        if row["margin_p5"] is None or row["margin_p5"] < RESERVE or row["runs_with_contact"]:
            break
        best = row["wind_kn"]
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="SS5")
    parser.add_argument("--runs", type=int, default=4)
    parser.add_argument("--hover", type=float, default=60.0, help="hover after arrival (s)")
    parser.add_argument("--winds", default=",".join(f"{w:g}" for w in WINDS_KN))
    parser.add_argument("--airframes", default=",".join(AIRFRAMES))
    parser.add_argument("--out", default=None, help="JSON file of the rows")
    args = parser.parse_args(argv)
    rows = []
    print(f"{args.scenario}: hover {args.hover:g} s, {args.runs} runs per row; thrust margin "
          "1 - T_demand / T_max along the hover")
    print("airframe    wind  T_max   steady   p50     p5    <10 %   at limit  contacts")
    for airframe in args.airframes.split(","):
        for wind in (float(w) for w in args.winds.split(",")):
            row = hover(args.scenario, airframe, wind, args.runs, args.hover)
            rows.append(row)
            print(f"{airframe:10s} {wind:4.0f} kn {row['thrust_max_n']:5.1f} N "
                  f"{row['steady_margin']:6.3f} {row['margin_p50']:6.3f} {row['margin_p5']:6.3f}"
                  f" {100 * row['within_10_percent']:6.1f} % {100 * row['at_limit']:6.1f} %"
                  f"  {row['runs_with_contact']}/{row['runs']}", flush=True)
    strongest = {a: strongest_wind(rows, a) for a in args.airframes.split(",")}
    for airframe, wind in strongest.items():
        print(f"strongest wind with a 10 % margin, {airframe}: "
              f"{'none of these' if wind is None else f'{wind:g} kn'}")
    if args.out:
        with open(args.out, "w") as stream:
            json.dump({"scenario": args.scenario, "hover_s": args.hover, "rows": rows,
                       "strongest_wind_kn": strongest}, stream, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
