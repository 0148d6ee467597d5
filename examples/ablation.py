"""Ablation of the improved profile: each of its options switched back to the paper's value in
turn, on the same campaign seeds, for Scenarios A (t0 = 95 s) and B (t0 = 130 s).

    python examples/ablation.py [--runs 100] [--workers 2]

Prints the Markdown table of docs/profiles.md (Ablation). Goals of the profile: h >= 0
throughout; touchdown within 5 cm of the deck centre at <= 0.5 m/s, within 15 s; D_hat RMSE
<= 0.3 RMS(D); V_hat RMSE <= 0.03 m/s (the last two are judged on the median run).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from shipland.campaign import run_campaign

ABLATIONS: list[tuple[str, dict]] = [
    ("improved (all options)", {}),
    ("- command filter (paper 25, 1.5 rad/s)", {"controller.attitude.filter_damping": 25.0,
                                               "controller.attitude.filter_frequency_radps": 1.5}),
    ("- scaled, bounded Chebyshev inputs", {"controller.estimator.zeta1_scale_m": 1.0,
                                            "controller.estimator.zeta2_scale_m": 1.0,
                                            "controller.estimator.bounded_inputs": False}),
    ("- update gains (paper chi 100, sigma 0.028)", {"controller.estimator.chi": 100.0,
                                                     "controller.estimator.sigma": 0.028}),
    ("- estimator bandwidth (paper k_gamma 95; chi 30)",
     {"controller.translational.k_gamma": 95.0, "controller.estimator.chi": 30.0}),
    ("- command compensation in (23)",
     {"controller.translational.command_compensation": False}),
    ("- bound Theta_D 2 (paper 1.2)", {"controller.estimator.theta_d": [1.2, 1.2, 1.2]}),
    ("- stiffer position loop (paper k_m 1, k_alpha 1.5)",
     {"controller.translational.k_m": 1.0, "controller.translational.k_alpha": 1.5}),
    ("- feature low-pass", {"camera.feature_filter_time_constant_s": 0.0}),
    ("- observer gains (paper 15, 15)", {"controller.observer.lambda1": 15.0,
                                         "controller.observer.lambda2": 15.0}),
    ("- filter-aware observer (lambda 25, 25)",
     {"controller.observer.models_feature_filter": False, "controller.observer.lambda1": 25.0}),
    ("- observer on measured thrust axis", {"controller.observer.measured_thrust_direction":
                                            False}),
    ("- barrier margin", {"controller.safety.margin_m": 0.0}),
    ("- thrust/tilt limit", {"controller.limits.limit_command": False}),
    ("- descent feed-forward", {"controller.descent.feed_forward": False}),
    ("- gated descent", {"controller.descent.enabled": False}),
    ("- visibility filter", {"controller.safety.enabled": False}),
]


def _row(table) -> dict:
    df = table.to_pandas()
    landed = df["status"] == "landed"
    good = (landed & (df["contact.position_error_m"] <= 0.05)
            & (df["contact.vertical_speed_mps"] <= 0.5) & (df["contact.time_s"] <= 15.0))
    d_ratio = np.nanmax(np.column_stack([
        df[f"d_hat_rmse_after_3s_mps2.{a}"] / df[f"d_rms_after_3s_mps2.{a}"] for a in "xyz"]),
        axis=1)
    v_max = df[[f"v_hat_rmse_after_1s_mps.{a}" for a in "xyz"]].max(axis=1)
    return {
        "h_ok": float((df["min_h_m2"] >= 0).mean()),
        "landed": float(landed.mean()),
        "goals": float(good.mean()),
        "err_cm": float(100 * df.loc[landed, "contact.position_error_m"].mean())
        if landed.any() else float("nan"),
        "d_ratio": float(np.nanmedian(d_ratio)),
        "v_rmse": float(np.nanmedian(v_max)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args()
    print(f"{args.runs} runs per cell, master seed 0, paper noise and random disturbances")
    print("| variant | scenario | h >= 0 | landed | all landing goals | mean contact error (cm) "
          "| median D_hat RMSE / RMS(D) | median V_hat RMSE (m/s) |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for label, change in ABLATIONS:
            for scenario, t0 in (("A", 95.0), ("B", 130.0)):
                out = Path(tmp) / f"{len(list(Path(tmp).iterdir()))}"
                res = run_campaign(scenario, args.runs, out_dir=out, workers=args.workers,
                                   overrides={"simulation.profile": "improved",
                                              "simulation.t0_s": t0, **change},
                                   progress=False, plots=False)
                r = _row(res.table)
                print(f"| {label} | {scenario} | {r['h_ok']:.0%} | {r['landed']:.0%} | "
                      f"{r['goals']:.0%} | {r['err_cm']:.1f} | {r['d_ratio']:.2f} | "
                      f"{r['v_rmse']:.3f} |", flush=True)


if __name__ == "__main__":
    main()
