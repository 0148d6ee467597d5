"""``shipland rao``: the response amplitude operators of a hull from a boundary-element solver
(Capytaine, ``pip install "shipland[hydro]"``), written as an RAO table that
``ship.spectral.rao_table`` reads (:mod:`shipland.ship.bem`)."""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

from shipland.cli.common import subcommand

#: Fields of the hull, mass and settings, and the options that give them.
OPTION_OF_FIELD = {
    "length_m": "--length", "beam_m": "--beam", "draught_m": "--draught",
    "block_coefficient": "--block-coefficient", "midship_coefficient": "--midship-coefficient",
    "n_panels": "--panels", "metacentric_height_m": "--gm",
    "centre_of_gravity_above_keel_m": "--kg",
    "metacentric_height_m / centre_of_gravity_above_keel_m": "--gm / --kg",
    "radii_of_gyration_m": "--gyration", "frequencies_radps": "--frequencies",
    "headings_deg": "--headings", "speeds_mps": "--speeds", "roll_damping": "--roll-damping",
    "course_keeping_period_s": "--course-keeping-period",
    "water_density_kgpm3": "--water-density",
}
PARAMETRIC = "parametric"


@subcommand
def _register_rao(sub: argparse._SubParsersAction) -> None:
    from shipland.ship.bem import FRIGATE_HULL, FRIGATE_MASS, FRIGATE_PANELS, FRIGATE_SETTINGS

    speeds_kn = " ".join(f"{u / (1852.0 / 3600.0):g}" for u in FRIGATE_SETTINGS.speeds_mps)
    p = sub.add_parser(
        "rao", help="RAOs of a hull from a boundary-element solver (Capytaine), as an RAO table",
        description="Response amplitude operators of a hull by linear potential flow "
                    "(Capytaine; pip install \"shipland[hydro]\"), written as the RAO table "
                    "that ship.spectral.rao_table reads. With every default, 'shipland rao "
                    "parametric' computes the frigate table shipped with shipland "
                    "(ship.spectral.rao = \"frigate-bem\").")
    p.add_argument("hull", metavar="HULL",
                   help="'parametric' (a hull of principal dimensions meshed by shipland; "
                        "default dimensions: the built-in frigate's) or a mesh file (STL or any "
                        "format meshio reads; axes x forward, y to port, z up, waterline z = 0)")
    p.add_argument("--out", type=Path, required=True, metavar="FILE",
                   help="the RAO table to write (CSV)")
    dims = p.add_argument_group("parametric hull (HULL = parametric)")
    dims.add_argument("--length", type=float, default=None, metavar="M",
                      help=f"waterline length (default {FRIGATE_HULL.length_m:g} m)")
    dims.add_argument("--beam", type=float, default=None, metavar="M",
                      help=f"waterline beam (default {FRIGATE_HULL.beam_m:g} m)")
    dims.add_argument("--draught", type=float, default=None, metavar="M",
                      help=f"draught (default {FRIGATE_HULL.draught_m:g} m)")
    dims.add_argument("--block-coefficient", type=float, default=None, metavar="CB",
                      help=f"block coefficient (default {FRIGATE_HULL.block_coefficient:g})")
    dims.add_argument("--midship-coefficient", type=float, default=None, metavar="CM",
                      help="midship section coefficient (default: sqrt(CB), the waterplane "
                           "coefficient alike)")
    dims.add_argument("--panels", type=int, default=FRIGATE_PANELS, metavar="N",
                      help=f"panels on the hull, about (default {FRIGATE_PANELS})")
    mass = p.add_argument_group("mass (the displacement is the mesh's)")
    where = mass.add_mutually_exclusive_group()
    where.add_argument("--gm", type=float, default=None, metavar="M",
                       help="transverse metacentric height (parametric default "
                            f"{FRIGATE_MASS.metacentric_height_m:g} m)")
    where.add_argument("--kg", type=float, default=None, metavar="M",
                       help="centre of gravity above the keel")
    mass.add_argument("--gyration", type=float, nargs=3, default=None,
                      metavar=("KXX", "KYY", "KZZ"),
                      help="radii of gyration in roll, pitch, yaw (m; default 0.40 B, "
                           "0.25 L, 0.25 L)")
    grid = p.add_argument_group("table")
    grid.add_argument("--frequencies", type=float, nargs=3, default=None,
                      metavar=("START", "STOP", "COUNT"),
                      help="wave frequencies, COUNT evenly from START to STOP (rad/s; default: "
                           f"the shipped table's {len(FRIGATE_SETTINGS.frequencies_radps)} from "
                           f"{FRIGATE_SETTINGS.frequencies_radps[0]:g} to "
                           f"{FRIGATE_SETTINGS.frequencies_radps[-1]:g}, finest near roll's peak)")
    grid.add_argument("--headings", type=int, default=None, metavar="COUNT",
                      help="relative headings, COUNT evenly from 0 (following seas) to 180 deg "
                           "(head seas); the table mirrors the other side (default 13)")
    grid.add_argument("--speeds", type=float, nargs="+", default=None, metavar="KN",
                      help=f"ship speeds (knots; default {speeds_kn})")
    grid.add_argument("--roll-damping", type=float, default=FRIGATE_SETTINGS.roll_damping,
                      metavar="ZETA",
                      help="roll's viscous damping added as a fraction of critical (default "
                           f"{FRIGATE_SETTINGS.roll_damping:g})")
    grid.add_argument("--course-keeping-period", type=float,
                      default=FRIGATE_SETTINGS.course_keeping_period_s, metavar="S",
                      help="period of the soft surge, sway and yaw spring standing in for "
                           "propulsion and autopilot (default "
                           f"{FRIGATE_SETTINGS.course_keeping_period_s:g} s)")
    grid.add_argument("--water-density", type=float,
                      default=FRIGATE_SETTINGS.water_density_kgpm3, metavar="KGPM3",
                      help=f"(default {FRIGATE_SETTINGS.water_density_kgpm3:g} kg/m^3)")
    grid.add_argument("--no-lid", action="store_true",
                      help="no lid on the waterplane (irregular frequencies stay)")
    p.set_defaults(func=_cmd_rao)


