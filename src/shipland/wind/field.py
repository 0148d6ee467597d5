"""The wind at the helicopter in the loop: mean wind over the deck, Dryden turbulence, discrete
gusts and the hangar's airwake (``disturbance.model = "wind"``).

**Mean wind.** The scenario gives the wind over the deck, speed ``U`` and the direction ``beta``
it comes from, off the bow. The air then moves at ``v_ship + U e_wind`` in the loop's inertial
axes, where ``v_ship`` is the ship's mean velocity (the drift of Section V's ship, the speed and
heading of a spectral one, the mean of a record) and ``e_wind`` the horizontal direction the
relative air moves, ``-[cos(psi + beta), sin(psi + beta), 0]`` for the ship's mean heading
``psi``. The true wind, ``|v_ship + U e_wind|``, sets the turbulence's intensity unless it is
given.

**Turbulence.** The Dryden forms (:mod:`shipland.wind.turbulence`) in wind axes (``u`` along
``e_wind``, ``v`` to its right, ``w`` down) with the angular-rate gusts, realised before the run
on a grid of ``turbulence.grid_rate_hz`` by the exact discretisation of the shaping filters
(the samples have the forms' covariance at every lag) from the run's own ``wind`` stream, and
interpolated linearly in the loop. Frozen turbulence is carried past the helicopter, which flies
with the ship, at the wind over the deck (floored at 1 m/s, where Taylor's hypothesis would stop
the field). Linear interpolation between samples ``dt`` apart passes a component at frequency
``f`` with the gain ``sinc^2(f dt)``: at 100 Hz it keeps 99.7 % of the power at 3 Hz, above the
corner frequencies ``V / L`` of the forms (0.1-2 Hz over a deck) and the helicopter's bandwidth,
and a grid costs nothing per step against a filter state in the loop, whose RK4 stages would
need white noise between the steps.

**Airwake.** :mod:`shipland.wind.airwake` at the helicopter's position relative to the landing
point: a deficit along ``e_wind``, a downdraft, and a factor on the turbulence.

**Gusts.** ``1 - cos`` gusts (MIL-HDBK-1797) at given times, inertial directions.

The logged ``wind_mps`` is the air velocity at the helicopter (inertial) and ``gust_mps`` its
turbulent part (turbulence with the airwake's factor, and the gusts).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from shipland.jit import kernel
from shipland.ship.deck import KNOT_MPS
from shipland.streams import run_stream
from shipland.wind.airwake import airwake_factors
from shipland.wind.turbulence import DrydenParameters, dryden_series, low_altitude_parameters

#: Columns of the turbulence grid: u, v, w (m/s), p, q, r (rad/s), wind axes.
TURBULENCE_COLUMNS = 6
#: Airspeed floor (m/s) of the frozen-turbulence time scaling.
MIN_AIRSPEED_MPS = 1.0


class WindParams(NamedTuple):
    """``disturbance.wind`` for the compiled loop (module docstring)."""

    mean_air_mps: np.ndarray  # (3,) inertial
    over_deck_mps: float  # U
    e_wind: np.ndarray  # (3,) direction the relative air moves
    e_lat: np.ndarray  # (3,) e_down x e_wind
    hangar_offset_m: np.ndarray  # (3,) hangar face centre from the landing point, inertial
    wake_strength: float  # max(0, cos beta), 0 without the airwake
    wake: np.ndarray  # (9,) airwake_factors' parameters from hangar_height_m on
    grid: np.ndarray  # (n, 6) turbulence at tau = j grid_dt, wind axes
    grid_dt: float
    gusts: np.ndarray  # (G, 6) start s, duration s, amplitude m/s, unit direction
    drag_per_mass_1ps: np.ndarray  # (3,) 1/s
    hub_height_m: float
    yaw_stiffness_nm_per_mps: float
    rate_moment_nm_per_radps: np.ndarray  # (3,)


def wind_stream(seed: int) -> np.random.Generator:
    """The run's generator of its turbulence: a fifth child of its seed, beside the noise
    streams and the sea's (:func:`shipland.ship.deck.sea_stream`), which it leaves unchanged."""
    return run_stream(seed, "wind")


