"""Response amplitude operators from a table (``ship.spectral.rao_table``), in place of the
parametric frigate of :mod:`shipland.ship.sea`.

File (CSV with a header row, or Parquet), one row per frequency, relative heading, speed and
degree of freedom:

==================  =============================================================================
column              meaning
==================  =============================================================================
``frequency_radps`` wave frequency ``omega`` (rad/s; not the encounter frequency)
``heading_deg``     relative wave heading ``chi``: 180 head seas, 0 following seas, 90 waves going
                    to starboard (from port); 0 to 180 (mirrored for the other side) or 0 to 360
``speed_mps``       ship speed (m/s)
``dof``             ``surge``, ``sway``, ``heave``, ``roll``, ``pitch`` or ``yaw``
``amplitude``       per metre of wave amplitude: m/m for surge, sway, heave; deg/m for rotations
``phase_deg``       phase lead over the wave elevation at the centre of gravity (deg)
==================  =============================================================================

Conventions: ship axes x forward, y starboard; **heave positive up**, surge forward, sway to
starboard, roll positive starboard down, pitch positive bow up, yaw positive bow to starboard.
A response is ``A a cos(omega_e t + eps + phase)`` for a wave component ``a cos(omega_e t +
eps)`` at the centre of gravity. Headings above 180 deg that the table does not give are the
mirror image of ``360 - chi``: sway, roll and yaw change sign. The complex RAO
``A exp(i phase)`` is interpolated linearly in frequency (held beyond the table's ends) and in
heading, and linearly between the tabulated speeds (held beyond them).

Lines starting with ``#`` before the header row are comments: a table computed by
``shipland rao`` (:mod:`shipland.ship.bem`) records there its solver, mesh and settings
(:func:`read_table_comments`). :data:`BUILTIN_TABLES` are shipped with shipland and read with
:func:`builtin_rao_table`, which needs nothing but this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from shipland.ship.recorded import RecordError, read_columns
from shipland.ship.sea import DOFS, encounter_frequency

_COLUMNS = ("frequency_radps", "heading_deg", "speed_mps", "dof", "amplitude", "phase_deg")
#: Tables shipped with shipland (``ship.spectral.rao``), files of this package's ``data/``.
BUILTIN_TABLES = {"frigate-bem": "frigate_bem.csv"}
_MIRROR_SIGN = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])  # surge sway heave roll pitch yaw
_TO_LOOP = np.array([1.0, 1.0, -1.0, math.pi / 180.0, math.pi / 180.0, math.pi / 180.0])


@dataclass(frozen=True)
class RAOTable:
    """Tabulated RAOs on a grid: ``values`` (speeds, headings, frequencies, 6) complex, in the
    loop's conventions (heave positive down, rotations in rad per m)."""

    frequency_radps: np.ndarray
    heading_rad: np.ndarray  # 0 .. 2 pi, increasing
    speed_mps: np.ndarray
    values: np.ndarray

    def raos(self, omega_radps: np.ndarray, chi_rad: np.ndarray,
             speed_mps: float) -> tuple[np.ndarray, np.ndarray]:
        """Encounter frequencies and RAOs (6, N) at the components' wave frequencies and
        relative headings, as :func:`shipland.ship.sea.frigate_raos` returns them."""
        omega = np.asarray(omega_radps, dtype=np.float64)
        chi = np.mod(np.broadcast_to(np.asarray(chi_rad, dtype=np.float64), omega.shape),
                     2.0 * math.pi)
        at_speed = _interp_axis(self.speed_mps, self.values, speed_mps)  # (H, F, 6)
        heading = self.heading_rad
        hi = np.clip(np.searchsorted(heading, chi, side="right"), 1, heading.size - 1)
        lo = hi - 1
        span = heading[hi] - heading[lo]
        w_h = np.clip((chi - heading[lo]) / np.where(span > 0, span, 1.0), 0.0, 1.0)
        f_lo, f_hi, w_f = _bracket(self.frequency_radps, omega)
        v = np.moveaxis(at_speed, -1, 0)  # (6, H, F)
        out = ((1.0 - w_h) * ((1.0 - w_f) * v[:, lo, f_lo] + w_f * v[:, lo, f_hi])
               + w_h * ((1.0 - w_f) * v[:, hi, f_lo] + w_f * v[:, hi, f_hi]))
        return encounter_frequency(omega, chi, speed_mps), out


