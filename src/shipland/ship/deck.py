"""The deck motion a scenario's loop and predictor see, whatever the ship model.

``ship.model = "sinusoids"`` is Section V (:mod:`shipland.ship.motion`), evaluated in the loop
as it is. ``"spectral"`` (:mod:`shipland.ship.sea`) is precomputed for the landing phase on a
grid of ``ship.spectral.grid_rate_hz`` and interpolated in the loop (:func:`deck_from_grid_into`),
so a landing costs the same whatever the number of wave components:

* deck-centre position, velocity and acceleration by the quintic Hermite polynomial that
  matches position, velocity and acceleration at both ends of the grid interval; the velocity
  and acceleration the loop uses are that polynomial's derivatives, so the three stay
  consistent (at 100 Hz the interpolation error is below a micrometre in a sea state 5);
* roll, pitch and yaw by the cubic Hermite polynomial of the angles and their rates.

The deck of a spectral sea is placed so that at ``tau = 0`` its centre is where the ship's mean
course puts it at the origin: the scenario's initial helicopter position is relative to it as
in Scenarios A and B, and the ship's forward speed appears as the deck's velocity (a scenario
starts the helicopter flying with the ship). Its realisation comes from
``ship.spectral.seed`` or, unset, from the run's own ``sea`` stream, so a campaign's runs meet
different seas and one run always the same one.
"""

from __future__ import annotations

import math

import numpy as np

from shipland.jit import kernel
from shipland.ship.motion import ship_roll_pitch
from shipland.ship.rao_table import builtin_rao_table, load_rao_table
from shipland.ship.recorded import load_deck_record
from shipland.ship.sea import (
    DeckMotion,
    FrigateModel,
    SeaComponents,
    WaveSystem,
    deck_motion,
    sea_components,
)
from shipland.streams import run_stream

KNOT_MPS = 1852.0 / 3600.0
#: Columns of a deck grid: position (3), velocity (3), acceleration (3), euler (3), rates (3).
GRID_COLUMNS = 15


def sea_stream(seed: int) -> np.random.Generator:
    """The run's generator of its sea (a fourth child of its seed, beside the feature,
    attitude and ship-sensor noise streams of :mod:`shipland.streams`, which it leaves
    unchanged)."""
    return run_stream(seed, "sea")


def _system(cfg) -> WaveSystem:
    return WaveSystem(cfg.spectrum, cfg.hs_m, cfg.tp_s, cfg.gamma, cfg.from_direction_deg,
                      cfg.spreading_s)


def spectral_components(scenario) -> SeaComponents:
    """Wave components of a scenario's spectral sea (``ship.spectral``)."""
    spec = scenario.ship.spectral
    systems = [_system(spec.wind_sea)] + ([_system(spec.swell)] if spec.swell else [])
    rng = (np.random.default_rng(spec.seed) if spec.seed is not None
           else sea_stream(scenario.simulation.seed))
    return sea_components(systems, spec.n_components, rng,
                          random_amplitudes=spec.random_amplitudes)


def rao_model(scenario):
    """The RAOs of a scenario's spectral ship: its table file, the parametric frigate or a
    table shipped with shipland (``ship.spectral.rao``)."""
    spec = scenario.ship.spectral
    if spec.rao_table:
        return load_rao_table(spec.rao_table)
    if spec.rao == "frigate":
        return FrigateModel(**spec.frigate.model_dump())
    return builtin_rao_table(spec.rao)


def spectral_motion(scenario, time_s: np.ndarray,
                    components: SeaComponents | None = None) -> DeckMotion:
    """Deck motion of a scenario's spectral sea at absolute times ``time_s`` (s)."""
    spec = scenario.ship.spectral
    comp = components if components is not None else spectral_components(scenario)
    model = rao_model(scenario)
    return deck_motion(comp, time_s, model=model,
                       speed_mps=spec.speed_kn * KNOT_MPS, heading_deg=spec.heading_deg,
                       lever_arm_m=tuple(spec.deck_lever_arm_m), ramp_s=spec.ramp_s)