def _bad(exc: ValueError):
    """A dataclass's one-line ``field: ...`` error, as the option that gave the field."""
    from shipland.config import ConfigError

    text = str(exc)
    for name, option in sorted(OPTION_OF_FIELD.items(), key=lambda kv: -len(kv[0])):
        if text.startswith(f"{name}:"):
            return ConfigError(option + text[len(name):])
    return ConfigError(text)


def _settings_and_hull(args: argparse.Namespace):
    """The hull (a :class:`ParametricHull` or a mesh path), mass and settings of the options,
    checked before any solver is imported."""
    import numpy as np

    from shipland.config import ConfigError
    from shipland.ship.bem import (
        FRIGATE_HULL,
        FRIGATE_MASS,
        FRIGATE_SETTINGS,
        KNOT_MPS,
        MassProperties,
        RAOSettings,
    )
    from shipland.ship.hull import ParametricHull

    parametric = args.hull == PARAMETRIC
    dims = {"length_m": args.length, "beam_m": args.beam, "draught_m": args.draught,
            "block_coefficient": args.block_coefficient,
            "midship_coefficient": args.midship_coefficient}
    given = {k: v for k, v in dims.items() if v is not None}
    if not parametric and given:
        raise ConfigError(f"{OPTION_OF_FIELD[next(iter(given))]}: only for HULL = parametric "
                          f"(a mesh file has its own dimensions)")
    if not parametric and args.gm is None and args.kg is None:
        raise ConfigError("--gm / --kg: a mesh file needs the metacentric height or the "
                          "centre of gravity above the keel")
    if args.out.suffix.lower() != ".csv":
        raise ConfigError(f"--out: the table is a CSV file, name it *.csv (got {args.out})")
    if args.out.is_dir():
        raise ConfigError(f"--out {args.out}: is a folder, not a file")
    try:
        hull = ParametricHull(**{**{k: getattr(FRIGATE_HULL, k) for k in dims}, **given}) \
            if parametric else Path(args.hull)
        if parametric:
            hull.grid_for(args.panels)
        radii = tuple(args.gyration) if args.gyration else None
        if parametric and radii is None:
            radii = (0.40 * hull.beam_m, 0.25 * hull.length_m, 0.25 * hull.length_m)
        if args.gm is None and args.kg is None:
            mass = MassProperties(metacentric_height_m=FRIGATE_MASS.metacentric_height_m,
                                  radii_of_gyration_m=radii)
        else:
            mass = MassProperties(metacentric_height_m=args.gm,
                                  centre_of_gravity_above_keel_m=args.kg,
                                  radii_of_gyration_m=radii)
        if args.frequencies is None:
            frequencies = FRIGATE_SETTINGS.frequencies_radps
        else:
            start, stop, count = args.frequencies
            if not (math.isfinite(count) and count == int(count) and 2 <= count <= 1000):
                raise ConfigError(f"--frequencies: COUNT must be a whole number in [2, 1000] "
                                  f"(got {count:g})")
            frequencies = tuple(float(w) for w in np.linspace(start, stop, int(count)))
        if args.headings is None:
            headings = FRIGATE_SETTINGS.headings_deg
        elif not 1 <= args.headings <= 181:
            raise ConfigError(f"--headings: must be in [1, 181] (got {args.headings})")
        else:
            headings = (180.0,) if args.headings == 1 else tuple(
                float(h) for h in np.linspace(0.0, 180.0, args.headings))
        speeds = (FRIGATE_SETTINGS.speeds_mps if args.speeds is None
                  else tuple(sorted(set(float(kn) * KNOT_MPS for kn in args.speeds))))
        if args.speeds is not None and not all(math.isfinite(kn) and 0.0 <= kn <= 48.0
                                               for kn in args.speeds):
            raise ConfigError(f"--speeds: each in [0, 48] kn (got "
                              f"{' '.join(f'{kn:g}' for kn in args.speeds)})")
        settings = RAOSettings(frequencies_radps=frequencies, headings_deg=headings,
                               speeds_mps=speeds, roll_damping=args.roll_damping,
                               course_keeping_period_s=args.course_keeping_period,
                               water_density_kgpm3=args.water_density, lid=not args.no_lid)
    except ConfigError:
        raise
    except ValueError as exc:
        raise _bad(exc) from None
    return hull, mass, settings


