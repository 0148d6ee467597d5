"""Figures 6-17 (shipland.analysis.plots): each builds, carries data, and saves as PNG."""

from __future__ import annotations

import dataclasses
import multiprocessing
import threading

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from shipland import simulate
from shipland.analysis import plots

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

EXPECTED_FILES = [
    "fig06_trajectory.png",
    "fig07_features.png",
    "fig08_attitude.png",
    "fig09_uncertainty.png",
    "fig10_torque_bound.png",
    "fig11_control_inputs.png",
    "fig12_image_plane.png",
    "fig16_barrier.png",
    "fig17_velocity.png",
]


@pytest.fixture(scope="module")
def result():
    return simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.duration_s": 2.0})


def _truncated(result, rows: int):
    signals = {name: np.asarray(v)[:rows] for name, v in result.signals.items()}
    return dataclasses.replace(result, signals=signals)


def test_figure_names_in_paper_order():
    assert list(plots.FIGURES) == [
        "trajectory", "features", "attitude", "uncertainty", "torque_bound",
        "control_inputs", "image_plane", "barrier", "velocity",
    ]
    assert [plots.figure_filename(name) for name in plots.FIGURES] == EXPECTED_FILES


@pytest.mark.parametrize("name", list(plots.FIGURES))
def test_figure_has_titled_axes_with_data(result, name):
    fig = plots.FIGURES[name](result)
    assert isinstance(fig, Figure)
    assert fig.axes, name
    suptitle = fig._suptitle.get_text() if fig._suptitle is not None else ""
    assert "Scenario A" in suptitle and "paper" in suptitle and "visibility filter on" in suptitle
    for ax in fig.axes:
        assert ax.get_title() or suptitle
    lines = [line for ax in fig.axes for line in ax.get_lines()]
    assert any(np.size(line.get_xdata()) > 10 for line in lines), name
    for line in lines:
        # decimated: never more points than the limit (plus the kept first and last rows)
        assert np.size(line.get_xdata()) <= plots.MAX_POINTS + 4


def test_image_plane_has_fov_circle_in_mm(result):
    fig = plots.image_plane(result)
    ax = fig.axes[0]
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    assert len(circles) == 1
    iota_mm = 1e3 * result.config.camera.fov_radius_m
    assert circles[0].get_radius() == pytest.approx(iota_mm)
    assert circles[0].center == pytest.approx((0.0, 0.0))
    ext = circles[0].get_path().transformed(circles[0].get_patch_transform()).get_extents()
    assert ext.width == pytest.approx(2 * iota_mm, rel=1e-3)
    # the 4 tracks are in mm: the start points (about 2.4 mm off centre at 4 m altitude)
    tracks = [line for line in ax.get_lines() if np.size(line.get_xdata()) > 10]
    assert len(tracks) == 4
    u0 = 1e3 * result.signals["image_u"][0]
    assert tracks[0].get_xdata()[0] == pytest.approx(u0[0])
    assert 0.5 < np.max(np.abs(u0)) < 10.0


def test_decimation_keeps_envelope_and_ends():
    t = np.linspace(0.0, 20.0, 20001)
    y = np.sin(t) + np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0)  # chattering signal
    idx = plots._decimate_index(y)
    assert idx.size <= plots.MAX_POINTS + 4
    assert idx[0] == 0 and idx[-1] == t.size - 1
    assert np.all(np.diff(idx) > 0)
    assert y[idx].max() == pytest.approx(y.max()) and y[idx].min() == pytest.approx(y.min())
    y[5] = np.nan  # non-finite: plain stride, still bounded
    assert plots._decimate_index(y).size <= plots.MAX_POINTS + 4


def test_save_all_figures_writes_pngs(result, tmp_path):
    paths = plots.save_all_figures(result, tmp_path / "figs")
    assert [p.name for p in paths] == EXPECTED_FILES
    for path in paths:
        data = path.read_bytes()
        assert data[:8] == PNG_SIGNATURE, path.name
        assert len(data) > 5000, path.name


def test_figures_drawn_in_two_processes_are_the_serial_ones(result, tmp_path, monkeypatch):
    """draw_jobs forks a child for every other figure where it can: the same files, byte for
    byte, in the same order, as one process drawing them all; a child that fails leaves its
    figures to the parent."""
    serial_dir, parallel_dir, failed_dir = tmp_path / "serial", tmp_path / "two", tmp_path / "f"
    monkeypatch.setattr(threading, "active_count", lambda: 2)  # "another thread": serial
    serial = plots.save_all_figures(result, serial_dir)
    monkeypatch.setattr(threading, "active_count", lambda: 1)
    forks = []
    context = multiprocessing.get_context("fork")
    real_process = context.Process

    def counting(*args, **kwargs):
        forks.append(kwargs.get("args"))
        return real_process(*args, **kwargs)

    monkeypatch.setattr(context, "Process", counting)
    parallel = plots.save_all_figures(result, parallel_dir)
    assert len(forks) == 1 and len(forks[0][0]) == len(EXPECTED_FILES) // 2
    assert [p.name for p in parallel] == [p.name for p in serial] == EXPECTED_FILES
    for a, b in zip(serial, parallel, strict=True):
        assert a.read_bytes() == b.read_bytes(), a.name

    def failing(jobs, conn):
        conn.close()  # dies without sending: its figures are the parent's
    monkeypatch.setattr(plots, "_draw_share", failing)
    failed = plots.save_all_figures(result, failed_dir)
    assert [p.name for p in failed] == EXPECTED_FILES and all(p.exists() for p in failed)


