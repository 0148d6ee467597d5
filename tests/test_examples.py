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
    assert scripts == {"ablation.py", "camera_rate.py", "own_controller.py", "paper_table.py",
                       "train_ppo.py", "walkthrough.py"}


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


def test_own_controller_is_compared_with_the_profiles_on_a(tmp_path):
    out = _run("own_controller.py", "--scenarios", "A", "--out", str(tmp_path))
    assert "FeaturePD: " in out and "paper: " in out and "improved: " in out
    assert (tmp_path / "A" / "comparison.md").is_file()


@pytest.mark.slow
def test_own_controller_is_compared_with_the_profiles_on_a_and_ss4(tmp_path):
    out = _run("own_controller.py", "--scenarios", "A,SS4", "--out", str(tmp_path))
    assert out.count("FeaturePD: ") == 2


@pytest.mark.slow
def test_train_ppo_trains_a_few_thousand_steps_and_evaluates():
    pytest.importorskip("stable_baselines3", reason="the rl extra (stable-baselines3) is not "
                                                    "installed")
    out = _run("train_ppo.py", "--steps", "2048", "--episodes", "2")
    assert "| 0 |" in out and "mean final error" in out