def ship_mean_motion(scenario) -> tuple[np.ndarray, float]:
    """The ship's mean velocity (m/s, the loop's inertial axes) and mean heading (rad)."""
    ship = scenario.ship
    if ship.model == "spectral":
        heading = math.radians(ship.spectral.heading_deg)
        speed = ship.spectral.speed_kn * KNOT_MPS
        return np.array([math.cos(heading), math.sin(heading), 0.0]) * speed, heading
    if ship.model == "recorded":
        from shipland.ship.recorded import load_deck_record

        record = load_deck_record(ship.recorded.path)
        span = record.values[:, 0:2]
        t = record.time_s
        velocity = np.zeros(3)
        if t[-1] > t[0]:
            velocity[0:2] = (span[-1] - span[0]) / (t[-1] - t[0])
    else:
        velocity = np.asarray(ship.drift_mps, dtype=np.float64).copy()
        velocity[2] = 0.0
    speed = math.hypot(velocity[0], velocity[1])
    return velocity, (math.atan2(velocity[1], velocity[0]) if speed > 0.0 else 0.0)


def turbulence_parameters(wind, true_wind_mps: float) -> DrydenParameters:
    """Intensities and lengths of ``disturbance.wind.turbulence``: given, or the handbook's at
    its reference height for the wind at 20 ft (default: the true wind)."""
    turb = wind.turbulence
    w20 = true_wind_mps if turb.wind_20ft_kn is None else turb.wind_20ft_kn * KNOT_MPS
    handbook = low_altitude_parameters(turb.reference_height_m, w20)
    sigma = handbook.sigma_mps if turb.sigma_mps is None else tuple(turb.sigma_mps)
    length = handbook.length_m if turb.length_m is None else tuple(turb.length_m)
    return DrydenParameters(tuple(float(v) for v in sigma), tuple(float(v) for v in length))


def wind_params(scenario, duration_s: float) -> WindParams:
    """The loop's wind for a validated scenario: the mean wind, the turbulence realised on its
    grid for the landing phase (``duration_s`` and two samples more), gusts, airwake and
    aerodynamics (``disturbance.wind``, read whatever ``disturbance.model`` is: the loop has
    the wind block only with ``"wind"``)."""
    dist = scenario.disturbance
    wind = dist.wind
    v_ship, heading = ship_mean_motion(scenario)
    over_deck = wind.over_deck_kn * KNOT_MPS
    bearing = heading + math.radians(wind.from_deg)
    e_wind = -np.array([math.cos(bearing), math.sin(bearing), 0.0])
    e_lat = np.cross(np.array([0.0, 0.0, 1.0]), e_wind)
    mean_air = v_ship + over_deck * e_wind
    turb = wind.turbulence
    dt = 1.0 / turb.grid_rate_hz
    n = int(math.ceil(duration_s / dt)) + 3
    if turb.model == "dryden":
        rng = (np.random.default_rng(turb.seed) if turb.seed is not None
               else wind_stream(scenario.simulation.seed))
        params = turbulence_parameters(wind, float(np.linalg.norm(mean_air)))
        grid = dryden_series(params, max(over_deck, MIN_AIRSPEED_MPS), dt, n, rng,
                             rotor_diameter_m=turb.rotor_diameter_m)
    else:
        grid = np.zeros((n, TURBULENCE_COLUMNS))
    wake = wind.airwake
    strength = max(0.0, math.cos(math.radians(wind.from_deg))) if wake.enabled else 0.0
    gusts = np.zeros((len(wind.gusts), 6))
    for i, gust in enumerate(wind.gusts):
        direction = np.asarray(gust.direction, dtype=np.float64)
        gusts[i, 0:3] = gust.start_s, gust.duration_s, gust.amplitude_mps
        gusts[i, 3:6] = direction / np.linalg.norm(direction)
    aero = wind.aero
    return WindParams(
        mean_air_mps=mean_air,
        over_deck_mps=over_deck,
        e_wind=e_wind,
        e_lat=e_lat,
        hangar_offset_m=np.array([math.cos(heading), math.sin(heading), 0.0])
        * wake.hangar_distance_m,
        wake_strength=strength,
        wake=np.array([wake.hangar_height_m, wake.hangar_half_width_m, wake.deficit,
                       wake.downdraft, wake.recirculation_length_m, wake.shear_thickness_m,
                       wake.shear_growth, wake.shear_turbulence, wake.turbulence_decay_m]),
        grid=grid,
        grid_dt=dt,
        gusts=gusts,
        drag_per_mass_1ps=np.asarray(aero.drag_per_mass_1ps, dtype=np.float64).copy(),
        hub_height_m=aero.hub_height_m,
        yaw_stiffness_nm_per_mps=aero.yaw_stiffness_nm_per_mps,
        rate_moment_nm_per_radps=np.asarray(aero.rate_moment_nm_per_radps,
                                            dtype=np.float64).copy(),
    )


