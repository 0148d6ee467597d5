"""Errors and outcomes: internal faults at the CLI, non-finite values anywhere in the schema,
runs too large, the log stride, numerical failures inside the loop, configuration objects edited
in Python, and the source-keyed numba cache."""

from __future__ import annotations

import errno
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from pydantic import BaseModel

import shipland
import shipland.cli as cli
from shipland.config import ConfigError, ScenarioConfig, load_scenario
from shipland.framework.runtime import RUN_DIVERGED
from shipland.jit import PYTHON_ONLY, compiled_sources, configure_cache, source_digest
from shipland.numerics.ar_limits import MAX_SCAN_ORDER
from shipland.prediction.ar import PredictionError, fit_ar
from shipland.sim.layout import SIGNAL_SIZE
from shipland.sim.simulate import check_run_size, initial_state, simulate
from shipland.sim.wiring import build_loop

# ---------------------------------------------------------------------------------------------
# The CLI's answers to faults that are not bad input
# ---------------------------------------------------------------------------------------------


def _fail_with(monkeypatch, exc: BaseException) -> None:
    def raise_it(*_args, **_kwargs):
        raise exc

    monkeypatch.setattr("shipland.sim.simulate.simulate", raise_it)


def _stderr_lines(capsys) -> list[str]:
    return [line for line in capsys.readouterr().err.splitlines() if line.strip()]


def test_internal_fault_is_one_line_exit_1_and_a_log(monkeypatch, tmp_path, capsys):
    _fail_with(monkeypatch, RuntimeError("something inside broke"))
    code = cli.main(["run", "A", "--t0", "95", "--out", str(tmp_path / "out")])
    assert code == cli.EXIT_INTERNAL
    lines = _stderr_lines(capsys)
    assert len(lines) == 1 and lines[0].startswith("shipland: error: internal error: ")
    log = tmp_path / "out" / cli.ERROR_LOG_NAME
    assert str(log) in lines[0]
    text = log.read_text()
    assert "Traceback" in text and "RuntimeError: something inside broke" in text


def test_debug_shows_the_traceback(monkeypatch, tmp_path):
    _fail_with(monkeypatch, RuntimeError("boom"))
    with pytest.raises(RuntimeError, match="boom"):
        cli.main(["run", "A", "--t0", "95", "--out", str(tmp_path), "--debug"])
    with pytest.raises(RuntimeError, match="boom"):
        cli.main(["--debug", "run", "A", "--t0", "95", "--out", str(tmp_path)])


@pytest.mark.parametrize("exc, needle", [
    (PredictionError("roll series is constant"), "prediction: roll series is constant"),
    (MemoryError("Unable to allocate 9 GiB"), "out of memory"),
    (OSError(errno.ENOSPC, "No space left on device", "metrics.json"),
     "metrics.json: No space left on device"),
])
def test_library_errors_are_one_line_exit_2(monkeypatch, tmp_path, capsys, exc, needle):
    _fail_with(monkeypatch, exc)
    code = cli.main(["run", "A", "--t0", "95", "--out", str(tmp_path)])
    assert code == cli.EXIT_BAD_INPUT
    lines = _stderr_lines(capsys)
    assert len(lines) == 1 and lines[0].startswith("shipland: error: ") and needle in lines[0]


def test_read_only_output_folder_is_refused_before_any_work(monkeypatch, tmp_path):
    """A read-only file system (EROFS on the first write) is named in one line; nothing runs."""
    import tempfile

    def read_only(*_args, **_kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "NamedTemporaryFile", read_only)
    with pytest.raises(ConfigError, match=r"--out .*cannot write in the folder \(Read-only"):
        cli.prepare_output_dir(tmp_path / "ro")


# ---------------------------------------------------------------------------------------------
# The schema rejects non-finite numbers in every float field
# ---------------------------------------------------------------------------------------------


def _float_fields(model: type[BaseModel], prefix: str = "") -> list[tuple[str, bool, object]]:
    """Dotted name, whether it is a list, and default of every float field of a schema."""
    out = []
    defaults = model()
    for name, info in model.model_fields.items():
        value = getattr(defaults, name)
        dotted = f"{prefix}{name}"
        if isinstance(value, BaseModel):
            out += _float_fields(type(value), f"{dotted}.")
        elif "float" in str(info.annotation):
            out.append((dotted, "list" in str(info.annotation), value))
    return out


FLOAT_FIELDS = _float_fields(ScenarioConfig)


