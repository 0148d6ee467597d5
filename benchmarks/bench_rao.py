"""Time to compute an RAO table by the boundary-element solver (``shipland rao``, Capytaine):
30 frequencies x 13 headings of a 1000-panel hull (the frigate), at one speed, as the solver
is used (the port half with the mirror symmetry, a lid on the waterplane), and the same hull
without the symmetry for comparison. Goal: under 10 minutes on 2 cores.

    python benchmarks/bench_rao.py [--no-full]
"""

from __future__ import annotations

import argparse
import logging
import os
import time
from dataclasses import replace

import numpy as np

from shipland.ship.bem import (
    FRIGATE_HULL,
    FRIGATE_MASS,
    FRIGATE_SETTINGS,
    hydrodynamics,
    motion_raos,
    parametric_mesh,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--no-full", action="store_true",
                        help="skip the hull without the symmetry")
    args = parser.parse_args()
    logging.getLogger("capytaine").setLevel(logging.ERROR)
    settings = replace(FRIGATE_SETTINGS, frequencies_radps=tuple(
        float(w) for w in np.linspace(0.2, 2.0, 30)), speeds_mps=(0.0,))
    mesh = parametric_mesh(FRIGATE_HULL, 1000)
    print(f"{os.cpu_count()} cores; 30 frequencies x 13 headings = 30 x (6 radiation + 13 "
          f"diffraction) problems")
    cases = [("symmetric (as shipland rao)", mesh, True)]
    if not args.no_full:
        cases.append(("whole hull, no symmetry", mesh.merged(), False))
    for label, m, symmetric in cases:
        start = time.perf_counter()
        hydro = hydrodynamics(m, FRIGATE_MASS, settings, symmetric=symmetric)
        solved = time.perf_counter()
        motion_raos(hydro, settings)
        done = time.perf_counter()
        print(f"{label}: {hydro.info['panels']} hull panels + {hydro.info['lid_panels']} lid "
              f"panels: {solved - start:.1f} s to solve, {done - solved:.2f} s for the motions, "
              f"{(done - start) / 30:.2f} s per frequency")


if __name__ == "__main__":
    main()