@kernel
def wind_at_into(tau: float, position_m: np.ndarray, landing_point_m: np.ndarray, w,
                 wind_mps: np.ndarray, gust_mps: np.ndarray,
                 rate_gust_radps: np.ndarray) -> None:
    """Air velocity ``wind_mps`` at the helicopter's ``position_m`` (m/s, inertial) at landing
    time ``tau`` (s), its turbulent part ``gust_mps`` and the angular-rate gust (rad/s,
    inertial) (module docstring); ``landing_point_m`` is the deck centre now."""
    grid = w.grid
    f = tau / w.grid_dt
    j = min(max(int(math.floor(f)), 0), grid.shape[0] - 2)
    a = min(max(f - j, 0.0), 1.0)
    rel0 = position_m[0] - landing_point_m[0] - w.hangar_offset_m[0]
    rel1 = position_m[1] - landing_point_m[1] - w.hangar_offset_m[1]
    xi = rel0 * w.e_wind[0] + rel1 * w.e_wind[1]
    zeta = rel0 * w.e_lat[0] + rel1 * w.e_lat[1]
    eta = landing_point_m[2] - position_m[2]  # height above the deck centre (NED)
    k = w.wake
    deficit, downdraft, factor = airwake_factors(xi, zeta, eta, w.wake_strength, k[0], k[1],
                                                 k[2], k[3], k[4], k[5], k[6], k[7], k[8])
    t0 = factor * ((1.0 - a) * grid[j, 0] + a * grid[j + 1, 0])  # wind axes u, v, w
    t1 = factor * ((1.0 - a) * grid[j, 1] + a * grid[j + 1, 1])
    t2 = factor * ((1.0 - a) * grid[j, 2] + a * grid[j + 1, 2])
    r0 = factor * ((1.0 - a) * grid[j, 3] + a * grid[j + 1, 3])  # p, q, r
    r1 = factor * ((1.0 - a) * grid[j, 4] + a * grid[j + 1, 4])
    r2 = factor * ((1.0 - a) * grid[j, 5] + a * grid[j + 1, 5])
    for i in range(3):
        down = 1.0 if i == 2 else 0.0
        gust_mps[i] = t0 * w.e_wind[i] + t1 * w.e_lat[i] + t2 * down
        rate_gust_radps[i] = r0 * w.e_wind[i] + r1 * w.e_lat[i] + r2 * down
    for g in range(w.gusts.shape[0]):
        t = tau - w.gusts[g, 0]
        if 0.0 <= t <= w.gusts[g, 1]:
            shape = 0.5 * w.gusts[g, 2] * (1.0 - math.cos(2.0 * math.pi * t / w.gusts[g, 1]))
            for i in range(3):
                gust_mps[i] += shape * w.gusts[g, 3 + i]
    u = w.over_deck_mps
    for i in range(3):
        down = 1.0 if i == 2 else 0.0
        wind_mps[i] = (w.mean_air_mps[i] - deficit * u * w.e_wind[i] + downdraft * u * down
                       + gust_mps[i])
