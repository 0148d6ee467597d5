"""The pages' generated parts, written into the Markdown itself, so that a page reads the same
on the repository's web page and in the site.

A generated part sits between two HTML comments (invisible on both):
``<!-- shipland:KIND ARGUMENT -->`` and ``<!-- /shipland:KIND -->``; ``python docs/hooks.py
--write`` fills every part of every page from the code, ``python docs/hooks.py --check`` says
which are stale (``tests/test_docs.py`` runs it), and the MkDocs build (this file is its hook)
fills them again, so the site never shows a stale part either. The kinds:

- ``signals``: every logged signal (``shipland.sim.layout.SIGNAL_FIELDS``);
- ``metrics``: every key of ``metrics.json`` with its unit;
- ``columns``: every column of a campaign's Parquet table;
- ``extras``: the optional extras;
- ``cli``: the command-line reference, from the argparse parser;
- ``api OBJECT [MEMBER,...]``: the reference of a Python object from its docstring (a
  module's: the members named);
- ``include FILE``: a file of the repository (``CHANGELOG.md``), its links made relative to
  ``docs/``;
- ``readme TITLE``: the README's section of that heading, with its subsections
  (``readme-only``: without them), its links made relative to ``docs/``;
- ``blocks ARGS``: the diagram of a scenario's closed loop as ``shipland blocks ARGS
  --format mermaid`` prints it, made from the wiring itself.

An unknown part, or a README heading that is gone, fails the build.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
OPEN = re.compile(r"^<!-- shipland:([a-z-]+)(?: (.+?))? -->$", re.MULTILINE)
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

    rows = [[f"`{f.key}`", _unit(f.unit), f.description.replace("``", "`")]
            for f in METRIC_FIELDS]
    return _table(["key", "unit", "meaning"], rows)


def columns_table() -> str:
    from shipland.analysis.catalog import campaign_columns

    rows = [[f"`{f.key}`", _unit(f.unit) if f.unit != "from the name" else "from the name",
             f.description.replace("``", "`")] for f in campaign_columns()]
    return _table(["column", "unit", "meaning"], rows)


def extras_table() -> str:
    import tomllib

    from shipland.metadata import EXTRAS

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    rows = [[f"`shipland[{name}]`", ", ".join(f"`{d}`" for d in packages),
             EXTRAS.get(name, "")] for name, packages in extras.items()]
    return _table(["extra", "packages", "what needs it"], rows)


def observation_table() -> str:
    from shipland.control.observation import OBSERVATION_FIELDS, OBSERVATION_SLICES

    rows = [[f"`{f.name}`", f"{OBSERVATION_SLICES[f.name].start}"
             + (f"-{OBSERVATION_SLICES[f.name].stop - 1}" if f.size > 1 else ""), f.size,
             _unit(f.unit), f.description] for f in OBSERVATION_FIELDS]
    return _table(["field", "index", "size", "unit", "meaning"], rows)


def commands_table() -> str:
    from shipland.control.observation import COMMAND_FIELDS

    rows = []
    for kind, fields in COMMAND_FIELDS.items():
        index = 0
        for f in fields:
            where = f"{index}" + (f"-{index + f.size - 1}" if f.size > 1 else "")
            rows.append([f"`{kind}`", where, f"`{f.name}`", _unit(f.unit), f.description])
            index += f.size
    return _table(["command", "index", "value", "unit", "meaning"], rows)


# ---- the command line ------------------------------------------------------------------------

def _subcommands():
    from shipland.cli import build_parser

    parser = build_parser()
    action = parser._subparsers._group_actions[0]
    helps = {a.dest: a.help for a in action._choices_actions}
    return parser, action.choices, helps


def _metavar(action: argparse.Action) -> str:
    if action.metavar:
        return action.metavar
    if action.choices:
        return "{" + ",".join(map(str, action.choices)) + "}"
    return action.dest.upper()


def _shown(action: argparse.Action) -> bool:
    return not isinstance(action, argparse._HelpAction) and action.help != argparse.SUPPRESS


def _usage(prog: str, parser: argparse.ArgumentParser, width: int = 96) -> str:
    """The usage of a parser, made here rather than by argparse (whose wrapping depends on the
    terminal and the Python version): options in brackets, a mutually exclusive group as
    ``[--a | --b]``, the positionals last, wrapped at ``width``."""
    grouped = {id(a): g for g in parser._mutually_exclusive_groups for a in g._group_actions}
    words, done = [], set()
    for action in parser._actions:
        if not _shown(action) or not action.option_strings or id(action) in done:
            continue
        group = grouped.get(id(action))
        members = [a for a in group._group_actions if _shown(a)] if group else [action]
        done.update(id(a) for a in members)
        parts = []
        for a in members:
            text = a.option_strings[0]
            if a.nargs != 0:
                text += f" {_metavar(a)}"
            if a.nargs == "append" or isinstance(a, argparse._AppendAction):
                text += " ..."
            parts.append(text)
        required = not group and action.required
        words.append(" | ".join(parts) if required else "[" + " | ".join(parts) + "]")
    positionals = [_metavar(a) for a in parser._actions if _shown(a) and not a.option_strings]
    words = positionals + words if prog != "shipland" else words + ["COMMAND ..."]
    lines, line = [], prog
    for word in words:
        if len(line) + 1 + len(word) > width:
            lines.append(line)
            line = " " * (len(prog) + 1) + word
        else:
            line += " " + word
    return "\n".join([*lines, line])


def _option_row(action: argparse.Action) -> list[object] | None:
    if not _shown(action):
        return None
    if action.option_strings:
        name = ", ".join(f"`{s}`" for s in action.option_strings)
        if action.nargs != 0:
            name += f" `{_metavar(action)}`"
    else:
        name = f"`{_metavar(action)}`"
    default = action.default
    if isinstance(default, list | tuple):
        default = ",".join(map(str, default))
    flag = action.nargs == 0  # store_true, store_false, version: no value to default
    shown = ("" if flag or default in (None, "", argparse.SUPPRESS) or not action.option_strings
             else f"`{default}`")
    return [name, shown, " ".join((action.help or "").split())]


def cli_reference() -> str:
    """One section per sub-command: what it does, its usage line and its arguments."""
    parser, commands, helps = _subcommands()
    parts = [f"```\n{_usage('shipland', parser)}\n```",
             "Options before the command: `--version` prints the version, `--debug` prints "
             "the traceback of an internal fault. `python -m shipland` is the same command."]
    for name, sub in commands.items():
        rows = [row for a in sub._actions if (row := _option_row(a)) is not None]
        description = " ".join((sub.description or helps.get(name) or "").split())
        parts += [f"## shipland {name}", description,
                  f"```\n{_usage(f'shipland {name}', sub)}\n```",
                  _table(["argument", "default", "meaning"], rows)]
    return "\n\n".join(parts)


# ---- the Python API, from the docstrings -----------------------------------------------------

_ROLE = re.compile(r":(?:func|meth|class|data|mod|attr|exc|obj):`~?([^`]+)`")
_SECTIONS = ("Parameters", "Returns", "Yields", "Raises", "Attributes", "Examples", "Notes",
             "See Also", "Other Parameters")


def _inline(text: str) -> str:
    """reStructuredText's inline markup as Markdown: roles and double backticks as code."""
    text = _ROLE.sub(lambda m: f"`{m.group(1).rsplit('.', 1)[-1]}`"
                     if m.group(0).count("~") else f"`{m.group(1)}`", text)
    return text.replace("``", "`")


