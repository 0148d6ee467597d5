"""A campaign's folder: its manifest ``campaign.json`` and its rows in ``runs/part-*.parquet``.

Rows are written in batches as runs finish; each part is written to a hidden temporary file and
renamed into place, so a part is either whole or absent, and a killed campaign loses only the rows
of the batch it had not yet written. Resuming reads the indices already there and runs the others.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from shipland.config import ConfigError

MANIFEST_NAME = "campaign.json"
SESSIONS_NAME = "sessions.jsonl"
RUNS_DIR = "runs"
MANIFEST_FORMAT = 1
#: Manifest fields that make two campaigns the same campaign (``--resume`` checks them).
IDENTITY_FIELDS = (
    "format", "sampling_version", "config_sha256", "vary", "master_seed", "runs",
    "random_disturbance",
)
_PART_RE = re.compile(r"^part-(\d+)\.parquet$")

_FLOAT_METRICS = (
    "t0_s", "time_to_5cm_s", "error_at_10s_m", "max_error_after_10s_m", "final_error_m",
    "min_h_m2", "worst_image_radius_m", "time_h_negative_s", "peak_thrust_demand_n",
    "peak_torque_demand_nm", "time_saturated_s", "time_qp_active_s", "dt_s", "duration_s",
    "wall_time_s", "time_command_limited_s", "time_barrier_relaxed_s", "max_barrier_slack_mps2",
    "log_period_s",
    "barrier_at_start_h_m2",
    "barrier_at_start_h_dot_plus_k1_h",
    *(f"{k}_{c}" for k in ("landing_point_10s_m", "d_hat_rmse_after_3s", "d_rms_after_3s",
                           "v_hat_rmse_after_1s") for c in "xyz"),
    *(f"contact_{k}" for k in ("time_s", "position_error_m", "vertical_speed_mps",
                               "horizontal_speed_mps", "deck_roll_deg", "deck_pitch_deg")),
)
#: Types of the columns that may be null in a whole batch (failed runs, runs without contact).
KNOWN_TYPES: dict[str, pa.DataType] = {
    "index": pa.int64(), "seed_entropy": pa.int64(), "noise_seed": pa.int64(),
    "seed": pa.int64(), "visibility": pa.bool_(), "contact": pa.bool_(),
    "barrier_at_start_admissible": pa.bool_(),
    **{k: pa.string() for k in ("status", "message", "error", "scenario", "t0_source", "profile",
                                "noise")},
    **{k: pa.float64() for k in _FLOAT_METRICS},
}


class CampaignError(ConfigError):
    """A campaign folder that cannot be used as asked (one line, exit status 2 on the CLI)."""


def config_digest(config: dict[str, Any]) -> str:
    """SHA-256 of a configuration dictionary in canonical JSON."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _write_atomic(path: Path, write: Callable[[Path], Any]) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    write(tmp)
    os.replace(tmp, path)


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as indented JSON, atomically."""
    text = json.dumps(data, indent=2, default=str) + "\n"  # default: TOML dates in overrides
    _write_atomic(path, lambda tmp: tmp.write_text(text))


def _difference(stored: dict[str, Any], wanted: dict[str, Any]) -> str | None:
    names = {"config_sha256": "configuration (scenario and overrides)", "vary": "--vary list",
             "master_seed": "master seed", "runs": "number of runs",
             "random_disturbance": "disturbance draw", "sampling_version": "sampling version",
             "format": "manifest format"}
    for key in IDENTITY_FIELDS:
        if stored.get(key) != wanted.get(key):
            if key == "config_sha256":
                return f"a different {names[key]}"
            return f"a different {names[key]} ({stored.get(key)!r}, not {wanted.get(key)!r})"
    return None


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
        if stored is not None:
            why = _difference(stored, manifest)
            if why is not None:
                raise CampaignError(f"--resume: {self.root} holds a campaign with {why}; "
                                    "choose another --out for this one")
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        for leftover in self.runs_dir.glob(".*.tmp"):
            leftover.unlink()
        if stored is None:
            write_json(self.manifest_path, manifest)

    def append_session(self, timing: dict[str, Any]) -> None:
        """Record one invocation's timing (a line of ``sessions.jsonl``)."""
        with self.sessions_path.open("a") as stream:
            stream.write(json.dumps(timing) + "\n")

    def read_sessions(self) -> list[dict[str, Any]]:
        """The timing of every invocation so far, oldest first."""
        if not self.sessions_path.is_file():
            return []
        lines = self.sessions_path.read_text().splitlines()
        return [json.loads(line) for line in lines if line.strip()]

    def read_table(self) -> pa.Table | None:
        """Every row written so far, one per index (the first if written twice), by index."""
        tables = [pq.read_table(p) for p in self.part_paths()]
        if not tables:
            return None
        table = pa.concat_tables(tables, promote_options="permissive")
        index = table.column("index").to_numpy()
        _, first = np.unique(index, return_index=True)
        return table.take(pa.array(first))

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
        fields.append(pa.field(name, dtype))
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))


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


def flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    """Scalar columns of a metrics value: dicts by ``prefix_key``, 3-lists as ``_x, _y, _z``,
    other lists of numbers as ``_0, _1, ...``; anything else as its JSON text."""
    from shipland.campaign.sampling import component_names

    if isinstance(value, dict):
        for key, item in value.items():
            flatten(f"{prefix}_{key}" if prefix else key, item, out)
    elif isinstance(value, list | tuple) and all(isinstance(v, int | float) for v in value):
        out.update(zip(component_names(prefix, len(value)), value, strict=True))
    elif isinstance(value, list | tuple):
        out[prefix] = json.dumps(value)
    else:
        out[prefix] = value


def flatten_metrics(metrics: dict[str, Any]) -> dict[str, Any]:
    """Every metric of ``metrics.json`` as a scalar column (``contact_time_s``, ...); the
    ``contact`` record becomes a boolean ``contact`` column and its ``contact_*`` fields."""
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        if key == "contact":
            out["contact"] = value is not None
            if value is None:
                continue
        flatten(key, value, out)
    return out
