"""A spectral sea and the deck motion of a ship sailing through it (linear seakeeping).

Waves
-----
The elevation at a point ``(x, y)`` (m, NED: x north, y east) is a sum of ``N`` regular waves,

    zeta(t, x, y) = sum_j a_j cos(omega_j t - k_j (x cos beta_j + y sin beta_j) + phi_j),

with deep-water wave numbers ``k_j = omega_j^2 / g`` and propagation directions ``beta_j`` (rad,
from north towards east: where the wave goes). :func:`sea_components` draws them from one or
more :class:`WaveSystem` (a wind sea, a swell with its own direction): frequencies of **equal
energy** (each component carries ``m0 / N`` of its system; a uniform grid would make the record
repeat after ``2 pi / d_omega``), each drawn uniformly within its energy band, directions drawn
from the cos-2s spreading, phases uniform, amplitudes ``sqrt(2 m0 / N)`` or Rayleigh with that
mean square (``random_amplitudes``), all from the generator given (the run's own stream).

Ship
----
The ship sails at ``speed_mps`` on ``heading_deg``; a wave of direction ``beta`` meets it at
the relative angle ``chi = beta - heading`` (180 deg: head seas, 0: following seas, 90: waves
from port going to starboard) and the encounter frequency ``omega_e = omega - k U cos chi``.
The response of each degree of freedom to a wave of unit amplitude is a response amplitude
operator ``H(omega, chi, U)`` (complex, its phase relative to the elevation at the centre of
gravity): ``x_d(t) = sum_j Re(H_d,j a_j exp(i (omega_e,j t + phi_j)))``.

:class:`FrigateModel` is a built-in parametric RAO model of a frigate, documented as a model,
not data: heave, pitch and roll are damped single-degree-of-freedom oscillators
``1 / (1 - (omega_e/omega_n)^2 + 2 i zeta omega_e/omega_n)`` driven by the wave elevation
(heave) and the wave slopes along and across the ship (pitch, roll), each averaged over the
hull (``sinc`` and ``3 (sin u - u cos u) / u^3`` factors of the length or beam) and attenuated
with the draft (``exp(-k T)``); surge and sway follow the horizontal particle motion, reduced
by the same factors; yaw is held by the autopilot (zero). So long waves give heave equal to
the elevation and pitch and roll equal to the wave slopes, and short waves average out.

Deck
----
The deck centre sits at ``lever_arm_m`` from the centre of gravity (ship axes: x forward,
y starboard, z down). To first order its displacement is ``eta + theta x r`` (translation
``eta``, small rotation ``theta = (roll, pitch, yaw)``), turned into NED by the heading, plus the
ship's mean course. Position, velocity and acceleration are analytic sums (no differencing);
a smooth ramp-in (:func:`_ramp`) multiplies every response during its first ``T`` seconds,
with its own derivatives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from shipland.ship.spectra import GRAVITY_MPS2, cos2s_spreading, wave_spectrum

#: Responses of :func:`frigate_raos`, in this order (translations m, rotations rad per m).
DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class WaveSystem:
    """One wave system: spectrum, ``hs_m``, ``tp_s`` (``gamma`` for JONSWAP), the direction the
    waves come **from** (deg, clockwise from north, as a sea-state report gives it) and the
    cos-2s spreading exponent (None: long-crested)."""

    spectrum: str = "jonswap"
    hs_m: float = 3.25
    tp_s: float = 9.7
    gamma: float = 3.3
    from_direction_deg: float = 0.0
    spreading_s: float | None = None


@dataclass(frozen=True)
class SeaComponents:
    """Regular-wave components (:func:`sea_components`), arrays of shape (N,)."""

    omega_radps: np.ndarray
    amplitude_m: np.ndarray
    direction_rad: np.ndarray  # propagation direction, from north towards east
    phase_rad: np.ndarray

    @property
    def wavenumber_radpm(self) -> np.ndarray:
        """Deep-water wave numbers ``omega^2 / g`` (rad/m)."""
        return self.omega_radps**2 / GRAVITY_MPS2


@dataclass(frozen=True)
class FrigateModel:
    """Parametric RAO model of a frigate (module docstring): hull length, beam and draft (m),
    natural periods (s) and damping ratios of heave, pitch and roll, and the share of the
    particle motion that surge and sway follow. The values are typical of a 120 m frigate, a
    model for studies and not any ship's data."""

    length_m: float = 120.0
    beam_m: float = 14.5
    draft_m: float = 4.5
    heave_period_s: float = 6.3
    heave_damping: float = 0.30
    pitch_period_s: float = 6.0
    pitch_damping: float = 0.30
    roll_period_s: float = 10.5
    roll_damping: float = 0.06
    horizontal_gain: float = 0.5

    def raos(self, omega_radps: np.ndarray, chi_rad: np.ndarray,
             speed_mps: float) -> tuple[np.ndarray, np.ndarray]:
        """:func:`frigate_raos` of this model."""
        return frigate_raos(self, omega_radps, chi_rad, speed_mps)


