"""The rigid body (11): conservation laws with zero inputs, closed forms, saturation."""

from __future__ import annotations

import numpy as np

from shipland.dynamics.helicopter import rigid_body_rates_into, saturate_actuators_into
from shipland.frames.quaternion import rotation_matrix

INERTIA = np.array([0.16, 0.3, 0.31])


def _rates(state, thrust, torque, d_t, d_tau, mass=7.4, g=9.81):
    out = np.empty(13)
    rigid_body_rates_into(state[3:6], state[6:10], state[10:13], thrust, torque, d_t, d_tau, mass,
                          INERTIA, g, out[0:3], out[3:6], out[6:10], out[10:13])
    return out


def _rk4(state, dt, n, **inputs):
    x = state.copy()
    for _ in range(n):
        k1 = _rates(x, **inputs)
        k2 = _rates(x + 0.5 * dt * k1, **inputs)
        k3 = _rates(x + 0.5 * dt * k2, **inputs)
        k4 = _rates(x + dt * k3, **inputs)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def _free_state():
    q = np.array([0.9, 0.1, -0.3, 0.2])
    return np.r_[[1.0, -2.0, -3.0], [0.5, 0.1, -0.2], q / np.linalg.norm(q), [2.0, -1.0, 3.0]]


def test_torque_free_body_conserves_momentum_and_energy():
    """No thrust, torque or disturbance: inertial angular momentum R J Omega and rotational
    energy 1/2 Omega^T J Omega are constant; the quaternion stays unit (Euler's equations)."""
    zero = np.zeros(3)
    x0 = _free_state()
    x1 = _rk4(x0, 1e-3, 3000, thrust=0.0, torque=zero, d_t=zero, d_tau=zero, g=0.0)

    def momentum(x):
        return rotation_matrix(x[6:10] / np.linalg.norm(x[6:10])) @ (INERTIA * x[10:13])

    def energy(x):
        return 0.5 * x[10:13] @ (INERTIA * x[10:13])

    np.testing.assert_allclose(momentum(x1), momentum(x0), rtol=1e-9)
    assert abs(energy(x1) - energy(x0)) < 1e-9 * energy(x0)
    assert abs(np.linalg.norm(x1[6:10]) - 1.0) < 1e-9
    # the motion is not trivial: the body really tumbled
    assert np.linalg.norm(x1[10:13] - x0[10:13]) > 0.5


def test_thrust_free_translation_is_ballistic():
    """T = 0: xi(t) = xi0 + V0 t + (g e3 + d_t) t^2 / 2 exactly (RK4 is exact on a quadratic)."""
    zero = np.zeros(3)
    d_t = np.array([0.1, -0.2, 0.3])
    x0 = _free_state()
    t = 2.0
    x1 = _rk4(x0, 1e-2, 200, thrust=0.0, torque=zero, d_t=d_t, d_tau=zero)
    expected = x0[0:3] + x0[3:6] * t + 0.5 * (np.array([0, 0, 9.81]) + d_t) * t * t
    np.testing.assert_allclose(x1[0:3], expected, atol=1e-10)


def test_hover_thrust_balances_gravity():
    x = _free_state()
    x[6:10] = [1, 0, 0, 0]
    x[10:13] = 0
    rates = _rates(x, thrust=7.4 * 9.81, torque=np.zeros(3), d_t=np.zeros(3), d_tau=np.zeros(3))
    np.testing.assert_allclose(rates[3:6], 0.0, atol=1e-14)


def test_saturation_limits_and_flag():
    out = np.empty(3)
    thrust, sat = saturate_actuators_into(90.0, np.array([1.0, -25.0, 3.0]), 85.0, 20.0, out)
    assert thrust == 85.0 and sat
    np.testing.assert_array_equal(out, [1.0, -20.0, 3.0])
    thrust, sat = saturate_actuators_into(-1.0, np.zeros(3), 85.0, 20.0, out)
    assert thrust == 0.0 and sat
    thrust, sat = saturate_actuators_into(70.0, np.array([1.0, 2.0, 3.0]), 85.0, 20.0, out)
    assert thrust == 70.0 and not sat
