"""The documentation reads the same on the repository's page and in the site: every generated
part (the command-line and API references, the changelog, the tables) is written into the
Markdown, and a part that no longer matches the code fails here (``python docs/hooks.py
--write`` writes them again)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


@pytest.fixture(scope="module")
def hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", DOCS / "hooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_no_generated_part_is_stale(hooks):
    assert hooks.stale_pages() == [], "run: python docs/hooks.py --write"


def test_the_generated_pages_hold_their_content(hooks):
    """On the repository's page (no site build) cli.md, api.md and changelog.md are read as
    they are: they hold the reference, not a marker for a generator or a mkdocstrings
    directive."""
    cli = (DOCS / "cli.md").read_text()
    assert "## shipland run" in cli and "| `--figure-format` `FORMATS` |" in cli
    api = (DOCS / "api.md").read_text()
    assert "### `simulate`" in api and "**Parameters**" in api and ":::" not in api
    assert ":func:" not in api and ":class:" not in api  # roles made into code spans
    changelog = (DOCS / "changelog.md").read_text()
    assert (ROOT / "CHANGELOG.md").read_text().strip() in changelog
    formats = (DOCS / "file-formats.md").read_text()
    assert "| `contact.vertical_speed_mps` | `m/s` |" in formats
    assert "| `disturbance.force_sin_amplitude_mps2` " not in formats  # a parameter: KEY row
    started = (DOCS / "getting-started.md").read_text()
    assert "## Quick start" in started and "| `shipland[vision]` |" in started
    for page in hooks.pages():
        text = page.read_text()
        opened = re.findall(r"^<!-- shipland:([a-z-]+)", text, re.M)
        closed = re.findall(r"^<!-- /shipland:([a-z-]+) -->$", text, re.M)
        assert opened == closed, page.name  # every part closed: its content is on the page


def test_a_stale_part_is_found_and_written_again(hooks, tmp_path, monkeypatch):
    page = tmp_path / "file-formats.md"
    fresh = (DOCS / "file-formats.md").read_text()
    page.write_text(fresh.replace("| `min_h_m2` | `m^2` |", "| `min_h_m2` | `m` |"))
    monkeypatch.setattr(hooks, "DOCS", tmp_path)
    assert hooks.stale_pages() == ["file-formats.md"]
    assert hooks.write_pages() == ["file-formats.md"]
    assert page.read_text() == fresh and hooks.stale_pages() == []
    bare = tmp_path / "cli.md"  # a marker without its part gets one, closed
    bare.write_text("# Command line\n\n<!-- shipland:cli -->\n")
    assert "cli.md" in hooks.stale_pages()
    hooks.write_pages()
    assert bare.read_text().rstrip().endswith("<!-- /shipland:cli -->")
    assert "## shipland compare" in bare.read_text()


def test_links_of_the_pages_point_at_files(hooks):
    """Every relative link of docs/ (the README's section included as they are) names a file
    that exists, so the pages' links work on the repository's page as in the site."""
    for page in DOCS.glob("*.md"):
        for target in re.findall(r"\]\(([^)\s#]+)(?:#[^)]*)?\)", page.read_text()):
            if re.match(r"^[a-z]+:", target):
                continue
            assert (page.parent / target).exists(), (page.name, target)
