"""What the recovery manager's runs and campaigns show: its phase as bands on the figures' time
axes and as a table in ``report.html``; the touchdown relative to the deck, the wave-offs and the
time to land in ``metrics.json`` and the Parquet table; the campaign's outcomes in the summary,
the printed summary and the campaign report."""

from __future__ import annotations

import json

import numpy as np
import pyarrow as pa
import pytest

from shipland.analysis.catalog import flatten_metrics
from shipland.analysis.phases import phase_stretches
from shipland.analysis.plots import FIGURES, phase_spans
from shipland.campaign.store import rows_to_table
from shipland.campaign.summary import recovery_outcomes
from shipland.control.recovery_block import APPROACH, DESCENT, STATION, WAIT
from shipland.report.campaign import recovery_html
from shipland.report.run import run_report
from shipland.sim.result import SimResult
from shipland.sim.simulate import simulate

SHORT = {"simulation.profile": "improved", "recovery.max_wait_s": 40.0, "recovery.final_s": 20.0}


@pytest.fixture(scope="module")
def landing():
    return simulate("SS3", overrides={**SHORT, "simulation.seed": 1})


def test_the_phase_stretches_are_the_runs_of_the_logged_phase():
    t = np.arange(8) * 0.5
    phase = np.array([1, 1, 2, 3, 3, 3, 4, 4], dtype=float)
    assert phase_stretches(t, phase) == [(0.0, 1.0, 1), (1.0, 1.5, 2), (1.5, 3.0, 3),
                                         (3.0, 3.5, 4)]
    assert phase_stretches(t, np.zeros(8)) == []


def test_the_phases_are_bands_on_every_time_axis(landing):
    spans = phase_spans(landing)
    assert [p for _, _, p in spans] == [APPROACH, STATION, WAIT, DESCENT]
    fig = FIGURES["features"](landing)
    counts = [sum(1 for p in ax.patches if p.get_zorder() == 0) for ax in fig.axes]
    assert counts and all(c == len(spans) for c in counts)
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert {"approach", "station", "wait", "descent"} <= set(labels)
    # without the manager (a phase of 0 throughout) there are none
    signals = {**landing.signals, "recovery_phase": np.zeros_like(landing.signals["time"])}
    plain = SimResult(landing.config, landing.status, landing.message, landing.metrics, signals)
    fig = FIGURES["features"](plain)
    assert all(not ax.patches for ax in fig.axes)


def test_report_html_has_the_phase_curve_and_table(landing, tmp_path):
    landing.save(tmp_path)
    page = run_report(tmp_path)
    assert 'id="plot-phase"' in page and 'id="recovery"' in page
    assert "after contact: held by the gear's friction" in page  # its securing on the deck
    for name in ("approach", "station", "wait", "descent"):
        assert f"<td>{name}</td>" in page
    data = json.loads(page.split('id="shipland-data">')[1].split("</script>")[0])
    phase = [p for p in data["curves"]["phase"] if p is not None]
    assert phase[0] == APPROACH and phase[-1] == DESCENT  # the replay's phase curve


def test_the_run_s_metrics_and_its_table_row_carry_the_recovery_fields(landing):
    flat = flatten_metrics(landing.metrics)
    contact, rec = landing.metrics["contact"], landing.metrics["recovery"]
    assert flat["contact.relative_vertical_speed_mps"] == contact["relative_vertical_speed_mps"]
    assert flat["recovery.wave_offs"] == rec["wave_offs"] == 0
    assert flat["recovery.time_to_land_s"] == pytest.approx(contact["time_s"])
    table = rows_to_table([flat])
    for name in ("contact.relative_vertical_speed_mps", "recovery.wave_offs",
                 "recovery.time_to_land_s", "recovery.first_try"):
        assert name in table.column_names
        assert table.schema.field(name).metadata[b"description"]
    assert table.column("recovery.time_to_land_s")[0].as_py() == pytest.approx(contact["time_s"])


