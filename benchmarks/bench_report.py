"""Report generation: the time to write ``report.html`` of a 20 s run and the page's size.

The run is what ``shipland run A --t0 95`` writes (dt = 1 ms, every step logged: 20,001 rows,
the nine figures); the report is timed on its own, reading the folder: ``shipland report DIR``
in a fresh interpreter (start-up and imports included), then ``write_report`` in this process
(goals: under 3 s, under 10 MB). A campaign folder and a comparison folder given on the
command line are timed too.

Usage::

    python benchmarks/bench_report.py [--run DIR] [--repeat N] [FOLDER ...]

``--run DIR`` reports an existing run folder instead of simulating one.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from shipland.cli import main  # noqa: E402
from shipland.report import write_report  # noqa: E402


def time_command(folder: Path) -> float:
    """Wall time (s) of ``shipland report DIR`` in a fresh interpreter (imports included)."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "shipland", "report", str(folder)], check=True,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def time_report(folder: Path, repeat: int) -> tuple[float, float, int]:
    """Median and best wall time (s) of ``write_report(folder)`` over ``repeat`` calls, and
    the page's size in bytes."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        path = write_report(folder)
        times.append(time.perf_counter() - start)
    return statistics.median(times), min(times), path.stat().st_size


def main_(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, default=None, metavar="DIR")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("folders", nargs="*", type=Path)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        run = args.run
        if run is None:
            run = Path(tmp) / "run-A"
            main(["run", "A", "--t0", "95", "--out", str(run), "--no-report"])
        for folder in [run, *args.folders]:
            command = time_command(folder)
            median, best, size = time_report(folder, args.repeat)
            print(f"{folder}: report {size / 1e6:.2f} MB; 'shipland report' {command:.2f} s "
                  f"in a fresh process; write_report {median:.3f} s (median of {args.repeat}, "
                  f"best {best:.3f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main_())
