"""MkDocs hook: the pages' generated parts, made from the code at build time.

A page asks for a part with an HTML comment on a line of its own:

- ``<!-- shipland:signals -->``: every logged signal (``shipland.sim.layout.SIGNAL_FIELDS``);
- ``<!-- shipland:metrics -->``: every key of ``metrics.json`` with its unit;
- ``<!-- shipland:columns -->``: every column of a campaign's Parquet table;
- ``<!-- shipland:extras -->``: the optional extras;
- ``<!-- shipland:cli -->``: the command-line reference, from the argparse parser;
- ``<!-- shipland:include FILE -->``: a file of the repository (``CHANGELOG.md``);
- ``<!-- shipland:readme TITLE -->``: the README's section of that heading, with its
  subsections (``readme-only``: without them).

An unknown part, or a README heading that is gone, fails the build.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MARKER = re.compile(r"^<!-- shipland:([a-z-]+)(?: (.+?))? -->$", re.MULTILINE)
HEADING = re.compile(r"^(#{1,6}) (.+?)\s*$")


class GenerationError(Exception):
    """A marker that cannot be filled (the build stops)."""


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _table(header: list[str], rows: list[list[object]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _unit(unit: str) -> str:
    return f"`{unit}`" if unit else ""


def signals_table() -> str:
    from shipland.sim.layout import SIGNAL_FIELDS
    from shipland.sim.timeseries import signal_dims

    rows = [[f"`{f.name}`", ", ".join(signal_dims(f.name, f.size)) if f.name != "time"
             else "time (the coordinate)", f.size, _unit(f.unit), f.description]
            for f in SIGNAL_FIELDS]
    return _table(["signal", "dimensions (netCDF, xarray)", "columns (npz)", "unit",
                   "meaning"], rows)


def metrics_table() -> str:
    from shipland.analysis.catalog import METRIC_FIELDS

    rows = [[f"`{f.key}`", _unit(f.unit), f.description] for f in METRIC_FIELDS]
    return _table(["key", "unit", "meaning"], rows)


def columns_table() -> str:
    from shipland.analysis.catalog import campaign_columns

    rows = [[f"`{f.key}`", _unit(f.unit) if f.unit != "from the name" else "from the name",
             f.description] for f in campaign_columns()]
    return _table(["column", "unit", "meaning"], rows)


def extras_table() -> str:
    import tomllib

    from shipland.metadata import EXTRAS

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    rows = [[f"`shipland[{name}]`", ", ".join(f"`{d}`" for d in packages),
             EXTRAS.get(name, "")] for name, packages in extras.items()]
    return _table(["extra", "packages", "what needs it"], rows)


def _subcommands():
    from shipland.cli import build_parser

    parser = build_parser()
    action = parser._subparsers._group_actions[0]
    helps = {a.dest: a.help for a in action._choices_actions}
    return parser, action.choices, helps


def _option_row(action) -> list[object] | None:
    import argparse

    if isinstance(action, argparse._HelpAction) or action.help == argparse.SUPPRESS:
        return None
    if action.option_strings:
        name = ", ".join(f"`{s}`" for s in action.option_strings)
        if action.nargs != 0:
            metavar = action.metavar or (
                "{" + ",".join(map(str, action.choices)) + "}" if action.choices
                else action.dest.upper())
            name += f" `{metavar}`"
    else:
        name = f"`{action.metavar or action.dest}`"
    default = action.default
    flag = action.nargs == 0  # store_true, store_false, version: no value to default
    shown = ("" if flag or default in (None, [], argparse.SUPPRESS) or not action.option_strings
             else f"`{default}`")
    return [name, shown, " ".join((action.help or "").split())]


def cli_reference() -> str:
    """One section per sub-command: what it does, its usage line and its arguments."""
    os.environ["COLUMNS"] = "100"  # argparse wraps the usage to the terminal's width
    parser, commands, helps = _subcommands()
    parts = [f"```\n{parser.format_usage().strip()}\n```",
             "Options before the command: `--version` prints the version, `--debug` prints "
             "the traceback of an internal fault. `python -m shipland` is the same command."]
    for name, sub in commands.items():
        usage = sub.format_usage().strip()
        rows = [row for a in sub._actions if (row := _option_row(a)) is not None]
        description = " ".join((sub.description or helps.get(name) or "").split())
        parts += [f"## shipland {name}", description, f"```\n{usage}\n```",
                  _table(["argument", "default", "meaning"], rows)]
    return "\n\n".join(parts)


def readme_section(title: str, subsections: bool = True) -> str:
    lines = (ROOT / "README.md").read_text().splitlines()
    start = level = None
    for i, line in enumerate(lines):
        match = HEADING.match(line)
        if match and match.group(2) == title:
            start, level = i, len(match.group(1))
            break
    if start is None:
        raise GenerationError(f"README.md has no heading {title!r} (docs ask for it)")
    end = len(lines)
    in_code = False
    for i in range(start + 1, len(lines)):
        if lines[i].startswith("```"):
            in_code = not in_code
        match = None if in_code else HEADING.match(lines[i])
        if match and (len(match.group(1)) <= level or not subsections):
            end = i
            break
    return "\n".join(lines[start:end]).strip()


def fill(markdown: str, page: str = "") -> str:
    """Replace every marker of ``markdown`` by its part."""

    def part(match: re.Match) -> str:
        kind, argument = match.group(1), match.group(2)
        makers = {"signals": signals_table, "metrics": metrics_table, "columns": columns_table,
                  "extras": extras_table, "cli": cli_reference}
        if kind in makers:
            return makers[kind]()
        if kind == "include":
            return (ROOT / argument).read_text().strip()
        if kind in ("readme", "readme-only"):
            return readme_section(argument, subsections=kind == "readme")
        raise GenerationError(f"{page}: unknown marker shipland:{kind}")

    return MARKER.sub(part, markdown)


def on_page_markdown(markdown: str, page, config, files) -> str:
    from mkdocs.exceptions import PluginError

    try:
        return fill(markdown, page.file.src_path)
    except GenerationError as exc:
        raise PluginError(str(exc)) from None


_ROLE = re.compile(r":(?:func|meth|class|data|mod|attr|exc|obj):(?=<code>)")


def on_page_content(html: str, page, config, files) -> str:
    """Drop the Sphinx roles (``:func:``) the docstrings use before their code spans."""
    return _ROLE.sub("", html)


if __name__ == "__main__":  # print a page's generated Markdown: python docs/hooks.py PAGE.md
    import sys

    print(fill((ROOT / "docs" / sys.argv[1]).read_text(), sys.argv[1]))
