"""A campaign's folder as the ecosystem reads it: units and version in the Parquet metadata,
the folder read back, pandas, and one row run again exactly."""

from __future__ import annotations

import json
import math
import sys

import pyarrow.parquet as pq
import pytest

from shipland import SimResult, __version__
from shipland.analysis.catalog import flatten_metrics
from shipland.campaign import CampaignResult, CampaignStore, run_campaign
from shipland.campaign.replay import replay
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
        elif key == "prediction.predictions":  # a nested column: every record's fields, the
            assert len(stored) == len(value)  # ones a cycle does not have as null
            for cell, cycle in zip(stored, value, strict=True):
                assert {k: v for k, v in cell.items() if k in cycle} == cycle
                assert all(v is None for k, v in cell.items() if k not in cycle)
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
    assert units["landing_point_10s_m.x"] == "m"  # a vector by component, null ones too
    assert units["helicopter.mass_kg"] == "kg"  # a sampled parameter, from its field name
    assert units["disturbance.torque_sin_amplitude_nm.x"] == "N m"
    assert schema.field("min_h_m2").metadata[b"unit"] == b"m^2"
    assert schema.field("status").metadata[b"unit"] == b""  # text has no unit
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
    assert result.config.disturbance.force_sin_amplitude_mps2 == [
        row[f"disturbance.force_sin_amplitude_mps2.{c}"] for c in "xyz"]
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


def test_every_column_carries_its_unit_in_its_name_and_its_metadata(campaign):
    """Every column of a campaign's Parquet part has a ``unit`` (empty only for text, flags
    and identifiers) and a ``description`` as field metadata, and every column with a unit
    other than ``1`` ends with that unit's suffix (``_m``, ``_mps2``, ...; a vector by
    component, ``.x``)."""
    import pyarrow as pa

    from shipland.analysis.catalog import unit_from_name

    schema = pq.read_schema(CampaignStore(campaign.out_dir).part_paths()[0])
    assert len(schema) > 90
    for field in schema:
        meta = field.metadata or {}
        assert b"unit" in meta and meta.get(b"description"), field.name
        unit = meta[b"unit"].decode()
        if pa.types.is_floating(field.type):
            assert unit, f"{field.name}: a number without a unit"
        if unit and unit != "1":
            assert unit_from_name(field.name) == unit, (field.name, unit)
    assert schema.field("disturbance.force_sin_amplitude_mps2.x").metadata[b"unit"] == b"m/s^2"
    assert schema.field("d_hat_rmse_after_3s_mps2.z").metadata[b"unit"] == b"m/s^2"


def test_prediction_cycles_are_a_nested_column(campaign):
    """The predictor's cycles are a list of records in the table, read by pandas as lists of
    dicts, not a JSON string."""
    import pyarrow as pa

    column = campaign.table.column("prediction.predictions")
    assert pa.types.is_list(column.type) and pa.types.is_struct(column.type.value_type)
    cycles = column.to_pylist()[0]
    assert cycles and cycles[-1]["passed"] is True
    assert cycles[-1]["t_pred_s"] == campaign.table.column("prediction.t0_s").to_pylist()[0]
    pd = pytest.importorskip("pandas")
    frame = pd.read_parquet(campaign.out_dir / "runs")
    assert frame["prediction.predictions"].iloc[0][0]["t_pred_s"] == cycles[0]["t_pred_s"]


def test_every_column_and_metric_is_documented(campaign):
    """The file-format page lists every column of a campaign table and every key of
    metrics.json (with its unit); a new metric without an entry fails here."""
    from shipland.analysis.catalog import METRIC_FIELDS, column_field, metric_keys
    from shipland.config import ScenarioConfig

    for name in campaign.table.column_names:
        sampled = name.split(".")[0] in ScenarioConfig.model_fields
        assert column_field(name) is not None or sampled, f"column {name} is not documented"
    metrics = replay(campaign.out_dir, 0).metrics
    keys = {f.key for f in METRIC_FIELDS}
    for key in metric_keys(metrics):
        assert key in keys or key.startswith("prediction.predictions"), f"metric {key}"


def test_a_table_of_shipland_0_1_reads_under_todays_names(campaign, tmp_path):
    """A part written with the names of 0.1 (joined by ``_``, units missing) loads with the
    columns of today, its numbers untouched."""
    import pyarrow as pa

    from shipland.campaign.store import upgrade_columns

    table = campaign.table.drop_columns(["prediction.predictions"])
    old = {"landing_point_10s_m.x": "landing_point_10s_m_x", "contact.time_s": "contact_time_s",
           "d_hat_rmse_after_3s_mps2.z": "d_hat_rmse_after_3s_z",
           "disturbance.force_sin_amplitude_mps2.y": "disturbance.force_sin_amplitude_y",
           "helicopter.mass_kg": "helicopter.mass_kg",
           "barrier_at_start.h_dot_plus_k1_h_m2ps": "barrier_at_start_h_dot_plus_k1_h"}
    legacy = pa.table({old[n]: table.column(n) for n in old} | {
        "index": table.column("index"), "status": table.column("status")})
    upgraded = upgrade_columns(legacy)
    assert set(upgraded.column_names) == {*old, "index", "status"}
    for name in old:
        assert upgraded.column(name).equals(table.column(name)), name
    assert upgrade_columns(table) is table  # today's part: as it is


def test_every_metric_names_its_unit(campaign):
    """Every key of a real ``metrics.json`` (predicted t0) is documented, and each number with
    a unit other than ``1`` ends with that unit's suffix (``_mps2``, ``_m2ps``, ``_px``, ...)."""
    from shipland.analysis.catalog import METRIC_FIELDS, flatten_metrics, unit_from_name

    documented = {f.key: f for f in METRIC_FIELDS}
    for f in METRIC_FIELDS:
        if f.kind in ("float", "list") and f.unit not in ("", "1"):
            assert unit_from_name(f.key) == f.unit, (f.key, f.unit)
    metrics = replay(campaign.out_dir, 0).metrics
    for key, value in flatten_metrics(metrics).items():
        field = documented.get(key) or documented[key.rsplit(".", 1)[0]]  # a vector's component
        if isinstance(value, float) and field.unit != "1":
            assert unit_from_name(key) == field.unit, (key, field.unit)
