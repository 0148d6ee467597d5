"""Figures 6-17 (shipland.analysis.plots): each builds, carries data, and saves as PNG."""

from __future__ import annotations

import dataclasses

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
