"""The scripts in examples/ run, with small settings, so that they cannot rot: each is run as a
user would run it, in a fresh interpreter, and must finish without an error and print its
table."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _run(script: str, *args: str, env: dict | None = None) -> str:
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True,
                          text=True, timeout=600, env={**os.environ, "MPLBACKEND": "Agg",
                                                       **(env or {})})
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def test_every_example_is_run_by_this_file():
    scripts = {p.name for p in EXAMPLES.glob("*.py")}
    assert scripts == {"ablation.py", "camera_rate.py", "paper_table.py", "walkthrough.py"}


def test_walkthrough_runs_from_a_landing_to_a_campaign():
    out = _run("walkthrough.py", env={"SHIPLAND_WALKTHROUGH_SMALL": "1"})
    assert "paper" in out and "improved" in out
    assert "runs met the touchdown goals" in out


def test_paper_table_prints_the_readme_table():
    out = _run("paper_table.py")
    assert out.count("| A |") + out.count("| B |") >= 4


def test_camera_rate_prints_its_table():
    out = _run("camera_rate.py", "--rate", "30", "--latency", "0.03")
    assert "30 Hz, 30 ms" in out


@pytest.mark.slow
def test_ablation_runs_with_few_runs():
    out = _run("ablation.py", "--runs", "2", "--workers", "1")
    assert "|" in out