def scenario_motion(scenario, time_s: np.ndarray) -> DeckMotion:
    """Deck motion of a spectral or recorded ship at absolute times ``time_s`` (s)."""
    if scenario.ship.model == "recorded":
        return load_deck_record(scenario.ship.recorded.path).motion(time_s)
    return spectral_motion(scenario, time_s)


def scenario_roll_pitch(scenario, t_abs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """True ship roll and pitch (rad) at absolute times ``t_abs`` (s), for the predictor."""
    if scenario.ship.model in ("spectral", "recorded"):
        motion = scenario_motion(scenario, np.asarray(t_abs, dtype=np.float64))
        return motion.euler_rad[:, 0].copy(), motion.euler_rad[:, 1].copy()
    return ship_roll_pitch(scenario.ship, t_abs)


def deck_grid(scenario, t0_s: float, duration_s: float) -> tuple[np.ndarray, float]:
    """The landing phase's deck motion of a spectral or recorded ship on a grid (module
    docstring, :mod:`shipland.ship.recorded`): array (n, 15) of
    :data:`GRID_COLUMNS` at ``tau = j dt`` for ``t = t0 + tau`` covering the duration and two
    steps more, and ``dt`` (s)."""
    recorded = scenario.ship.model == "recorded"
    spec = scenario.ship.spectral
    dt = 1.0 / (scenario.ship.recorded.grid_rate_hz if recorded else spec.grid_rate_hz)
    n = int(math.ceil(duration_s / dt)) + 3
    tau = np.arange(n) * dt
    if recorded:  # horizontally from the deck at t0 (tau = 0), vertically from the mean
        record = load_deck_record(scenario.ship.recorded.path)
        motion = record.motion(t0_s + tau)
        origin = np.array([motion.position_m[0, 0], motion.position_m[0, 1],
                           float(np.mean(record.values[:, 2]))])
    else:
        motion = spectral_motion(scenario, t0_s + tau)
        heading = math.radians(spec.heading_deg)
        origin = np.array([math.cos(heading), math.sin(heading), 0.0]) * (
            spec.speed_kn * KNOT_MPS * t0_s)
    grid = np.empty((n, GRID_COLUMNS))
    grid[:, 0:3] = motion.position_m - origin
    grid[:, 3:6] = motion.velocity_mps
    grid[:, 6:9] = motion.acceleration_mps2
    grid[:, 9:12] = motion.euler_rad
    grid[:, 12:15] = motion.euler_rate_radps
    return grid, dt


#: Length (s) of a chunk of a deck grid filled as the run goes (:class:`DeckGridSource`).
GRID_CHUNK_S = 30.0


class DeckGridSource:
    """A landing phase's deck grid (:func:`deck_grid`'s rows) made chunk by chunk, as a long
    run needs it: a run with the recovery manager lasts up to ``recovery.max_wait_s`` and more,
    most of it never flown, and its whole grid (66 000 rows of 1000 wave components for 660 s
    at 100 Hz) would cost most of a short run's time. Chunk ``j`` is the rows of
    ``tau in [j C, (j + 1) C]`` and two more (``C``: :data:`GRID_CHUNK_S`), the same rows
    whenever they are made.

    Parameters
    ----------
    scenario : ScenarioConfig
        A spectral or recorded ship.
    t0_s : float
        The landing phase's start (s).
    """

    def __init__(self, scenario, t0_s: float) -> None:
        self.recorded = scenario.ship.model == "recorded"
        spec = scenario.ship.spectral
        self.t0_s = float(t0_s)
        self.dt = 1.0 / (scenario.ship.recorded.grid_rate_hz if self.recorded
                         else spec.grid_rate_hz)
        self.rows_per_chunk = int(round(GRID_CHUNK_S / self.dt))
        self.scenario = scenario
        if self.recorded:
            self.record = load_deck_record(scenario.ship.recorded.path)
            start = self.record.motion(np.array([self.t0_s]))
            self.origin = np.array([start.position_m[0, 0], start.position_m[0, 1],
                                    float(np.mean(self.record.values[:, 2]))])
        else:
            self.components = spectral_components(scenario)
            heading = math.radians(spec.heading_deg)
            self.origin = np.array([math.cos(heading), math.sin(heading), 0.0]) * (
                spec.speed_kn * KNOT_MPS * self.t0_s)

    def rows(self, i0: int, i1: int) -> np.ndarray:
        """Grid rows ``i0 .. i1 - 1`` (at ``tau = j dt``), shape (i1 - i0, 15)."""
        tau = np.arange(i0, i1) * self.dt
        motion = (self.record.motion(self.t0_s + tau) if self.recorded
                  else spectral_motion(self.scenario, self.t0_s + tau, self.components))
        out = np.empty((tau.size, GRID_COLUMNS))
        out[:, 0:3] = motion.position_m - self.origin
        out[:, 3:6] = motion.velocity_mps
        out[:, 6:9] = motion.acceleration_mps2
        out[:, 9:12] = motion.euler_rad
        out[:, 12:15] = motion.euler_rate_radps
        return out

    def fill(self, grid: np.ndarray, chunk: int) -> None:
        """Write chunk ``chunk`` into ``grid`` (the rows that fit)."""
        i0 = chunk * self.rows_per_chunk
        i1 = min((chunk + 1) * self.rows_per_chunk + 3, grid.shape[0])
        if i0 < i1:
            grid[i0:i1] = self.rows(i0, i1)


@kernel
def deck_from_grid_into(tau: float, grid: np.ndarray, dt: float, ship: np.ndarray,
                        euler: np.ndarray) -> None:
    """Deck-centre position, velocity, acceleration (``ship`` (9,), m, m/s, m/s^2) and roll,
    pitch, yaw (``euler`` (3,), rad) at ``tau`` (s) from the grid of :func:`deck_grid`
    (module docstring; held at the grid's ends outside it)."""
    last = grid.shape[0] - 2
    x = tau / dt
    i = int(np.floor(x))
    i = 0 if i < 0 else (last if i > last else i)
    s = x - i
    s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    # quintic Hermite basis (values, first and second derivatives in s)
    h0 = 1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5
    h1 = s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5
    h2 = 0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5
    h3 = 0.5 * s3 - s4 + 0.5 * s5
    h4 = -4.0 * s3 + 7.0 * s4 - 3.0 * s5
    h5 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5
    d0 = -30.0 * s2 + 60.0 * s3 - 30.0 * s4
    d1 = 1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4
    d2 = s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4
    d3 = 1.5 * s2 - 4.0 * s3 + 2.5 * s4
    d4 = -12.0 * s2 + 28.0 * s3 - 15.0 * s4
    d5 = -d0
    e0 = -60.0 * s + 180.0 * s2 - 120.0 * s3
    e1 = -36.0 * s + 96.0 * s2 - 60.0 * s3
    e2 = 1.0 - 9.0 * s + 18.0 * s2 - 10.0 * s3
    e3 = 3.0 * s - 12.0 * s2 + 10.0 * s3
    e4 = -24.0 * s + 84.0 * s2 - 60.0 * s3
    e5 = -e0
    a = grid[i]
    b = grid[i + 1]
    h = dt
    for k in range(3):
        p0, v0, a0 = a[k], h * a[3 + k], h * h * a[6 + k]
        p1, v1, a1 = b[k], h * b[3 + k], h * h * b[6 + k]
        ship[k] = h0 * p0 + h1 * v0 + h2 * a0 + h3 * a1 + h4 * v1 + h5 * p1
        ship[3 + k] = (d0 * p0 + d1 * v0 + d2 * a0 + d3 * a1 + d4 * v1 + d5 * p1) / h
        ship[6 + k] = (e0 * p0 + e1 * v0 + e2 * a0 + e3 * a1 + e4 * v1 + e5 * p1) / (h * h)
    # cubic Hermite of the angles with their rates
    c00 = 2.0 * s3 - 3.0 * s2 + 1.0
    c10 = s3 - 2.0 * s2 + s
    c01 = -2.0 * s3 + 3.0 * s2
    c11 = s3 - s2
    for k in range(3):
        euler[k] = (c00 * a[9 + k] + c10 * h * a[12 + k] + c01 * b[9 + k]
                    + c11 * h * b[12 + k])
