"""A campaign's folder as the ecosystem reads it: units and version in the Parquet metadata,
the folder read back, pandas, and one row run again exactly."""

from __future__ import annotations

import json
import math
import sys

import pyarrow.parquet as pq
import pytest

from shipland import SimResult, __version__
from shipland.campaign import CampaignResult, CampaignStore, run_campaign
from shipland.campaign.replay import replay
from shipland.campaign.store import flatten_metrics
from shipland.cli import main
from shipland.metadata import MissingExtraError

RUNS = 3
VARY = ["helicopter.mass_kg=uniform(7,8)"]
BASE = {"simulation.duration_s": 0.4, "simulation.noise": "paper"}  # t0 from the predictor


@pytest.fixture(scope="module")
def campaign(tmp_path_factory) -> CampaignResult:
    out = tmp_path_factory.mktemp("campaign") / "A"
    return run_campaign("A", RUNS, out_dir=out, overrides=BASE, vary=VARY, master_seed=5,
                        workers=0, progress=False, plots=False)


def _row(table, index: int) -> dict:
    rows = table.to_pylist()
    return next(r for r in rows if r["index"] == index)


def assert_metrics_equal_row(metrics: dict, row: dict) -> None:
    flat = flatten_metrics(json.loads(json.dumps(metrics)))
    flat.pop("wall_time_s")
    assert flat, "no metrics"
    for key, value in flat.items():
        stored = row[key]
        if isinstance(value, float) and isinstance(stored, float) and math.isnan(stored):
            assert math.isnan(value), key
        else:
            assert stored == value, (key, stored, value)


def test_parquet_schema_carries_units_and_version(campaign):
    part = CampaignStore(campaign.out_dir).part_paths()[0]
    schema = pq.read_schema(part)
    assert schema.metadata[b"shipland_version"].decode() == __version__
    units = json.loads(schema.metadata[b"units"])
    assert units["t0_s"] == "s"
    assert units["min_h_m2"] == "m^2"
    assert units["peak_thrust_demand_n"] == "N"
    assert units["landing_point_10s_m"] == "m" or "landing_point_10s_m_x" in units
    assert units["helicopter.mass_kg"] == "kg"  # a sampled parameter, from its field name
    assert units["disturbance.torque_sin_amplitude_nm_x"] == "N m"
    assert schema.field("min_h_m2").metadata == {b"unit": b"m^2"}
    assert schema.field("status").metadata is None  # text has no unit
    assert campaign.units["helicopter.mass_kg"] == "kg"
    assert campaign.manifest["shipland_version"] == __version__
    assert set(campaign.table.column("shipland_version").to_pylist()) == {__version__}


def test_load_reads_the_folder_back(campaign):
    loaded = CampaignResult.load(campaign.out_dir)
    assert loaded.table.equals(campaign.table)
    assert loaded.manifest == campaign.manifest
    assert loaded.summary == json.loads(json.dumps(campaign.summary))
    assert loaded.out_dir == campaign.out_dir


def test_load_names_a_folder_that_is_no_campaign(tmp_path):
    from shipland.campaign import CampaignError

    with pytest.raises(CampaignError, match="no campaign.json"):
        CampaignResult.load(tmp_path)
    with pytest.raises(CampaignError, match="no such folder"):
        CampaignResult.load(tmp_path / "nowhere")


def test_to_pandas(campaign):
    pd = pytest.importorskip("pandas")
    frame = campaign.to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert list(frame["index"]) == list(range(RUNS))
    assert "helicopter.mass_kg" in frame.columns


def test_to_pandas_without_pandas_names_the_extra(campaign, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(MissingExtraError, match=r'pip install "shipland\[analysis\]"'):
        campaign.to_pandas()


@pytest.mark.parametrize("index", range(RUNS))
def test_replay_gives_the_row(campaign, index):
    result = replay(campaign.out_dir, index)
    row = _row(campaign.table, index)
    assert result.config.simulation.seed == row["noise_seed"]
    assert result.config.helicopter.mass_kg == row["helicopter.mass_kg"]
    assert result.config.disturbance.force_sin_amplitude == [
        row[f"disturbance.force_sin_amplitude_{c}"] for c in "xyz"]
    assert_metrics_equal_row(result.metrics, row)


def test_cli_replay_writes_a_run_folder_with_figures(campaign, tmp_path, capsys):
    out = tmp_path / "replay"
    assert main(["replay", str(campaign.out_dir), "1", "--out", str(out)]) == 0
    assert f"written to        {out}" in capsys.readouterr().out
    assert len(list(out.glob("fig*.png"))) >= 10
    assert (out / "report.html").read_text().startswith("<!DOCTYPE html>")  # its own report
    loaded = SimResult.load(out)
    assert_metrics_equal_row(loaded.metrics, _row(campaign.table, 1))


def test_cli_replay_default_folder_and_bad_index(campaign, capsys):
    assert main(["replay", str(campaign.out_dir), "0", "--no-plots", "--no-report"]) == 0
    assert (campaign.out_dir / "replay-0" / "metrics.json").is_file()
    assert not (campaign.out_dir / "replay-0" / "report.html").exists()
    capsys.readouterr()
    assert main(["replay", str(campaign.out_dir), str(RUNS)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"runs 0 to {RUNS - 1} (got {RUNS})" in err
    assert not (campaign.out_dir / f"replay-{RUNS}").exists()


def test_cli_replay_of_no_campaign_is_one_line(tmp_path, capsys):
    assert main(["replay", str(tmp_path), "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no campaign.json" in err


def test_every_column_and_metric_is_documented(campaign):
    """The file-format page lists every column of a campaign table and every key of
    metrics.json (with its unit); a new metric without an entry fails here."""
    from shipland.analysis.catalog import METRIC_FIELDS, campaign_columns, metric_keys

    documented = {f.key for f in campaign_columns()}
    for name in campaign.table.column_names:
        assert name in documented or "." in name, f"column {name} is not documented"
    metrics = replay(campaign.out_dir, 0).metrics
    keys = {f.key for f in METRIC_FIELDS}
    for key in metric_keys(metrics):
        assert key in keys or key.startswith("prediction.predictions"), f"metric {key}"
