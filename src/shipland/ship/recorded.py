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
from pathlib import Path

import numpy as np
from scipy.interpolate import make_interp_spline

from shipland.ship.sea import DeckMotion

#: Scale to SI of each unit suffix a column may carry.
UNIT_SCALE = {"m": 1.0, "cm": 0.01, "mm": 0.001, "rad": 1.0, "deg": math.pi / 180.0,
              "s": 1.0, "ms": 0.001}
DOF_UNITS = {"north": ("m", "cm", "mm"), "east": ("m", "cm", "mm"), "down": ("m", "cm", "mm"),
             "roll": ("rad", "deg"), "pitch": ("rad", "deg"), "yaw": ("rad", "deg")}


class RecordError(ValueError):
    """A deck-motion record that cannot be used; the message is one line naming the file."""


def _columns(path: Path) -> dict[str, np.ndarray]:
    if path.suffix.lower() in (".parquet", ".pq"):
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        return {name: np.asarray(table[name].to_numpy(), dtype=np.float64)
                for name in table.column_names}
    with path.open() as handle:
        header = handle.readline().strip()
    names = [name.strip() for name in header.split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(names):
        raise RecordError(f"{path}: {len(names)} header names but {data.shape[1]} columns")
    return {name: data[:, i] for i, name in enumerate(names)}


def read_deck_record(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Time (s) and the six degrees of freedom (north, east, down in m; roll, pitch, yaw in
    rad), shape (T,) and (T, 6), of a record file (module docstring)."""
    path = Path(path)
    if not path.is_file():
        raise RecordError(f"ship.recorded.path: no such file {str(path)!r}")
    try:
        columns = _columns(path)
    except (OSError, ValueError) as exc:
        if isinstance(exc, RecordError):
            raise
        raise RecordError(f"ship.recorded.path: cannot read {str(path)!r}: {exc}") from None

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


def recorded_motion(path: str | Path, time_s: np.ndarray) -> DeckMotion:
    """Deck motion of a record at ``time_s`` (s, within the record's span), by its quintic
    interpolating spline and the spline's derivatives (``wave_elevation_m`` is not known: NaN)."""
    record_t, values = read_deck_record(path)
    t = np.asarray(time_s, dtype=np.float64)
    if t.size and (t.min() < record_t[0] - 1e-9 or t.max() > record_t[-1] + 1e-9):
        raise RecordError(f"ship.recorded.path: {path} covers {record_t[0]:g} to "
                          f"{record_t[-1]:g} s, the run needs {t.min():g} to {t.max():g} s")
    spline = make_interp_spline(record_t, values, k=5)
    value, rate, accel = spline(t), spline(t, 1), spline(t, 2)
    return DeckMotion(t, value[:, :3], rate[:, :3], accel[:, :3], value[:, 3:6],
                      rate[:, 3:6], np.full(t.size, np.nan))
