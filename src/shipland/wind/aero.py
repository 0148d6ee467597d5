"""Linear aerodynamics of the helicopter: the force and moment disturbances the air exerts.

For the air velocity ``w`` at the helicopter (inertial, m/s) and its velocity ``V``, the air
moves relative to the body at ``b = R^T (w - V)`` (body axes). The rotor and fuselage answer, to
first order about hover, with a force per unit mass

    f = diag(c_u, c_v, c_w) b           (m/s^2, body axes),   d_t = R f   (inertial)

where ``c_u = -X_u``, ``c_v = -Y_v`` are the translational (rotor H-force and fuselage) drag
derivatives and ``c_w = -Z_w`` the thrust change with the vertical inflow (a downdraft lowers the
rotor's angle of attack and its thrust). The defaults, ``c = [0.05, 0.15, 0.6]`` 1/s, are of the
order of the hover derivatives identified for small-scale helicopters (Mettler, Tischler and
Kanade's identification of a Yamaha R-50, 2002, gives X_u and Y_v of a few hundredths to a few
tenths and Z_w of about -0.6 1/s); they are not a particular helicopter's data.

The torque disturbance (N m, body axes) has three parts:

* the in-plane drag acts at the rotor hub, ``h`` above the centre of mass:
  ``r_hub x F = [h F_y, -h F_x, 0]`` with ``F = m f`` (a head wind blows the rotor back and
  pitches the nose up);
* the tail's weathercock moment turns the nose into a side wind: ``N = -k_N b_y``;
* the angular-rate gusts ``omega_g`` (body axes) act through the rotor's rate moment,
  ``diag(k_p, k_q, k_r) omega_g``. The rotor's damping of the body's own rates is not added:
  the rigid body (11) has none, and adding it would change the helicopter, not the air.

With ``model = "wind"`` these replace the sinusoids of Section V: ``d_t`` is then the true
disturbance of (11) (as an acceleration) and ``d_true`` (the lumped ``D`` the estimator aims at)
follows from it as before.
"""

from __future__ import annotations

import numpy as np

from shipland.jit import kernel


@kernel
def aero_disturbance_into(wind_mps: np.ndarray, rate_gust_radps: np.ndarray,
                          velocity_mps: np.ndarray, r_body: np.ndarray, mass_kg: float,
                          drag_per_mass_1ps: np.ndarray, hub_height_m: float,
                          yaw_stiffness_nm_per_mps: float, rate_moment_nm_per_radps: np.ndarray,
                          d_t: np.ndarray, d_tau: np.ndarray) -> None:
    """Force (as the acceleration ``d_t``, m/s^2, inertial) and torque ``d_tau`` (N m, body) of
    the air (module docstring).

    Parameters
    ----------
    wind_mps, rate_gust_radps : ndarray, shape (3,)
        Air velocity at the helicopter and the angular-rate gust, inertial axes.
    velocity_mps : ndarray, shape (3,)
        The helicopter's velocity, inertial.
    r_body : ndarray, shape (3, 3)
        Body to inertial rotation ``R``.
    """
    b0 = b1 = b2 = 0.0
    g0 = g1 = g2 = 0.0
    for i in range(3):
        rel = wind_mps[i] - velocity_mps[i]
        b0 += r_body[i, 0] * rel
        b1 += r_body[i, 1] * rel
        b2 += r_body[i, 2] * rel
        g0 += r_body[i, 0] * rate_gust_radps[i]
        g1 += r_body[i, 1] * rate_gust_radps[i]
        g2 += r_body[i, 2] * rate_gust_radps[i]
    f0 = drag_per_mass_1ps[0] * b0
    f1 = drag_per_mass_1ps[1] * b1
    f2 = drag_per_mass_1ps[2] * b2
    for i in range(3):
        d_t[i] = r_body[i, 0] * f0 + r_body[i, 1] * f1 + r_body[i, 2] * f2
    d_tau[0] = hub_height_m * mass_kg * f1 + rate_moment_nm_per_radps[0] * g0
    d_tau[1] = -hub_height_m * mass_kg * f0 + rate_moment_nm_per_radps[1] * g1
    d_tau[2] = -yaw_stiffness_nm_per_mps * b1 + rate_moment_nm_per_radps[2] * g2