@pytest.mark.parametrize("rows", [0, 1])
def test_empty_or_single_row_result(result, rows, tmp_path):
    short = _truncated(result, rows)
    for name, make in plots.FIGURES.items():
        fig = make(short)
        assert isinstance(fig, Figure) and fig.axes, name
        assert "no data" in fig.axes[0].texts[0].get_text()
    assert plots.save_all_figures(short, tmp_path) == []


def test_very_short_result(result, tmp_path):
    short = _truncated(result, 3)
    paths = plots.save_all_figures(short, tmp_path)
    assert [p.name for p in paths] == EXPECTED_FILES


def test_result_plot_method(result):
    assert isinstance(result.plot("barrier"), Figure)
    with pytest.raises(KeyError):
        result.plot("nope")


# ---- figures fit for a paper (issue #31) ----------------------------------------------------

def _pixels(fig, dpi: int = 100) -> np.ndarray:
    """The figure drawn as an RGB array (rows from the top)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig.set_dpi(dpi)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].astype(int)


def test_fig11_shows_the_demand_above_the_chatter(result):
    """In every panel of Fig. 11 the demand is drawn in its own, opaque colour above the
    applied input's band: pixels of that colour cover most of the demand's drawn length
    (the band hid it before, and the legend's colours were blends of overlapping lines)."""
    from matplotlib.colors import to_rgb

    fig = plots.control_inputs(result)
    image = _pixels(fig)
    red = np.array(to_rgb(plots.DEMAND_COLOR)) * 255
    height = image.shape[0]
    for ax in fig.axes:
        box = ax.get_window_extent()
        rows = slice(int(height - box.y1) + 2, int(height - box.y0) - 2)
        cols = slice(int(box.x0) + 2, int(box.x1) - 2)
        region = image[rows, cols]
        legend = ax.get_legend().get_window_extent()
        mask = np.ones(region.shape[:2], bool)  # leave the legend out
        mask[max(0, int(height - legend.y1) - rows.start):int(height - legend.y0) - rows.start,
             max(0, int(legend.x0) - cols.start):int(legend.x1) - cols.start] = False
        demand = np.abs(region - red).sum(axis=2) < 40
        assert np.count_nonzero(demand & mask) > 0.5 * region.shape[1], ax.get_ylabel()
        for handle, text in zip(ax.get_legend().legend_handles, ax.get_legend().get_texts(),
                                strict=True):  # each entry has its artist's colour
            drawn = [a for a in [*ax.lines, *ax.collections] if a.get_label() == text.get_text()]
            assert drawn, text.get_text()
            colour = (handle.get_facecolor() if hasattr(handle, "get_facecolor")
                      and not hasattr(handle, "get_xdata") else handle.get_color())
            artist = drawn[0]
            mine = (artist.get_facecolor() if not hasattr(artist, "get_xdata")
                    else artist.get_color())
            from matplotlib.colors import to_rgba_array

            assert np.allclose(to_rgba_array(colour)[0], to_rgba_array(mine)[0]), text.get_text()


def test_fig06_3d_panel_has_equal_axes(result):
    fig = plots.trajectory(result)
    ax3 = next(ax for ax in fig.axes if ax.name == "3d")
    spans = [np.ptp(ax3.get_xlim()), np.ptp(ax3.get_ylim()), np.ptp(ax3.get_zlim())]
    assert np.allclose(spans, spans[0]), spans
    assert np.allclose(ax3.get_box_aspect() / ax3.get_box_aspect()[0], 1.0)


def test_figure_formats_dpi_and_the_paper_style_from_the_cli(tmp_path):
    """``run --figure-format png,pdf,svg --dpi 200 --figure-style paper``: each figure in each
    format under the paper's figure number, the PNG at 200 dpi, no title inside a figure."""
    from PIL import Image

    from shipland.cli import main

    out = tmp_path / "paper"
    base = ["run", "A", "--t0", "95", "--duration", "1", "--noise", "none", "--no-report",
            "--set", "simulation.log_period_s=0.01"]
    assert main([*base, "--out", str(out), "--figure-format", "png,pdf,svg", "--dpi", "200",
                 "--figure-style", "paper"]) == 0
    for name in EXPECTED_FILES:
        stem = name.removesuffix(".png")
        for fmt in ("png", "pdf", "svg"):
            assert (out / f"{stem}.{fmt}").stat().st_size > 1000, (stem, fmt)
    assert (out / "fig11_control_inputs.pdf").read_bytes()[:5] == b"%PDF-"
    dpi = Image.open(out / "fig11_control_inputs.png").info["dpi"]
    assert np.allclose(dpi, 200, atol=0.5)
    paper = (out / "fig11_control_inputs.svg").read_text()
    assert main([*base, "--out", str(tmp_path / "plain"), "--figure-format", "svg"]) == 0
    plain = (tmp_path / "plain" / "fig11_control_inputs.svg").read_text()
    assert "Control inputs: thrust T" in plain and "thrust T</text>" in plain
    assert "Control inputs" not in paper and "thrust T</text>" not in paper
    assert "T (N)" in paper  # the axis labels stay
    assert not (tmp_path / "plain" / "fig11_control_inputs.png").exists()


def test_figure_options_refuse_what_they_cannot_write(tmp_path, capsys):
    from shipland.cli import main

    with pytest.raises(SystemExit) as done:
        main(["run", "A", "--figure-format", "png,gif", "--out", str(tmp_path)])
    assert done.value.code == 2
    assert "gif is not a figure format (allowed: png, pdf, svg" in capsys.readouterr().err
    with pytest.raises(ValueError, match="style"):
        plots.FigureOptions(style="poster")
