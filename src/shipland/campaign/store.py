"""A campaign's folder: its manifest ``campaign.json`` and its rows in ``runs/part-*.parquet``.

Rows are written in batches as runs finish. Every file is written so that a kill or a power cut
cannot leave it half-written: a part (and ``campaign.json``, ``summary.json``) goes to a hidden
temporary file, is flushed and ``fsync``-ed, renamed into place with :func:`os.replace`, and the
folder is ``fsync``-ed so the rename itself is durable; a line of ``sessions.jsonl`` is appended,
flushed and ``fsync``-ed. So a part is either whole or absent, and a killed campaign loses only the
rows of the batch it had not yet written. Resuming reads the indices already there and runs the
others.

A folder damaged anyway (a zero-byte or corrupt part, a garbled line of ``sessions.jsonl``: a disk
that lied about ``fsync``, a copy cut short) is repaired by :meth:`CampaignStore.repair` when a
campaign opens it: the damaged file is moved into ``DIR/damaged/``, one line on stderr says so,
and its runs are simply run again.

One campaign at a time: :meth:`CampaignStore.lock` holds an exclusive :func:`fcntl.flock` on
``DIR/.lock`` (released by the kernel if the process dies; the file is removed when the campaign
ends), and a second campaign on the same folder stops with a :class:`CampaignError` naming the
process that holds it.

JSON files never hold ``NaN`` or ``Infinity`` (not JSON): non-finite numbers are written as
``null`` (:func:`shipland.jsonio.finite_or_none`).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import re
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from shipland.analysis.catalog import campaign_columns, column_description, column_unit
from shipland.config import ConfigError
from shipland.jsonio import dumps

MANIFEST_NAME = "campaign.json"
SESSIONS_NAME = "sessions.jsonl"
RUNS_DIR = "runs"
DAMAGED_DIR = "damaged"
LOCK_NAME = ".lock"
#: 2 (shipland 0.2): columns by dotted key with their units (``contact.time_s``,
#: ``landing_point_10s_m.x``); 1: joined with ``_`` (read by :func:`upgrade_columns`).
MANIFEST_FORMAT = 2
#: Manifest fields that make two campaigns the same campaign (``--resume`` checks them).
IDENTITY_FIELDS = (
    "format", "sampling_version", "config_sha256", "vary", "master_seed", "runs",
    "random_disturbance", "cells",
)
_PART_RE = re.compile(r"^part-(\d+)\.parquet$")

#: A prediction cycle of ``prediction.predictions`` in a table: the nested column's record
#: (:meth:`shipland.prediction.window.PredictionCycle.to_dict` without its forecasts).
PREDICTION_CYCLE = pa.struct([
    ("t_pred_s", pa.float64()), ("n_history", pa.int64()), ("roll_order", pa.int64()),
    ("pitch_order", pa.int64()), ("mean_abs_roll_rad", pa.float64()),
    ("mean_abs_pitch_rad", pa.float64()), ("passed", pa.bool_()), ("n_actual", pa.int64()),
    ("roll_rmse_rad", pa.float64()), ("pitch_rmse_rad", pa.float64()),
    ("heave_rate_order", pa.int64()), ("mean_abs_heave_rate_mps", pa.float64()),
    ("heave_rate_rmse_mps", pa.float64()),
])
_ARROW_KINDS = {"float": pa.float64(), "int": pa.int64(), "bool": pa.bool_(),
                "text": pa.string()}


def _known_types() -> dict[str, pa.DataType]:
    types = {f.key: _ARROW_KINDS[f.kind] for f in campaign_columns() if f.kind in _ARROW_KINDS
             and " " not in f.key}
    types["prediction.predictions"] = pa.list_(PREDICTION_CYCLE)
    return types


#: Types of the columns that may be null in a whole batch (failed runs, runs without contact),
#: from the catalog's kind of each documented column.
KNOWN_TYPES: dict[str, pa.DataType] = _known_types()


class CampaignError(ConfigError):
    """A campaign folder that cannot be used as asked (one line, exit status 2 on the CLI)."""


def config_digest(config: dict[str, Any]) -> str:
    """SHA-256 of a configuration dictionary in canonical JSON."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def fsync_dir(path: Path) -> None:
    """``fsync`` a folder, so that the renames and new files in it survive a power cut."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_atomic(path: Path, write: Callable[[Path], Any]) -> None:
    """``write(tmp)`` a hidden temporary file, ``fsync`` it, rename it to ``path`` and ``fsync``
    the folder: ``path`` is then the old file or the whole new one, whenever the process dies."""
    tmp = path.with_name(f".{path.name}.tmp")
    write(tmp)
    fd = os.open(tmp, os.O_RDWR)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, path)
    fsync_dir(path.parent)




def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as indented JSON, atomically and durably (non-finite numbers as null)."""
    text = dumps(data, indent=2) + "\n"
    _write_atomic(path, lambda tmp: tmp.write_text(text))