def test_the_sweep_covers_the_schema():
    names = {name for name, _, _ in FLOAT_FIELDS}
    assert {"helicopter.mass_kg", "simulation.t0_s", "ship.roll_rad.amplitudes",
            "controller.estimator.theta_d", "camera.fov_half_widths_m"} <= names
    assert len(names) > 60


@pytest.mark.parametrize("bad", [float("inf"), float("-inf"), float("nan")])
def test_every_float_field_rejects_non_finite_values(bad):
    for name, is_list, default in FLOAT_FIELDS:
        value = [bad] * max(len(default or []), 1) if is_list else bad
        with pytest.raises(ConfigError) as info:
            load_scenario("A", {name: value})
        assert str(info.value).startswith(name), (name, str(info.value))
        assert "finite" in str(info.value), (name, str(info.value))


# ---------------------------------------------------------------------------------------------
# Work too large for the machine, and the log stride that keeps it possible
# ---------------------------------------------------------------------------------------------


def test_run_too_large_is_refused_with_the_estimate_and_the_way_out():
    with pytest.raises(ConfigError, match=r"200000000 steps need 2\d\d GiB.*log_period_s"):
        check_run_size(200_000_000, 1, available=16 * 2**30)
    check_run_size(200_000_000, 1, available=None)  # unknown memory: not refused
    check_run_size(20_000, 1, available=16 * 2**30)


def test_log_stride_logs_every_kth_row_of_the_same_run():
    base = {"simulation.t0_s": 95.0, "simulation.duration_s": 1.0}
    every = simulate("A", overrides=base)
    strided = simulate("A", overrides={**base, "simulation.log_period_s": 0.01})
    assert strided["time"].size == 101
    np.testing.assert_allclose(strided["time"], np.arange(101) * 0.01, atol=1e-12)
    for name in every.signals:  # the same computation, only fewer rows kept: bit for bit
        np.testing.assert_array_equal(strided[name], every[name][::10], err_msg=name)
    assert strided.metrics["log_period_s"] == pytest.approx(0.01)
    assert strided.metrics["min_h_m2"] >= every.metrics["min_h_m2"]


def test_log_stride_keeps_the_last_step_of_a_run_that_ends_early():
    base = {"simulation.t0_s": 95.0, "simulation.profile": "improved", "simulation.noise": "none"}
    every = simulate("A", overrides=base)
    strided = simulate("A", overrides={**base, "simulation.log_period_s": 0.007})
    assert every.status == strided.status == "landed"
    n = every["time"].size
    assert (n - 1) % 7 != 0  # the contact step is not on the stride ...
    assert strided["time"][-1] == every["time"][-1]  # ... and is logged all the same
    np.testing.assert_array_equal(strided["position"][:-1], every["position"][:-1:7])


# ---------------------------------------------------------------------------------------------
# Numerical failures inside the loop are outcomes
# ---------------------------------------------------------------------------------------------


def test_zero_quaternion_norm_ends_the_run_diverged_not_raising():
    cfg = load_scenario("A", {"simulation.t0_s": 95.0, "simulation.noise": "none"})
    loop = build_loop(cfg, 95.0, False)
    noise = np.zeros((11, 5))
    x0 = initial_state(cfg, loop, noise[0])
    x0[loop.state_slice("quaternion")] = 0.0
    log = np.zeros((12, SIGNAL_SIZE))
    n_logged, code = loop.integrate(loop.new_carry(x0), noise, 1e-3, 10, log, 1)
    assert code == RUN_DIVERGED and n_logged >= 1


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan, -np.nan])
@pytest.mark.parametrize("where", [0, 1, 2, 3, 7, 8, 161, 162])
def test_finite_check_of_the_state_agrees_with_numpy(bad, where):
    """The integrator's check of the state (integer bits, vectorised) says what np.isfinite
    says, next to the extremes of the finite numbers (the largest, the smallest subnormal, -0)."""
    from shipland.framework.runtime import finite_all as _finite

    rng = np.random.default_rng(where)
    v = rng.normal(size=163) * 10.0 ** rng.integers(-300, 300, size=163)
    v[[5, 6, 9]] = [np.finfo(float).max, -np.finfo(float).max, 5e-324]
    v[10] = -0.0
    assert _finite(v) and np.isfinite(v).all()
    v[where] = bad
    assert not _finite(v)
    assert not _finite(v[:where + 1]) and _finite(v[:where])


def test_zero_thrust_vector_gives_nan_not_an_exception():
    from shipland.control.attitude import command_attitude

    assert not np.all(np.isfinite(command_attitude(np.zeros(3))))