def _campaign_table() -> pa.Table:
    """Eight rows of a campaign with the manager: two first tries (one outside the precise
    goals), landings after one and after two wave-offs, one landing after the time limit, no
    safe window, an unsafe touchdown and a lost target."""
    rows = [
        ("landed", 0, 30.0, 0.2, 0.01),
        ("landed", 0, 45.0, 0.7, 0.02),
        ("landed", 1, 120.0, 0.3, 0.03),
        ("landed", 2, 300.0, 0.1, 0.01),
        ("landed", 1, 640.0, 0.2, 0.02),
        ("no_safe_window", 4, None, None, None),
        ("unsafe_touchdown", 0, 20.0, 1.6, 0.2),
        ("target_lost", 1, None, None, None),
    ]
    # securing: of the landings, the first three held by friction, the fourth not (a pull of
    # 12 N needed), the fifth held by a lock; no record without a landing
    secure = [(True, 0.0), (True, 0.0), (True, 0.0), (False, 12.0), (True, 40.0)]
    table = rows_to_table([{"status": s, "recovery.wave_offs": w, "recovery.time_to_land_s": t,
                            "contact.relative_vertical_speed_mps": v,
                            "contact.position_error_m": e,
                            "securing.held": secure[i][0] if i < 5 else None,
                            "securing.hold_down_needed_n": secure[i][1] if i < 5 else None}
                           for i, (s, w, t, v, e) in enumerate(rows)])
    return table


def test_the_campaign_outcomes_count_each_way_a_recovery_ends():
    out = recovery_outcomes(_campaign_table())
    assert out["of"] == 8 and out["landed"] == 5
    assert out["landed_first_try"] == 2
    assert out["landed_after_wave_offs"] == {1: 2, 2: 1}
    assert out["landed_in_time"] == 4  # the landing at 640 s is past the 600 s
    assert (out["no_safe_window"], out["unsafe_touchdown"], out["target_lost"],
            out["other"]) == (1, 1, 1, 0)
    assert out["precise"]["count"] == 4 and out["precise"]["of_landed"] == 5
    assert out["time_to_land_s"]["max"] == pytest.approx(640.0)
    assert out["secured"]["count"] == 4 and out["secured"]["of_landed"] == 5
    assert out["secured"]["hold_down_needed_n"]["max"] == pytest.approx(40.0)
    assert recovery_outcomes(rows_to_table([{"status": "landed"}])) is None


def test_the_campaign_report_and_the_printed_summary_show_the_outcomes():
    from shipland.cli.campaign import _recovery_lines

    out = recovery_outcomes(_campaign_table())
    page = recovery_html(out)
    for text in ("landed on the first try", "landed after 1 wave-off", "landed after 2 wave-offs",
                 "no safe window", "unsafe touchdown", "target lost"):
        assert f"<td>{text}</td>" in page
    assert "<td>landings the deck held (securing)</td>" in page and "4 of 5" in page
    lines = "\n".join(_recovery_lines(json.loads(json.dumps(out)), _fmt))
    assert "first try 2" in lines and "1: 2, 2: 1" in lines and "unsafe touchdown 1" in lines
    assert "secured         4 of 5 landings" in lines


def _fmt(value, unit="", digits=3):
    return "n/a" if value is None else f"{value:.{digits}f}{unit}"


def test_the_world_flies_the_manager_as_simulate_does_bit_for_bit(landing):
    from shipland.sim.world import World

    world = World("SS3", seed=1, overrides=SHORT, rate_hz=5.0)
    world.reset()
    while not world.done:
        world.step()
    result = world.result()
    assert result.status == landing.status
    for name, values in landing.signals.items():
        np.testing.assert_array_equal(values, result.signals[name], err_msg=name)
    assert result.metrics["recovery"] == landing.metrics["recovery"]


def test_a_controller_of_one_s_own_flies_without_the_manager():
    from shipland.config import load_scenario
    from shipland.sim.world import with_recovery_schedule, without_manager

    cfg = without_manager(load_scenario("SS3"))
    assert not cfg.recovery.enabled
    assert with_recovery_schedule(cfg).simulation.duration_s == cfg.simulation.duration_s
