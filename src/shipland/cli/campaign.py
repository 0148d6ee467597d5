"""``shipland campaign``: registers itself with :func:`shipland.cli.subcommand` on import."""

from __future__ import annotations

import argparse
from pathlib import Path

from shipland.cli.common import (
    add_figure_options,
    add_run_options,
    default_out,
    figure_options,
    non_negative_int,
    overrides_from_args,
    plural,
    positive_int,
    subcommand,
)


@subcommand
def _register_campaign(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "campaign", help="Monte Carlo campaign: N landings with random disturbances (Fig. 18)",
        description="Run N landings, each with the paper's random disturbances (Section V.B), its "
                    "own noise seed and the --vary samples, all drawn from "
                    "SeedSequence(MASTER).spawn(N)[i]; on local processes, or on a Dask cluster "
                    "with --scheduler. Rows go to DIR/runs/part-*.parquet as runs finish; "
                    "summary.json and figures at the end.")
    add_run_options(p)
    p.set_defaults(seed=0)
    for action in p._actions:
        if action.dest == "seed":
            action.help = ("master seed of the campaign (default 0): run i draws from "
                           "SeedSequence(N).spawn(runs)[i]")
    p.add_argument("--runs", type=positive_int, required=True, metavar="N",
                   help="number of runs")
    p.add_argument("--workers", type=non_negative_int, default=None, metavar="K",
                   help="local worker processes (default: all cores; 0: in this process)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on this Dask distributed scheduler (e.g. tcp://10.0.0.5:8786)")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=DIST",
                   help="sample a field per run (repeatable): uniform(a,b), normal(mu,sigma), "
                        "offset_uniform(a,b), offset_normal(mu,sigma) (scenario value + sample), "
                        "scale_uniform(a,b) (scenario value x sample), choice(v1,v2,...); "
                        "KEY[i] samples one component of a list")
    p.add_argument("--fixed-disturbance", action="store_true",
                   help="keep the scenario's disturbances instead of drawing them per run")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="campaign folder (default results/campaign-SCENARIO)")
    p.add_argument("--resume", action="store_true",
                   help="finish the campaign in DIR: run only the indices without a row "
                        "(damaged parts are moved to DIR/damaged/ and their runs run again); "
                        "with a larger --runs, grow it by the new runs")
    p.add_argument("--retry-failed", action="store_true",
                   help="with --resume: also run again the runs whose row is 'failed'; the new "
                        "row supersedes the old one")
    p.add_argument("--chunk-size", type=positive_int, default=None, metavar="N",
                   help="runs per task sent to a worker (default: automatic, at most 8)")
    p.add_argument("--batch-size", type=positive_int, default=200, metavar="N",
                   help="rows per Parquet part (default 200; also written every 10 s)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    add_figure_options(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_campaign)


def _print_summary(summary: dict, out: Path) -> None:
    def fmt(value, unit="", digits=3):
        return "n/a" if value is None else f"{value:.{digits}f}{unit}"

    counts = ", ".join(f"{k} {v}" for k, v in summary["status_counts"].items() if v)
    err = summary["landing_error_10s_m"]
    contact = summary["contact_error_m"]
    goals = summary["touchdown_goals"]
    square = summary["inside_square"]
    h = summary["h_nonnegative"]
    timing = summary["timing"]
    margin = summary["thrust_margin"]
    margin_stats = margin["statistics"]
    lines = [
        f"runs              {summary['rows']} of {summary['runs']}: {counts}",
        f"h >= 0            {h['count']} of {plural(h['of'], 'run')}",
        f"landing error 10s mean {fmt(err['mean'], ' m')}, p50 {fmt(err['p50'], ' m')}, "
        f"p95 {fmt(err['p95'], ' m')}, max {fmt(err['max'], ' m')}",
        f"inside {square['side_m']:g} m sq. {square['count']} of {plural(square['of'], 'run')}",
        f"contact error     mean {fmt(contact['mean'], ' m')}, p95 {fmt(contact['p95'], ' m')}, "
        f"max {fmt(contact['max'], ' m')} ({plural(contact['count'], 'run')} with contact)",
        f"touchdown goals   {goals['count']} of {plural(goals['of'], 'run')} (within "
        f"{goals['max_error_m'] * 100:g} cm, <= {goals['max_speed_mps']:g} m/s, within "
        f"{goals['max_time_s']:g} s; latest contact "
        f"{fmt(summary['contact_time_s']['max'], ' s', 2)})",
        f"thrust margin     min {fmt(margin_stats and margin_stats['min'], '', 3)}, "
        f"p50 {fmt(margin_stats and margin_stats['p50'], '', 3)}; "
        f"{'n/a runs' if margin['near_limit'] is None else plural(margin['near_limit'], 'run')}"
        f" within {margin['near_fraction'] * 100:g} % of the thrust limit",
        *_recovery_lines(summary.get("recovery"), fmt),
        f"this session      {plural(timing['runs'], 'run')} in "
        f"{fmt(timing['wall_time_s'], ' s', 1)} ({fmt(timing['runs_per_second'], ' runs/s', 2)}"
        f", {timing['executor']}, {plural(timing['workers'], 'worker')})",
        f"written to        {out}",
    ]
    print("\n".join(lines))


def _recovery_lines(rec: dict | None, fmt) -> list[str]:
    """The recovery manager's outcomes (:func:`shipland.campaign.summary.recovery_outcomes`)."""
    if rec is None:
        return []
    after = ", ".join(f"{n}: {c}" for n, c in rec["landed_after_wave_offs"].items()) or "none"
    to_land, speed = rec["time_to_land_s"], rec["relative_vertical_speed_mps"]
    precise = rec["precise"]
    return [
        f"recovery          landed {rec['landed']} of {rec['of']} (first try "
        f"{rec['landed_first_try']}; after N wave-offs {after}), within "
        f"{rec['landed_within_s']:g} s {rec['landed_in_time']}; no safe window "
        f"{rec['no_safe_window']}, unsafe touchdown {rec['unsafe_touchdown']}, target lost "
        f"{rec['target_lost']}",
        f"  precise goals   {precise['count']} of {precise['of_landed']} landings (within "
        f"{precise['max_error_m'] * 100:g} cm, <= {precise['max_speed_mps']:g} m/s)",
        f"  time to land    p50 {fmt(to_land['p50'], ' s', 1)}, p95 {fmt(to_land['p95'], ' s', 1)}"
        f", max {fmt(to_land['max'], ' s', 1)}; relative vertical speed p50 "
        f"{fmt(speed['p50'], ' m/s', 2)}, p95 {fmt(speed['p95'], ' m/s', 2)}, max "
        f"{fmt(speed['max'], ' m/s', 2)}",
    ] + _secured_lines(rec.get("secured"), fmt)


def _secured_lines(secured: dict | None, fmt) -> list[str]:
    """The landings the deck held over the securing window (``summary.json``'s
    ``recovery.secured``)."""
    if not secured:
        return []
    needed = secured["hold_down_needed_n"]
    return [f"  secured         {secured['count']} of {secured['of_landed']} landings held on the "
            f"deck; hold-down needed p50 {fmt(needed['p50'], ' N', 1)}, max "
            f"{fmt(needed['max'], ' N', 1)}"]


def _cmd_campaign(args: argparse.Namespace) -> int:
    from shipland.campaign.runner import run_campaign

    master_seed = args.seed
    args.seed = None  # the master seed is not a run's noise seed
    out = args.out or default_out(args.scenario, "campaign")
    if out.is_dir():  # an internal fault's log goes there (run_campaign checks the folder)
        args.error_log_dir = out
    result = run_campaign(
        args.scenario, args.runs, out_dir=out, overrides=overrides_from_args(args),
        vary=args.vary, master_seed=master_seed, workers=args.workers, scheduler=args.scheduler,
        resume=args.resume, retry_failed=args.retry_failed, progress=not args.no_progress,
        random_disturbance=not args.fixed_disturbance, chunk_size=args.chunk_size,
        batch_size=args.batch_size, plots=not args.no_plots, command=args.argv,
        figure_options=figure_options(args))
    _print_summary(result.summary, result.out_dir)
    if not args.no_report:
        from shipland.cli.report import report_after

        report_after(result.out_dir)
    return 0


def _run_index(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a run index, an integer >= 0 (got {text!r})"
                                         ) from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a run index, an integer >= 0 (got {value})")
    return value


@subcommand
def _register_replay(sub: argparse._SubParsersAction) -> None:
    from shipland.cli.common import add_format_option, add_report_option

    p = sub.add_parser(
        "replay", help="run one row of a campaign again, exactly, with every signal and figure",
        description="Simulate run INDEX of the campaign in CAMPAIGN again from its "
                    "campaign.json: "
                    "the same configuration, noise seed, disturbances and --vary samples, so "
                    "its metrics equal the campaign's row; writes a run folder (as shipland "
                    "run does) with its figures.")
    p.add_argument("campaign_dir", type=Path, metavar="CAMPAIGN", help="the campaign folder")
    p.add_argument("index", type=_run_index, metavar="INDEX", help="the run's index (the "
                   "table's index column)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="run folder to write (default CAMPAIGN/replay-INDEX)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    add_figure_options(p)
    add_report_option(p)
    add_format_option(p)
    p.set_defaults(func=_cmd_replay)


def _cmd_replay(args: argparse.Namespace) -> int:
    from shipland.campaign.replay import read_manifest, replay, replay_overrides
    from shipland.cli.common import prepare_output_dir
    from shipland.cli.run import figures_line, print_metrics_summary, save_run_figures
    from shipland.metadata import require

    # a wrong folder or index is named before anything is made
    replay_overrides(read_manifest(args.campaign_dir), args.index)
    if args.format == "netcdf":
        require("xarray", "analysis", "--format netcdf")
    out = prepare_output_dir(args.out or args.campaign_dir / f"replay-{args.index}")
    args.error_log_dir = out
    result = replay(args.campaign_dir, args.index)
    result.save(out, timeseries_format=args.format)
    print(f"run {args.index} of {args.campaign_dir}")
    print_metrics_summary(result.metrics, result.config.helicopter.thrust_max_n)
    if not args.no_plots:
        print(figures_line(save_run_figures(result, out, figure_options(args))))
    if not args.no_report:
        from shipland.cli.report import report_after

        report_after(out)
    print(f"written to        {out}")
    return 0
