"""Monte Carlo campaigns: seeds per run index, executors give identical rows, interruption and
resume, failed runs, summary and figures, CLI errors."""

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
    return _campaign(tmp_path_factory.mktemp("serial"), workers=0, plots=True, batch_size=3)


# --- seeds and sampling -------------------------------------------------------------------------

def _expected_draws(master: int, n: int, index: int) -> dict:
    """Run ``index``'s draws as SPEC.md 11 and the sampling docstring say, from spawn(n)."""
    rng = np.random.default_rng(np.random.SeedSequence(master).spawn(n)[index])
    out = {"noise_seed": int(rng.integers(2**63 - 1))}
    for name, low, high in DISTURBANCE_DRAWS:
        out[f"disturbance.{name}"] = rng.uniform(low, high, size=3)
    out["helicopter.mass_kg"] = rng.uniform(7.2, 7.6)
    out["helicopter.initial_position_m_z"] = rng.uniform(-4.2, -3.8)
    return out


def test_disturbance_ranges_are_the_papers():
    ranges = dict((name, (low, high)) for name, low, high in DISTURBANCE_DRAWS)
    assert ranges["force_sin_amplitude"] == ranges["force_cos_amplitude"] == (-0.5, 0.5)
    assert ranges["torque_sin_amplitude_nm"] == ranges["torque_cos_amplitude_nm"] == (-0.05, 0.05)
    for name in ranges:
        if "frequency" in name:
            assert ranges[name] == (0.0, 1.0)
    base = load_scenario("B", FAST)
    draws = np.array([sample_run(i, 3, base)["disturbance.force_sin_amplitude"]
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
        assert row["helicopter.initial_position_m_z"] == expected["helicopter.initial_position_m_z"]
        assert row["helicopter.initial_position_m_x"] == -3.0  # other components kept
        for c, axis in enumerate("xyz"):
            assert row[f"disturbance.torque_cos_frequency_radps_{axis}"] == \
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

def _cli_command(out: Path, *extra: str) -> list[str]:
    args = ["campaign", "A", "--runs", str(N), "--seed", str(MASTER), *CLI_FAST, "--out",
            str(out), "--no-plots", "--no-progress", *[a for v in VARY for a in ("--vary", v)],
            *extra]
    return [sys.executable, "-c", "import sys; from shipland.cli import main; sys.exit(main())",
            *args]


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


def test_resume_checks_the_manifest(reference, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(reference.out_dir, out)
    with pytest.raises(CampaignError, match="already holds a campaign.*--resume"):
        _campaign(out, workers=0)
    with pytest.raises(CampaignError, match="master seed"):
        _campaign(out, workers=0, resume=True, master_seed=MASTER + 1)
    with pytest.raises(CampaignError, match="number of runs"):
        run_campaign("A", N + 1, out_dir=out, overrides=FAST, vary=VARY, master_seed=MASTER,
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


@pytest.mark.slow
@pytest.mark.parametrize("scenario, t0", [("A", "95"), ("B", "130")])
def test_improved_profile_campaign_meets_the_goals(tmp_path, scenario, t0):
    """The improved profile's Monte Carlo goals: h >= 0 in at least 99 % of 200 runs, and every
    run touches down within 5 cm at <= 0.5 m/s within 15 s (paper noise, random disturbances)."""
    out = tmp_path / scenario
    code = main(["campaign", scenario, "--runs", "200", "--t0", t0, "--profile", "improved",
                 "--seed", "0", "--out", str(out), "--no-progress", "--no-plots"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["h_nonnegative"]["fraction"] >= 0.99
    assert summary["touchdown_goals"]["count"] == 200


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
        assert "helicopter.mass_kg" in row["error"] and "ConfigError" in row["error"]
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
    x = np.array([r["landing_point_10s_m_x"] for r in rows])
    y = np.array([r["landing_point_10s_m_y"] for r in rows])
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
    contact = [r["contact_position_error_m"] for r in rows if r["contact"]]
    assert all((r["contact_time_s"] is not None) == r["contact"] for r in rows)
    assert summary["contact_error_m"]["count"] == len(contact)
    met = [r for r in rows if r["contact"] and r["contact_position_error_m"] <= 0.05
           and abs(r["contact_vertical_speed_mps"]) <= 0.5 and r["contact_time_s"] <= 15.0]
    goals = summary["touchdown_goals"]
    assert (goals["count"], goals["of"]) == (len(met), N)
    times = [r["contact_time_s"] for r in rows if r["contact"]]
    assert summary["contact_time_s"]["max"] == (pytest.approx(max(times)) if times else None)
    timing = summary["timing"]
    assert timing["runs"] == N and timing["runs_per_second"] > 0
    for name in ("landing_points.png", "landing_error_hist.png", "min_h_hist.png"):
        assert (reference.out_dir / name).read_bytes()[:4] == b"\x89PNG"
    assert isinstance(landing_points_figure(reference.table, 0.1), Figure)


def test_rows_hold_every_metric_as_a_scalar(reference):
    columns = set(reference.table.column_names)
    for name in ("status", "error", "message", "t0_s", "min_h_m2", "final_error_m",
                 "landing_point_10s_m_x", "landing_point_10s_m_y", "landing_point_10s_m_z",
                 "d_hat_rmse_after_3s_z", "v_hat_rmse_after_1s_x", "contact_time_s",
                 "contact_position_error_m", "peak_thrust_demand_n", "seed", "wall_time_s"):
        assert name in columns, name
    for field in reference.table.schema:
        assert not pa.types.is_nested(field.type), field.name
    for part in CampaignStore(reference.out_dir).part_paths():  # one schema, no null columns
        assert pq.read_schema(part).equals(reference.table.schema)
    assert ds.dataset(reference.out_dir / "runs").to_table().num_rows == N
    manifest = json.loads((reference.out_dir / "campaign.json").read_text())
    assert manifest["runs"] == N and manifest["master_seed"] == MASTER
    assert manifest["vary"] == [parse_vary(v).text for v in VARY]
