"""The distribution: one version, extras, the optional Dask, ``python -m shipland``, the scenario
schema and a validation that names every bad field."""

from __future__ import annotations

import ast
import importlib.metadata
import json
import re
import subprocess
import sys
import textwrap
import tomllib
from importlib import resources
from pathlib import Path

import pytest

import shipland
from shipland.cli import main
from shipland.config import ScenarioConfig

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "shipland"
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_one_version_in_one_place():
    version = PYPROJECT["project"]["version"]
    assert shipland.__version__ == version == importlib.metadata.version("shipland")
    literal = re.compile(r"""version\w*\s*(:\s*str)?\s*=\s*["']\d+\.\d""", re.IGNORECASE)
    for path in SRC.rglob("*.py"):  # read from the metadata, never written in the code
        assert not literal.search(path.read_text()), path
    citation = (ROOT / "CITATION.cff").read_text()
    assert f'version: "{version}"' in citation  # the citation file follows it


def test_the_version_is_a_release_of_the_changelog():
    """Outputs record the version, so it moves with the changes: it is the CHANGELOG's latest
    release, or, while changes are listed as unreleased, a development version of the next
    one."""
    version = PYPROJECT["project"]["version"]
    changelog = (ROOT / "CHANGELOG.md").read_text()
    sections = re.split(r"^## ", changelog, flags=re.M)[1:]
    releases = [re.match(r"\[(\d+\.\d+\.\d+)\] - \d{4}-\d{2}-\d{2}\n", s) for s in sections]
    latest = next(m.group(1) for m in releases if m)
    unreleased = [s for s in sections if s.startswith("[Unreleased]")]
    listed = bool(unreleased and re.search(r"^- ", unreleased[0], re.M))
    if listed:
        match = re.fullmatch(r"(\d+)\.(\d+)\.(\d+)\.dev\d+", version)
        assert match, "changes listed as unreleased: the version is a .devN of the next release"
        assert tuple(map(int, match.groups())) > tuple(map(int, latest.split(".")))
    else:
        assert version == latest, (version, latest)
    assert sections[0].startswith(("[Unreleased]", f"[{latest}]"))  # newest first