def _interp_axis(axis: np.ndarray, values: np.ndarray, x: float) -> np.ndarray:
    """Linear interpolation of ``values`` along its first axis at ``x`` (held at the ends)."""
    if axis.size == 1:
        return values[0]
    i = int(np.clip(np.searchsorted(axis, x, side="right"), 1, axis.size - 1))
    w = float(np.clip((x - axis[i - 1]) / (axis[i] - axis[i - 1]), 0.0, 1.0))
    return (1.0 - w) * values[i - 1] + w * values[i]


def _bracket(axis: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices below and above each ``x`` on an increasing ``axis`` and the weight of the one
    above (values beyond the ends are held)."""
    if axis.size == 1:
        zero = np.zeros(x.shape, dtype=np.int64)
        return zero, zero, np.zeros(x.shape)
    xc = np.clip(x, axis[0], axis[-1])
    hi = np.clip(np.searchsorted(axis, xc, side="right"), 1, axis.size - 1)
    lo = hi - 1
    return lo, hi, (xc - axis[lo]) / (axis[hi] - axis[lo])


def load_rao_table(path: str | Path) -> RAOTable:
    """Read an RAO table file (module docstring)."""
    path = Path(path)
    rows = read_columns(path, "ship.spectral.rao_table")
    missing = [c for c in _COLUMNS if c not in rows]
    if missing:
        raise RecordError(f"{path}: missing column(s) {', '.join(missing)} (needs "
                          f"{', '.join(_COLUMNS)})")
    try:
        freq = rows["frequency_radps"].astype(np.float64)
        heading = rows["heading_deg"].astype(np.float64)
        speed = rows["speed_mps"].astype(np.float64)
        amplitude = rows["amplitude"].astype(np.float64)
        phase = np.radians(rows["phase_deg"].astype(np.float64))
    except ValueError as exc:
        raise RecordError(f"{path}: a number column holds text: {exc}") from None
    dofs = np.array([str(d).strip() for d in rows["dof"]])
    unknown = sorted(set(dofs) - set(DOFS))
    if unknown:
        raise RecordError(f"{path}: dof must be one of {', '.join(DOFS)} (got {unknown[0]!r})")
    if not (np.all(np.isfinite(freq)) and np.all(np.isfinite(amplitude))
            and np.all(np.isfinite(phase)) and np.all(freq > 0.0)):
        raise RecordError(f"{path}: frequencies must be positive, amplitudes and phases finite")
    freqs, headings, speeds = np.unique(freq), np.unique(np.mod(heading, 360.0)), np.unique(speed)
    values = np.zeros((speeds.size, headings.size, freqs.size, 6), dtype=np.complex128)
    seen = np.zeros(values.shape, dtype=bool)
    si = np.searchsorted(speeds, speed)
    hi = np.searchsorted(headings, np.mod(heading, 360.0))
    fi = np.searchsorted(freqs, freq)
    di = np.array([DOFS.index(d) for d in dofs])
    values[si, hi, fi, di] = amplitude * np.exp(1j * phase) * _TO_LOOP[di]
    seen[si, hi, fi, di] = True
    if not seen.all():
        raise RecordError(f"{path}: the table must give every dof at every frequency, heading "
                          f"and speed it names ({int((~seen).sum())} entries missing)")
    heading_rad = np.radians(headings)
    if headings.max() <= 180.0 + 1e-9:  # mirror 180..360 from 180..0
        mirror = heading_rad[::-1][1:] if headings.max() == 180.0 else heading_rad[::-1]
        mirrored = values[:, ::-1][:, 1:] if headings.max() == 180.0 else values[:, ::-1]
        heading_rad = np.concatenate([heading_rad, 2.0 * math.pi - mirror])
        values = np.concatenate([values, mirrored * _MIRROR_SIGN], axis=1)
    if heading_rad[0] > 0.0 or heading_rad[-1] < 2.0 * math.pi:  # wrap around the circle
        heading_rad = np.concatenate([heading_rad[-1:] - 2.0 * math.pi, heading_rad,
                                      heading_rad[:1] + 2.0 * math.pi])
        values = np.concatenate([values[:, -1:], values, values[:, :1]], axis=1)
    return RAOTable(freqs, heading_rad, speeds, values)


def write_rao_table(path: str | Path, model, frequency_radps: np.ndarray,
                    heading_deg: np.ndarray, speed_mps: np.ndarray) -> Path:
    """Tabulate a model's RAOs (anything with ``raos(omega, chi, speed)``, e.g. the frigate)
    in the file format of this module (CSV)."""
    lines = [",".join(_COLUMNS)]
    for speed in speed_mps:
        for heading in heading_deg:
            _, raos = model.raos(np.asarray(frequency_radps, dtype=np.float64),
                                 math.radians(heading), float(speed))
            for dof, name in enumerate(DOFS):
                h = raos[dof] / _TO_LOOP[dof]
                for w, value in zip(frequency_radps, h, strict=True):
                    lines.append(f"{float(w)!r},{float(heading)!r},{float(speed)!r},{name},"
                                 f"{float(abs(value))!r},"
                                 f"{math.degrees(float(np.angle(value)))!r}")
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path


def format_rao_table(frequency_radps: np.ndarray, heading_deg: np.ndarray,
                     speed_mps: np.ndarray, values: np.ndarray,
                     header: list[str] | tuple[str, ...] = ()) -> str:
    """The text of a table file (CSV, module docstring) of complex RAOs ``values`` (speeds,
    headings, frequencies, 6) in the file's axes (heave positive up; m/m and **rad/m**, the
    rotations written in deg/m), after ``header`` lines as ``#`` comments.

    Numbers are written so that the same values give the same bytes: amplitudes to 7
    significant digits, phases to 1e-4 deg; an amplitude below 1e-9 of the largest of its
    degree of freedom in the table (a motion that symmetry makes zero) is written as 0, phase 0.
    """
    values = np.asarray(values, dtype=np.complex128) * np.array(
        [1.0, 1.0, 1.0, 180.0 / math.pi, 180.0 / math.pi, 180.0 / math.pi])  # deg/m
    floor = 1e-9 * np.max(np.abs(values), axis=(0, 1, 2))
    lines = [f"# {text}" for text in header] + [",".join(_COLUMNS)]
    for s, speed in enumerate(speed_mps):
        for h, heading in enumerate(heading_deg):
            for dof, name in enumerate(DOFS):
                for f, omega in enumerate(frequency_radps):
                    value = values[s, h, f, dof]
                    amplitude = abs(value)
                    if amplitude <= floor[dof]:
                        cells = "0,0"
                    else:
                        phase = round(math.degrees(float(np.angle(value))), 4) + 0.0
                        cells = f"{amplitude:.7g},{phase:.4f}"
                    lines.append(f"{float(omega)!r},{float(heading):g},{float(speed)!r},{name},"
                                 f"{cells}")
    return "\n".join(lines) + "\n"


def read_table_comments(path: str | Path) -> list[str]:
    """The comment lines (``#`` removed) before a table file's header row."""
    out = []
    with Path(path).open() as handle:
        for line in handle:
            if not line.startswith("#"):
                break
            out.append(line[1:].strip())
    return out


def builtin_table_path(name: str) -> Path:
    """The file of a table shipped with shipland (:data:`BUILTIN_TABLES`)."""
    if name not in BUILTIN_TABLES:
        raise ValueError(f"ship.spectral.rao: must be one of frigate, "
                         f"{', '.join(BUILTIN_TABLES)} (got {name!r})")
    return Path(str(resources.files("shipland.ship") / "data" / BUILTIN_TABLES[name]))


@lru_cache(maxsize=4)
def builtin_rao_table(name: str) -> RAOTable:
    """A table shipped with shipland (:data:`BUILTIN_TABLES`), read once per process."""
    return load_rao_table(builtin_table_path(name))
