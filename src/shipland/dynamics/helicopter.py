"""6-DOF helicopter rigid body (11) with actuator saturation (SPEC.md 2).

State: position ``xi`` (m, inertial NED), velocity ``V`` (m/s, inertial), quaternion ``Q`` (body to
inertial, scalar first), angular velocity ``Omega`` (rad/s, body axes)::

    xi_dot = V
    V_dot  = -(T/m) R(Q) e3 + g e3 + d_t
    Q_dot  = G(Q) Omega
    J Omega_dot = -S(Omega) J Omega + tau + d_tau
"""

from __future__ import annotations

import numpy as np
from numba import njit

from shipland.frames.quaternion import cross, quat_kinematics_matrix, rotation_matrix


@njit(cache=True)
def saturate_actuators(thrust_n, torque_nm, thrust_max_n, torque_max_nm):
    """Clip thrust to ``[0, T_max]`` (N) and each torque to ``[-tau_max, tau_max]`` (N m).

    Returns the applied thrust, the applied torque and whether any limit was active.
    """
    thrust = min(max(thrust_n, 0.0), thrust_max_n)
    torque = np.minimum(np.maximum(torque_nm, -torque_max_nm), torque_max_nm)
    saturated = thrust != thrust_n or np.any(torque != torque_nm)
    return thrust, torque, saturated


@njit(cache=True)
def rigid_body_rates(velocity, quaternion, omega, thrust_n, torque_nm, d_t_mps2, d_tau_nm,
                     mass_kg, inertia, gravity):
    """Right-hand side of (11).

    Parameters
    ----------
    inertia : ndarray, shape (3,)
        Diagonal of ``J`` (kg m^2).
    d_t_mps2 : ndarray, shape (3,)
        Translational disturbance as an acceleration (m/s^2).

    Returns
    -------
    position_dot (m/s), velocity_dot (m/s^2), quaternion_dot (1/s), omega_dot (rad/s^2)
    """
    r = rotation_matrix(quaternion)
    velocity_dot = -(thrust_n / mass_kg) * r[:, 2] + d_t_mps2
    velocity_dot[2] += gravity
    quaternion_dot = quat_kinematics_matrix(quaternion) @ omega
    j_omega = inertia * omega
    omega_dot = (-cross(omega, j_omega) + torque_nm + d_tau_nm) / inertia
    return velocity.copy(), velocity_dot, quaternion_dot, omega_dot
