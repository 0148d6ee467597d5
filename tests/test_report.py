"""``shipland report``: the page of a run, a comparison and a campaign, checked as files and in
a real browser.

The browser tests drive headless Chromium (Debian's ``chromium`` and ``chromium-driver``) with
selenium; they are skipped, saying why, where either is missing. Each opens a report from disk,
fails on any SEVERE console message, checks that the canvases are drawn and that moving the
time slider changes what they show, and saves screenshots in a temporary folder; with
``SHIPLAND_ARTIFACTS=DIR`` set they are also copied to ``DIR/report/`` (``SHIPLAND_ARTIFACTS=
artifacts`` from the repository root keeps them in ``artifacts/report/``). ``SHIPLAND_CHROMIUM``
and ``SHIPLAND_CHROMEDRIVER`` name the two programs where they are not on ``PATH``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

from shipland.cli import main
from shipland.report import REPORT_NAME, folder_kind, render, write_report
from shipland.report.campaign import (
    replay_command,
    status_counts,
    thrust_margin,
    varied_columns,
    worst_runs,
)
from shipland.report.data import decimation_indices, histogram, series
from shipland.report.html import json_block
from shipland.report.run import camera_view

SHORT = ["A", "--t0", "95", "--noise", "none", "--set", "simulation.log_period_s=0.01"]


@pytest.fixture(scope="module")
def folders(tmp_path_factory) -> dict[str, Path]:
    """A 3 s run, a comparison of two 3 s runs and a campaign of four 15 s landings of the
    improved profile (long enough for the 10 s landing points and contact), all written by the
    CLI in this process."""
    root = tmp_path_factory.mktemp("report")
    out = {"run": root / "run", "comparison": root / "compare", "campaign": root / "campaign"}
    assert main(["run", *SHORT, "--duration", "3", "--out", str(out["run"]), "--no-report"]) == 0
    assert main(["compare", *SHORT, "--duration", "3", "--out", str(out["comparison"])]) == 0
    assert main(["campaign", *SHORT, "--profile", "improved", "--duration", "15", "--runs", "4",
                 "--workers", "0",
                 "--no-progress", "--no-plots", "--vary", "helicopter.mass_kg=uniform(7,8)",
                 "--out", str(out["campaign"])]) == 0
    return out


def data_block(text: str) -> dict:
    match = re.search(r'<script type="application/json" id="shipland-data">(.*?)</script>',
                      text, re.S)
    assert match
    return json.loads(match.group(1).replace("<\\/", "</"))


# ---- pure functions ----

def test_decimation_keeps_the_ends_and_the_rate():
    time = np.arange(20001) * 1e-3
    index = decimation_indices(time, 50.0)
    assert index[0] == 0 and index[-1] == 20000
    assert np.allclose(np.diff(time[index]), 0.02)
    assert decimation_indices(time[:3], 1000.0).tolist() == [0, 1, 2]  # slower log: all rows
    assert decimation_indices(np.arange(7) * 0.3, 50.0).tolist() == list(range(7))
    assert decimation_indices(np.zeros(0)).size == 0
    assert decimation_indices(np.array([0.0, 0.02, 0.03]) , 50.0)[-1] == 2  # the last row kept


def test_series_rounds_scales_and_writes_null_for_nan():
    assert series(np.array([[1.23456e-3, np.nan], [np.inf, -2e-3]]), 2, 1e3) == \
        [[1.23, None], [None, -2.0]]


def test_histogram_of_finite_values():
    h = histogram(np.array([0.0, 1.0, 1.0, np.nan, 2.0]), bins=2)
    assert h == {"edges": [0.0, 1.0, 2.0], "counts": [1, 3], "n": 4}
    assert histogram(np.array([np.nan]))["counts"] == []
    assert sum(histogram(np.full(3, 5.0))["counts"]) == 3  # one value: a bin around it


def test_worst_runs_by_status_then_error():
    status = ["landed", "timeout", "landed", "failed", "landed"]
    error = np.array([0.01, 0.02, 0.09, np.nan, np.nan])
    assert worst_runs(status, error, 4) == [3, 1, 4, 2]


def test_status_counts_and_thrust_margin():
    assert status_counts(["landed", "odd", "failed", "landed"]) == \
        {"failed": 1, "landed": 2, "odd": 1}
    table = pa.table({"thrust_margin": [0.1, None], "peak_thrust_demand_n": [76.5, 68.0]})
    assert np.allclose(thrust_margin(table, 85.0), [0.1, 0.2])


def test_varied_columns_of_a_campaign():
    names = ["index", "helicopter.mass_kg", "helicopter.initial_position_m.x",
             "helicopter.initial_position_m.z", "status"]
    assert varied_columns(names, ["helicopter.initial_position_m[2]=uniform(-5,-3)",
                                  "helicopter.mass_kg=uniform(7,8)"]) == \
        ["helicopter.initial_position_m.x", "helicopter.initial_position_m.z",
         "helicopter.mass_kg"]


def test_camera_view_of_the_config():
    assert camera_view({})["shape"] == "circle"
    view = camera_view({"camera": {"model": "strapdown", "fov_shape": "rectangle",
                                   "fov_half_widths_m": [6e-3, 4.5e-3], "tilt_deg": 10.0}})
    assert view["shape"] == "rectangle" and view["half_widths_mm"] == pytest.approx([6, 4.5])
    assert view["tilt_deg"] == 10.0
    gimbal = camera_view({"camera": {"fov_shape": "rectangle", "tilt_deg": 10.0}})
    assert gimbal["shape"] == "circle" and gimbal["tilt_deg"] == 0.0  # the virtual plane


def test_replay_command_quotes_the_folder():
    assert replay_command(Path("results/my camp"), 7) == \
        "shipland replay 'results/my camp' 7"


def test_json_block_cannot_end_the_script():
    text = json_block({"a": "</script><!--", "b": float("nan")})
    assert "</" not in text and "<!--" not in text and '"b":null' in text


def test_twenty_second_run_report_stays_small(tmp_path):
    """A 20 s run logged at 1 kHz (the default) is decimated to 50 Hz frames and 100 Hz
    curves: the page stays far below 10 MB."""
    n = 20001
    time = np.arange(n) * 1e-3
    rng = np.random.default_rng(0)
    signals = {"time": time, "position": rng.normal(size=(n, 3)),
               "quaternion": np.tile([1.0, 0, 0, 0], (n, 1)),
               "ship_position": rng.normal(size=(n, 3)), "ship_euler": rng.normal(size=(n, 3)),
               "image_u": rng.normal(size=(n, 4)) * 1e-3,
               "image_n": rng.normal(size=(n, 4)) * 1e-3, "h": rng.normal(size=n) * 1e-5,
               "thrust": rng.normal(size=n), "thrust_demand": rng.normal(size=n),
               "gear_height": rng.normal(size=n)}
    np.savez_compressed(tmp_path / "timeseries.npz", **signals)
    (tmp_path / "metrics.json").write_text('{"status": "landed"}')
    page = write_report(tmp_path)
    assert page.stat().st_size < 2e6
    data = data_block(page.read_text())
    assert len(data["frames"]["t"]) == 1001 and len(data["curves"]["t"]) == 2001


# ---- the pages as files ----

def test_folder_kinds(folders, tmp_path):
    assert {kind: folder_kind(path) for kind, path in folders.items()} == \
        {"run": "run", "comparison": "comparison", "campaign": "campaign"}
    assert folder_kind(tmp_path) is None
    with pytest.raises(ValueError, match="not a run, comparison or campaign folder"):
        render(tmp_path)


def test_run_report_is_self_contained(folders, capsys):
    folder = folders["run"]
    assert not (folder / REPORT_NAME).exists()  # --no-report
    assert main(["report", str(folder)]) == 0
    assert "report.html" in capsys.readouterr().out
    text = (folder / REPORT_NAME).read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)
    assert "<script src" not in text and "<link" not in text
    pngs = sorted(folder.glob("*.png"))
    assert pngs and text.count("data:image/png;base64,") == len(pngs)
    assert "[camera]" in text and "fov_radius_m" in text  # the resolved configuration
    assert "min_h_m2" in text  # the metrics
    data = data_block(text)
    assert data["kind"] == "run" and data["camera"]["shape"] == "circle"
    frames = data["frames"]
    assert len(frames["t"]) == 151 and frames["t"][-1] == pytest.approx(3.0)  # 50 Hz
    assert len(frames["u"][0]) == 4 and len(frames["quat"][0]) == 4


def test_run_report_from_netcdf(folders, tmp_path):
    """A run written with ``--format netcdf`` gives the same replay as its ``.npz``."""
    pytest.importorskip("xarray", reason="netCDF needs the analysis extra (xarray)")
    from shipland.sim.result import SimResult

    result = SimResult.load(folders["run"])
    result.save(tmp_path, timeseries_format="netcdf")
    assert not (tmp_path / "timeseries.npz").exists()
    assert data_block(render(tmp_path))["frames"] == \
        data_block(render(folders["run"]))["frames"]


def test_comparison_and_campaign_reports_written_by_default(folders):
    comparison = data_block((folders["comparison"] / REPORT_NAME).read_text())
    assert [p["name"] for p in comparison["profiles"]] == ["paper", "improved"]
    text = (folders["campaign"] / REPORT_NAME).read_text()
    data = data_block(text)
    assert len(data["points"]["x"]) == 4 and all(v is not None for v in data["points"]["x"])
    assert [h["title"] for h in data["histograms"]][:3] == \
        ["touchdown error", "vertical speed", "thrust margin"]
    assert f"shipland replay {folders['campaign']} " in text
    assert 'class="runs sortable"' in text and "<th>helicopter.mass_kg</th>" in text


def test_report_of_a_folder_that_is_none(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "not a run, comparison or campaign folder" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "missing")]) == 2


# ---- in a browser ----

def _program(env: str, *names: str) -> str | None:
    if os.environ.get(env):
        return os.environ[env]
    for name in names:
        found = shutil.which(name)
        if found:
            return found
    return None


@pytest.fixture(scope="module")
def browser():
    webdriver = pytest.importorskip("selenium.webdriver",
                                    reason="selenium is not installed (pip install selenium)")
    binary = _program("SHIPLAND_CHROMIUM", "chromium", "chromium-browser")
    driver_path = _program("SHIPLAND_CHROMEDRIVER", "chromedriver", "chromium-driver")
    if binary is None or driver_path is None:
        pytest.skip("no chromium binary or chromedriver found (Debian: apt-get install "
                    "chromium chromium-driver; or set SHIPLAND_CHROMIUM and "
                    "SHIPLAND_CHROMEDRIVER)")
    options = webdriver.ChromeOptions()
    options.binary_location = binary
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
                "--window-size=1400,1800", "--allow-file-access-from-files"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(options=options,
                              service=webdriver.ChromeService(executable_path=driver_path))
    driver.set_page_load_timeout(30)
    yield driver
    driver.quit()


@pytest.fixture(scope="module")
def artifacts(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("report-artifacts")


def _keep(path: Path) -> None:
    target = os.environ.get("SHIPLAND_ARTIFACTS")
    if target:
        folder = Path(target) / "report"
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, folder / path.name)


def _screenshot(driver, artifacts: Path, name: str) -> None:
    path = artifacts / f"{name}.png"
    assert driver.save_screenshot(str(path))
    _keep(path)


def _open(driver, page: Path) -> None:
    from selenium.webdriver.support.ui import WebDriverWait

    driver.get_log("browser")  # drop what an earlier page left
    driver.get(page.resolve().as_uri())
    WebDriverWait(driver, 20).until(
        lambda d: d.execute_script("return document.body.dataset.ready === '1'"))


def _no_console_errors(driver) -> None:
    severe = [entry for entry in driver.get_log("browser") if entry["level"] == "SEVERE"]
    assert not severe, severe


#: Pixels of a canvas that differ from its top-left pixel, and a digest of all of them.
CANVAS_STATE = """
const c = document.getElementById(arguments[0]);
const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
let drawn = 0, hash = 0;
for (let i = 0; i < d.length; i += 4) {
  if (d[i] !== d[0] || d[i + 1] !== d[1] || d[i + 2] !== d[2]) drawn++;
  hash = (hash * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) | 0;
}
return [drawn / (d.length / 4), hash];
"""


def _canvas(driver, ident: str) -> tuple[float, int]:
    drawn, digest = driver.execute_script(CANVAS_STATE, ident)
    return drawn, digest


def _check_replay(driver, artifacts: Path, name: str, canvases: list[str]) -> None:
    from selenium.webdriver.common.keys import Keys

    before = {c: _canvas(driver, c) for c in canvases}
    for ident, (drawn, _) in before.items():
        assert drawn > 0.01, f"{ident}: blank canvas"
    clock = driver.find_element("id", "clock").text
    _screenshot(driver, artifacts, f"{name}-start")
    slider = driver.find_element("id", "slider")
    slider.send_keys(Keys.END)
    assert driver.find_element("id", "clock").text != clock
    after = {c: _canvas(driver, c) for c in canvases}
    for ident in ("view3d", "image"):
        assert after[ident][1] != before[ident][1], f"{ident}: the slider changed nothing"
    _screenshot(driver, artifacts, f"{name}-end")
    driver.find_element("id", "play").click()  # from the end, play starts again at 0
    driver.execute_script("return new Promise(r => setTimeout(r, 300));")
    assert int(slider.get_attribute("value")) < int(slider.get_attribute("max"))
    _no_console_errors(driver)


def test_run_report_in_a_browser(folders, browser, artifacts):
    page = folders["run"] / REPORT_NAME
    if not page.exists():
        write_report(folders["run"])
    _open(browser, page)
    _no_console_errors(browser)
    _check_replay(browser, artifacts, "run", ["view3d", "image", "plot-h", "plot-thrust"])


def test_rectangular_sensor_in_a_browser(folders, browser, artifacts, tmp_path):
    """A body-fixed camera with a rectangular sensor: the view is a pyramid, the field of view
    on the image plane a rectangle (the signals of the gimbal run, drawn with that camera)."""
    import tomllib

    import tomli_w

    for name in ("timeseries.npz", "metrics.json"):
        shutil.copy2(folders["run"] / name, tmp_path / name)
    config = tomllib.loads((folders["run"] / "config.toml").read_text())
    config["camera"].update(model="strapdown", fov_shape="rectangle", tilt_deg=15.0)
    (tmp_path / "config.toml").write_text(tomli_w.dumps(config))
    _open(browser, write_report(tmp_path))
    _no_console_errors(browser)
    _check_replay(browser, artifacts, "rectangle", ["view3d", "image"])


def test_comparison_report_in_a_browser(folders, browser, artifacts):
    _open(browser, folders["comparison"] / REPORT_NAME)
    _no_console_errors(browser)
    _check_replay(browser, artifacts, "comparison",
                  ["view3d", "image", "plot-error", "plot-gear", "plot-h", "plot-thrust"])


def test_campaign_report_in_a_browser(folders, browser, artifacts):
    _open(browser, folders["campaign"] / REPORT_NAME)
    _no_console_errors(browser)
    for ident in ("landing-points", "hist-0", "hist-2", "hist-3"):
        assert _canvas(browser, ident)[0] > 0.01, f"{ident}: blank canvas"
    _screenshot(browser, artifacts, "campaign")
    first = "return [...document.querySelectorAll('table.runs tbody tr')]" \
            ".map(r => r.cells[0].textContent);"
    order = browser.execute_script(first)
    header = browser.find_elements("css selector", "table.runs th")
    header[0].click()
    header[0].click()  # descending by run index
    assert browser.execute_script(first) == sorted(order, key=int, reverse=True)
    _no_console_errors(browser)


# ---- one key convention; what the pages draw (issue #31) ----------------------------------

def test_one_key_convention_for_runs_comparisons_and_campaigns(folders):
    """The run report's metrics, the comparison's columns and the campaign table's columns are
    named by one flatten (records by dotted key, vectors by ``.x``): every metric of the
    comparison is a column of the campaign table under the same name."""
    from shipland.analysis.catalog import flatten_metrics
    from shipland.campaign.compare import read_comparison
    from shipland.campaign.store import CampaignStore

    columns, provenance = read_comparison(folders["comparison"] / "comparison.json")
    assert provenance["shipland_version"]
    table = CampaignStore(folders["campaign"]).read_table()
    for name, column in columns.items():
        missing = [k for k in column if k not in table.column_names]
        assert not missing, (name, missing)
    assert "landing_point_10s_m.x" in columns["paper"] and "contact" in columns["paper"]
    metrics = json.loads((folders["run"] / "metrics.json").read_text())
    page = render(folders["run"])
    for key in flatten_metrics(metrics):
        assert f"<td>{key}</td>" in page, key


LEGEND_ROW = """
const c = document.getElementById(arguments[0]);
const legend = JSON.parse(c.getAttribute('data-legend'));
const ctx = c.getContext('2d');
return legend.map(e => {
  const row = ctx.getImageData(Math.round(e.x0), Math.round(e.y), Math.round(e.x1 - e.x0), 2).data;
  const ink = [];
  for (let i = 0; i < row.length / 2; i += 4) {
    const v = Math.min(row[i], row[i + 1], row[i + 2]);
    ink.push(v <= 245);
  }
  return [e.label, e.dash, ink];
});
"""


def test_plot_legends_draw_each_line_as_it_is_drawn(folders, browser):
    """The thrust plot's legend draws the dashed limit dashed (gaps in its sample) and the
    applied thrust solid."""
    _open(browser, folders["run"] / REPORT_NAME if (folders["run"] / REPORT_NAME).exists()
          else write_report(folders["run"]))
    entries = {label: (dash, ink) for label, dash, ink in
               browser.execute_script(LEGEND_ROW, "plot-thrust")}
    assert set(entries) >= {"applied", "demanded", "limit"}
    dash, ink = entries["limit"]
    assert dash == [6, 4]
    gaps = sum(1 for a, b in zip(ink, ink[1:], strict=False) if a and not b)
    assert gaps >= 2 and 0.3 < sum(ink) / len(ink) < 0.9, ink
    dash, ink = entries["applied"]
    assert dash == [] and all(ink), ink
    _no_console_errors(browser)


def test_the_replay_has_scales_and_keeps_its_view_on_the_canvas(folders, browser, artifacts):
    """At t = 0 (the helicopter highest above the deck, the camera's footprint widest) the
    field-of-view lines end inside the 3-D canvas, and the view carries scales in metres."""
    page = folders["run"] / REPORT_NAME
    _open(browser, page if page.exists() else write_report(folders["run"]))
    view = browser.find_element("id", "view3d")
    width, height = int(view.get_attribute("width")), int(view.get_attribute("height"))
    fov = json.loads(view.get_attribute("data-fov"))
    assert len(fov) >= 5
    for x, y in fov:
        assert 0 <= x <= width and 0 <= y <= height, (x, y)
    scales = json.loads(view.get_attribute("data-scales"))
    texts = [text for text, *_ in scales]
    assert any(t.endswith(" m") for t in texts), texts  # the height ruler
    assert "x (m)" in texts or "y (m)" in texts, texts
    assert sum(1 for t in texts if re.fullmatch(r"-?\d+(\.\d+)?", t)) >= 3, texts  # grid ticks
    for _, x, y in scales:
        assert 0 <= x <= width and 0 <= y <= height
    _screenshot(browser, artifacts, "run-scales")
    _no_console_errors(browser)


def test_campaign_report_counts_the_square_as_the_summary_does(folders, browser, tmp_path):
    """A landing point 40 micrometres outside the square rounds to its edge at 4 decimals: the
    page counts it outside, as summary.json does."""
    import pyarrow.parquet as pq

    from shipland.campaign.store import CampaignStore
    from shipland.campaign.summary import summarize

    folder = tmp_path / "campaign"
    shutil.copytree(folders["campaign"], folder)
    store = CampaignStore(folder)
    (part,) = store.part_paths()
    table = pq.read_table(part)
    x = table.column("landing_point_10s_m.x").to_pylist()
    x[0] = 0.10004
    table = table.set_column(table.column_names.index("landing_point_10s_m.x"),
                             table.schema.field("landing_point_10s_m.x"), pa.array(x))
    pq.write_table(table, part)
    summary = summarize(store.read_table(), store.read_manifest(), {"runs": 4, "wall_time_s": 1.0,
                        "startup_s": 0.0}, target_half_side_m=0.1)
    (folder / "summary.json").write_text(json.dumps(summary))
    inside = summary["inside_square"]["count"]
    y0 = table.column("landing_point_10s_m.y").to_pylist()[0]
    assert abs(y0) <= 0.1  # the point rounds into the square: only x puts it outside
    assert inside == sum(1 for a, b in zip(x, table.column("landing_point_10s_m.y").to_pylist(),
                                           strict=True) if abs(a) <= 0.1 and abs(b) <= 0.1)
    data = data_block(render(folder))
    assert data["points"]["x"][0] == 0.1  # drawn at the edge ...
    assert data["points"]["inside"][0] is False  # ... and outside, as the summary counts
    assert sum(data["points"]["inside"]) == inside
    _open(browser, write_report(folder))
    caption = browser.find_element("id", "landing-points").get_attribute("data-caption")
    assert caption == f"4 runs, {inside} inside the 0.20 m square", caption
    _no_console_errors(browser)