def _report(message: str) -> None:
    print(f"shipland: {message}", file=sys.stderr, flush=True)


def _damaged_name(folder: Path, name: str) -> Path:
    """A new name for a damaged file in ``folder``: ``NAME.YYYYMMDDTHHMMSSZ`` (``.1``, ``.2``,
    ... after it when that exists already)."""
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    target = folder / f"{name}.{stamp}"
    number = 0
    while target.exists():
        number += 1
        target = folder / f"{name}.{stamp}.{number}"
    return target


def _part_problem(path: Path) -> str | None:
    """Why the part at ``path`` cannot be read as rows (None when it can)."""
    try:
        if path.stat().st_size == 0:
            return "empty file (0 bytes)"
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        return f"not a readable Parquet file: {' '.join(str(exc).split())}"
    names = table.column_names
    if "index" not in names or not pa.types.is_integer(table.schema.field("index").type):
        return "no integer index column"
    if table.column("index").null_count:
        return "null run index"
    if "status" not in names:
        return "no status column"
    return None


def _session_line_ok(line: bytes) -> bool:
    try:
        return isinstance(json.loads(line.decode("utf-8")), dict)
    except (UnicodeDecodeError, ValueError):
        return False


def _difference(stored: dict[str, Any], wanted: dict[str, Any]) -> str | None:
    names = {"config_sha256": "configuration (scenario and overrides)", "vary": "--vary list",
             "master_seed": "master seed", "runs": "number of runs",
             "random_disturbance": "disturbance draw", "sampling_version": "sampling version",
             "format": "manifest format", "cells": "grid of cells"}
    for key in IDENTITY_FIELDS:
        if stored.get(key) != wanted.get(key):
            if key in ("config_sha256", "cells"):
                return f"a different {names[key]}"
            return f"a different {names[key]} ({stored.get(key)!r}, not {wanted.get(key)!r})"
    return None


def _added_fields(old: Any, new: Any, prefix: str = "") -> list[str]:
    """Dotted names of the fields of ``new`` that ``old`` lacks (nested dictionaries)."""
    if not (isinstance(old, dict) and isinstance(new, dict)):
        return []
    added = []
    for key, value in new.items():
        name = f"{prefix}{key}"
        if key not in old:
            added.append(name)
        else:
            added += _added_fields(old[key], value, f"{name}.")
    return added


def _upgraded(stored: dict[str, Any], wanted: dict[str, Any]) -> dict[str, Any] | None:
    """The stored manifest with its configuration as this shipland reads it, where that is
    ``wanted``'s: a campaign begun before fields were added to the configuration, which it
    lacks, is the same campaign when the fields' defaults are the values ``wanted`` has (a new
    field's default keeps what was computed before). None otherwise, or when this shipland
    does not read the stored configuration (a field since removed or renamed)."""
    from pydantic import ValidationError

    from shipland.config.schema import ScenarioConfig

    config = stored.get("config")
    if not isinstance(config, dict):
        return None
    try:
        read = ScenarioConfig.model_validate(config).model_dump(mode="json")
    except (ValidationError, ValueError, TypeError):
        return None
    if config_digest(read) != wanted.get("config_sha256"):
        return None
    return {**stored, "config": read, "config_sha256": wanted["config_sha256"],
            "fields_added": _added_fields(config, read)}