@dataclass(frozen=True)
class DeckMotion:
    """Deck motion record (:func:`deck_motion`), first axis time.

    ``position_m``, ``velocity_mps``, ``acceleration_mps2`` (T, 3): deck centre in NED, from
    where it would be on the mean course at ``t = 0``; ``euler_rad``, ``euler_rate_radps`` (T, 3):
    roll, pitch and yaw of the ship; ``wave_elevation_m`` (T,): the elevation (up) of the
    encountered sea at the deck's horizontal position."""

    time_s: np.ndarray
    position_m: np.ndarray
    velocity_mps: np.ndarray
    acceleration_mps2: np.ndarray
    euler_rad: np.ndarray
    euler_rate_radps: np.ndarray
    wave_elevation_m: np.ndarray


def _band_frequencies(kind: str, hs_m: float, tp_s: float, gamma: float, n: int,
                      rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """``n`` frequencies of equal energy (one drawn uniformly in each band of the cumulative
    energy) and the spectrum's ``m0`` (m^2)."""
    omega_p = 2.0 * math.pi / tp_s
    grid = np.linspace(0.05 * omega_p, 8.0 * omega_p, 20_000)
    spectrum = wave_spectrum(kind, grid, hs_m, tp_s, gamma)
    cumulative = np.concatenate(([0.0], np.cumsum(0.5 * (spectrum[1:] + spectrum[:-1])
                                                  * np.diff(grid))))
    m0 = float(cumulative[-1])
    levels = (np.arange(n) + rng.uniform(0.0, 1.0, n)) / n * m0
    return np.interp(levels, cumulative, grid), m0


def _spread_directions(mean_rad: float, s: float | None, n: int,
                       rng: np.random.Generator) -> np.ndarray:
    """``n`` propagation directions drawn from the cos-2s spreading about ``mean_rad``."""
    if s is None:
        return np.full(n, mean_rad)
    theta = np.linspace(-math.pi, math.pi, 4001)
    density = cos2s_spreading(theta, s)
    cdf = np.concatenate(([0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(theta))))
    cdf /= cdf[-1]
    return mean_rad + np.interp(rng.uniform(0.0, 1.0, n), cdf, theta)


def sea_components(systems: tuple[WaveSystem, ...] | list[WaveSystem], n_components: int,
                   rng: np.random.Generator, *, random_amplitudes: bool = True) -> SeaComponents:
    """Components of the sea of ``systems`` (module docstring): ``n_components`` in all, shared
    among the systems in proportion to their ``m0`` (at least 16 each)."""
    systems = list(systems)
    if not systems:
        raise ValueError("a spectral sea needs at least one wave system")
    if n_components < 16 * len(systems):
        raise ValueError(f"n_components must be at least {16 * len(systems)}, got {n_components}")
    m0s = np.array([s.hs_m**2 / 16.0 for s in systems])
    counts = np.maximum(16, np.floor(n_components * m0s / m0s.sum()).astype(int))
    counts[0] += n_components - counts.sum()
    parts: list[tuple[np.ndarray, ...]] = []
    for system, count in zip(systems, counts, strict=True):
        omega, m0 = _band_frequencies(system.spectrum, system.hs_m, system.tp_s, system.gamma,
                                      int(count), rng)
        mean_direction = math.radians(system.from_direction_deg) + math.pi  # from -> to
        direction = _spread_directions(mean_direction, system.spreading_s, int(count), rng)
        rms = math.sqrt(2.0 * m0 / count)
        amplitude = (rms * np.sqrt(-np.log(rng.uniform(1e-300, 1.0, int(count))))
                     if random_amplitudes else np.full(int(count), rms))
        phase = rng.uniform(0.0, 2.0 * math.pi, int(count))
        parts.append((omega, amplitude, direction, phase))
    return SeaComponents(*(np.concatenate([p[i] for p in parts]) for i in range(4)))


def encounter_frequency(omega_radps: np.ndarray, chi_rad: np.ndarray,
                        speed_mps: float) -> np.ndarray:
    """``omega_e = omega - k U cos chi`` (rad/s; deep water), negative where a following wave
    is overtaken by the ship."""
    omega = np.asarray(omega_radps, dtype=np.float64)
    return omega - omega**2 / GRAVITY_MPS2 * speed_mps * np.cos(chi_rad)


def _sinc(u: np.ndarray) -> np.ndarray:
    return np.sinc(u / math.pi)  # sin(u) / u, 1 at 0


def _slope_factor(u: np.ndarray) -> np.ndarray:
    """``3 (sin u - u cos u) / u^3``: the slope of a wave averaged with a linear weight over a
    hull of half-length ``u / k``; 1 at 0."""
    u = np.asarray(u, dtype=np.float64)
    small = np.abs(u) < 1e-3
    safe = np.where(small, 1.0, u)
    return np.where(small, 1.0 - u * u / 10.0,
                    3.0 * (np.sin(safe) - safe * np.cos(safe)) / safe**3)


def _oscillator(omega_e: np.ndarray, period_s: float, damping: float) -> np.ndarray:
    ratio = omega_e * period_s / (2.0 * math.pi)
    return 1.0 / (1.0 - ratio**2 + 2j * damping * ratio)


def frigate_raos(model: FrigateModel, omega_radps: np.ndarray, chi_rad: np.ndarray,
                 speed_mps: float) -> tuple[np.ndarray, np.ndarray]:
    """Encounter frequencies (rad/s) and the RAOs of the six degrees of freedom (:data:`DOFS`;
    heave positive down as NED, roll positive starboard down, pitch positive bow up), complex,
    shape (6, N), per metre of wave amplitude, phases relative to the elevation at the centre
    of gravity."""
    omega = np.asarray(omega_radps, dtype=np.float64)
    chi = np.broadcast_to(np.asarray(chi_rad, dtype=np.float64), omega.shape)
    k = omega**2 / GRAVITY_MPS2
    omega_e = encounter_frequency(omega, chi, speed_mps)
    depth = np.exp(-k * model.draft_m)
    u_len = 0.5 * k * model.length_m * np.cos(chi)
    u_beam = 0.5 * k * model.beam_m * np.sin(chi)
    area = _sinc(u_len) * _sinc(u_beam) * depth
    raos = np.zeros((6,) + omega.shape, dtype=np.complex128)
    # horizontal particle displacement along the propagation direction: Re(-i a e^{i theta})
    raos[0] = -1j * model.horizontal_gain * np.cos(chi) * area
    raos[1] = -1j * model.horizontal_gain * np.sin(chi) * area
    raos[2] = -area * _oscillator(omega_e, model.heave_period_s, model.heave_damping)  # down
    # wave slopes: d zeta / d x_ship = Re(-i k cos chi a e^{i theta}), across: ... sin chi
    slope_x = -1j * k * np.cos(chi) * _slope_factor(u_len) * _sinc(u_beam) * depth
    slope_y = -1j * k * np.sin(chi) * _slope_factor(u_beam) * _sinc(u_len) * depth
    raos[3] = -slope_y * _oscillator(omega_e, model.roll_period_s, model.roll_damping)
    raos[4] = slope_x * _oscillator(omega_e, model.pitch_period_s, model.pitch_damping)
    return omega_e, raos


def _ramp(time_s: np.ndarray, ramp_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ramp-in ``10 s^3 - 15 s^4 + 6 s^5`` (``s = t / T``) and its first two derivatives: it
    starts and ends with zero slope and curvature, so the deck's acceleration stays continuous;
    1 after ``T``."""
    t = np.asarray(time_s, dtype=np.float64)
    if ramp_s <= 0.0:
        return np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
    s = np.clip(t / ramp_s, 0.0, 1.0)
    value = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
    rate = 30.0 * s**2 * (1.0 - s) ** 2 / ramp_s
    accel = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / ramp_s**2
    return value, rate, accel


def _powers(step: np.ndarray, n: int) -> np.ndarray:
    """``step**j`` for ``j = 0..n-1`` (rows) by doubling: ``log2 n`` products, no powers."""
    out = np.empty((n, step.size), dtype=np.complex128)
    out[0] = 1.0
    filled = 1
    factor = step.astype(np.complex128)
    while filled < n:
        take = min(filled, n - filled)
        out[filled:filled + take] = out[:take] * factor
        filled += take
        factor = factor * factor
    return out


def deck_coefficients(components: SeaComponents, *, model: Any = None, speed_mps: float = 7.7,
                      heading_deg: float = 0.0,
                      lever_arm_m: tuple[float, float, float] = (-45.0, 0.0, -6.0)
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The deck's response to each wave component (module docstring): encounter frequencies
    (rad/s, shape (N,)) and complex coefficients, shape (7, N): the deck centre's surge, sway
    and heave in ship axes (m, z down), roll, pitch and yaw (rad) and the encountered elevation
    at the deck (m, up), each ``x(t) = sum_j Re(c_j exp(i (omega_e,j t + phase_j)))``."""
    model = model or FrigateModel()
    heading = math.radians(heading_deg)
    chi = components.direction_rad - heading
    omega_e, raos = model.raos(components.omega_radps, chi, speed_mps)
    rx, ry, rz = (float(v) for v in lever_arm_m)
    k = components.wavenumber_radpm
    # deck displacement in ship axes, eta + theta x r, as RAOs of the deck centre
    surge, sway, heave, roll, pitch, yaw = raos
    deck = np.stack([surge + pitch * rz - yaw * ry, sway + yaw * rx - roll * rz,
                     heave + roll * ry - pitch * rx, roll, pitch, yaw])
    # the encountered elevation at the deck's horizontal position (up)
    elevation = np.exp(-1j * k * (rx * np.cos(chi) + ry * np.sin(chi)))
    return omega_e, np.vstack([deck, elevation[None, :]]) * components.amplitude_m


def deck_motion(components: SeaComponents, time_s: np.ndarray, *,
                model: Any = None, speed_mps: float = 7.7,
                heading_deg: float = 0.0, lever_arm_m: tuple[float, float, float] = (
                    -45.0, 0.0, -6.0), ramp_s: float = 0.0,
                chunk: int = 256) -> DeckMotion:
    """Deck motion of the ship of ``model`` in the sea of ``components`` at ``time_s`` (s),
    module docstring. ``model`` is :class:`FrigateModel` (the default), an RAO table
    (:class:`shipland.ship.rao_table.RAOTable`) or anything with ``raos(omega, chi, speed)``.
    Sums are evaluated in chunks of ``chunk`` samples as matrix products of the component
    oscillations with their RAOs; on a uniform grid the oscillations of a chunk are its first
    sample's phasors times rotations computed once."""
    t = np.asarray(time_s, dtype=np.float64)
    heading = math.radians(heading_deg)
    omega_e, coeff = deck_coefficients(components, model=model, speed_mps=speed_mps,
                                       heading_deg=heading_deg, lever_arm_m=lever_arm_m)
    # Re(c e^{i arg}) = Re c cos - Im c sin and its time derivatives (arg' = omega_e), as the
    # coefficients of cos and sin in one matrix product per chunk: (N, 3 x 7)
    on_cos = np.hstack([coeff.real.T, -(coeff.imag * omega_e).T, -(coeff.real * omega_e**2).T])
    on_sin = np.hstack([-coeff.imag.T, -(coeff.real * omega_e).T, (coeff.imag * omega_e**2).T])
    # cos(arg) on_cos + sin(arg) on_sin = Re(e^{i arg} (on_cos - i on_sin)): one complex product
    on_phasor = on_cos - 1j * on_sin
    outputs = np.empty((3, t.size, 7))
    steps = np.diff(t)
    uniform = t.size > 1 and bool(np.all(np.abs(steps - steps[0]) <= 1e-9 * abs(steps[0])))
    if uniform:  # e^{i w (t_c + j dt)} = e^{i w t_c} e^{i w j dt}: a chunk's rotations once
        rotation = _powers(np.exp(1j * omega_e * steps[0]), min(chunk, t.size))
    for start in range(0, t.size, chunk):
        stop = min(start + chunk, t.size)
        if uniform:
            phasor = rotation[:stop - start] * np.exp(1j * (omega_e * t[start]
                                                            + components.phase_rad))
        else:
            phasor = np.exp(1j * (np.outer(t[start:stop], omega_e) + components.phase_rad))
        block = (phasor @ on_phasor).real  # (b, 21): values, rates, accelerations
        outputs[:, start:stop] = block.reshape(stop - start, 3, 7).transpose(1, 0, 2)
    value, rate, accel = _ramp(t, ramp_s)
    x = outputs[0] * value[:, None]
    xd = outputs[1] * value[:, None] + outputs[0] * rate[:, None]
    xdd = (outputs[2] * value[:, None] + 2.0 * outputs[1] * rate[:, None]
           + outputs[0] * accel[:, None])
    c, s = math.cos(heading), math.sin(heading)
    to_ned = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    course = np.array([c, s, 0.0]) * speed_mps
    position = x[:, :3] @ to_ned.T + np.outer(t, course)
    velocity = xd[:, :3] @ to_ned.T + course
    acceleration = xdd[:, :3] @ to_ned.T
    euler = x[:, 3:6].copy()
    euler[:, 2] += heading
    return DeckMotion(t, position, velocity, acceleration, euler, xd[:, 3:6].copy(), x[:, 6].copy())


def deck_signals(motion: DeckMotion) -> dict[str, np.ndarray]:
    """The deck motions that deck limits speak of, by name with their unit: roll and pitch
    (deg), heave about its mean (m, NED down) and heave rate (m/s)."""
    return {"roll_deg": np.degrees(motion.euler_rad[:, 0]),
            "pitch_deg": np.degrees(motion.euler_rad[:, 1]),
            "heave_m": motion.position_m[:, 2] - np.mean(motion.position_m[:, 2]),
            "heave_rate_mps": motion.velocity_mps[:, 2]}


def motion_statistics(motion: DeckMotion) -> dict[str, float]:
    """RMS and significant amplitudes (``2 RMS``) of roll and pitch (deg), heave (m) and heave
    rate (m/s) of the deck, and the ``Hs`` of the encountered elevation (``4 std``, m)."""
    out = {"hs_record_m": float(4.0 * np.std(motion.wave_elevation_m))}
    for name, signal in deck_signals(motion).items():
        rms = float(np.sqrt(np.mean((signal - np.mean(signal)) ** 2)))
        out[f"{name}_rms"] = rms
        out[f"{name}_significant"] = 2.0 * rms
        out[f"{name}_max"] = float(np.max(np.abs(signal)))
    return out


def quiescent_periods(motion: DeckMotion, roll_limit_deg: float, pitch_limit_deg: float,
                      heave_rate_limit_mps: float | None = None) -> dict:
    """Periods when the deck is within its limits (|roll|, |pitch| and, if given, |heave rate|
    at most the limits): the fraction of the record, the number of periods, their durations'
    mean and longest (s), and a histogram of the durations (edges in s, counts)."""
    ok = (np.abs(np.degrees(motion.euler_rad[:, 0])) <= roll_limit_deg) & (
        np.abs(np.degrees(motion.euler_rad[:, 1])) <= pitch_limit_deg)
    if heave_rate_limit_mps is not None:
        ok &= np.abs(motion.velocity_mps[:, 2]) <= heave_rate_limit_mps
    t = motion.time_s
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    edges_of = np.flatnonzero(np.diff(np.concatenate(([0], ok.astype(np.int8), [0]))))
    durations = (edges_of[1::2] - edges_of[0::2]) * dt
    bins = np.array([0.0, 2.0, 5.0, 10.0, 20.0, 40.0, 80.0, np.inf])
    counts, _ = np.histogram(durations, bins=bins)
    return {
        "limits": {"roll_deg": roll_limit_deg, "pitch_deg": pitch_limit_deg,
                   "heave_rate_mps": heave_rate_limit_mps},
        "fraction_of_time": float(np.mean(ok)) if ok.size else 0.0,
        "count": int(durations.size),
        "mean_duration_s": float(np.mean(durations)) if durations.size else 0.0,
        "longest_s": float(np.max(durations)) if durations.size else 0.0,
        "histogram_edges_s": [float(b) for b in bins[:-1]] + [None],
        "histogram_counts": [int(c) for c in counts],
    }


def block_maxima(motion: DeckMotion, block_s: float = 600.0) -> dict[str, list[float]]:
    """Largest |roll|, |pitch| (deg), |heave| (m) and |heave rate| (m/s) of each ``block_s``
    block of the record (10 minutes by default)."""
    t = motion.time_s
    signals = deck_signals(motion)
    block = np.floor((t - t[0]) / block_s).astype(int) if t.size else np.zeros(0, int)
    n_blocks = int(block.max()) + 1 if block.size else 0
    return {name: [float(np.max(np.abs(x[block == b]))) for b in range(n_blocks)]
            for name, x in signals.items()}