def test_runaway_reason_names_the_limit():
    result = simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.duration_s": 2.0,
                                      "simulation.divergence_distance_m": 4.0})
    assert result.status == "diverged"
    assert "divergence_distance_m" in result.message


# ---------------------------------------------------------------------------------------------
# A configuration object runs exactly as it reads
# ---------------------------------------------------------------------------------------------


def test_nested_edit_of_a_loaded_config_is_used():
    cfg = load_scenario("A")
    cfg.simulation.t0_s = 95.0
    cfg.simulation.duration_s = 0.5
    cfg.helicopter.inertia_kgm2[0] = 0.2  # edited in place, not assigned
    result = simulate(cfg)
    assert result.metrics["t0_s"] == 95.0 and result.metrics["t0_source"] == "fixed"
    assert result["time"][-1] == pytest.approx(0.5)
    assert result.config.helicopter.inertia_kgm2 == [0.2, 0.3, 0.31]
    assert load_scenario(cfg) == cfg


def test_profile_switch_of_a_config_object_still_drops_the_old_presets():
    improved = load_scenario("A", {"simulation.profile": "improved"})
    assert load_scenario(improved) == improved
    assert load_scenario(improved, {"simulation.profile": "paper"}) == load_scenario("A")


# ---------------------------------------------------------------------------------------------
# The predictor refuses a scan that would take hours (and crashed OpenBLAS)
# ---------------------------------------------------------------------------------------------


def test_order_scan_too_large_is_refused_before_any_allocation():
    samples = np.sin(0.1 * np.arange(3 * MAX_SCAN_ORDER + 3))
    with pytest.raises(PredictionError, match=f"at most {MAX_SCAN_ORDER}"):
        fit_ar(samples)


def test_schema_refuses_the_prediction_that_crashed_the_interpreter():
    with pytest.raises(ConfigError, match="prediction.search_limit_s"):
        load_scenario("A", {"prediction.sample_period_s": 0.001})


# ---------------------------------------------------------------------------------------------
# numba's disk cache is keyed by every source that can change compiled code
# ---------------------------------------------------------------------------------------------

PACKAGE = Path(shipland.__file__).parent
COMPILED_MARKERS = re.compile(r"@kernel|@compiled|njit|register_jitable|_inline_kernel")


def test_python_only_parts_hold_no_compiled_code():
    """The parts left out of the cache key must stay free of compiled code."""
    for part in PYTHON_ONLY:
        for path in [PACKAGE / part] if part.endswith(".py") else (PACKAGE / part).rglob("*.py"):
            if path.exists():
                assert not COMPILED_MARKERS.search(path.read_text()), path
    sources = {p.relative_to(PACKAGE).as_posix() for p in compiled_sources()}
    assert {"sim/wiring.py", "sim/layout.py", "numerics/qp.py", "jit.py",
            "framework/diagram.py"} <= sources
    assert not any(s.startswith(("campaign/", "config/")) for s in sources)


def test_source_digest_changes_with_any_compiled_source(tmp_path):
    copy = tmp_path / "shipland"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = source_digest(copy)
    assert before == source_digest(PACKAGE)
    layout = copy / "sim" / "layout.py"  # a module of constants, no kernel of its own
    layout.write_text(layout.read_text() + "\n# edited\n")
    assert source_digest(copy) != before
    (copy / "cli" / "main.py").write_text("# edited\n")  # Python-only: same compiled code
    (copy / "sim" / "layout.py").write_text(layout.read_text().removesuffix("\n# edited\n"))
    assert source_digest(copy) == before


def test_cache_folder_is_named_by_the_digest_and_old_ones_are_pruned(tmp_path, monkeypatch):
    import numba

    monkeypatch.setattr(numba.config, "CACHE_DIR", numba.config.CACHE_DIR)
    for i in range(6):
        (tmp_path / f"src-old{i}").mkdir()
    folder = configure_cache(tmp_path)
    assert folder.name == f"src-{source_digest()[:16]}"
    assert numba.config.CACHE_DIR == str(folder)
    left = sorted(p.name for p in tmp_path.iterdir())
    assert folder.name in left and len(left) == 4  # the current one and three older ones


def test_metrics_json_is_strict(tmp_path):
    result = simulate("A", overrides={"simulation.t0_s": 0.0, "simulation.duration_s": 0.01,
                                      "helicopter.initial_position_m": [-3.0, 3.0, 0.0]})
    path = result.save_metrics(tmp_path / "metrics.json")
    json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"{c} in metrics.json"))
