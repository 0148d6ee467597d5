"""Monte Carlo campaigns: seeds per run index, executors give identical rows, interruption and
resume, failed runs, summary and figures, CLI errors; damaged folders, the folder lock, dying
workers, lazy task drawing, single-threaded BLAS in workers, strict JSON."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.dataset as ds
import pyarrow.parquet as pq
import pytest
from matplotlib.figure import Figure

from shipland.campaign import CampaignError, CampaignStore, parse_vary, run_campaign, sample_run
from shipland.campaign.runner import auto_chunk_size, build_manifest
from shipland.campaign.sampling import DISTURBANCE_DRAWS
from shipland.campaign.summary import landing_points_figure
from shipland.cli import main
from shipland.config import ConfigError, load_scenario
from shipland.sim.result import RunStatus

N = 8
MASTER = 20240607
# 10 s of landing (5000 steps) so that the 10 s landing point exists; a run takes ~0.1 s.
FAST = {"simulation.t0_s": 95.0, "simulation.duration_s": 10.0, "simulation.dt_s": 0.002}
VARY = ["helicopter.mass_kg=uniform(7.2,7.6)",
        "helicopter.initial_position_m[2]=uniform(-4.2,-3.8)"]
CLI_FAST = ["--t0", "95", "--duration", "10", "--dt", "0.002"]
TIMING_COLUMNS = {"wall_time_s"}


def _campaign(out_dir: Path, **kwargs):
    options = dict(overrides=FAST, vary=VARY, master_seed=MASTER, progress=False, plots=False)
    options.update(kwargs)
    return run_campaign("A", N, out_dir=out_dir, **options)


def assert_same_rows(a: pa.Table, b: pa.Table) -> None:
    """Bit-identical values, column by column, after sorting by index (timing excluded)."""
    a, b = a.sort_by("index"), b.sort_by("index")
    if "error" in a.column_names and "error" in b.column_names:  # a failed run says why first
        errors = {e for e in a.column("error").to_pylist() + b.column("error").to_pylist() if e}
        assert not errors, sorted(errors)[:3]
    names = [n for n in a.column_names if n not in TIMING_COLUMNS]
    assert sorted(names) == sorted(n for n in b.column_names if n not in TIMING_COLUMNS)
    for name in names:
        x, y = a.column(name).to_pylist(), b.column(name).to_pylist()
        if pa.types.is_floating(a.schema.field(name).type):
            x, y = (np.array([np.nan if v is None else v for v in z], dtype=float) for z in (x, y))
            np.testing.assert_array_equal(x, y, err_msg=name)
        else:
            assert x == y, name


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The campaign run in this process, one run after the other."""
    # parts of 3 rows, never cut by the time flush however slow the machine
    return _campaign(tmp_path_factory.mktemp("serial"), workers=0, plots=True, batch_size=3,
                     flush_s=1e9)


# --- seeds and sampling -------------------------------------------------------------------------

def _expected_draws(master: int, n: int, index: int) -> dict:
    """Run ``index``'s draws as docs/paper-corrections.md §11 and the sampling docstring say, from
    spawn(n)."""
    rng = np.random.default_rng(np.random.SeedSequence(master).spawn(n)[index])
    out = {"noise_seed": int(rng.integers(2**63 - 1))}
    for name, low, high in DISTURBANCE_DRAWS:
        out[f"disturbance.{name}"] = rng.uniform(low, high, size=3)
    out["helicopter.mass_kg"] = rng.uniform(7.2, 7.6)
    out["helicopter.initial_position_m.z"] = rng.uniform(-4.2, -3.8)
    return out


def test_disturbance_ranges_are_the_papers():
    ranges = dict((name, (low, high)) for name, low, high in DISTURBANCE_DRAWS)
    assert ranges["force_sin_amplitude_mps2"] == ranges["force_cos_amplitude_mps2"] == (-0.5, 0.5)
    assert ranges["torque_sin_amplitude_nm"] == ranges["torque_cos_amplitude_nm"] == (-0.05, 0.05)
    for name in ranges:
        if "frequency" in name:
            assert ranges[name] == (0.0, 1.0)
    base = load_scenario("B", FAST)
    draws = np.array([sample_run(i, 3, base)["disturbance.force_sin_amplitude_mps2"]
                      for i in range(2000)])
    assert draws.min() >= -0.5 and draws.max() <= 0.5
    assert abs(draws.mean()) < 0.03 and draws.std() == pytest.approx(1 / np.sqrt(12), rel=0.05)
    assert "disturbance.scale" not in sample_run(0, 3, base)  # B's x1.5 applies in the sim


def test_run_draws_equal_spawned_stream_independent_of_n(reference):
    base = load_scenario("A", FAST)
    specs = [parse_vary(v, base) for v in VARY]
    table = reference.table.sort_by("index")
    for n in (N, N + 5):
        for i in range(N):
            expected = _expected_draws(MASTER, n, i)
            drawn = sample_run(i, MASTER, base, specs)
            assert drawn["simulation.seed"] == expected["noise_seed"]
            assert drawn["helicopter.mass_kg"] == expected["helicopter.mass_kg"]
            for name, _, _ in DISTURBANCE_DRAWS:
                np.testing.assert_array_equal(drawn[f"disturbance.{name}"],
                                              expected[f"disturbance.{name}"])
    for i in range(N):
        expected = _expected_draws(MASTER, N, i)
        row = {k: v[i] for k, v in table.to_pydict().items()}
        assert row["index"] == i and row["seed_entropy"] == MASTER
        assert row["noise_seed"] == row["seed"] == expected["noise_seed"]
        assert row["helicopter.mass_kg"] == expected["helicopter.mass_kg"]
        assert row["helicopter.initial_position_m.z"] == expected["helicopter.initial_position_m.z"]
        assert row["helicopter.initial_position_m.x"] == -3.0  # other components kept
        for c, axis in enumerate("xyz"):
            assert row[f"disturbance.torque_cos_frequency_radps.{axis}"] == \
                expected["disturbance.torque_cos_frequency_radps"][c]


