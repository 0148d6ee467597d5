"""What a camera at 30 frames per second with 30 and 50 ms of latency does to the paper's design
and to ours: the table of docs/results.md (gimbal camera, paper noise, t0 fixed at 95 s / 130 s,
seed 0). The improved profile compensates the latency (``camera.latency_compensation``); its
rows without the compensation show what that does.

    python examples/camera_rate.py [--rate 30] [--latency 0.03 0.05] [--seeds 0]
"""

from __future__ import annotations

import argparse

from shipland.sim.simulate import simulate


def _fmt(value, digits=2):
    return "-" if value is None else f"{value:.{digits}f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate", type=float, default=30.0, help="frames per second")
    parser.add_argument("--latency", type=float, nargs="+", default=[0.03, 0.05],
                        help="latencies (s)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0], help="noise seeds")
    args = parser.parse_args()
    print("| scenario | profile | camera | seed | status | time to 5 cm (s) | touchdown (s) | "
          "contact error (cm) | min h (mm^2) | time h < 0 (s) | D_hat RMSE / RMS(D), x y z | "
          "V_hat RMSE (m/s), x y z |")
    print("|" + "---|" * 12)
    for scenario, t0 in (("A", 95.0), ("B", 130.0)):
        for profile in ("paper", "improved"):
            cameras: list[tuple[str, dict]] = [("every step", {})]
            for latency in args.latency:
                label = f"{args.rate:g} Hz, {1e3 * latency:g} ms"
                sampled = {"camera.frame_rate_hz": args.rate, "camera.latency_s": latency}
                cameras.append((label, sampled))
                if profile == "improved" and latency > 0.0:
                    cameras.append((label + ", uncompensated",
                                    {**sampled, "camera.latency_compensation": False}))
            for label, camera in cameras:
                for seed in args.seeds:
                    over = {"simulation.t0_s": t0, "simulation.profile": profile,
                            "simulation.seed": seed, **camera}
                    m = simulate(scenario, overrides=over).metrics
                    contact = m["contact"] or {}
                    ratios = [e / d for e, d in zip(m["d_hat_rmse_after_3s_mps2"],
                                                    m["d_rms_after_3s_mps2"], strict=True)]
                    error = contact.get("position_error_m")
                    print(f"| {scenario} | {profile} | {label} | "
                          f"{seed} | {m['status']} | {_fmt(m['time_to_5cm_s'])} | "
                          f"{_fmt(contact.get('time_s'))} | "
                          f"{_fmt(None if error is None else 100 * error, 1)} | "
                          f"{_fmt(1e6 * m['min_h_m2'], 1)} | {_fmt(m['time_h_negative_s'])} | "
                          f"{' '.join(_fmt(r) for r in ratios)} | "
                          f"{' '.join(_fmt(v, 3) for v in m['v_hat_rmse_after_1s_mps'])} |",
                          flush=True)

if __name__ == "__main__":
    main()
