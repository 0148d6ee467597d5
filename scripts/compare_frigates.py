"""Deck motion of the parametric frigate and of the BEM frigate side by side, in the built-in
sea states SS3-SS6 (``shipland sea``): RMS roll and pitch, heave and heave rate at the flight
deck, and the fraction of the time the deck is within the landing window's roll and pitch
limits (1.5 deg), each from one record per sea state and ship.

    python scripts/compare_frigates.py [--duration 10800] [--seed 0] [--out results/frigates]

Prints a Markdown table (the one in docs/results.md) and writes each record's ``sea.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
from pathlib import Path

from shipland.cli import main as shipland

SHIPS = {"frigate": "parametric", "frigate-bem": "BEM"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=10800.0, help="record length (s)")
    parser.add_argument("--seed", type=int, default=0, help="the sea's seed")
    parser.add_argument("--out", type=Path, default=Path("results/frigates"))
    args = parser.parse_args()
    rows = ["| sea state | frigate | Hs of the record | roll RMS | pitch RMS | heave RMS | "
            "heave rate RMS | within 1.5 deg |", "|---|---|---|---|---|---|---|---|"]
    for state in ("SS3", "SS4", "SS5", "SS6"):
        for rao, label in SHIPS.items():
            out = args.out / f"{state}-{rao}"
            with contextlib.redirect_stdout(io.StringIO()):
                code = shipland(["sea", state, "--duration", str(args.duration), "--seed",
                                 str(args.seed), "--set", f"ship.spectral.rao={rao}",
                                 "--no-plots", "--out", str(out)])
            if code != 0:
                raise SystemExit(code)
            record = json.loads((out / "sea.json").read_text())
            s, q = record["statistics"], record["quiescent"]
            rows.append(f"| {state} | {label} | {s['hs_record_m']:.2f} m | "
                        f"{s['roll_deg_rms']:.2f} deg | {s['pitch_deg_rms']:.2f} deg | "
                        f"{s['heave_m_rms']:.2f} m | {s['heave_rate_mps_rms']:.2f} m/s | "
                        f"{100.0 * q['fraction_of_time']:.0f} % |")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
