"""``shipland run | compare | validate | schema``: one landing, profiles side by side, and the
scenario file's checks."""

from __future__ import annotations

import argparse
import sys
from functools import partial
from pathlib import Path
from typing import Any

from shipland.cli.common import (
    EXIT_BAD_INPUT,
    add_figure_options,
    add_format_option,
    add_run_options,
    error_line,
    figure_options,
    non_negative_int,
    output_dir,
    overrides_from_args,
    plural,
    subcommand,
)


def goal_lines(metrics: dict[str, Any], thrust_max_n: float) -> list[str]:
    """The run's goals in words, one line each: held first, then not held
    (:func:`shipland.sim.metrics.goal_verdicts`)."""
    from shipland.sim.metrics import goal_verdicts

    goals = goal_verdicts(metrics, thrust_max_n)
    held = sum(g.held is True for g in goals)
    lines = [f"goals             {held} of {len(goals)} held"]
    for wanted, word in ((True, "held"), (False, "not held"), (None, "not judged")):
        lines += [f"  {word:<16}{g.name} ({g.detail})" for g in goals if g.held is wanted]
    return lines


def print_metrics_summary(metrics: dict[str, Any], thrust_max_n: float | None = None) -> None:
    """Print a run's outcome: its status, the metrics of the paper's claims and, with
    ``thrust_max_n``, which goals held and which did not (:func:`goal_lines`)."""
    def fmt(v, unit="", scale=1.0, digits=3):
        return "n/a" if v is None else f"{v * scale:.{digits}f}{unit}"

    contact = metrics.get("contact")
    lines = [
        f"status            {metrics['status']}: {metrics.get('message', '')}",
        f"t0                {fmt(metrics.get('t0_s'), ' s', digits=1)} "
        f"({metrics.get('t0_source')})",
        f"time to 5 cm      {fmt(metrics.get('time_to_5cm_s'), ' s')}",
        f"error at 10 s     {fmt(metrics.get('error_at_10s_m'), ' m')}",
        f"max error > 10 s  {fmt(metrics.get('max_error_after_10s_m'), ' m')}",
        f"min h             {fmt(metrics.get('min_h_m2'), ' m^2', digits=8)}",
        f"worst image radius {fmt(metrics.get('worst_image_radius_m'), ' mm', 1e3, 2)}"
        f" (h < 0 for {fmt(metrics.get('time_h_negative_s'), ' s')})",
        f"peak thrust       {fmt(metrics.get('peak_thrust_demand_n'), ' N', digits=1)}, "
        f"peak torque {fmt(metrics.get('peak_torque_demand_nm'), ' N m', digits=2)}",
        f"filter            acted {fmt(metrics.get('time_qp_active_s'), ' s')}, limits "
        f"{fmt(metrics.get('time_command_limited_s'), ' s')}, barrier relaxed "
        f"{fmt(metrics.get('time_barrier_relaxed_s'), ' s')} (largest slack "
        f"{fmt(metrics.get('max_barrier_slack_mps2'), ' m/s^2')})",
    ]
    if contact:
        lines.append(
            f"contact           tau = {contact['time_s']:.3f} s, "
            f"{100 * contact['position_error_m']:.1f} cm off centre, "
            f"{contact['vertical_speed_mps']:.3f} m/s vertical"
        )
    seen = metrics.get("perception")
    if seen:
        lines.append(
            f"camera            {seen['frames']} frames, detected "
            f"{fmt(seen['detected_fraction'], ' %', 100.0, 1)}, corner error "
            f"{fmt(seen['corner_error_rms_px'], ' px')} RMS, "
            f"{plural(seen['loss_episodes'], 'loss')}, {plural(seen['wave_offs'], 'wave-off')}"
        )
    if thrust_max_n is not None:
        lines += goal_lines(metrics, thrust_max_n)
    print("\n".join(lines))


@subcommand
def _register_run(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="simulate one landing and write metrics, signals and figures")
    add_run_options(p)
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default results/run-SCENARIO)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    add_figure_options(p)
    add_format_option(p)
    p.set_defaults(func=_cmd_run)