def test_vary_forms():
    base = load_scenario("A", FAST)
    offset = parse_vary("helicopter.initial_position_m=offset_uniform(-1,1)", base)
    scale = parse_vary("helicopter.inertia_kgm2=scale_uniform(0.9,1.1)", base)
    choice = parse_vary("simulation.noise=choice(paper,centered)", base)
    normal = parse_vary("controller.safety.k1=normal(10, 1)", base)
    for i in range(20):
        drawn = sample_run(i, 1, base, [offset, scale, choice, normal], random_disturbance=False)
        assert set(drawn) == {"simulation.seed", "helicopter.initial_position_m",
                              "helicopter.inertia_kgm2", "simulation.noise",
                              "controller.safety.k1"}
        assert isinstance(drawn["controller.safety.k1"], float)
        delta = np.subtract(drawn["helicopter.initial_position_m"], [-3.0, 3.0, -4.0])
        assert np.all(np.abs(delta) <= 1) and len(set(delta)) == 3  # one draw per component
        ratio = np.divide(drawn["helicopter.inertia_kgm2"], [0.16, 0.3, 0.31])
        assert np.all((ratio >= 0.9) & (ratio <= 1.1))
        assert drawn["simulation.noise"] in ("paper", "centered")
    picks = {sample_run(i, 1, base, [parse_vary("simulation.t0_s=choice(95,100)", base)],
                        random_disturbance=False)["simulation.t0_s"] for i in range(30)}
    assert picks == {95.0, 100.0} and all(isinstance(p, float) for p in picks)


@pytest.mark.parametrize("text, names", [
    ("helicopter.mass=uniform(1,2)", "helicopter.mass"),
    ("helicopter.mass_kg=uniform(1)", "helicopter.mass_kg"),
    ("helicopter.mass_kg=beta(1,2)", "beta"),
    ("helicopter.mass_kg:uniform(1,2)", "helicopter.mass_kg"),
    ("helicopter.mass_kg=uniform(a,b)", "helicopter.mass_kg"),
    ("helicopter=normal(0,1)", "helicopter"),
    ("simulation.noise=uniform(0,1)", "simulation.noise"),
    ("simulation.noise=choice(paper,loud)", "loud"),
    ("helicopter.initial_position_m[3]=uniform(0,1)", "helicopter.initial_position_m"),
    ("simulation.seed=choice(1,2)", "simulation.seed"),
])
def test_bad_vary_is_one_line_config_error(text, names):
    with pytest.raises(ConfigError) as info:
        parse_vary(text, load_scenario("A"))
    message = str(info.value)
    assert "\n" not in message and names in message and "uniform(a,b)" in message


