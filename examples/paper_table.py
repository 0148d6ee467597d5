"""Scenarios A and B at the paper's switching times, with and without noise and the visibility
filter: prints the Markdown table that docs/results.md reports.

    python examples/paper_table.py [--profile paper|improved] [--camera gimbal|strapdown]
    python examples/paper_table.py --touchdown [--profile improved]

``--touchdown`` prints the landing goals instead (filter on, paper noise, seeds 0 and 1, t0 fixed
and, for A, from the predictor).
"""

from __future__ import annotations

import argparse

from shipland import simulate

ROWS = [(s, t0, vis, noise) for s, t0 in (("A", 95.0), ("B", 130.0))
        for vis in (False, True) for noise in ("none", "paper")]


def _fmt(v, scale=1.0, digits=3):
    return "-" if v is None else f"{v * scale:.{digits}f}"


def _estimation_columns(m: dict) -> tuple[str, str]:
    """``D_hat RMSE / RMS(D)`` and ``V_hat RMSE`` (m/s), per axis, as table cells."""
    ratio = " ".join(f"{a / b:.2f}" for a, b in zip(m["d_hat_rmse_after_3s_mps2"],
                                                    m["d_rms_after_3s_mps2"], strict=True))
    return ratio, " ".join(f"{v:.3f}" for v in m["v_hat_rmse_after_1s_mps"])


def touchdown_table(profile: str, camera: str) -> None:
    print("| scenario | t0 | seed | status | touchdown (s) | contact error (cm) | "
          "vertical speed (m/s) | min h (mm^2) | D_hat RMSE / RMS(D), x y z | "
          "V_hat RMSE (m/s), x y z | peak thrust passed on (N) | barrier relaxed (s) |")
    print("|" + "---|" * 12)
    for scenario, t0 in (("A", 95.0), ("A", None), ("B", 130.0)):
        for seed in (0, 1):
            over = {"simulation.seed": seed, "simulation.profile": profile,
                    "camera.model": camera}
            if t0 is not None:
                over["simulation.t0_s"] = t0
            m = simulate(scenario, overrides=over).metrics
            c = m["contact"] or {}
            ratio, vhat = _estimation_columns(m)
            print(f"| {scenario} | {m['t0_s']:g} ({m['t0_source']}) | {seed} | {m['status']} | "
                  f"{_fmt(c.get('time_s'), digits=2)} | "
                  f"{_fmt(c.get('position_error_m'), 100, 1)} | "
                  f"{_fmt(c.get('vertical_speed_mps'), digits=2)} | "
                  f"{_fmt(m['min_h_m2'], 1e6, 1)} | {ratio} | {vhat} | "
                  f"{_fmt(m['peak_thrust_demand_n'], digits=1)} | "
                  f"{_fmt(m['time_barrier_relaxed_s'], digits=3)} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--profile", default="paper", choices=["paper", "improved"])
    ap.add_argument("--camera", default="gimbal", choices=["gimbal", "strapdown"])
    ap.add_argument("--touchdown", action="store_true",
                    help="the landing goals table (filter on, paper noise) instead")
    args = ap.parse_args()
    if args.touchdown:
        touchdown_table(args.profile, args.camera)
        return
    print("| scenario | filter | noise | status | time to 5 cm (s) | error at 10 s (m) | "
          "max error after 10 s (m) | worst radius (mm) | time h < 0 (s) | "
          "D_hat RMSE / RMS(D), x y z | V_hat RMSE (m/s), x y z | peak thrust (N) |")
    print("|" + "---|" * 12)
    for scenario, t0, vis, noise in ROWS:
        m = simulate(scenario, overrides={"simulation.t0_s": t0, "simulation.noise": noise,
                                          "controller.safety.enabled": vis,
                                          "simulation.profile": args.profile,
                                          "camera.model": args.camera}).metrics
        ratio, vhat = _estimation_columns(m)
        print(f"| {scenario} | {'on' if vis else 'off'} | {noise} | {m['status']} | "
              f"{_fmt(m['time_to_5cm_s'], digits=2)} | {_fmt(m['error_at_10s_m'])} | "
              f"{_fmt(m['max_error_after_10s_m'])} | "
              f"{_fmt(m['worst_image_radius_m'], 1e3, 2)} | "
              f"{_fmt(m['time_h_negative_s'], digits=2)} | {ratio} | {vhat} | "
              f"{_fmt(m['peak_thrust_demand_n'], digits=1)} |")


if __name__ == "__main__":
    main()
