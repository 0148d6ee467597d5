"""``shipland predict``: the ship-motion predictor alone, with the paper's Figs. 4 and 5."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from shipland.cli.common import add_figure_options, figure_options, subcommand, write_provenance

#: Width of the noise of the measured deck heave in ``--evaluate`` (m; the distribution is the
#: scenario's ``simulation.noise``), as a ship's motion sensor gives it.
HEAVE_NOISE_M = 0.01


def save_prediction_figures(cfg, window, out: Path, options=None) -> list[Path]:
    """Write Fig. 4 (forecast vs actual roll and pitch) and Fig. 5 (window means against the
    thresholds, the switching time marked) for a predictor result, in the formats, dpi and
    style of ``options`` (a :class:`shipland.analysis.plots.FigureOptions`)."""
    from shipland.analysis.plots import save_figure
    from shipland.analysis.prediction_plots import plot_prediction, plot_window
    from shipland.prediction.schedule import measured_ship_attitude

    pc = cfg.prediction
    last = window.predictions[-1].t_pred_s if window.predictions else pc.first_prediction_s
    time_s, roll, pitch, _, _ = measured_ship_attitude(cfg, last + pc.horizon_s)
    paths = []
    for name, fig in (
        ("fig04_prediction", plot_prediction(window, time_s, roll, pitch)),
        ("fig05_window", plot_window(window, math.radians(pc.roll_threshold_deg),
                                     math.radians(pc.pitch_threshold_deg))),
    ):
        paths += save_figure(fig, out, name, options)
    return paths


@subcommand
def _register_predict(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("predict", help="predict the ship's roll and pitch and pick the landing "
                                       "window (Figs. 4, 5)")
    p.add_argument("scenario", help="A, B, SS3-SS6 (sea states) or a scenario TOML file")
    p.add_argument("--noise", choices=["paper", "centered", "none"], default=None,
                   help="noise on the measured roll and pitch (default: the scenario's, paper)")
    p.add_argument("--seed", type=int, default=None, metavar="N",
                   help="seed of the measurement noise on roll and pitch (default: the "
                        "scenario's, 0)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any config field by dotted name (repeatable)")
    p.add_argument("--all-cycles", action="store_true",
                   help="keep predicting after the first window that passes, up to the limit")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default results/predict-SCENARIO)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    add_figure_options(p)
    p.add_argument("--evaluate", action="store_true",
                   help="judge the predictor on a long record instead: forecast error against "
                        "the horizon, the paper's AR beside a decimated long-memory AR, and the "
                        "window decisions against what the ship did")
    p.add_argument("--duration", type=float, default=1800.0, metavar="SECONDS",
                   help="record length for --evaluate (default 1800 s)")
    p.set_defaults(func=_cmd_predict)


def _cmd_evaluate(args: argparse.Namespace, cfg, out: Path) -> int:
    import numpy as np

    from shipland.config import ConfigError
    from shipland.jsonio import dumps
    from shipland.numerics.noise import uniform_noise
    from shipland.prediction.evaluate import evaluate_predictors
    from shipland.prediction.schedule import ship_measurement_noise
    from shipland.ship.deck import scenario_motion, scenario_roll_pitch
    from shipland.streams import run_stream

    if not (math.isfinite(args.duration) and 400.0 <= args.duration <= 86400.0):
        raise ConfigError(f"--duration: must be in [400, 86400] s for --evaluate (got "
                          f"{args.duration:g})")
    pc = cfg.prediction
    time_s = np.arange(0.0, args.duration, pc.sample_period_s)
    truth: dict[str, np.ndarray] = {}
    if cfg.ship.model in ("spectral", "recorded"):
        motion = scenario_motion(cfg, time_s)
        truth = {"roll": motion.euler_rad[:, 0], "pitch": motion.euler_rad[:, 1],
                 "heave": motion.position_m[:, 2] - np.mean(motion.position_m[:, 2])}
    else:
        truth["roll"], truth["pitch"] = scenario_roll_pitch(cfg, time_s)
    noise, _ = ship_measurement_noise(cfg, time_s.size)
    measured = dict(truth)
    measured["roll"] = truth["roll"] + noise[0]
    measured["pitch"] = truth["pitch"] + noise[1]
    if "heave" in truth:  # a motion sensor's heave, with its noise
        measured["heave"] = truth["heave"] + uniform_noise(
            run_stream(cfg.simulation.seed, "feature"), cfg.simulation.noise,
            HEAVE_NOISE_M, time_s.size)
    thresholds = {"roll": math.radians(pc.roll_threshold_deg),
                  "pitch": math.radians(pc.pitch_threshold_deg)}
    report = evaluate_predictors(time_s, measured, thresholds=thresholds, truth=truth)
    report["scenario"] = cfg.name
    report["provenance"] = write_provenance(out, args, cfg)
    (out / "evaluation.json").write_text(dumps(report, indent=2) + "\n")
    lead = np.array(report["lead_time_s"])
    picks = [int(np.argmin(np.abs(lead - s))) for s in (1.0, 5.0, 10.0, 15.0)]
    print(f"{cfg.name}: {report['n_origins']} forecast origins over {args.duration:g} s; RMS "
          "error / std of the signal at lead 1, 5, 10, 15 s")
    for name, entry in report["signals"].items():
        for label in ("paper", "decimated"):
            values = "  ".join(f"{entry[label]['normalised'][i]:5.2f}" for i in picks)
            print(f"  {name:6s} {label:9s} {values}")
    for label, w in report.get("windows", {}).items():
        print(f"  windows {label:9s} opened {w['opened']:3d} of {w['origins']}, quiet "
              f"{w['quiet']:3d}, false {w['false_windows']:3d}, missed {w['missed']:3d}")
    if not args.no_plots:
        from shipland.analysis.plots import save_figure
        from shipland.analysis.prediction_plots import plot_evaluation

        save_figure(plot_evaluation(report), out, "prediction_evaluation", figure_options(args))
    print(f"written to {out}")
    return 0


def _cmd_predict(args: argparse.Namespace) -> int:
    from shipland.cli.common import output_dir
    from shipland.config import load_scenario, parse_override
    from shipland.jsonio import dumps
    from shipland.prediction.schedule import predict_landing_window

    overrides = dict(parse_override(text) for text in args.overrides)
    if args.noise is not None:
        overrides["simulation.noise"] = args.noise
    if args.seed is not None:
        overrides["simulation.seed"] = args.seed
    cfg = load_scenario(args.scenario, overrides)
    out = output_dir(args, "predict")
    if args.evaluate:
        return _cmd_evaluate(args, cfg, out)
    window = predict_landing_window(cfg, stop_at_first=not args.all_cycles)
    document = {**window.to_dict(include_forecasts=True),
                "provenance": write_provenance(out, args, cfg)}
    (out / "prediction.json").write_text(dumps(document, indent=2) + "\n")
    for cycle in window.predictions:
        verdict = "pass" if cycle.passed else "    "
        print(f"t_p = {cycle.t_pred_s:6.1f} s  orders roll {cycle.roll_order:3d} pitch "
              f"{cycle.pitch_order:3d}  mean |roll| {math.degrees(cycle.mean_abs_roll_rad):5.2f}"
              f" deg  mean |pitch| {math.degrees(cycle.mean_abs_pitch_rad):5.2f} deg  {verdict}")
    if window.attitude is not None:
        a = window.attitude
        print(f"deck attitude from the image: {a['frames']} frames, {a['missing']} without a "
              f"detection (held), error RMS {a['error_rms_deg']:.2f} deg, seen "
              f"{a['view_angle_deg']:.0f} deg from the deck's normal")
    if window.t0_s is None:
        print(f"no landing window before t = {cfg.prediction.search_limit_s:g} s")
    else:
        print(f"landing window: t0 = {window.t0_s:g} s")
    if not args.no_plots:
        save_prediction_figures(cfg, window, out, figure_options(args))
    print(f"written to {out}")
    return 0