def test_cli_bad_vary_exits_2_with_one_line(tmp_path, capsys):
    out = tmp_path / "c"
    code = main(["campaign", "A", "--runs", "3", *CLI_FAST, "--out", str(out),
                 "--vary", "helicopter.mass_kg=uniform(7)"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "helicopter.mass_kg" in err and "choice(" in err
    assert not out.exists()


def test_auto_chunks_keep_workers_busy():
    assert auto_chunk_size(8, 2) == 1
    assert auto_chunk_size(1000, 4) == 8
    assert auto_chunk_size(0, 4) == 1


# --- executors ----------------------------------------------------------------------------------

def test_rows_identical_on_1_and_2_workers_and_dask(reference, tmp_path):
    from dask.distributed import LocalCluster

    one = _campaign(tmp_path / "one", workers=1, chunk_size=1)
    assert one.summary["timing"]["executor"] == "local"
    assert_same_rows(reference.table, one.table)
    two = _campaign(tmp_path / "two", workers=2, chunk_size=3)
    assert two.summary["timing"]["workers"] == 2
    assert_same_rows(reference.table, two.table)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        dask = _campaign(tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert dask.summary["timing"]["executor"] == "dask"
    assert dask.summary["timing"]["workers"] == 2
    assert_same_rows(reference.table, dask.table)
    assert reference.table.num_rows == N
    assert sorted(reference.table.column("index").to_pylist()) == list(range(N))


# --- interruption and resume --------------------------------------------------------------------

def _cli_args(out: Path, *extra: str) -> list[str]:
    """``shipland`` arguments of the campaign of :func:`_campaign`."""
    return ["campaign", "A", "--runs", str(N), "--seed", str(MASTER), *CLI_FAST, "--out",
            str(out), "--no-plots", "--no-progress", *[a for v in VARY for a in ("--vary", v)],
            *extra]


def _cli_command(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-c", "import sys; from shipland.cli import main; sys.exit(main())",
            *_cli_args(out, *extra)]


def test_killed_campaign_resumes_to_the_same_rows(reference, tmp_path):
    out = tmp_path / "killed"
    store = CampaignStore(out)
    proc = subprocess.Popen(
        _cli_command(out, "--workers", "1", "--chunk-size", "1", "--batch-size", "1"),
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 120
    try:
        while not store.part_paths() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.005)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its worker process
        proc.wait()
    written = len(store.part_paths())
    assert 0 < written < N, f"{written} parts when killed: {proc.stderr.read().decode()[-500:]}"
    assert len(store.done_indices()) == written

    result = subprocess.run(_cli_command(out, "--workers", "0", "--resume"),
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    table = store.read_table()
    index = table.column("index").to_pylist()
    assert len(index) == N and sorted(index) == list(range(N))
    assert sum(pq.read_metadata(p).num_rows for p in store.part_paths()) == N  # none twice
    assert_same_rows(reference.table, table)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rows"] == N and summary["timing"]["runs"] == N - written


def test_terminated_campaign_stops_its_workers_and_keeps_its_rows(reference, tmp_path):
    """SIGTERM to ``shipland campaign`` (a batch system's stop, ``kill``) stops it as Ctrl-C
    does: its worker processes end with it instead of running on through their chunks, the
    rows written are kept, the exit status is 143, and ``--resume`` finishes the same rows."""
    import psutil

    out = tmp_path / "terminated"
    store = CampaignStore(out)
    proc = subprocess.Popen(
        _cli_command(out, "--workers", "2", "--chunk-size", "1", "--batch-size", "1"),
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    parent = psutil.Process(proc.pid)
    deadline = time.monotonic() + 120
    while not store.part_paths() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.005)
    workers = parent.children(recursive=True)
    assert proc.poll() is None and workers, proc.stderr.read().decode()[-500:]
    proc.send_signal(signal.SIGTERM)
    code = proc.wait(timeout=60)
    _, alive = psutil.wait_procs(workers, timeout=10)
    for leftover in alive:  # do not leave them to the next test (they hold stderr), but fail
        leftover.kill()
    stderr = proc.stderr.read().decode()
    assert code == 128 + signal.SIGTERM, stderr
    assert stderr.strip().splitlines()[-1] == "shipland: terminated", stderr
    assert not alive, f"{len(alive)} worker processes outlived the campaign"
    written = len(store.done_indices())
    assert 0 < written < N

    result = subprocess.run(_cli_command(out, "--workers", "0", "--resume"),
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert_same_rows(reference.table, store.read_table())


def test_resume_checks_the_manifest(reference, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(reference.out_dir, out)
    with pytest.raises(CampaignError, match="already holds a campaign.*--resume"):
        _campaign(out, workers=0)
    with pytest.raises(CampaignError, match="master seed"):
        _campaign(out, workers=0, resume=True, master_seed=MASTER + 1)
    with pytest.raises(CampaignError, match="number of runs"):  # it may grow, not shrink
        run_campaign("A", N - 1, out_dir=out, overrides=FAST, vary=VARY, master_seed=MASTER,
                     workers=0, resume=True, progress=False, plots=False)
    with pytest.raises(CampaignError, match="configuration"):
        _campaign(out, workers=0, resume=True, overrides={**FAST, "helicopter.mass_kg": 7.0})
    with pytest.raises(CampaignError, match="--vary"):
        _campaign(out, workers=0, resume=True, vary=VARY[:1])
    again = _campaign(out, workers=0, resume=True)  # nothing left to run
    assert again.summary["timing"]["runs"] == 0
    assert_same_rows(reference.table, again.table)
    code = main(["campaign", "A", "--runs", str(N), *CLI_FAST, "--out", str(out)])
    assert code == 2


def test_resume_with_more_runs_grows_the_campaign_to_the_same_rows(reference, tmp_path, capsys):
    """``--resume --runs M`` on a folder of N < M runs runs only the M - N new ones: the rows
    are those of the M-run campaign, the first N untouched, and the manifest says M."""
    out = tmp_path / "grown"
    run_campaign(
        "A", N - 3, out_dir=out, overrides=FAST, vary=VARY, master_seed=MASTER, workers=0,
        progress=False, plots=False)
    first = CampaignStore(out).read_table()
    grown = _campaign(out, workers=0, resume=True)
    assert grown.summary["timing"]["runs"] == 3
    assert f"grows from {N - 3} to {N} runs" in capsys.readouterr().err
    assert_same_rows(reference.table, grown.table)
    assert_same_rows(first, grown.table.filter(pc.less(grown.table["index"], N - 3)))
    assert json.loads((out / "campaign.json").read_text())["runs"] == N
    again = _campaign(out, workers=0, resume=True)  # now the folder is the N-run campaign
    assert again.summary["timing"]["runs"] == 0


def _config_without(config: dict, dotted: str) -> dict:
    """``config`` without the field ``dotted`` (as a campaign begun before it existed)."""
    out = json.loads(json.dumps(config))
    node = out
    *parents, last = dotted.split(".")
    for part in parents:
        node = node[part]
    del node[last]
    return out


def test_resume_of_a_campaign_begun_before_a_field_was_added(reference, tmp_path, capsys):
    """A campaign whose stored configuration lacks fields added since resumes when their
    defaults are what the run asks for (they keep what it computed), and the folder's
    manifest then holds the configuration as read now; a value other than the default, or a
    field this shipland does not know, is another campaign."""
    added = ("controller.estimator.full_rate_height_m",
             "controller.estimator.height_time_constant_s")
    old = tmp_path / "old"
    shutil.copytree(reference.out_dir, old)
    manifest = json.loads((old / "campaign.json").read_text())
    config = manifest["config"]
    for dotted in added:
        config = _config_without(config, dotted)
    from shipland.campaign.store import config_digest

    unknown = json.loads(json.dumps(config))
    unknown["controller"]["estimator"]["a_field_since_removed"] = 1.0
    (old / "campaign.json").write_text(json.dumps(
        {**manifest, "config": config, "config_sha256": config_digest(config)}))
    other = tmp_path / "other"
    shutil.copytree(old, other)
    with pytest.raises(CampaignError, match="configuration"):  # not the new field's default
        _campaign(other, workers=0, resume=True,
                  overrides={**FAST, "controller.estimator.full_rate_height_m": 2.0})
    removed = tmp_path / "removed"
    shutil.copytree(old, removed)
    (removed / "campaign.json").write_text(json.dumps(
        {**manifest, "config": unknown, "config_sha256": config_digest(unknown)}))
    with pytest.raises(CampaignError, match="configuration"):
        _campaign(removed, workers=0, resume=True)
    capsys.readouterr()
    again = _campaign(old, workers=0, resume=True)  # nothing left to run
    assert again.summary["timing"]["runs"] == 0
    assert f"configuration field(s) were added ({', '.join(added)})" in capsys.readouterr().err
    assert_same_rows(reference.table, again.table)
    assert json.loads((old / "campaign.json").read_text())["config_sha256"] == \
        manifest["config_sha256"]
    assert json.loads((other / "campaign.json").read_text())["config_sha256"] != \
        manifest["config_sha256"]  # a refused resume leaves the folder as it was


def test_folder_with_manifest_but_no_rows_is_reused(tmp_path):
    base = load_scenario("A", FAST)
    manifest = build_manifest("A", base, FAST, [], MASTER, N, True)
    store = CampaignStore(tmp_path / "c")
    store.prepare(manifest, resume=False)  # e.g. the scheduler could not be reached
    store.prepare(manifest, resume=False)
    with pytest.raises(CampaignError, match="already holds a campaign"):
        store.prepare({**manifest, "master_seed": 1}, resume=False)


@pytest.mark.slow
def test_fig18_campaign_at_paper_settings(tmp_path):
    """Scenario B, 20 s at 1 ms, t0 = 130 s, through the CLI on all cores."""
    out = tmp_path / "fig18"
    code = main(["campaign", "B", "--runs", "40", "--t0", "130", "--seed", "18", "--out", str(out),
                 "--no-progress"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rows"] == 40 and summary["status_counts"]["failed"] == 0
    assert summary["landing_error_10s_m"]["count"] == 40
    assert summary["inside_square"]["of"] == 40
    assert (out / "landing_points.png").is_file()


def test_the_campaign_goals_are_checked_on_seeds_never_used_for_tuning():
    from shipland.config.profiles import (
        HELD_OUT_MASTER_SEEDS,
        TUNING_MASTER_SEEDS,
        TUNING_RUN_SEEDS,
    )

    assert HELD_OUT_MASTER_SEEDS and not set(HELD_OUT_MASTER_SEEDS) & set(TUNING_MASTER_SEEDS)
    assert not set(HELD_OUT_MASTER_SEEDS) & set(TUNING_RUN_SEEDS)


@pytest.mark.slow
@pytest.mark.parametrize("scenario, t0, seed", [("A", "95", 7), ("B", "130", 11)])
def test_improved_profile_campaign_meets_the_goals(tmp_path, scenario, t0, seed):
    """The improved profile's Monte Carlo goals on held-out master seeds (never used to tune
    it, ``config.profiles.HELD_OUT_MASTER_SEEDS``): h >= 0 in at least 99 % of 200 runs, and
    every run touches down within 5 cm at <= 0.5 m/s within 15 s (paper noise, random
    disturbances, the gimbal camera)."""
    from shipland.config.profiles import HELD_OUT_MASTER_SEEDS

    assert seed in HELD_OUT_MASTER_SEEDS
    out = tmp_path / scenario
    code = main(["campaign", scenario, "--runs", "200", "--t0", t0, "--profile", "improved",
                 "--seed", str(seed), "--out", str(out), "--no-progress", "--no-plots"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["h_nonnegative"]["fraction"] >= 0.99
    assert summary["touchdown_goals"]["count"] == 200


@pytest.mark.slow
@pytest.mark.parametrize("scenario, t0, seed", [("A", "95", 7), ("B", "130", 11)])
def test_the_improved_controller_through_the_interface_meets_the_same_goals(tmp_path, scenario,
                                                                            t0, seed):
    """Issue #28: the improved controller flown through the Python interface (its reference
    implementation, ``shipland.control.reference``) meets the goals of
    :func:`test_improved_profile_campaign_meets_the_goals` on the same held-out master seeds."""
    from shipland.config.profiles import HELD_OUT_MASTER_SEEDS

    assert seed in HELD_OUT_MASTER_SEEDS
    out = tmp_path / scenario
    code = main(["campaign", scenario, "--runs", "200", "--t0", t0, "--profile", "improved",
                 "--controller", "shipland.control.reference:ImprovedController",
                 "--seed", str(seed), "--out", str(out), "--no-progress", "--no-plots",
                 "--no-report"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status_counts"]["landed"] == 200
    assert summary["h_nonnegative"]["fraction"] >= 0.99
    assert summary["touchdown_goals"]["count"] == 200


def _assert_body_fixed_campaign_meets_the_goals(out, scenario, t0, seed, *extra):
    """The goals of issue #15 for a 200-run campaign of the improved profile with the
    body-fixed camera (``extra``: more CLI arguments) on held-out master seed ``seed``."""
    from shipland.config.profiles import HELD_OUT_MASTER_SEEDS

    assert seed in HELD_OUT_MASTER_SEEDS
    code = main(["campaign", scenario, "--runs", "200", "--t0", t0, "--profile", "improved",
                 "--camera", "strapdown", *extra, "--seed", str(seed), "--out", str(out),
                 "--no-progress", "--no-plots", "--no-report"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["h_nonnegative"]["fraction"] >= 0.99
    assert summary["touchdown_goals"]["count"] >= 198
    table = pq.read_table(sorted((out / "runs").glob("*.parquet"))).to_pandas()
    assert len(table) == 200
    assert (table["thrust_margin"] >= -1e-12).all()
    assert (table["tilt_margin_deg"] >= -1e-9).all()
    assert (table["peak_torque_demand_nm"] <= 20.0).all()


@pytest.mark.slow
@pytest.mark.parametrize("scenario, t0, seed", [("A", "95", 7), ("B", "130", 11)])
def test_body_fixed_camera_campaign_meets_the_goals(tmp_path, scenario, t0, seed):
    """Issue #15 on held-out master seeds: the improved profile with a body-fixed camera
    (circular view, its preset) keeps h_c >= 0 at every step and touches down within 5 cm at
    <= 0.5 m/s within 15 s in at least 99 % of 200 runs, with the passed-on command within its
    thrust and tilt limits and the torque demand within the plant's limit in every run."""
    _assert_body_fixed_campaign_meets_the_goals(tmp_path / scenario, scenario, t0, seed)


@pytest.mark.slow
@pytest.mark.parametrize("scenario, t0, seed", [("A", "95", 7), ("B", "130", 11),
                                                ("B", "130", 101)])
def test_body_fixed_rectangular_sensor_campaign_meets_the_goals(tmp_path, scenario, t0, seed):
    """Issue #15, the rectangular 4:3 sensor (``camera.fov_shape = "rectangle"``, 6 x 4.5 mm)
    on held-out master seeds: the improved profile with a body-fixed camera (its preset: the
    command at the length closest to U, the descent committed in the last 3 cm) keeps h_c >= 0
    at every step and touches down within 5 cm at <= 0.5 m/s within 15 s in at least 99 % of
    200 runs, with the passed-on command within its thrust and tilt limits and the torque
    demand within the plant's limit in every run. B seed 101 gave 195/200 before."""
    _assert_body_fixed_campaign_meets_the_goals(tmp_path / scenario, scenario, t0, seed,
                                                "--set", "camera.fov_shape=rectangle")


@pytest.mark.slow
@pytest.mark.parametrize("scenario, t0, seed", [("A", "95", 7), ("B", "130", 11),
                                                ("SS4", None, 101)])
def test_body_fixed_rendered_camera_campaign_meets_the_ideal_camera_s_goals(tmp_path, scenario,
                                                                            t0, seed):
    """Issue #32, reduced to 40 runs on held-out master seeds: the improved profile with the
    body-fixed camera and the rendered image at 30 Hz with 30 ms of latency meets the touchdown
    goals in as many runs as the ideal camera at the same rate and latency on the same seeds,
    but one at most; in A in every run. In A and B the detector finds the marker in at least
    99 % of each run's frames; in SS4 in at least half of the runs, because there the gusts push
    the target to the rim of the view (h just below 0 with the ideal camera too), where the
    detector's edge margin loses it: measured on these runs (the first 40 of the campaigns of
    docs/results.md), goals A 40 / 40 against the ideal camera's 40, B 40 against 37, SS4 39
    against 38, detection below 99 % in six SS4 runs, 15 % in the one that came down 60 cm off
    the spot at 2.3 m/s."""
    from shipland.config.profiles import HELD_OUT_MASTER_SEEDS

    assert seed in HELD_OUT_MASTER_SEEDS
    counts = {}
    for perception in ("ideal", "rendered"):
        out = tmp_path / perception
        args = ["campaign", scenario, "--runs", "40", "--profile", "improved", "--camera",
                "strapdown", "--seed", str(seed), "--set", "camera.frame_rate_hz=30",
                "--set", "camera.latency_s=0.03", "--set", f"camera.perception={perception}",
                "--out", str(out), "--no-progress", "--no-plots", "--no-report"]
        if t0 is not None:
            args += ["--t0", t0]
        assert main(args) == 0
        counts[perception] = json.loads((out / "summary.json").read_text())["touchdown_goals"]
    assert counts["rendered"]["count"] >= counts["ideal"]["count"] - 1
    if scenario == "A":
        assert counts["rendered"]["count"] == 40
    table = pq.read_table(sorted((tmp_path / "rendered" / "runs").glob("*.parquet")))
    detected = sorted(table.column("perception.detected_fraction").to_pylist())
    assert len(detected) == 40
    assert (detected[20] if scenario == "SS4" else detected[0]) >= 0.99
    assert "missed_deck" not in table.column("status").to_pylist()


def test_a_campaign_of_a_camera_with_latency_warms_its_loop():
    """The loop a campaign compiles before its runs is that of a short run of the scenario, and
    a camera's latency must be shorter than a run: with a duration of 4 ms a campaign at 30 ms
    of latency was refused before its first run (``camera.latency_s ... is not shorter than
    simulation.duration_s = 0.004 s``)."""
    from shipland.config.loader import load_scenario
    from shipland.sim.simulate import warm_loop

    warm_loop(load_scenario("A", {"camera.frame_rate_hz": 30.0, "camera.latency_s": 0.03}))


# --- failures, summary, figures -----------------------------------------------------------------

def test_failing_runs_are_recorded_and_the_others_complete(tmp_path):
    """A sampled mass <= 0 makes ``simulate`` raise (schema validation inside the worker)."""
    result = run_campaign("A", N, out_dir=tmp_path / "f", overrides=FAST, master_seed=5,
                          vary=["helicopter.mass_kg=uniform(-7.4,7.4)"], workers=1,
                          chunk_size=N, batch_size=1, progress=False, plots=False)
    rows = result.table.sort_by("index").to_pylist()
    assert len(rows) == N
    assert rows[0]["status"] == "failed"  # so the first part holds a failed run only
    for part in CampaignStore(result.out_dir).part_paths():  # and it fixed the types anyway
        assert pq.read_schema(part).equals(result.table.schema)
    failed = [r for r in rows if r["helicopter.mass_kg"] <= 0]
    ok = [r for r in rows if r["helicopter.mass_kg"] > 0]
    assert failed and ok
    for row in failed:
        assert row["status"] == "failed"
        # the schema's own error (a ConfigError), named with the field
        assert "helicopter.mass_kg" in row["error"]
        assert row["error"].startswith("ScenarioValidationError:")
        assert row["min_h_m2"] is None and row["noise_seed"] is not None
    for row in ok:
        assert row["error"] is None and row["status"] in set(RunStatus)
        assert row["min_h_m2"] is not None
    assert result.summary["status_counts"]["failed"] == len(failed)


def test_summary_matches_the_rows(reference):
    summary = json.loads((reference.out_dir / "summary.json").read_text())
    assert summary == json.loads(json.dumps(reference.summary))
    rows = reference.table.to_pylist()
    assert sum(summary["status_counts"].values()) == N
    x = np.array([r["landing_point_10s_m.x"] for r in rows])
    y = np.array([r["landing_point_10s_m.y"] for r in rows])
    error = np.hypot(x, y)
    stats = summary["landing_error_10s_m"]
    assert stats["count"] == N
    assert stats["mean"] == pytest.approx(error.mean())
    assert stats["max"] == pytest.approx(error.max())
    assert stats["p50"] == pytest.approx(np.median(error))
    inside = np.sum((np.abs(x) <= 0.1) & (np.abs(y) <= 0.1))
    assert summary["inside_square"] == {"side_m": 0.2, "count": int(inside), "of": N,
                                        "fraction": inside / N}
    min_h = np.array([r["min_h_m2"] for r in rows])
    assert summary["h_nonnegative"]["fraction"] == pytest.approx(np.mean(min_h >= 0))
    contact = [r["contact.position_error_m"] for r in rows if r["contact"]]
    assert all((r["contact.time_s"] is not None) == r["contact"] for r in rows)
    assert summary["contact_error_m"]["count"] == len(contact)
    met = [r for r in rows if r["contact"] and r["contact.position_error_m"] <= 0.05
           and abs(r["contact.vertical_speed_mps"]) <= 0.5 and r["contact.time_s"] <= 15.0]
    goals = summary["touchdown_goals"]
    assert (goals["count"], goals["of"]) == (len(met), N)
    times = [r["contact.time_s"] for r in rows if r["contact"]]
    assert summary["contact_time_s"]["max"] == (pytest.approx(max(times)) if times else None)
    margins = np.array([r["thrust_margin"] for r in rows])
    assert summary["thrust_margin"]["near_limit"] == int(np.sum(margins < 0.05))
    assert summary["thrust_margin"]["statistics"]["min"] == pytest.approx(margins.min())
    peaks = np.array([r["peak_thrust_demand_n"] for r in rows])
    np.testing.assert_allclose(margins, 1.0 - peaks / 85.0, rtol=1e-12)
    timing = summary["timing"]
    assert timing["runs"] == N and timing["runs_per_second"] > 0
    for name in ("landing_points.png", "landing_error_hist.png", "min_h_hist.png"):
        assert (reference.out_dir / name).read_bytes()[:4] == b"\x89PNG"
    assert isinstance(landing_points_figure(reference.table, 0.1), Figure)


def test_rows_hold_every_metric_as_a_scalar(reference):
    columns = set(reference.table.column_names)
    for name in ("status", "error", "message", "t0_s", "min_h_m2", "final_error_m",
                 "landing_point_10s_m.x", "landing_point_10s_m.y", "landing_point_10s_m.z",
                 "d_hat_rmse_after_3s_mps2.z", "v_hat_rmse_after_1s_mps.x", "contact.time_s",
                 "contact.position_error_m", "peak_thrust_demand_n", "seed", "wall_time_s"):
        assert name in columns, name
    for field in reference.table.schema:  # the predictor's cycles: the one nested column
        assert not pa.types.is_nested(field.type) or field.name == "prediction.predictions", \
            field.name
    for part in CampaignStore(reference.out_dir).part_paths():  # one schema, no null columns
        assert pq.read_schema(part).equals(reference.table.schema)
    assert ds.dataset(reference.out_dir / "runs").to_table().num_rows == N
    manifest = json.loads((reference.out_dir / "campaign.json").read_text())
    assert manifest["runs"] == N and manifest["master_seed"] == MASTER
    assert manifest["vary"] == [parse_vary(v).text for v in VARY]


# --- damaged folders, the folder lock, durable writes ------------------------------------------

def test_damaged_parts_and_session_lines_are_moved_aside_on_resume(reference, tmp_path, capsys):
    out = tmp_path / "damaged"
    shutil.copytree(reference.out_dir, out)
    store = CampaignStore(out)
    parts = store.part_paths()
    assert [pq.read_metadata(p).num_rows for p in parts] == [3, 3, 2]  # batch_size=3
    parts[0].write_bytes(b"")  # zero bytes
    parts[2].write_bytes(parts[2].read_bytes()[:-40])  # cut short: no footer
    good_session = store.sessions_path.read_bytes()
    store.sessions_path.write_bytes(b"\x00\xffgarbled\n" + good_session + b'{"executor": "lo')
    capsys.readouterr()

    result = _campaign(out, workers=0, resume=True)

    stderr = capsys.readouterr().err
    err = [line for line in stderr.splitlines() if "moved to" in line]
    assert len(err) == 3 and "Traceback" not in stderr, stderr  # one line per damaged file
    assert any(str(parts[0]) in line and "0 bytes" in line for line in err)
    assert any(str(parts[2]) in line and "Parquet" in line for line in err)
    assert any(str(store.sessions_path) in line and "2 damaged line(s)" in line for line in err)
    damaged = sorted(p.name for p in (out / "damaged").iterdir())
    assert len(damaged) == 3 and all("." in name for name in damaged)
    assert (out / "damaged" / next(n for n in damaged if n.startswith("part-000000"))
            ).read_bytes() == b""
    assert result.table.num_rows == N
    assert_same_rows(reference.table, result.table)
    assert result.summary["timing"]["runs"] == 5, result.summary  # the two damaged parts' runs
    sessions = [json.loads(line) for line in store.sessions_path.read_text().splitlines()]
    assert len(sessions) == 2 and sessions[0] == json.loads(good_session)  # the good line kept
    assert result.summary["sessions"]["count"] == 2
    assert sum(pq.read_metadata(p).num_rows for p in store.part_paths()) == N


def test_writes_are_fsynced_before_and_after_the_rename(tmp_path, monkeypatch):
    from shipland.campaign.store import write_json

    synced: list[tuple[str, set[str]]] = []
    real_fsync = os.fsync

    def fsync(fd):
        synced.append((os.readlink(f"/proc/self/fd/{fd}"), {p.name for p in tmp_path.rglob("*")}))
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    store = CampaignStore(tmp_path)
    store.runs_dir.mkdir()
    with store.writer(batch_size=1, flush_s=60) as writer:
        writer.add([{"index": 0, "status": "failed"}])
    write_json(tmp_path / "summary.json", {"rows": 1})
    store.append_session({"runs": 1})
    store.append_session({"runs": 2})
    targets = [target for target, _ in synced]
    runs = str(store.runs_dir)
    tmp_part = str(store.runs_dir / ".part-000000.parquet.tmp")
    assert targets == [tmp_part, runs, str(tmp_path / ".summary.json.tmp"), str(tmp_path),
                       str(store.sessions_path), str(tmp_path), str(store.sessions_path)]
    assert "part-000000.parquet" not in synced[0][1]  # the data reach the disk before the rename
    assert "part-000000.parquet" in synced[1][1] and ".part-000000.parquet.tmp" not in synced[1][1]
    assert store.read_sessions() == [{"runs": 1}, {"runs": 2}]


def test_second_campaign_on_a_folder_is_refused_naming_the_pid(tmp_path, capsys):
    out = tmp_path / "locked"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys; from shipland.campaign.store import CampaignStore\n"
         "with CampaignStore(sys.argv[1]).lock():\n    print('locked', flush=True)\n"
         "    sys.stdin.read()", str(out)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        code = main(_cli_args(out, "--workers", "0"))
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1, err
        assert err[0].startswith("shipland: error: ") and str(out) in err[0]
        assert f"pid {holder.pid}" in err[0]
        with pytest.raises(CampaignError, match=f"pid {holder.pid}"):
            _campaign(out, workers=0, resume=True)
        assert sorted(p.name for p in out.iterdir()) == [".lock"]  # nothing written
    finally:
        holder.kill()  # SIGKILL: the kernel releases its lock
        holder.wait()
    first = _campaign(out, workers=0, batch_size=3)
    assert first.table.num_rows == N
    parts = {p: p.read_bytes() for p in CampaignStore(out).part_paths()}
    with CampaignStore(out).lock():  # a campaign of this process holds it: refused as well
        with pytest.raises(CampaignError, match=f"in use by another campaign .pid {os.getpid()}"):
            _campaign(out, workers=0, resume=True, retry_failed=True)
    assert {p: p.read_bytes() for p in CampaignStore(out).part_paths()} == parts
    again = _campaign(out, workers=0, resume=True)
    assert again.summary["timing"]["runs"] == 0
    assert sum(pq.read_metadata(p).num_rows for p in parts) == N  # none lost, none twice


# --- failed and dying runs ----------------------------------------------------------------------

FAILED_INDEX = 2
KILLED_INDEX = 3


def chunk_failing_one_run(base, tasks):
    """Fault-test chunk function: run ``FAILED_INDEX`` fails, the others run normally."""
    from shipland.campaign.executors import run_chunk

    return [(i, {}, "RuntimeError: injected failure") if i == FAILED_INDEX
            else run_chunk(base, [(i, o)])[0] for i, o in tasks]


def chunk_killing_one_run(base, tasks):
    """Fault-test chunk function: the process running ``KILLED_INDEX`` kills itself (SIGKILL,
    as the out-of-memory killer would); the other runs run normally."""
    from shipland.campaign.executors import run_chunk

    if any(i == KILLED_INDEX for i, _ in tasks):
        os.kill(os.getpid(), signal.SIGKILL)
    return run_chunk(base, tasks)


def _without(table: pa.Table, index: int) -> pa.Table:
    return table.filter(pa.compute.not_equal(table.column("index"), index))


def test_retry_failed_runs_again_and_the_new_row_wins(reference, tmp_path, capsys):
    out = tmp_path / "retry"
    first = _campaign(out, workers=0, chunk_fn=chunk_failing_one_run)
    assert first.table.sort_by("index").column("status")[FAILED_INDEX].as_py() == "failed"
    assert first.summary["status_counts"]["failed"] == 1
    plain = _campaign(out, workers=0, resume=True)  # a failed run has a row: not run again
    assert plain.summary["timing"]["runs"] == 0 and plain.summary["status_counts"]["failed"] == 1
    assert main(_cli_args(out, "--workers", "0", "--resume", "--retry-failed")) == 0
    capsys.readouterr()
    store = CampaignStore(out)
    table = store.read_table()
    assert table.num_rows == N and table.column("index").to_pylist() == list(range(N))
    assert_same_rows(reference.table, table)  # the retried row superseded the failed one
    assert sum(pq.read_metadata(p).num_rows for p in store.part_paths()) == N + 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status_counts"]["failed"] == 0 and summary["timing"]["runs"] == 1


def test_killed_worker_becomes_a_failed_row_and_the_campaign_goes_on(reference, tmp_path,
                                                                     capsys):
    result = _campaign(tmp_path / "oom", workers=1, chunk_size=1,
                       chunk_fn=chunk_killing_one_run)
    rows = result.table.sort_by("index").to_pylist()
    assert [r["index"] for r in rows] == list(range(N))
    killed = rows[KILLED_INDEX]
    assert killed["status"] == "failed" and killed["min_h_m2"] is None
    assert killed["error"] == "worker process died: killed by signal 9 (SIGKILL; out of memory?)"
    assert [r["status"] for r in rows].count("failed") == 1
    assert_same_rows(_without(reference.table, KILLED_INDEX),
                     _without(result.table, KILLED_INDEX))
    assert result.summary["status_counts"]["failed"] == 1
    assert "a worker process died" in capsys.readouterr().err


def test_dask_killed_worker_becomes_a_failed_row(reference, tmp_path):
    import dask
    from dask.distributed import Client, LocalCluster
    from threadpoolctl import threadpool_info

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), \
            LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                         dashboard_address=None) as cluster, Client(cluster) as client:
        result = _campaign(tmp_path / "dask", scheduler=client, chunk_size=2,
                           chunk_fn=chunk_killing_one_run)
        client.wait_for_workers(1, timeout=60)  # the last run lost restarted the worker
        infos = client.run(threadpool_info)  # the restarted worker ran init_worker too
    rows = result.table.sort_by("index").to_pylist()
    assert [r["index"] for r in rows] == list(range(N))
    killed = rows[KILLED_INDEX]
    assert killed["status"] == "failed"
    assert killed["error"].startswith("worker process died: KilledWorker: Attempted to run task")
    assert killed["error"].endswith("all those workers died while running it")
    assert [r["status"] for r in rows].count("failed") == 1
    assert_same_rows(_without(reference.table, KILLED_INDEX),
                     _without(result.table, KILLED_INDEX))
    blas = [lib for info in infos.values() for lib in info]
    assert blas and all(lib["num_threads"] == 1 for lib in blas)


def test_dask_cluster_without_workers_ends_the_campaign_with_one_line(tmp_path, monkeypatch,
                                                                     capsys):
    """A cluster whose workers are all gone (here: it never had one) left the campaign waiting
    for ever; now it waits ``NO_WORKER_TIMEOUT_S`` and stops with one line and exit 2, the
    folder resumable."""
    from dask.distributed import LocalCluster

    from shipland.campaign import executors

    monkeypatch.setattr(executors, "NO_WORKER_TIMEOUT_S", 1.0)
    monkeypatch.setattr(executors, "NO_WORKER_POLL_S", 0.2)
    out = tmp_path / "lonely"
    with LocalCluster(n_workers=0, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        started = time.monotonic()
        code = main(_cli_args(out, "--scheduler", cluster.scheduler_address))
        waited_s = time.monotonic() - started
    err = capsys.readouterr().err
    assert code == 2 and waited_s < 60
    assert "the Dask cluster has no worker; waiting up to 1 s for one" in err
    lines = [line for line in err.splitlines() if line.startswith("shipland: error")]
    assert len(lines) == 1 and "has had no worker for 1 s" in lines[0], err
    assert "Traceback" not in err
    assert CampaignStore(out).read_manifest()["runs"] == N  # --resume finishes it
    sessions = CampaignStore(out).read_sessions()
    assert sessions[-1]["interrupted"] and sessions[-1]["runs"] == 0


def test_worker_dying_at_startup_is_reported_at_once(tmp_path):
    """Spawned children (only they have ``--multiprocessing-fork``) exit at interpreter start;
    the campaign must say so in one line, not wait for the 300 s start-up barrier."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(
        "import os, sys\nif '--multiprocessing-fork' in sys.argv:\n    os._exit(3)\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(site), *filter(None, [os.environ.get("PYTHONPATH")])])}
    result = subprocess.run(_cli_command(tmp_path / "c", "--workers", "2"), env=env,
                            capture_output=True, text=True, timeout=60)
    err = result.stderr.strip().splitlines()
    assert result.returncode == 2
    assert len(err) == 1 and "Traceback" not in result.stderr, result.stderr
    assert err[0].startswith("shipland: error: a worker process died at start-up (exit code 3)")


# --- lazy tasks, thread pools -------------------------------------------------------------------

def report_worker_threads(base, tasks):
    """Stand-in chunk function: the worker's thread pools, and the environment it started with
    (``/proc/self/environ``: what it was spawned with, whatever it set since)."""
    from threadpoolctl import threadpool_info

    start_env = dict(entry.split(b"=", 1) for entry in
                     Path("/proc/self/environ").read_bytes().split(b"\0") if b"=" in entry)
    return [(i, {"threadpools": threadpool_info(), "omp": start_env.get(b"OMP_NUM_THREADS"),
                 "openblas": start_env.get(b"OPENBLAS_NUM_THREADS"),
                 "mkl": start_env.get(b"MKL_NUM_THREADS")}, None) for i, _ in tasks]


def _blas_threads_around_init_worker(conn):
    from threadpoolctl import threadpool_info

    import shipland.sim.simulate  # noqa: F401 - every library of a run loaded
    from shipland.campaign.worker import init_worker

    before = threadpool_info()
    init_worker(warm_up=False)
    conn.send((before, threadpool_info()))


def test_init_worker_pins_blas_to_one_thread(monkeypatch):
    import multiprocessing

    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    context = multiprocessing.get_context("spawn")
    receive, send = context.Pipe(duplex=False)
    process = context.Process(target=_blas_threads_around_init_worker, args=(send,))
    process.start()
    send.close()  # the child's end: EOF rather than a wait if it dies
    before, after = receive.recv()
    process.join()
    assert max(lib["num_threads"] for lib in before) == 2  # the environment asked for 2
    assert any(lib["user_api"] == "blas" for lib in after)
    assert all(lib["num_threads"] == 1 for lib in after), after


def test_local_executor_draws_chunks_lazily_and_pins_worker_threads(monkeypatch):
    from shipland.campaign.executors import LocalExecutor

    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    drawn = 0

    def chunks():
        nonlocal drawn
        for i in range(40):
            drawn += 1
            yield [(i, {})]

    base = load_scenario("A", FAST)
    seen, in_flight = [], []
    with LocalExecutor(2, chunk_fn=report_worker_threads) as executor:
        assert executor.max_in_flight == 4
        for outcomes in executor.run(base, chunks()):
            in_flight.append(drawn - len(seen))  # drawn and not yet returned, this one included
            seen.extend(outcomes)
    assert sorted(i for i, _, _ in seen) == list(range(40))
    assert max(in_flight) <= executor.max_in_flight
    assert os.environ["OPENBLAS_NUM_THREADS"] == "2" and "OMP_NUM_THREADS" not in os.environ
    for _, info, _ in seen:
        assert info["omp"] == info["openblas"] == info["mkl"] == b"1"
        assert info["threadpools"] and all(p["num_threads"] == 1 for p in info["threadpools"])


def test_campaign_draws_samples_as_chunks_are_submitted(tmp_path, monkeypatch):
    import shipland.campaign.runner as runner

    draws = 0
    real_sample_run = runner.sample_run

    def counting_sample_run(*args, **kwargs):
        nonlocal draws
        draws += 1
        return real_sample_run(*args, **kwargs)

    seen = []

    def chunk_fn(base, tasks):  # in this process (workers=0): sees the counter
        seen.append((draws, len(seen) + 1))
        return [(i, {}, "RuntimeError: not run") for i, _ in tasks]

    monkeypatch.setattr(runner, "sample_run", counting_sample_run)
    result = run_campaign("A", 200, out_dir=tmp_path / "lazy", overrides=FAST, master_seed=1,
                          workers=0, chunk_size=5, progress=False, plots=False,
                          chunk_fn=chunk_fn)
    assert result.table.num_rows == 200 and draws == 200 and len(seen) == 40
    assert all(drawn <= 5 * chunks for drawn, chunks in seen)


# --- summaries and JSON -------------------------------------------------------------------------

def _hand_built_table() -> pa.Table:
    from shipland.campaign.store import rows_to_table

    nan = float("nan")
    met = {"status": "landed", "min_h_m2": 0.5, "landing_point_10s_m.x": 0.01,
           "landing_point_10s_m.y": 0.02, "contact.position_error_m": 0.01,
           "contact.vertical_speed_mps": -0.1, "contact.time_s": 5.0}
    missed = {"status": "landed", "min_h_m2": -0.1, "landing_point_10s_m.x": 0.5,
              "landing_point_10s_m.y": 0.0, "contact.position_error_m": 0.2,
              "contact.vertical_speed_mps": -0.1, "contact.time_s": 5.0}
    failed = {"status": "failed", "error": "RuntimeError: boom"}
    non_finite = {"status": "timeout", "min_h_m2": nan, "landing_point_10s_m.x": nan,
                  "landing_point_10s_m.y": 0.0, "contact.position_error_m": nan,
                  "contact.vertical_speed_mps": nan, "contact.time_s": nan}
    rows = [met, missed, failed, non_finite]
    return rows_to_table([{"index": i, **row} for i, row in enumerate(rows)])


def test_summary_counts_runs_without_a_metric_as_failing_the_goals():
    from shipland.campaign.summary import summarize

    timing = {"runs": 4, "wall_time_s": 1.0, "startup_s": 0.1, "executor": "serial"}
    summary = summarize(_hand_built_table(), {"runs": 4}, timing, target_half_side_m=0.1)
    assert summary["h_nonnegative"] == {"count": 1, "of": 4, "fraction": 0.25}
    assert summary["inside_square"] == {"side_m": 0.2, "count": 1, "of": 4, "fraction": 0.25}
    goals = summary["touchdown_goals"]
    assert (goals["count"], goals["of"], goals["fraction"]) == (1, 4, 0.25)
    assert summary["status_counts"]["failed"] == 1


def _strict_json(text: str):
    def refuse(constant):
        raise AssertionError(f"{constant} in JSON")

    return json.loads(text, parse_constant=refuse)


def test_non_finite_numbers_are_written_as_json_null(tmp_path):
    from shipland.campaign.store import write_json
    from shipland.campaign.summary import summarize

    nan, inf = float("nan"), float("inf")
    write_json(tmp_path / "x.json", {"a": nan, "b": [inf, 1.5, (-inf,)],
                                      "c": {"d": np.float64(nan)}, "e": np.float32(2.0),
                                      "f": np.array([1.0, np.nan])})
    assert _strict_json((tmp_path / "x.json").read_text()) == {
        "a": None, "b": [None, 1.5, [None]], "c": {"d": None}, "e": 2.0, "f": [1.0, None]}
    store = CampaignStore(tmp_path)
    store.append_session({"runs": 1, "wall_time_s": nan, "first_result_s": inf})
    assert _strict_json(store.sessions_path.read_text()) == {
        "runs": 1, "wall_time_s": None, "first_result_s": None}
    timing = {"runs": 4, "wall_time_s": 2.0, "startup_s": 0.5, "first_result_s": nan}
    summary = summarize(_hand_built_table(), {"runs": 4, "x": inf}, timing,
                        store.read_sessions(), target_half_side_m=0.1)
    write_json(tmp_path / "summary.json", summary)
    written = _strict_json((tmp_path / "summary.json").read_text())
    assert written["timing"]["first_result_s"] is None and written["rows"] == 4


def test_campaign_without_plots_does_not_import_matplotlib(tmp_path):
    """matplotlib (about 0.7 s to import) is loaded by the figures only."""
    code = ("import sys\n"
            "from shipland.campaign import run_campaign\n"
            f"run_campaign('A', 1, out_dir={str(tmp_path / 'c')!r}, workers=0, progress=False,\n"
            "             plots=False, overrides={'simulation.t0_s': 95.0,\n"
            "                                     'simulation.duration_s': 0.01})\n"
            "print('matplotlib' in sys.modules)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "False"