def _cmd_rao(args: argparse.Namespace) -> int:
    import logging
    import time

    from shipland.config import ConfigError
    from shipland.metadata import require
    from shipland.ship.bem import compute_rao_table

    hull, mass, settings = _settings_and_hull(args)
    require("capytaine", "hydro", "shipland rao")
    logging.getLogger("capytaine").setLevel(logging.ERROR)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    try:
        result, text = compute_rao_table(hull, mass, settings, n_panels=args.panels)
    except ValueError as exc:
        if isinstance(exc, ConfigError):
            raise
        text = re.sub(r"\s+", " ", str(exc))
        raise ConfigError(f"HULL: {text}") from None
    args.out.write_text(text)
    info = result.info
    periods = info["natural_periods_s"]
    print(f"{info['panels']} panels (lid {info['lid_panels']}), "
          f"{len(settings.frequencies_radps)} frequencies x {len(settings.headings_deg)} "
          f"headings x {len(settings.speeds_mps)} speeds in {time.perf_counter() - start:.1f} s")
    print(f"displacement {info['displacement_kg'] / 1000.0:.0f} t, GM "
          f"{info['metacentric_height_m']:.2f} m; natural periods: heave {periods['heave']:.2f} "
          f"s, pitch {periods['pitch']:.2f} s, roll {periods['roll']:.2f} s (damping "
          f"{info['roll_damping_potential'] + info['roll_damping_viscous']:.3f} of critical)")
    print(f"written to {args.out}")
    return 0
