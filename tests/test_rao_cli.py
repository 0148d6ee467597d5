"""``shipland rao``: bad input is one line and exit 2 before any solver runs, a missing extra
names it, and a table it writes is one that ``ship.spectral.rao_table`` reads."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from shipland.cli import main


@pytest.mark.parametrize(("argv", "fragment"), [
    (["parametric", "--out", "t.txt"], "--out: the table is a CSV file"),
    (["parametric", "--block-coefficient", "1.5", "--out", "t.csv"],
     "--block-coefficient: must be in [0.2, 0.9]"),
    (["parametric", "--length", "0", "--out", "t.csv"], "--length: must be in [1, 500] m"),
    (["parametric", "--panels", "5", "--out", "t.csv"], "--panels: must be in [20, 50000]"),
    (["parametric", "--gm", "-1", "--out", "t.csv"], "--gm: must be in [0.05, 20] m"),
    (["parametric", "--frequencies", "0.1", "2", "2.5", "--out", "t.csv"],
     "--frequencies: COUNT must be a whole number"),
    (["parametric", "--frequencies", "2", "0.1", "10", "--out", "t.csv"],
     "--frequencies: at least two increasing frequencies"),
    (["parametric", "--headings", "0", "--out", "t.csv"], "--headings: must be in [1, 181]"),
    (["parametric", "--speeds", "-3", "--out", "t.csv"], "--speeds: each in [0, 48] kn"),
    (["parametric", "--roll-damping", "2", "--out", "t.csv"], "--roll-damping: must be in [0, 1]"),
    (["hull.stl", "--length", "100", "--gm", "1", "--out", "t.csv"],
     "--length: only for HULL = parametric"),
    (["hull.stl", "--out", "t.csv"], "--gm / --kg: a mesh file needs"),
    (["missing.stl", "--gm", "1", "--out", "t.csv"], "no such mesh file"),
])
def test_bad_input_is_one_line_naming_the_option(argv, fragment, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "hull.stl").write_text("solid empty\nendsolid empty\n")
    assert main(["rao", *argv]) == 2, argv
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("shipland: error: "), err
    assert fragment in err and "Traceback" not in err
    assert not (tmp_path / "t.csv").exists()


def test_a_mesh_file_without_faces_is_one_line(tmp_path, capsys):
    pytest.importorskip("capytaine", reason="the hydro extra (Capytaine) is not installed")
    (tmp_path / "hull.stl").write_text("solid empty\nendsolid empty\n")
    assert main(["rao", str(tmp_path / "hull.stl"), "--gm", "1",
                 "--out", str(tmp_path / "t.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("shipland: error: HULL: ")
    assert "no triangle or quadrilateral faces" in err


def test_gm_and_kg_together_are_refused(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["rao", "parametric", "--gm", "1", "--kg", "5", "--out", "t.csv"])
    assert stop.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_without_the_extra_it_names_the_extra(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "capytaine", None)  # import capytaine -> ImportError
    assert main(["rao", "parametric", "--out", str(tmp_path / "t.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and 'pip install "shipland[hydro]"' in err
    assert not (tmp_path / "t.csv").exists()


def test_a_table_it_writes_drives_a_spectral_ship(tmp_path, capsys):
    pytest.importorskip("capytaine", reason="the hydro extra (Capytaine) is not installed")
    from shipland.config import load_scenario
    from shipland.ship.deck import spectral_motion
    from shipland.ship.rao_table import load_rao_table, read_table_comments

    out = tmp_path / "hull.csv"
    assert main(["rao", "parametric", "--panels", "200", "--frequencies", "0.2", "1.4", "7",
                 "--headings", "5", "--speeds", "0", "15", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "natural periods" in printed and str(out) in printed
    comments = read_table_comments(out)
    assert any(c.startswith("solver: capytaine") for c in comments)
    assert any(c.startswith("mesh: parametric hull") for c in comments)
    table = load_rao_table(out)
    assert table.frequency_radps.size == 7 and table.speed_mps.size == 2
    scenario = load_scenario("SS4", {"ship.spectral.rao_table": str(out),
                                     "ship.spectral.seed": 1})
    motion = spectral_motion(scenario, np.arange(0.0, 60.0, 0.5))
    assert np.all(np.isfinite(motion.euler_rad)) and np.std(motion.position_m[:, 2]) > 0.1
