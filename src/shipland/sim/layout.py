"""The logged signals of the closed loop, declared once: name, size, unit and description.

The blocks of the loop (:mod:`shipland.sim.wiring`) write them: each logged output of a block is
a view into the logged row, the state fields logged as they are are copied in at each logged
evaluation, and a signal that no block of a diagram writes is logged with its default. The result
object (:class:`shipland.sim.result.SimResult`), ``timeseries.npz`` and the figures use the same
names and units. The state's layout is each diagram's own (its blocks' state slices, in order).
"""

from __future__ import annotations

from shipland.framework.fields import Field

SIGNAL_FIELDS: tuple[Field, ...] = (
    Field("time", 1, "s", "landing-phase time tau = t - t0"),
    Field("position", 3, "m", "helicopter position xi, inertial NED"),
    Field("velocity", 3, "m/s", "helicopter velocity V"),
    Field("quaternion", 4, "1", "true attitude Q"),
    Field("omega", 3, "rad/s", "angular velocity, body axes"),
    Field("ship_position", 3, "m", "deck centre (landing point)"),
    Field("ship_velocity", 3, "m/s", "deck-centre velocity V_t"),
    Field("ship_acceleration", 3, "m/s^2", "deck-centre acceleration"),
    Field("ship_euler", 3, "rad", "ship roll, pitch, yaw"),
    Field("feature", 3, "m", "true image features q (14)"),
    Field("feature_measured", 3, "m", "measured features q with noise"),
    Field("feature_error", 3, "m", "true feature error q - q_d"),
    Field("zeta1", 3, "m", "auxiliary state zeta1"),
    Field("zeta1_dot", 3, "m/s", "auxiliary rate zeta1_dot"),
    Field("zeta2", 3, "m", "auxiliary state zeta2"),
    Field("zeta2_dot", 3, "m/s", "auxiliary rate zeta2_dot (24)"),
    Field("delta1", 3, "m", "error variable delta1"),
    Field("d_hat", 3, "m/s^2", "estimate D_hat (29)"),
    Field("d_hat_raw", 3, "m/s^2", "unsaturated W_hat Phi"),
    Field("d_true", 3, "m/s^2", "true lumped uncertainty D = V_t_dot - d_t"),
    Field("v_a", 3, "m/s", "true relative velocity V_a = V - V_t"),
    Field("v_a_hat", 3, "m/s", "observer estimate of V_a (65)"),
    Field("u_nominal", 3, "m/s^2", "nominal input U (28)"),
    Field("u_applied", 3, "m/s^2", "input after the safety filter U_con (66)"),
    Field("thrust_demand", 1, "N", "commanded thrust m ||U_con|| (31)"),
    Field("thrust", 1, "N", "applied (saturated) thrust"),
    Field("torque_demand", 3, "N m", "commanded torque (52)"),
    Field("torque", 3, "N m", "applied (saturated) torque"),
    Field("quaternion_cmd", 4, "1", "commanded attitude Q_c (46)"),
    Field("quaternion_filtered", 4, "1", "command-filter output X1 (49)"),
    Field("quaternion_measured", 4, "1", "measured attitude with noise"),
    Field("omega_cmd", 3, "rad/s", "desired rate Omega_c (47)"),
    Field("d_tau_hat", 3, "N m", "adaptive torque bound (53)"),
    Field("d_t", 3, "m/s^2", "translational disturbance (as acceleration)"),
    Field("d_tau", 3, "N m", "torque disturbance"),
    Field("image_u", 4, "m", "virtual-plane u of the four target points"),
    Field("image_n", 4, "m", "virtual-plane n of the four target points"),
    Field("h", 1, "m^2", "barrier h of the worst point (61)"),
    Field("h_dot", 1, "m^2/s", "true h_dot = L V_a (63)"),
    Field("worst_point", 1, "1", "index of the worst point (Remark 5)"),
    Field("barrier_bound", 1, "m^2/s^2",
          "E of (66) (QP filter: of the row with the least margin), NaN when the filter is off"),
    Field("barrier_lhs", 1, "m^2/s^2", "L U_con of that row, NaN when the filter is off"),
    Field("qp_active", 1, "1",
          "1 when the safety filter changed U (the QP filter: also by its thrust/tilt rows)"),
    Field("saturated", 1, "1", "1 when an actuator limit clipped the command"),
    Field("gear_height", 1, "m", "landing gear above the deck plane, along the deck normal"),
    Field("min_depth", 1, "m", "smallest depth of the target points"),
    Field("frozen_rows", 1, "1", "rows of W_hat frozen by the literal rule of (30)"),
    Field("feature_control", 3, "m", "features the controller and observer use"),
    Field("q_d", 3, "m", "feature set-point q_d (its z moves in the gated descent)"),
    Field("command_limited", 1, "1", "1 when the thrust/tilt limit changed the command"),
    Field("barrier_relaxed", 1, "1",
          "1 when the thrust/tilt limit left a barrier row violated (the hard limits win)"),
    Field("barrier_slack", 1, "m/s^2",
          "slack of the QP filter's barrier rows (0 when they all hold, NaN on solver fallback)"),
    Field("wind_mps", 3, "m/s",
          "air velocity at the helicopter, inertial (disturbance.model = wind; else 0)"),
    Field("gust_mps", 3, "m/s", "its turbulent part: turbulence and discrete gusts"),
)


def _offsets(fields: tuple[Field, ...]) -> tuple[dict[str, slice], int]:
    out: dict[str, slice] = {}
    start = 0
    for f in fields:
        out[f.name] = slice(start, start + f.size)
        start += f.size
    return out, start


SIGNAL_SLICES, SIGNAL_SIZE = _offsets(SIGNAL_FIELDS)
SIGNAL_UNITS = {f.name: f.unit for f in SIGNAL_FIELDS}
SIGNAL_DESCRIPTIONS = {f.name: f.description for f in SIGNAL_FIELDS}