def _items(lines: list[str]) -> list[str]:
    """The entries of a numpy-style section (``name : type`` and an indented description) as a
    Markdown list."""
    out: list[str] = []
    for line in lines:
        if not line.strip():
            continue
        if not line.startswith(" "):
            name, _, kind = line.partition(" : ")
            entry = f"- `{name.strip()}`" if name.strip() else "-"
            if kind.strip():
                entry += f" (*{_inline(kind.strip())}*)"
            out.append(entry + ":")
        elif out:
            out[-1] += " " + _inline(line.strip())
        else:
            out.append("- " + _inline(line.strip()))
    return [line.removesuffix(":") if line.endswith(":") else line for line in out]


def docstring_markdown(doc: str) -> str:
    """A numpy-style docstring as Markdown: its sections as bold headings and lists, its
    ``>>>`` examples as Python code, its inline markup as code spans."""
    lines = inspect.cleandoc(doc).splitlines()
    out: list[str] = []
    section: str | None = None
    body: list[str] = []

    def flush() -> None:
        if section is None:
            return
        out.append(f"**{section}**\n")
        if section in ("Examples",):
            out.append("```python\n" + "\n".join(line.removeprefix(">>> ").removeprefix("... ")
                                                 for line in body if line.strip()) + "\n```")
        elif section in ("Notes",):
            out.append(_inline("\n".join(body)).strip())
        else:
            out.append("\n".join(_items(body)))
        out.append("")

    i = 0
    while i < len(lines):
        line = lines[i]
        underline = lines[i + 1] if i + 1 < len(lines) else ""
        if line.strip() in _SECTIONS and set(underline.strip()) == {"-"}:
            flush()
            section, body = line.strip(), []
            i += 2
            continue
        if section is None:
            out.append(_inline(line))
        else:
            body.append(line)
        i += 1
    flush()
    text = "\n".join(out).strip()
    return re.sub(r"\n{3,}", "\n\n", text)