def _grown(stored: dict[str, Any], wanted: dict[str, Any]) -> dict[str, Any] | None:
    """The stored manifest with ``wanted``'s larger number of runs (runs per cell for a grid)
    where ``wanted`` is ``stored`` with more runs and all else the same (:func:`_difference`
    finds nothing else); otherwise None. A run's draws depend on its index (and cell) alone,
    never on the number of runs, so the rows a campaign holds are the first rows of the larger
    one."""
    stored_cells, wanted_cells = stored.get("cells"), wanted.get("cells")
    if (stored_cells is None) != (wanted_cells is None):
        return None
    resized = {**stored, "runs": wanted.get("runs")}
    if stored_cells is None:
        more = int(wanted.get("runs") or 0) > int(stored.get("runs") or 0)
    else:
        more = wanted_cells["runs_per_cell"] > stored_cells["runs_per_cell"]
        resized["cells"] = {**stored_cells, "runs_per_cell": wanted_cells["runs_per_cell"]}
    return resized if more and _difference(resized, wanted) is None else None


class CampaignStore:
    """The files of one campaign in ``root``.

    Parameters
    ----------
    root : Path
        The campaign folder (``--out``).
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.runs_dir = self.root / RUNS_DIR
        self.manifest_path = self.root / MANIFEST_NAME
        self.sessions_path = self.root / SESSIONS_NAME
        self.damaged_dir = self.root / DAMAGED_DIR
        self.lock_path = self.root / LOCK_NAME

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        """Hold the folder for one campaign: an exclusive, non-blocking :func:`fcntl.flock` on
        ``DIR/.lock`` (which holds the holder's pid), released by the kernel when the process
        dies however it dies. On a normal end (an error or an interruption included) the file
        is removed, so no ``.lock`` with a dead pid outlives the campaign; one left by a
        process that was killed is taken over by the next campaign, since its lock died with
        it.

        Raises
        ------
        CampaignError
            Another process holds the folder (one line, naming the folder and that pid).
        """
        self.root.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "unknown"
                os.close(fd)
                raise CampaignError(
                    f"{self.root} is in use by another campaign (pid {holder}, lock "
                    f"{self.lock_path}); wait for it to end, or choose another --out") from None
            try:  # the file locked must still be the one at the path (not one removed since)
                same = os.fstat(fd).st_ino == os.stat(self.lock_path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            yield
        finally:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.lock_path)  # while the lock is held: no other holder can see it
            os.close(fd)  # closing the only descriptor of the lock releases it

    def part_paths(self) -> list[Path]:
        """The parts in write order."""
        if not self.runs_dir.is_dir():
            return []
        parts = [p for p in self.runs_dir.iterdir() if _PART_RE.match(p.name)]
        return sorted(parts, key=lambda p: int(_PART_RE.match(p.name).group(1)))

    def read_manifest(self) -> dict[str, Any] | None:
        if not self.manifest_path.is_file():
            return None
        try:
            return json.loads(self.manifest_path.read_text())
        except json.JSONDecodeError as exc:
            raise CampaignError(f"{self.manifest_path}: not valid JSON ({exc})") from None

    def prepare(self, manifest: dict[str, Any], resume: bool) -> None:
        """Create the folder for a new campaign, or check it holds this one when resuming.

        On resume, ``manifest`` may be the stored campaign with more runs (more runs a cell
        over a grid), all else the same: the campaign grows, its manifest says the new count
        and only the new runs are to be run (a run's draws depend on its index alone, so the
        rows it holds are the first of the larger campaign). Fewer runs are refused.

        Raises
        ------
        CampaignError
            The folder holds another campaign, or holds rows of this one and ``resume`` is
            false (a folder with this campaign's manifest and no rows yet is simply reused).
        """
        stored = self.read_manifest()
        if stored is None and self.part_paths():
            raise CampaignError(f"{self.runs_dir} holds run parts but no {MANIFEST_NAME}: "
                                "not a shipland campaign; choose another --out")
        same_and_empty = (stored is not None and not self.part_paths()
                          and _difference(stored, manifest) is None)
        if stored is not None and not resume and not same_and_empty:
            raise CampaignError(f"{self.root} already holds a campaign ({MANIFEST_NAME}); "
                                "pass --resume to finish it, or choose another --out")
        grown = None
        added: list[str] = []
        if (stored is not None and resume
                and stored.get("config_sha256") != manifest.get("config_sha256")):
            upgraded = _upgraded(stored, manifest)
            if upgraded is not None:
                added = upgraded.pop("fields_added")
                stored = upgraded
        if stored is not None:
            grown = _grown(stored, manifest)
            why = None if grown is not None else _difference(stored, manifest)
            if why is not None:
                raise CampaignError(f"--resume: {self.root} holds a campaign with {why}; "
                                    "choose another --out for this one")
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        for folder in (self.root, self.runs_dir):  # a write cut short (the lock is held)
            for leftover in folder.glob(".*.tmp"):
                leftover.unlink()
        if added:
            _report(f"--resume: {self.root} began before {len(added)} configuration field(s) "
                    f"were added ({', '.join(added)}); their defaults keep what it computed, so "
                    "it is this campaign")
        if stored is None:
            write_json(self.manifest_path, manifest)
        elif added and grown is None:
            write_json(self.manifest_path, stored)
        elif grown is not None:
            if grown.get("cells"):
                what = (f"{stored['cells']['runs_per_cell']} to "
                        f"{grown['cells']['runs_per_cell']} runs a cell")
            else:
                what = f"{stored['runs']} to {grown['runs']} runs"
            _report(f"--resume: {self.root} grows from {what}; the runs it holds stay as "
                    "they are")
            write_json(self.manifest_path, grown)

    def _move_damaged(self, path: Path, why: str, what: str) -> Path:
        self.damaged_dir.mkdir(exist_ok=True)
        target = _damaged_name(self.damaged_dir, path.name)
        os.replace(path, target)
        fsync_dir(self.damaged_dir)
        fsync_dir(path.parent)
        _report(f"{path}: {why}; moved to {target}{what}")
        return target

    def repair(self) -> list[Path]:
        """Move the damaged files of the folder into ``DIR/damaged/``, one line on stderr each.

        A part that cannot be read (zero bytes, not Parquet, cut short, no index) is moved as a
        whole: its runs have no row any more, so they are run again. Lines of ``sessions.jsonl``
        that are not JSON objects (a line cut short by a kill, garbled bytes) are moved into a
        file of their own there, and the good lines are kept in ``sessions.jsonl``.

        Call it holding :meth:`lock`.

        Returns
        -------
        list of Path
            The files written into ``DIR/damaged/``.
        """
        moved = []
        for path in self.part_paths():
            why = _part_problem(path)
            if why is not None:
                moved.append(self._move_damaged(path, why, "; its runs will be run again"))
        if self.sessions_path.is_file():
            lines = [line for line in self.sessions_path.read_bytes().split(b"\n") if line.strip()]
            good = [line for line in lines if _session_line_ok(line)]
            if len(good) < len(lines):
                self.damaged_dir.mkdir(exist_ok=True)
                target = _damaged_name(self.damaged_dir, self.sessions_path.name)
                bad = [line for line in lines if not _session_line_ok(line)]
                _write_atomic(target, lambda tmp: tmp.write_bytes(b"\n".join(bad) + b"\n"))
                _write_atomic(self.sessions_path,
                              lambda tmp: tmp.write_bytes(b"".join(g + b"\n" for g in good)))
                _report(f"{self.sessions_path}: {len(bad)} damaged line(s) (not JSON); moved to "
                        f"{target}, the {len(good)} good one(s) kept")
                moved.append(target)
        return moved

    def append_session(self, timing: dict[str, Any]) -> None:
        """Record one invocation's timing: a line of ``sessions.jsonl``, written, flushed and
        ``fsync``-ed (non-finite numbers as null)."""
        line = (dumps(timing) + "\n").encode()
        created = not self.sessions_path.exists()
        with self.sessions_path.open("ab") as stream:
            if stream.tell() > 0:  # a last line cut short must not swallow this one
                with self.sessions_path.open("rb") as existing:
                    existing.seek(-1, os.SEEK_END)
                    if existing.read(1) != b"\n":
                        line = b"\n" + line
            stream.write(line)
            stream.flush()
            os.fsync(stream.fileno())
        if created:
            fsync_dir(self.root)

    def read_sessions(self) -> list[dict[str, Any]]:
        """The timing of every invocation so far, oldest first (damaged lines skipped: see
        :meth:`repair`)."""
        if not self.sessions_path.is_file():
            return []
        lines = self.sessions_path.read_bytes().split(b"\n")
        return [json.loads(line) for line in lines if line.strip() and _session_line_ok(line)]

    def read_table(self) -> pa.Table | None:
        """Every row written so far, one per index, sorted by index. Where an index has several
        rows (a failed run retried with ``--retry-failed``), the latest written wins: the last
        row of the last part, parts in write order."""
        tables = [upgrade_columns(pq.read_table(p)) for p in self.part_paths()]
        if not tables:
            return None
        table = pa.concat_tables(tables, promote_options="permissive")
        index = table.column("index").to_numpy()
        _, from_end = np.unique(index[::-1], return_index=True)
        return table.take(pa.array(len(index) - 1 - from_end))

    def latest_status(self) -> dict[int, str | None]:
        """The ``status`` of each index's latest row (see :meth:`read_table`)."""
        status: dict[int, str | None] = {}
        for path in self.part_paths():
            columns = pq.read_table(path, columns=["index", "status"]).to_pydict()
            status.update(zip(columns["index"], columns["status"], strict=True))
        return status

    def done_indices(self) -> set[int]:
        """Indices of the runs already recorded."""
        done: set[int] = set()
        for path in self.part_paths():
            done.update(pq.read_table(path, columns=["index"]).column("index").to_pylist())
        return done

    def writer(self, batch_size: int, flush_s: float) -> PartWriter:
        """A writer that appends parts after the existing ones."""
        parts = self.part_paths()
        start = int(_PART_RE.match(parts[-1].name).group(1)) + 1 if parts else 0
        schema = pq.read_schema(parts[-1]) if parts else None
        return PartWriter(self.runs_dir, start, batch_size, flush_s, schema)


#: Columns of shipland 0.1 whose names gained a unit (its name: the name now).
_RENAMED_COLUMNS = {
    "barrier_at_start_h_dot_plus_k1_h": "barrier_at_start.h_dot_plus_k1_h_m2ps",
    "perception_corner_error_px_rms": "perception.corner_error_rms_px",
    "perception_deck_attitude_error_deg_rms": "perception.deck_attitude_error_rms_deg",
    **{f"{old}_{c}": f"{new}.{c}" for old, new in (
        ("d_hat_rmse_after_3s", "d_hat_rmse_after_3s_mps2"),
        ("d_rms_after_3s", "d_rms_after_3s_mps2"),
        ("v_hat_rmse_after_1s", "v_hat_rmse_after_1s_mps"),
        ("disturbance.force_sin_amplitude", "disturbance.force_sin_amplitude_mps2"),
        ("disturbance.force_cos_amplitude", "disturbance.force_cos_amplitude_mps2"))
       for c in "xyz"},
}
_OLD_COMPONENT = re.compile(r"^([a-z_]+\.[\w.]+)_(x|y|z|\d+)$")


def upgrade_columns(table: pa.Table) -> pa.Table:
    """A part written by shipland 0.1 (manifest format 1) with its columns under today's names:
    records and vectors joined by ``.`` instead of ``_`` (``contact_time_s``:
    ``contact.time_s``, ``landing_point_10s_m_x``: ``landing_point_10s_m.x``, a sampled
    ``helicopter.initial_position_m_z``: ``helicopter.initial_position_m.z``) and the names that
    gained their unit. A part of today is returned as it is."""
    if "contact_time_s" not in table.column_names:  # every part of 0.1 has it, none of today
        return table
    joined = {key.replace(".", "_"): key for key in KNOWN_TYPES if "." in key}
    names = []
    for name in table.column_names:
        new = _RENAMED_COLUMNS.get(name) or joined.get(name)
        match = _OLD_COMPONENT.match(name)
        if new is None and match is not None:
            new = f"{match.group(1)}.{match.group(2)}"
        names.append(new or name)
    return table.rename_columns(names)


def _infer_type(values: Sequence[Any]) -> pa.DataType:
    present = [v for v in values if v is not None]
    if not present:
        return pa.null()
    if all(isinstance(v, bool) for v in present):
        return pa.bool_()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.int64()
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        return pa.float64()
    if all(isinstance(v, list) for v in present):
        try:  # a nested column (lists of numbers or of records)
            return pa.array(present).type
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            pass
    return pa.string()  # strings, and anything else as its JSON text (see _cell)


def _cell(value: Any, dtype: pa.DataType) -> Any:
    if value is None or not pa.types.is_string(dtype) or isinstance(value, str):
        return value
    return json.dumps(value)


def rows_to_table(rows: Sequence[dict[str, Any]], schema: pa.Schema | None = None) -> pa.Table:
    """Rows (dicts of scalars) as a table; columns in ``schema`` keep its type and order,
    null columns take their :data:`KNOWN_TYPES` type, new columns follow in first-seen order."""
    names = list(schema.names) if schema is not None else []
    seen = set(names)
    for row in rows:
        for key in row:
            if key not in seen:
                seen.add(key)
                names.append(key)
    for key in KNOWN_TYPES:
        if key not in seen and schema is None:
            names.append(key)
    fields, arrays = [], []
    for name in names:
        values = [row.get(name) for row in rows]
        dtype = schema.field(name).type if schema is not None and name in schema.names else None
        if dtype is None or pa.types.is_null(dtype):
            dtype = _infer_type(values)
        if pa.types.is_null(dtype):
            dtype = KNOWN_TYPES.get(name, pa.null())
        try:
            array = pa.array([_cell(v, dtype) for v in values], type=dtype)
        except (pa.ArrowInvalid, pa.ArrowTypeError):  # a value the earlier parts' type can't hold
            dtype = _infer_type(values)
            array = pa.array([_cell(v, dtype) for v in values], type=dtype)
        arrays.append(array)
        fields.append(pa.field(name, dtype, metadata={"unit": column_unit(name) or "",
                                                      "description": column_description(name)}))
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields, metadata=schema_metadata(names)))


