"""6-DOF helicopter rigid body (11) with actuator saturation (docs/paper-corrections.md §2).

State: position ``xi`` (m, inertial NED), velocity ``V`` (m/s, inertial), quaternion ``Q`` (body to
inertial, scalar first), angular velocity ``Omega`` (rad/s, body axes)::

    xi_dot = V
    V_dot  = -(T/m) R(Q) e3 + g e3 + d_t
    Q_dot  = G(Q) Omega
    J Omega_dot = -S(Omega) J Omega + tau + d_tau
"""

from __future__ import annotations

import numpy as np

from shipland.frames.quaternion import body_z_axis
from shipland.framework.fields import Field
from shipland.jit import kernel

#: State of the rigid body of (11) (a slice of the packed state, ``sim.layout``).
HELICOPTER_STATE = (
    Field("position", 3, "m", "helicopter position xi, inertial NED"),
    Field("velocity", 3, "m/s", "helicopter velocity V, inertial"),
    Field("quaternion", 4, "1", "attitude Q, body to inertial, scalar first"),
    Field("omega", 3, "rad/s", "angular velocity Omega, body axes"),
)


@kernel
def saturate_actuators_into(thrust_n, torque_nm, thrust_max_n, torque_max_nm, torque_out):
    """Clip thrust to ``[0, T_max]`` (N) and each torque to ``[-tau_max, tau_max]`` (N m).

    Writes the applied torque into ``torque_out``; returns the applied thrust and whether any
    limit was active.
    """
    thrust = min(max(thrust_n, 0.0), thrust_max_n)
    saturated = thrust != thrust_n
    for i in range(3):
        torque_out[i] = min(max(torque_nm[i], -torque_max_nm), torque_max_nm)
        saturated = saturated or torque_out[i] != torque_nm[i]
    return thrust, saturated


@kernel
def rigid_body_rates_into(velocity, quaternion, omega, thrust_n, torque_nm, d_t_mps2, d_tau_nm,
                          mass_kg, inertia, gravity, position_dot, velocity_dot, quaternion_dot,
                          omega_dot) -> None:
    """Right-hand side of (11), written into the four ``*_dot`` arrays.

    Parameters
    ----------
    inertia : ndarray, shape (3,)
        Diagonal of ``J`` (kg m^2).
    d_t_mps2 : ndarray, shape (3,)
        Translational disturbance as an acceleration (m/s^2).
    """
    w, x, y, z = quaternion[0], quaternion[1], quaternion[2], quaternion[3]
    body_z = body_z_axis(quaternion)
    a = thrust_n / mass_kg
    for i in range(3):
        position_dot[i] = velocity[i]
        velocity_dot[i] = -a * body_z[i] + d_t_mps2[i]
    velocity_dot[2] += gravity
    # Q_dot = G(Q) Omega
    p, q, r = omega[0], omega[1], omega[2]
    quaternion_dot[0] = 0.5 * (-x * p - y * q - z * r)
    quaternion_dot[1] = 0.5 * (w * p - z * q + y * r)
    quaternion_dot[2] = 0.5 * (z * p + w * q - x * r)
    quaternion_dot[3] = 0.5 * (-y * p + x * q + w * r)
    euler_rates_into(omega, torque_nm, d_tau_nm, inertia, omega_dot)


@kernel
def euler_rates_into(omega: np.ndarray, torque_nm: np.ndarray, d_tau_nm: np.ndarray,
                     inertia: np.ndarray, omega_dot: np.ndarray) -> None:
    """Euler's equation of (11): ``Omega_dot = J^-1 (tau + d_tau - Omega x J Omega)`` (rad/s^2)
    for a diagonal ``J`` (``inertia``, kg m^2), body rates ``omega`` (rad/s), torques (N m)."""
    p, q, r = omega[0], omega[1], omega[2]
    j0, j1, j2 = inertia[0] * p, inertia[1] * q, inertia[2] * r
    omega_dot[0] = (-(q * j2 - r * j1) + torque_nm[0] + d_tau_nm[0]) / inertia[0]
    omega_dot[1] = (-(r * j0 - p * j2) + torque_nm[1] + d_tau_nm[1]) / inertia[1]
    omega_dot[2] = (-(p * j1 - q * j0) + torque_nm[2] + d_tau_nm[2]) / inertia[2]


@kernel
def thrust_from_input(u: np.ndarray, mass_kg: float) -> float:
    """Thrust (31) that gives the acceleration command ``U`` (m/s^2): ``T = m ||U||``, N."""
    return mass_kg * np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