def _signature(name: str, obj: object) -> str:
    """``name(parameters) -> return`` with the annotations as written in the source (``self``
    and ``cls`` left out), one parameter a line when it is long."""
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return name

    def annotation(value: object) -> str:
        return value if isinstance(value, str) else inspect.formatannotation(value)

    params, star = [], False
    for p in signature.parameters.values():
        if p.name in ("self", "cls"):
            continue
        if p.kind is p.KEYWORD_ONLY and not star:
            params.append("*")
            star = True
        prefix = {p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "")
        star = star or p.kind is p.VAR_POSITIONAL
        text = prefix + p.name
        if p.annotation is not p.empty:
            text += f": {annotation(p.annotation)}"
        if p.default is not p.empty:
            text += f" = {p.default!r}" if p.annotation is not p.empty else f"={p.default!r}"
        params.append(text)
    tail = ("" if signature.return_annotation is signature.empty
            else f" -> {annotation(signature.return_annotation)}")
    one = f"{name}({', '.join(params)}){tail}"
    if len(one) <= 92:
        return one
    return f"{name}(\n" + "".join(f"    {p},\n" for p in params) + f"){tail}"


def _members(cls: type) -> list[tuple[str, object]]:
    out = []
    for name, value in cls.__dict__.items():
        if name.startswith("_"):
            continue
        target = value.__func__ if isinstance(value, classmethod | staticmethod) else value
        if isinstance(target, property) or inspect.isfunction(target):
            if getattr(target, "__doc__", None):
                out.append((name, value))
    return out


def api_reference(argument: str) -> str:
    """The Markdown reference of the object ``argument`` names (``shipland.simulate``, or a
    module and the members to show: ``shipland.sim.timeseries to_xarray,read_run``)."""
    target, _, members = argument.partition(" ")
    module_name, _, attribute = target.rpartition(".")
    try:
        obj = importlib.import_module(target)
        is_module = True
    except ImportError:
        obj = getattr(importlib.import_module(module_name), attribute)
        is_module = False
    title = target.rsplit(".", 1)[-1] if not is_module else target
    parts = [f"### `{title}`"]
    if is_module:
        parts.append(docstring_markdown(obj.__doc__ or ""))
        for name in filter(None, members.split(",")):
            parts.append(_object(f"{target}.{name}", getattr(obj, name), level=4))
        return "\n\n".join(parts)
    parts[0:1] = [_object(target, obj, level=3)]
    return "\n\n".join(parts)


def _object(qualified: str, obj: object, level: int) -> str:
    name = qualified.rsplit(".", 1)[-1]
    hashes = "#" * level
    parts = [f"{hashes} `{name}`"]
    if inspect.isclass(obj) and issubclass(obj, tuple) and hasattr(obj, "_fields"):
        parts.append(f"```python\n{name}({', '.join(obj._fields)})\n```")
    elif inspect.isclass(obj) and hasattr(obj, "__members__"):  # an enum: its values
        values = ", ".join(f"`{m.value}`" for m in obj.__members__.values())
        parts.append(f"```python\nclass {name}\n```\n\nValues: {values}.")
    elif callable(obj):
        signature = _signature(name, obj)
        if inspect.isclass(obj):  # a class's call makes an instance, not None
            signature = signature.removesuffix(" -> None")
        parts.append(f"```python\n{signature}\n```")
    parts.append(docstring_markdown(inspect.getdoc(obj) or ""))
    if inspect.isclass(obj) and not hasattr(obj, "__members__"):
        for member, value in _members(obj):
            target = value.__func__ if isinstance(value, classmethod | staticmethod) else value
            kind = "property" if isinstance(target, property) else "method"
            head = f"{'#' * (level + 1)} `{name}.{member}`"
            sig = "" if kind == "property" else f"```python\n{_signature(member, target)}\n```"
            parts += [head, *([sig] if sig else []),
                      docstring_markdown(inspect.getdoc(target) or "")]
    return "\n\n".join(p for p in parts if p)


