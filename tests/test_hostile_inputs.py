"""Hostile input at the real command line: every case ends with its exit status and one
``shipland: error:`` line naming what is wrong, never a traceback or a crash of the interpreter.

Each case runs ``python -m shipland`` in a fresh process, as a user would run ``shipland``.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

BAD_INPUT = 2


def shipland(*args: str, cwd: Path, timeout: float = 240.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "shipland", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)


def assert_one_error_line(proc: subprocess.CompletedProcess, *needles: str) -> str:
    """The process printed exactly one ``shipland: error:`` line on stderr, containing every
    needle, and no traceback; returns that line."""
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("shipland: error:")]
    assert len(errors) == 1 and len(lines) == 1, proc.stderr
    for needle in needles:
        assert needle in errors[0], errors[0]
    return errors[0]


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("hostile")
    (root / "a_file").write_text("not a folder\n")
    (root / "inf_mass.toml").write_text('name = "x"\n[helicopter]\nmass_kg = inf\n')
    (root / "nan_heave.toml").write_text(
        'name = "x"\n[ship.heave_m]\namplitudes = [0.1, nan]\nfrequencies_radps = [0.8, 0.7]\n')
    (root / "broken.toml").write_text("[helicopter\nmass_kg = 7\n")
    (root / "binary.toml").write_bytes(b"\xff\xfe\x00\x01garbage")
    (root / "a_folder.toml").mkdir()
    return root


T0 = ("--t0", "95")
#: (arguments, words the error line must contain); every case exits with status 2.
BAD_CASES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "t0 inf": (("run", "A", "--t0", "inf"), ("simulation.t0_s", "finite")),
    "t0 -inf": (("run", "A", "--t0=-inf"), ("simulation.t0_s", "finite")),
    "t0 nan": (("run", "A", "--t0", "nan"), ("simulation.t0_s", "finite")),
    "t0 negative": (("run", "A", "--t0", "-1"), ("simulation.t0_s",)),
    "t0 not a number": (("run", "A", "--t0", "soon"), ("--t0",)),
    "mass inf by --set": (("run", "A", *T0, "--set", "helicopter.mass_kg=inf"),
                          ("helicopter.mass_kg", "finite")),
    "inertia entry nan": (("run", "A", *T0, "--set", "helicopter.inertia_kgm2=[nan, 0.3, 0.31]"),
                          ("helicopter.inertia_kgm2", "finite")),
    "mass inf in TOML": (("run", "inf_mass.toml", *T0), ("helicopter.mass_kg", "finite")),
    "list entry nan in TOML": (("run", "nan_heave.toml", *T0),
                               ("ship.heave_m.amplitudes", "finite")),
    "duration shorter than the step": (("run", "A", *T0, "--dt", "0.01", "--duration", "0.005"),
                                       ("simulation.dt_s", "duration_s")),
    "log period not whole steps": (("run", "A", *T0, "--set", "simulation.log_period_s=0.0015"),
                                   ("simulation.log_period_s", "dt_s")),
    "margin as wide as the view": (("run", "A", *T0, "--set", "controller.safety.margin_m=0.007"),
                                   ("controller.safety.margin_m", "camera.fov_radius_m")),
    "filter faster than the step": (
        ("run", "A", *T0, "--set", "camera.feature_filter_time_constant_s=0.0001"),
        ("camera.feature_filter_time_constant_s", "simulation.dt_s")),
    "horizon not whole samples": (("predict", "A", "--set", "prediction.horizon_s=10.05"),
                                  ("prediction.horizon_s", "sample_period_s")),
    "first prediction too short": (("predict", "A", "--set", "prediction.first_prediction_s=0.2"),
                                   ("prediction.first_prediction_s", "samples")),
    "prediction scan too large (was a segfault)": (
        ("predict", "A", "--set", "prediction.sample_period_s=0.001"),
        ("prediction.search_limit_s", "sample_period_s")),
    "log too large for the machine": (("run", "A", *T0, "--dt", "1e-7"),
                                      ("GiB", "simulation.log_period_s")),
    "seed beyond int64": (("run", "A", *T0, "--seed", str(2**63)), ("simulation.seed",)),
    "master seed beyond int64": (("campaign", "A", *T0, "--runs", "2", "--seed", str(2**63)),
                                 ("seed",)),
    "negative seed": (("run", "A", *T0, "--seed", "-3"), ("simulation.seed",)),
    "unknown key": (("run", "A", *T0, "--set", "helicopter.colour=red"),
                    ("helicopter.colour", "unknown key")),
    "override without =": (("run", "A", *T0, "--set", "helicopter.mass_kg"),
                           ("helicopter.mass_kg", "KEY=VALUE")),
    "a section set to a value": (("run", "A", *T0, "--set", "helicopter=3"), ("helicopter",)),
    "bad noise mode": (("run", "A", *T0, "--set", "simulation.noise=loud"), ("simulation.noise",)),
    "bad profile": (("run", "A", "--profile", "fastest"), ("--profile",)),
    "missing scenario file": (("run", "nowhere.toml", *T0), ("nowhere.toml",)),
    "scenario is a folder": (("run", "a_folder.toml", *T0), ("a_folder.toml",)),
    "scenario not TOML": (("validate", "broken.toml"), ("broken.toml", "TOML")),
    "scenario not text": (("validate", "binary.toml"), ("binary.toml",)),
    "--out names a file": (("run", "A", *T0, "--out", "a_file"), ("--out", "a_file", "file")),
    "--out inside a file": (("run", "A", *T0, "--out", "a_file/sub"), ("--out", "a_file/sub")),
    "--out where no folder can be made": (("run", "A", *T0, "--out", "/proc/no/such"),
                                          ("--out", "/proc/no/such")),
    "predict --out names a file": (("predict", "A", "--out", "a_file"), ("--out", "a_file")),
    "compare --out names a file": (("compare", "A", *T0, "--out", "a_file"), ("--out",)),
    "campaign --out names a file": (("campaign", "A", *T0, "--runs", "2", "--out", "a_file"),
                                    ("a_file",)),
    "campaign without runs": (("campaign", "A", "--runs", "0"), ("--runs",)),
    "campaign vary bound inf": (("campaign", "A", *T0, "--runs", "2", "--vary",
                                 "helicopter.mass_kg=uniform(7,inf)"), ("finite",)),
    "campaign vary choice nan": (("campaign", "A", *T0, "--runs", "2", "--vary",
                                  "helicopter.mass_kg=choice(7.0,nan)"), ("helicopter.mass_kg",)),
    "compare unknown profile": (("compare", "A", *T0, "--profiles", "paper,best"),
                                ("--profiles", "best")),
    "no command": ((), ("COMMAND",)),
    "sea of a sinusoid ship": (("sea", "A"), ("ship.model", "spectral")),
    "sea duration inf": (("sea", "SS5", "--duration", "inf"), ("--duration",)),
    "wave height nan": (("sea", "SS5", "--set", "ship.spectral.wind_sea.hs_m=nan"),
                        ("ship.spectral.wind_sea.hs_m", "finite")),
    "recorded ship without a file": (("run", "A", *T0, "--set", "ship.model=recorded"),
                                     ("ship.recorded.path",)),
    "recorded file missing": (("run", "A", *T0, "--set", "ship.model=recorded", "--set",
                               "ship.recorded.path=nowhere.csv"), ("no such file",)),
    "heave-rate limit on sinusoids": (("predict", "A", "--set",
                                       "prediction.heave_rate_threshold_mps=0.5"),
                                      ("prediction.heave_rate_threshold_mps",)),
    "evaluate too short": (("predict", "SS4", "--evaluate", "--duration", "60"),
                           ("--duration",)),
}


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_bad_input_is_one_line_and_exit_2(case, workdir):
    args, needles = BAD_CASES[case]
    proc = shipland(*args, cwd=workdir)
    assert proc.returncode == BAD_INPUT, (proc.returncode, proc.stderr)
    assert_one_error_line(proc, *needles)


def test_nothing_is_written_before_bad_input_is_named(workdir):
    """A bad value is reported before the output folder is made: nothing half-done is left."""
    proc = shipland("run", "A", "--t0", "inf", "--out", "never_made", cwd=workdir)
    assert proc.returncode == BAD_INPUT
    assert not (workdir / "never_made").exists()


def test_zero_depth_at_start_is_an_outcome_with_strict_json(workdir):
    """The camera at the deck's height divides by a zero depth: a target_lost outcome with its
    reason and time, metrics.json strict JSON (null where a metric cannot be given)."""
    proc = shipland("run", "A", "--t0", "0", "--set", "helicopter.initial_position_m=[-3,3,0]",
                    "--no-plots", "--out", "zero_depth", cwd=workdir)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr

    def reject(constant):
        raise AssertionError(f"metrics.json holds {constant}")

    text = (workdir / "zero_depth" / "metrics.json").read_text()
    metrics = json.loads(text, parse_constant=reject)
    assert metrics["status"] == "target_lost"
    assert "behind the camera" in metrics["message"] and "tau = 0.000 s" in metrics["message"]
    assert metrics["peak_thrust_demand_n"] is None


def test_a_run_that_fails_joins_its_figure_warm_up_before_it_exits(monkeypatch, tmp_path):
    """``shipland run`` draws matplotlib's first figure in a thread while it simulates; a run
    that fails joins it before the error leaves (a daemon thread left in matplotlib's C++ code
    at the interpreter's exit aborts the process instead of exiting with code 2)."""
    import threading

    import shipland.sim.simulate as simulate_module
    from shipland.cli.main import main
    from shipland.config import ConfigError

    def failing(*args, **kwargs):
        raise ConfigError("simulation: a failure for the test")

    monkeypatch.setattr(simulate_module, "simulate", failing)
    try:
        code = main(["run", "A", "--t0", "95", "--out", str(tmp_path / "out")])
    except SystemExit as exit_info:
        code = exit_info.code
    assert code == 2
    assert not [t for t in threading.enumerate() if t.name == "shipland-warm-figures"]
