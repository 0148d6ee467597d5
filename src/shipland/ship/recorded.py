"""Recorded deck motion (``ship.model = "recorded"``): a CSV or Parquet file of time and the
deck's six degrees of freedom at any rate, interpolated smoothly for the loop and the predictor.

Columns (a header row in CSV; column names in Parquet), each name ending in its unit:

* ``time_s`` (or ``_ms``): increasing sample times;
* ``north_*``, ``east_*``, ``down_*``: the deck centre's displacement in NED axes (``_m``,
  ``_cm``, ``_mm``);
* ``roll_*``, ``pitch_*``, ``yaw_*``: the ship's Euler angles (``_rad`` or ``_deg``), roll
  positive starboard down, pitch positive bow up.

Missing translations or ``yaw`` are zero; roll and pitch are required. Each column is
interpolated by a quintic interpolating spline (scipy ``make_interp_spline``, ``k = 5``): the
velocities and accelerations the loop uses are that spline's derivatives, continuous, and the
samples themselves are reproduced exactly. In the loop the horizontal position is taken from
the deck's position at the switching time ``t0`` (the scenario's initial helicopter position is
relative to it, as in Scenarios A and B), the vertical one from the record's mean.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

from shipland.ship.sea import DeckMotion

#: Scale to SI of each unit suffix a column may carry.
UNIT_SCALE = {"m": 1.0, "cm": 0.01, "mm": 0.001, "rad": 1.0, "deg": math.pi / 180.0,
              "s": 1.0, "ms": 0.001}
DOF_UNITS = {"north": ("m", "cm", "mm"), "east": ("m", "cm", "mm"), "down": ("m", "cm", "mm"),
             "roll": ("rad", "deg"), "pitch": ("rad", "deg"), "yaw": ("rad", "deg")}


FIELD = "ship.recorded.path"


class RecordError(ValueError):
    """A deck-motion record that cannot be used; the message is one line naming the file."""


def read_columns(path: str | Path, field: str) -> dict[str, np.ndarray]:
    """The columns of a CSV (a header row of names, then comma-separated rows, read as text;
    lines starting with ``#`` before the header are comments) or Parquet file by name; a
    missing or unreadable file, or a header that does not match the rows, is a
    :class:`RecordError` naming the config ``field`` that gave the path."""
    path = Path(path)
    if not path.is_file():
        raise RecordError(f"{field}: no such file {str(path)!r}")
    try:
        if path.suffix.lower() in (".parquet", ".pq"):
            import pyarrow.parquet as pq

            table = pq.read_table(path)
            return {name: table[name].to_numpy() for name in table.column_names}
        with path.open() as handle:
            comments = 0
            line = handle.readline()
            while line.startswith("#"):  # leading comment lines (a table's provenance)
                comments += 1
                line = handle.readline()
            names = [name.strip() for name in line.split(",")]
        raw = np.loadtxt(path, delimiter=",", skiprows=comments + 1, dtype=str, ndmin=2)
    except (OSError, ValueError) as exc:
        raise RecordError(f"{field}: cannot read {str(path)!r}: {exc}") from None
    if raw.shape[1] != len(names):
        raise RecordError(f"{path}: {len(names)} header names but {raw.shape[1]} columns")
    return {name: raw[:, i] for i, name in enumerate(names)}


def read_deck_record(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Time (s) and the six degrees of freedom (north, east, down in m; roll, pitch, yaw in
    rad), shape (T,) and (T, 6), of a record file (module docstring)."""
    path = Path(path)
    try:  # every column a number, as the record's rows are
        columns = {name: np.asarray(column, dtype=np.float64)
                   for name, column in read_columns(path, FIELD).items()}
    except ValueError as exc:
        if isinstance(exc, RecordError):
            raise
        raise RecordError(f"{FIELD}: cannot read {str(path)!r}: {exc}") from None

    def find(dof: str, units: tuple[str, ...], required: bool) -> np.ndarray | None:
        for unit in units:
            if f"{dof}_{unit}" in columns:
                return columns[f"{dof}_{unit}"] * UNIT_SCALE[unit]
        if required:
            raise RecordError(f"{path}: needs a column {dof}_<unit> with unit one of "
                              f"{', '.join(units)} (has {', '.join(columns)})")
        return None

    time_s = find("time", ("s", "ms"), True)
    if time_s.size < 6:
        raise RecordError(f"{path}: needs at least 6 samples, has {time_s.size}")
    if not np.all(np.isfinite(time_s)) or not np.all(np.diff(time_s) > 0.0):
        raise RecordError(f"{path}: time must be finite and strictly increasing")
    values = np.zeros((time_s.size, 6))
    for k, dof in enumerate(DOF_UNITS):
        column = find(dof, DOF_UNITS[dof], dof in ("roll", "pitch"))
        if column is not None:
            if not np.all(np.isfinite(column)):
                raise RecordError(f"{path}: column {dof} has non-finite values")
            values[:, k] = column
    return time_s, values


@dataclass(frozen=True)
class DeckRecord:
    """A record read once (:func:`load_deck_record`): its samples and their quintic spline."""

    path: Path
    time_s: np.ndarray  # (T,) s
    values: np.ndarray  # (T, 6): north, east, down (m); roll, pitch, yaw (rad)
    spline: BSpline

    def motion(self, time_s: np.ndarray) -> DeckMotion:
        """Deck motion at ``time_s`` (s, within the record's span), by the spline and its
        derivatives (``wave_elevation_m`` is not known: NaN)."""
        t = np.asarray(time_s, dtype=np.float64)
        first, last = self.time_s[0], self.time_s[-1]
        if t.size and (t.min() < first - 1e-9 or t.max() > last + 1e-9):
            raise RecordError(f"{FIELD}: {self.path} covers {first:g} to {last:g} s, the run "
                              f"needs {t.min():g} to {t.max():g} s")
        value, rate, accel = self.spline(t), self.spline(t, 1), self.spline(t, 2)
        return DeckMotion(t, value[:, :3], rate[:, :3], accel[:, :3], value[:, 3:6],
                          rate[:, 3:6], np.full(t.size, np.nan))


def load_deck_record(path: str | Path) -> DeckRecord:
    """Read a record file (:func:`read_deck_record`) and fit its spline, once."""
    record_t, values = read_deck_record(path)
    return DeckRecord(Path(path), record_t, values, make_interp_spline(record_t, values, k=5))


def recorded_motion(path: str | Path, time_s: np.ndarray) -> DeckMotion:
    """Deck motion of a record file at ``time_s`` (s): :meth:`DeckRecord.motion`."""
    return load_deck_record(path).motion(time_s)
