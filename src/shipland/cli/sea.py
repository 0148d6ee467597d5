"""``shipland sea``: the deck motion of a scenario's spectral sea, its statistics, quiescent
periods and the input spectrum against the periodogram of what was generated."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from shipland.cli.common import add_figure_options, figure_options, subcommand, write_provenance

#: Units of the arrays of ``sea.npz`` (as ``timeseries.npz``: ``<name>__unit`` beside each).
SEA_ARRAYS = {
    "time": ("s", "absolute time"),
    "wave_elevation": ("m", "elevation (up) of the encountered sea at the deck's position"),
    "deck_position": ("m", "deck centre, NED, from its mean-course position at t = 0"),
    "deck_velocity": ("m/s", "deck-centre velocity, NED"),
    "deck_acceleration": ("m/s^2", "deck-centre acceleration, NED"),
    "ship_euler": ("rad", "roll, pitch, yaw of the ship"),
    "ship_euler_rate": ("rad/s", "rates of roll, pitch, yaw"),
}


@subcommand
def _register_sea(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sea", help="deck motion of a spectral sea: record, statistics, quiescent "
                                   "periods, spectrum against periodogram")
    p.add_argument("scenario", help="SS3-SS6 or a scenario TOML file with ship.model = spectral")
    p.add_argument("--duration", type=float, default=1800.0, metavar="SECONDS",
                   help="record length (default 1800 s)")
    p.add_argument("--rate", type=float, default=10.0, metavar="HZ",
                   help="samples per second (default 10)")
    p.add_argument("--heave-rate-limit", type=float, default=None, metavar="MPS",
                   help="also require |deck heave rate| <= this for a quiescent period")
    p.add_argument("--seed", type=int, default=None, metavar="N",
                   help="seed of the sea's realisation, unless ship.spectral.seed fixes it "
                        "(default: the scenario's, 0)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any config field by dotted name (repeatable)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default results/sea-SCENARIO)")
    p.add_argument("--no-plots", action="store_true", help="skip the figure")
    add_figure_options(p)
    p.set_defaults(func=_cmd_sea)


def _cmd_sea(args: argparse.Namespace) -> int:
    import numpy as np

    from shipland.cli.common import output_dir
    from shipland.config import ConfigError, load_scenario, parse_override
    from shipland.jsonio import dumps
    from shipland.ship.deck import spectral_components, spectral_motion
    from shipland.ship.sea import block_maxima, motion_statistics, quiescent_periods

    overrides = dict(parse_override(text) for text in args.overrides)
    if args.seed is not None:
        overrides["simulation.seed"] = args.seed
    cfg = load_scenario(args.scenario, overrides)
    if cfg.ship.model != "spectral":
        raise ConfigError(f"ship.model: shipland sea needs a spectral sea (got "
                          f"{cfg.ship.model!r}); use SS3-SS6 or set ship.model=spectral")
    if not (math.isfinite(args.duration) and 1.0 <= args.duration <= 86400.0):
        raise ConfigError(f"--duration: must be in [1, 86400] s (got {args.duration:g})")
    if not (math.isfinite(args.rate) and 0.5 <= args.rate <= 1000.0):
        raise ConfigError(f"--rate: must be in [0.5, 1000] Hz (got {args.rate:g})")
    if args.heave_rate_limit is not None and not (math.isfinite(args.heave_rate_limit)
                                                  and args.heave_rate_limit > 0.0):
        raise ConfigError(f"--heave-rate-limit: must be a positive number of m/s (got "
                          f"{args.heave_rate_limit:g})")
    out = output_dir(args, "sea")
    time_s = np.arange(0.0, args.duration, 1.0 / args.rate)
    components = spectral_components(cfg)
    motion = spectral_motion(cfg, time_s, components)
    payload = {"time": motion.time_s, "wave_elevation": motion.wave_elevation_m,
               "deck_position": motion.position_m, "deck_velocity": motion.velocity_mps,
               "deck_acceleration": motion.acceleration_mps2, "ship_euler": motion.euler_rad,
               "ship_euler_rate": motion.euler_rate_radps}
    for name, (unit, description) in SEA_ARRAYS.items():
        payload[f"{name}__unit"] = np.array(unit)
        payload[f"{name}__description"] = np.array(description)
    np.savez_compressed(out / "sea.npz", **payload)
    pc = cfg.prediction
    stats = {
        "scenario": cfg.name,
        "duration_s": float(args.duration),
        "rate_hz": float(args.rate),
        "n_components": int(components.omega_radps.size),
        "statistics": motion_statistics(motion),
        "maxima_10min": block_maxima(motion),
        "quiescent": quiescent_periods(motion, pc.roll_threshold_deg, pc.pitch_threshold_deg,
                                       args.heave_rate_limit),
        "provenance": write_provenance(out, args, cfg),
    }
    (out / "sea.json").write_text(dumps(stats, indent=2) + "\n")
    s = stats["statistics"]
    q = stats["quiescent"]
    print(f"{cfg.name}: Hs of the record {s['hs_record_m']:.2f} m (target "
          f"{cfg.ship.spectral.wind_sea.hs_m:g} m); RMS roll {s['roll_deg_rms']:.2f} deg, pitch "
          f"{s['pitch_deg_rms']:.2f} deg, heave {s['heave_m_rms']:.2f} m, heave rate "
          f"{s['heave_rate_mps_rms']:.2f} m/s")
    print(f"deck within roll {pc.roll_threshold_deg:g} deg and pitch {pc.pitch_threshold_deg:g} "
          f"deg for {100 * q['fraction_of_time']:.1f} % of the time, {q['count']} periods, "
          f"longest {q['longest_s']:.1f} s")
    if not args.no_plots:
        from shipland.analysis.plots import save_figure
        from shipland.analysis.sea_plots import plot_sea_spectra

        save_figure(plot_sea_spectra(cfg, components, motion), out, "sea_spectra",
                    figure_options(args))
    print(f"written to {out}")
    return 0