def test_version_and_python_m(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out.strip() == f"shipland {shipland.__version__}"
    proc = subprocess.run([sys.executable, "-m", "shipland", "--version"], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"shipland {shipland.__version__}"


def test_typed_marker_and_extras():
    assert resources.files("shipland").joinpath("py.typed").is_file()
    project = PYPROJECT["project"]
    assert not [d for d in project["dependencies"] if d.startswith(("dask", "distributed"))]
    extras = project["optional-dependencies"]
    assert {"dask", "analysis", "test", "docs", "dev"} <= extras.keys()
    assert any(d.startswith("dask[distributed]") for d in extras["dask"])
    assert {d.split(">")[0] for d in extras["analysis"]} >= {"xarray", "pandas"}
    assert "Typing :: Typed" in project["classifiers"]
    assert PYPROJECT["tool"]["setuptools"]["package-data"]["shipland"] == ["py.typed"]


def test_the_solver_is_an_extra_and_imported_only_inside_functions():
    """Capytaine and meshio come with the ``hydro`` extra alone (the test extra includes it),
    never with the core install, and no module imports them at its top level; the shipped RAO
    tables are package data."""
    project = PYPROJECT["project"]
    extras = project["optional-dependencies"]
    assert {d.split(">")[0] for d in extras["hydro"]} == {"capytaine", "meshio"}
    own = [d for d in extras["test"] if d.startswith("shipland[")]
    assert len(own) == 1 and "hydro" in own[0][len("shipland["):-1].split(",")
    assert not [d for d in project["dependencies"] if d.startswith(("capytaine", "meshio"))]
    assert "data/*.csv" in PYPROJECT["tool"]["setuptools"]["package-data"]["shipland.ship"]
    for path in SRC.rglob("*.py"):
        tree = ast.parse(path.read_text())
        top = [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)
               and any((a.name if isinstance(n, ast.Import) else n.module or "").split(".")[0]
                       in ("capytaine", "meshio") for a in n.names)]
        assert not top, f"{path}: imports the solver at module level"


def _imports_dask(node: ast.AST) -> bool:
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    elif isinstance(node, ast.ImportFrom):
        names = [node.module or ""]
    else:
        return False
    return any(n.split(".")[0] in ("dask", "distributed") or n.endswith("dask_plugin")
               for n in names)


def test_dask_is_imported_only_inside_functions():
    """Every import of dask, distributed or the worker plugin that needs them is in a function
    body (the plugin module itself is imported only that way)."""
    for path in SRC.rglob("*.py"):
        if path.name == "dask_plugin.py":
            continue
        tree = ast.parse(path.read_text())
        top = [n for n in tree.body if _imports_dask(n)]
        top += [n for stmt in tree.body if isinstance(stmt, ast.If | ast.Try)
                for n in ast.walk(stmt) if _imports_dask(n)]
        assert not top, f"{path}: imports dask at module level (line {top[0].lineno})"


BLOCK_DASK = textwrap.dedent("""
    import sys
    sys.modules["dask"] = None
    sys.modules["distributed"] = None
""")


def _python(code: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", BLOCK_DASK + textwrap.dedent(code)],
                          capture_output=True, text=True, cwd=cwd, timeout=600)


def test_everything_but_scheduler_runs_without_dask(tmp_path):
    proc = _python("""
        import importlib, pkgutil
        import shipland
        for info in pkgutil.walk_packages(shipland.__path__, "shipland."):
            if info.name not in ("shipland.campaign.dask_plugin", "shipland.__main__",
                                 "shipland.cli.__main__"):
                importlib.import_module(info.name)
        from shipland.campaign import run_campaign
        from shipland.cli import main
        assert main(["validate", "A"]) == 0
        run_campaign("A", 2, out_dir="camp", overrides={"simulation.t0_s": 95.0,
                     "simulation.duration_s": 0.02}, workers=0, progress=False, plots=False)
        print("ok")
    """, tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.strip().endswith("ok")
    assert (tmp_path / "camp" / "summary.json").is_file()


def test_scheduler_without_dask_names_the_extra(tmp_path):
    proc = _python("""
        import sys
        from shipland.cli import main
        sys.exit(main(["campaign", "A", "--runs", "1", "--t0", "95", "--duration", "0.02",
                       "--no-plots", "--no-progress", "--scheduler", "tcp://127.0.0.1:9",
                       "--out", "camp"]))
    """, tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr.startswith("shipland: error: --scheduler needs the Python package")
    assert 'pip install "shipland[dask]"' in proc.stderr
    assert "Traceback" not in proc.stderr


def test_schema_prints_the_json_schema(tmp_path, capsys):
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["$schema"].startswith("https://json-schema.org/")
    assert set(schema["properties"]) == set(ScenarioConfig.model_fields)
    assert schema["additionalProperties"] is False  # unknown keys are errors, as in the loader
    simulation = schema["$defs"]["SimulationConfig"]["properties"]
    assert simulation["dt_s"]["exclusiveMinimum"] == 0
    assert "predictor" in simulation["t0_s"]["description"]
    out = tmp_path / "scenario.schema.json"
    assert main(["schema", "--out", str(out)]) == 0
    assert json.loads(out.read_text()) == schema


def test_schema_accepts_the_builtin_scenarios():
    jsonschema = pytest.importorskip("jsonschema")
    from shipland.cli import scenario_json_schema
    from shipland.config.loader import read_scenario_dict

    schema = scenario_json_schema()
    for name in ("A", "B", "SS4"):
        jsonschema.validate(read_scenario_dict(name), schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"helicopter": {"mass_kg": -1.0}}, schema)


def test_validate_lists_every_bad_field(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(textwrap.dedent("""
        [simulation]
        dt_s = -0.001
        noise = "loud"
        [helicopter]
        mass_kg = "heavy"
        colour = "red"
        [camera]
        focal_length_m = 0.0
    """))
    assert main(["validate", str(bad)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 5, lines
    assert all(line.startswith("shipland: error: ") for line in lines)
    text = "\n".join(lines)
    assert "simulation.dt_s: must be in (0, 0.05] (got -0.001)" in text
    assert "simulation.noise: Input should be 'paper', 'centered' or 'none' (got 'loud')" in text
    assert "helicopter.mass_kg: Input should be a valid number" in text
    assert "helicopter.colour: unknown key" in text
    assert "camera.focal_length_m: must be in [0.0001, 1] (got 0.0)" in text


def test_run_still_says_one_line_for_many_bad_fields(tmp_path, capsys):
    argv = ["run", "A", "--set", "simulation.dt_s=-1", "--set", "helicopter.mass_kg=-1",
            "--no-plots", "--out", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "[+1 more error]" in err