def save_run_figures(result, out: Path, options=None) -> list[Path]:
    """Write every figure of a run into its folder (the predictor's too, when it chose t0),
    in the formats, dpi and style of ``options``; returns their paths."""
    from shipland.analysis.plots import draw_jobs, figure_jobs

    jobs = figure_jobs(result, out, options) if result.signals["time"].size else []
    if result.prediction is not None:
        from shipland.cli.predict import save_prediction_figures

        jobs.append(partial(save_prediction_figures, result.config, result.prediction, out,
                            options))
    return draw_jobs(jobs)


def figures_line(paths: list[Path]) -> str:
    """``figures  11 files (PNG)``: how many figure files were written, in which formats."""
    kinds = ", ".join(dict.fromkeys(p.suffix.lstrip(".").upper() for p in paths)) or "none"
    return f"figures           {plural(len(paths), 'file')} ({kinds})"


def _cmd_run(args: argparse.Namespace) -> int:
    from shipland.config import load_scenario
    from shipland.metadata import require
    from shipland.sim.simulate import simulate

    overrides = overrides_from_args(args)
    cfg = load_scenario(args.scenario, overrides)  # bad input is named before the folder
    if args.format == "netcdf":
        require("xarray", "analysis", "--format netcdf")
    out = output_dir(args, "run")
    warming = None
    if not args.no_plots:  # matplotlib's first figure, drawn while the loop runs (or compiles)
        import threading

        from shipland.analysis.plots import warm_up

        warming = threading.Thread(target=warm_up, name="shipland-warm-figures", daemon=True)
        warming.start()
    keep_frames = cfg.camera.perception == "rendered" and not args.no_plots
    try:
        result = simulate(cfg, keep_frames=keep_frames)
    finally:  # joined on an error too: a daemon thread left in matplotlib's C++ code while the
        # interpreter exits aborts the process (SIGABRT, "terminate called without an active
        # exception") instead of its exit code 2
        if warming is not None:
            warming.join()
    result.save(out, timeseries_format=args.format)
    print_metrics_summary(result.metrics, cfg.helicopter.thrust_max_n)
    if not args.no_plots:
        paths = save_run_figures(result, out, figure_options(args))
        print(figures_line(paths))
        if result.frames:  # a rendered camera: frames through the descent
            from shipland.cli.render import write_contact_sheet, write_video

            write_contact_sheet(result.frames, out / "contact_sheet.png")
            video = result.video_frames or []
            if video:
                write_video(video, out / "camera.mp4", cfg.camera.frame_rate_hz)
            print(f"camera frames     {len(result.frames)} in contact_sheet.png, "
                  f"{len(video)} in camera.mp4")
    if not args.no_report:
        from shipland.cli.report import report_after

        report_after(out)
    print(f"written to        {out}")
    return 0


@subcommand
def _register_compare(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compare", help="profiles side by side: a table of every metric and "
                                       "overlaid figures")
    add_run_options(p)
    p.add_argument("--profiles", default="paper,improved", metavar="NAMES",
                   help="comma-separated profiles (default paper,improved)")
    p.add_argument("--runs", type=non_negative_int, default=0, metavar="N",
                   help="also run an N-landing campaign per profile (same seeds) and compare "
                        "their summaries and landing points (default 0: none)")
    p.add_argument("--workers", type=non_negative_int, default=None, metavar="K",
                   help="local worker processes of those campaigns (default: all cores; 0: in "
                        "this process)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default results/compare-SCENARIO)")
    add_figure_options(p)
    for action in p._actions:  # --profile is the run's; here --profiles says which
        if action.dest == "profile":
            action.help = argparse.SUPPRESS
    p.set_defaults(func=_cmd_compare)