# ---- the README and other files --------------------------------------------------------------

def relative_to_docs(markdown: str) -> str:
    """Links and images of a repository file made relative to ``docs/``: ``docs/x.md`` is
    ``x.md``, any other repository path goes one folder up."""
    def link(match: re.Match) -> str:
        text, target = match.group(1), match.group(2)
        if re.match(r"^[a-z]+:|^#", target):
            return match.group(0)
        if target.startswith("docs/"):
            target = target.removeprefix("docs/") or "index.md"
        elif target == "CHANGELOG.md":
            target = "changelog.md"
        else:
            target = f"../{target}"
        return f"{text}]({target})"

    return re.sub(r"(!?\[[^\]]*)\]\(([^)\s]+)\)", link, markdown)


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
    return relative_to_docs("\n".join(lines[start:end]).strip())


def blocks_diagram(argument: str) -> str:
    """The Mermaid figure of ``shipland blocks ARGUMENT`` (a scenario and its options)."""
    import contextlib
    import io
    import shlex

    from shipland.cli import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        if main(["blocks", *shlex.split(argument), "--format", "mermaid"]) != 0:
            raise GenerationError(f"shipland blocks {argument}: failed")
    return f"```mermaid\n{out.getvalue()}```"


def part(kind: str, argument: str | None, page: str = "") -> str:
    """The generated Markdown of one marker."""
    makers = {"signals": signals_table, "metrics": metrics_table, "columns": columns_table,
              "extras": extras_table, "cli": cli_reference, "observation": observation_table,
              "commands": commands_table}
    if kind in makers:
        return makers[kind]()
    if kind == "api" and argument:
        return api_reference(argument)
    if kind == "include" and argument:
        return relative_to_docs((ROOT / argument).read_text().strip())
    if kind in ("readme", "readme-only") and argument:
        return readme_section(argument, subsections=kind == "readme")
    if kind == "blocks" and argument:
        return blocks_diagram(argument)
    raise GenerationError(f"{page}: unknown marker shipland:{kind}")


def fill(markdown: str, page: str = "") -> str:
    """``markdown`` with every generated part made anew from the code (a marker without its
    closing comment gets one)."""
    out, position = [], 0
    for match in OPEN.finditer(markdown):
        if match.start() < position:  # inside a part replaced already
            continue
        kind, argument = match.group(1), match.group(2)
        close = f"<!-- /shipland:{kind} -->"
        end = markdown.find(close, match.end())
        following = OPEN.search(markdown, match.end())
        if end < 0 or (following is not None and following.start() < end):
            end, tail = match.end(), match.end()  # no closing comment yet: insert the part
        else:
            tail = end + len(close)
        out += [markdown[position:match.start()], match.group(0), "\n\n",
                part(kind, argument, page), "\n\n", close]
        position = tail
    out.append(markdown[position:])
    return "".join(out)


def pages() -> list[Path]:
    """The pages of ``docs/`` with a generated part."""
    return sorted(p for p in DOCS.glob("*.md") if OPEN.search(p.read_text()))


def stale_pages() -> list[str]:
    """The pages whose generated parts differ from what the code makes now."""
    return [p.name for p in pages() if fill(p.read_text(), p.name) != p.read_text()]


def write_pages() -> list[str]:
    """Write every page's generated parts; returns the pages that changed."""
    changed = []
    for path in pages():
        text = path.read_text()
        fresh = fill(text, path.name)
        if fresh != text:
            path.write_text(fresh)
            changed.append(path.name)
    return changed


def on_page_markdown(markdown: str, page, config, files) -> str:
    from mkdocs.exceptions import PluginError

    try:
        return fill(markdown, page.file.src_path)
    except GenerationError as exc:
        raise PluginError(str(exc)) from None


def main(argv: list[str]) -> int:
    """``--write``: fill every page; ``--check``: exit 1 naming the stale pages; ``PAGE.md``:
    print a page's Markdown as generated."""
    if argv == ["--write"]:
        for name in write_pages():
            print(f"docs/{name}: written")
        return 0
    if argv == ["--check"]:
        stale = stale_pages()
        for name in stale:
            print(f"docs/{name}: stale; run python docs/hooks.py --write", file=sys.stderr)
        return 1 if stale else 0
    if len(argv) == 1:
        print(fill((DOCS / argv[0]).read_text(), argv[0]))
        return 0
    print("usage: python docs/hooks.py --write | --check | PAGE.md", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
