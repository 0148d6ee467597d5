"""Ship motion of Section V and the deck it carries (docs/paper-corrections.md §3).

Translation of the deck centre (the landing point), inertial NED axes, in the landing-phase time
``tau = t - t0`` (s)::

    p_s(tau) = drift * tau + sum_k a_k sin(w_k tau + phi_k)        (per axis, m)

Roll and pitch use the absolute time ``t`` (rad); yaw is the bearing ``atan2(y_s, x_s)`` as printed
(a choice, docs/paper-corrections.md §3; 0 at tau = 0). Velocity and acceleration are the
analytic derivatives.

The sinusoid tables are packed as arrays of shape (5, K): rows surge, sway, heave, roll, pitch.
"""

from __future__ import annotations

import numpy as np

from shipland.frames.quaternion import rotation_zyx_into
from shipland.jit import kernel

SURGE, SWAY, HEAVE, ROLL, PITCH = 0, 1, 2, 3, 4


@kernel
def sinusoid_sum(row: int, t: float, amps: np.ndarray, freqs: np.ndarray, phases: np.ndarray):
    """Value, first and second time derivative of ``sum_k a_k sin(w_k t + phi_k)``."""
    value = 0.0
    rate = 0.0
    accel = 0.0
    for k in range(amps.shape[1]):
        a = amps[row, k]
        if a == 0.0:
            continue
        w = freqs[row, k]
        arg = w * t + phases[row, k]
        s = np.sin(arg)
        c = np.cos(arg)
        value += a * s
        rate += a * w * c
        accel -= a * w * w * s
    return value, rate, accel


@kernel
def roll_pitch_values(t: float, amps: np.ndarray, freqs: np.ndarray,
                      phases: np.ndarray) -> tuple[float, float]:
    """Roll and pitch, ``sum_k a_k sin(w_k t + phi_k)`` of their rows alone: the values of
    :func:`sinusoid_sum`, the same sums in the same order, without the cosines its derivatives
    need. Where the k-th terms of both rows have one argument (Scenario A's 0.46 and 0.54
    rad/s), pitch reuses roll's sine (a zero argument is computed afresh: the sines of 0.0 and
    -0.0 differ in sign)."""
    roll = 0.0
    pitch = 0.0
    for k in range(amps.shape[1]):
        a_roll = amps[ROLL, k]
        a_pitch = amps[PITCH, k]
        arg_roll = freqs[ROLL, k] * t + phases[ROLL, k]
        arg_pitch = freqs[PITCH, k] * t + phases[PITCH, k]
        sin_roll = 0.0
        if a_roll != 0.0:
            sin_roll = np.sin(arg_roll)
            roll += a_roll * sin_roll
        if a_pitch != 0.0:
            shared = a_roll != 0.0 and arg_pitch == arg_roll and arg_roll != 0.0
            pitch += a_pitch * (sin_roll if shared else np.sin(arg_pitch))
    return roll, pitch


@kernel
def ship_translation(tau: float, drift: np.ndarray, amps, freqs, phases, out: np.ndarray) -> None:
    """Deck-centre position, velocity and acceleration at ``tau`` (s).

    Writes ``out[0:3]`` position (m), ``out[3:6]`` velocity (m/s), ``out[6:9]`` acceleration
    (m/s^2), all in inertial axes.
    """
    for axis in range(3):
        v, r, a = sinusoid_sum(axis, tau, amps, freqs, phases)
        out[axis] = drift[axis] * tau + v
        out[3 + axis] = drift[axis] + r
        out[6 + axis] = a


@kernel
def ship_attitude(t_abs: float, x_s: float, y_s: float, yaw_bearing: bool, amps, freqs, phases):
    """Roll, pitch (absolute time ``t_abs``) and yaw (bearing of the deck centre), rad."""
    roll, pitch = roll_pitch_values(t_abs, amps, freqs, phases)
    yaw = np.arctan2(y_s, x_s) if yaw_bearing else 0.0
    return roll, pitch, yaw


@kernel
def deck_rotation_into(roll: float, pitch: float, yaw: float, out: np.ndarray) -> None:
    """Ship-to-inertial rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` written into ``out`` (3, 3)."""
    rotation_zyx_into(yaw, pitch, roll, out)


@kernel
def deck_points_into(centre: np.ndarray, rotation: np.ndarray, corners_ship: np.ndarray,
                     out: np.ndarray) -> None:
    """Inertial positions (m) of the target corners, ``out`` shape (n, 3), from ship-frame
    corners ``corners_ship`` (n, 3)."""
    n = corners_ship.shape[0]
    for i in range(n):
        for r in range(3):
            out[i, r] = (
                centre[r]
                + rotation[r, 0] * corners_ship[i, 0]
                + rotation[r, 1] * corners_ship[i, 1]
                + rotation[r, 2] * corners_ship[i, 2]
            )


def square_corners(half_side_m: float) -> np.ndarray:
    """Corners ``(+-h, +-h, 0)`` of the target square in the ship frame, shape (4, 3), m."""
    h = half_side_m
    return np.array([[h, h, 0.0], [-h, h, 0.0], [-h, -h, 0.0], [h, -h, 0.0]])


def sinusoid_tables(ship_cfg) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pack the five sinusoid sums of a :class:`ShipConfig` into (5, K) arrays."""
    sums = [ship_cfg.surge_m, ship_cfg.sway_m, ship_cfg.heave_m, ship_cfg.roll_rad,
            ship_cfg.pitch_rad]
    k = max(1, max(len(s.amplitudes) for s in sums))
    amps = np.zeros((5, k))
    freqs = np.zeros((5, k))
    phases = np.zeros((5, k))
    for row, s in enumerate(sums):
        n = len(s.amplitudes)
        amps[row, :n] = s.amplitudes
        freqs[row, :n] = s.frequencies_radps
        if s.phases_rad is not None:
            phases[row, :n] = s.phases_rad
    return amps, freqs, phases


def ship_roll_pitch(ship_cfg, t_abs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """True roll and pitch (rad) at absolute times ``t_abs`` (s), vectorised for the predictor."""
    amps, freqs, phases = sinusoid_tables(ship_cfg)
    t = np.asarray(t_abs, dtype=float)[:, None]
    roll = (amps[ROLL] * np.sin(freqs[ROLL] * t + phases[ROLL])).sum(axis=1)
    pitch = (amps[PITCH] * np.sin(freqs[PITCH] * t + phases[PITCH])).sum(axis=1)
    return roll, pitch