def _cmd_compare(args: argparse.Namespace) -> int:
    import numpy as np

    from shipland.campaign import compare
    from shipland.config import ConfigError, load_scenario
    from shipland.sim.simulate import simulate

    if args.profile is not None:
        raise ConfigError(f"--profile {args.profile}: compare runs every profile of --profiles "
                          f"(default paper,improved); give --profiles {args.profile} instead")
    profiles = [name.strip() for name in args.profiles.split(",") if name.strip()]
    bad = [name for name in profiles if name not in ("paper", "improved")]
    if bad or not profiles:
        raise ConfigError(f"--profiles: {','.join(bad) or 'empty'} is not a profile "
                          "(allowed: paper, improved)")
    base = overrides_from_args(args)
    load_scenario(args.scenario, base)
    own = base.pop("simulation.controller", None)  # a column of its own beside the profiles
    out = output_dir(args, "compare")
    options = figure_options(args)
    runs = {name: {**base, "simulation.profile": name} for name in profiles}
    if own is not None:
        from shipland.control.interface import controller_name, load_controller

        runs[controller_name(load_controller(own)).rpartition(":")[2].rpartition(".")[2]] = {
            **base, "simulation.controller": own}
    results = {}
    for name, over in runs.items():
        results[name] = simulate(args.scenario, overrides=over)
    columns = {name: compare.comparison_columns(r.metrics) for name, r in results.items()}
    for name, r in results.items():  # each profile's run folder, for the report's overlays
        r.save(out / f"profile-{name}")
    figures = {"image_plane": compare.overlay_image_plane(results),
               "barrier": compare.overlay_barrier(results)}
    if args.runs > 0:
        from shipland.campaign import run_campaign
        from shipland.campaign.summary import column

        points = {}
        for name, run_over in runs.items():
            over = {k: v for k, v in run_over.items() if k != "simulation.seed"}
            camp = run_campaign(args.scenario, args.runs, out_dir=out / f"campaign-{name}",
                                overrides=over,
                                master_seed=args.seed or 0, workers=args.workers,
                                plots=False, resume=(out / f"campaign-{name}").exists(),
                                command=args.argv)
            columns[f"{name} ({plural(args.runs, 'run')})"] = compare.comparison_columns(
                camp.summary)
            x = column(camp.table, "landing_point_10s_m.x")
            y = column(camp.table, "landing_point_10s_m.y")
            keep = np.isfinite(x) & np.isfinite(y)
            points[name] = np.column_stack([x[keep], y[keep]])
        figures["landing_points"] = compare.overlay_landing_points(points)
    from shipland.metadata import provenance

    record = provenance(seed=next(iter(results.values())).config.simulation.seed,
                        config={name: r.config.model_dump(mode="json")
                                for name, r in results.items()}, command=args.argv)
    paths = compare.write_comparison(out, columns, figures,
                                     f"Scenario {args.scenario}: {', '.join(results)}",
                                     record, options)
    print(compare.comparison_table({k: v for k, v in columns.items() if k in results}))
    for name, r in results.items():  # each profile's goals, in words
        print(f"{name}: {r.metrics['status']}: {r.metrics.get('message', '')}")
        print("\n".join(goal_lines(r.metrics, r.config.helicopter.thrust_max_n)))
    if not args.no_report:
        from shipland.cli.report import report_after

        report_after(out)
    print(f"written to {out} ({plural(len(paths), 'file')})")
    return 0


@subcommand
def _register_validate(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("validate", help="check a scenario TOML file against the schema")
    p.add_argument("file", help="scenario TOML file (or A, B)")
    p.set_defaults(func=_cmd_validate)


def _cmd_validate(args: argparse.Namespace) -> int:
    from shipland.config import load_scenario
    from shipland.config.loader import ScenarioValidationError

    try:
        cfg = load_scenario(args.file)
    except ScenarioValidationError as exc:  # every bad field, one line each
        for problem in exc.problems:
            error_line(problem)
        return EXIT_BAD_INPUT
    print(f"{args.file}: valid scenario {cfg.name!r}")
    return 0


@subcommand
def _register_schema(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("schema", help="print the JSON Schema of a scenario file (for editors "
                                      "that complete and check TOML)")
    p.add_argument("--out", type=Path, default=None, metavar="FILE",
                   help="write it to FILE instead of printing it")
    p.set_defaults(func=_cmd_schema)


def scenario_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a scenario file, from the pydantic schema."""
    from shipland.config import ScenarioConfig
    from shipland.metadata import __version__

    schema = ScenarioConfig.model_json_schema()
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": "shipland scenario",
            "description": f"A shipland {__version__} scenario file (TOML): "
                           "every field name carries its unit.", **{
                k: v for k, v in schema.items() if k not in ("title", "description")}}


def _cmd_schema(args: argparse.Namespace) -> int:
    import json

    text = json.dumps(scenario_json_schema(), indent=2) + "\n"
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text)
        print(f"written to {args.out}")
    return 0