def schema_metadata(names: Sequence[str]) -> dict[str, str]:
    """The Parquet schema metadata of a part: ``shipland_version`` (the shipland that wrote
    it) and ``units``, a JSON object of the unit of each column that has one (each field also
    carries ``unit``, empty for text, flags and identifiers, and ``description`` as its
    metadata; see :func:`shipland.analysis.catalog.column_unit`)."""
    from shipland.metadata import __version__

    units = {name: unit for name in names if (unit := column_unit(name))}
    return {"shipland_version": __version__, "units": json.dumps(units)}


class PartWriter:
    """Buffers rows and writes them as ``part-NNNNNN.parquet`` every ``batch_size`` rows or
    ``flush_s`` seconds, whichever comes first; :meth:`close` writes the rest."""

    def __init__(self, runs_dir: Path, start: int, batch_size: int, flush_s: float,
                 schema: pa.Schema | None = None) -> None:
        self.runs_dir = runs_dir
        self.next_part = start
        self.batch_size = max(1, int(batch_size))
        self.flush_s = flush_s
        self.schema = schema
        self.rows: list[dict[str, Any]] = []
        self.last_flush = time.monotonic()
        self.written = 0

    def add(self, rows: Iterable[dict[str, Any]]) -> None:
        """Buffer ``rows``; write every full batch, and the rest if ``flush_s`` has passed."""
        self.rows.extend(rows)
        while len(self.rows) >= self.batch_size:
            self._write_part()
        if self.rows and time.monotonic() - self.last_flush >= self.flush_s:
            self.flush()

    def flush(self) -> None:
        """Write every buffered row (in parts of at most ``batch_size``)."""
        while self.rows:
            self._write_part()

    def _write_part(self) -> None:
        batch, self.rows = self.rows[:self.batch_size], self.rows[self.batch_size:]
        table = rows_to_table(batch, self.schema)
        self.schema = table.schema
        path = self.runs_dir / f"part-{self.next_part:06d}.parquet"
        _write_atomic(path, lambda tmp: pq.write_table(table, tmp))
        self.next_part += 1
        self.written += len(batch)
        self.last_flush = time.monotonic()

    def close(self) -> None:
        self.flush()

    def __enter__(self) -> PartWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
