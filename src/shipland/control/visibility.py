"""Visibility safety filter (60)-(66): the command ``U_con`` closest to ``U`` that keeps the
target in the camera's field of view, for every camera and row set.

Rows ``F U <= E`` (m/s^2) come from the barrier of :mod:`shipland.control.safety` (virtual plane,
the gimbal camera of the paper) or of :mod:`shipland.vision.strapdown` (real image of a
body-fixed camera, circular or rectangular sensor), built on the image points the camera
delivered (``seen_u/n``), and go to the QP with soft rows of :mod:`shipland.numerics.slack_qp`:

- ``safety.rows = "worst_point"``: the worst point's row (Remark 5; two rows, one per side, for
  a rectangular sensor), the QP (66) without slack (one row is a projection in closed form);
- ``safety.rows = "every_point"``: a row per point (two per point for a rectangular sensor) and,
  with ``limits.limit_command``, the polyhedral thrust and tilt rows of
  :mod:`shipland.control.limits` as hard rows, with a penalised slack per row (or one shared);
- ``safety.rows = "commanded_attitude"`` (body-fixed camera): in the same QP, a row per point
  (per side of a rectangular sensor) on the image the camera will see at the commanded attitude
  ``R_c(U)`` of (46), linearised at ``U`` (:func:`commanded_attitude_rows`,
  :mod:`shipland.vision.strapdown` (C1)-(C3)) instead of the rows that take the attitude as
  given.

The functions take the filter's parameters (:class:`VisibilityParams`), the signals it reads
(``inp``: :class:`GimbalViewInputs` or :class:`StrapdownViewInputs`) and its work record
(``work``, :class:`VisibilityWork`): ``U_con`` goes to ``work.u_applied``. The true barrier
``h`` and ``h_dot`` (from the true image and velocity) are returned for the log beside the
filter's own row. The block that calls them is :mod:`shipland.control.visibility_block`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.control.limits import limit_thrust_tilt_into
from shipland.control.safety import (
    barrier_bound,
    barrier_gradient_into,
    barrier_gradient_rate_into,
    barrier_value,
    worst_point,
)
from shipland.frames.quaternion import dot3
from shipland.jit import inline_kernel, inner_kernel, kernel
from shipland.numerics.arrays import put
from shipland.numerics.qp import QPWork
from shipland.numerics.slack_qp import (
    SlackWork,
    in_ball,
    make_soft_qp_work,
    project_onto_rows_into,
    row_margin,
    rows_hold,
    solve_soft_qp_into,
)
from shipland.vision.strapdown import (
    BarrierGains,
    CameraMount,
    angular_acceleration_estimate_into,
    camera_point_from_ray_into,
    commanded_view_rows_into,
    fov_circle_constraint_into,
    fov_rectangle_constraint_into,
    line_of_sight_into,
    worst_point_axis,
)

MAX_SOFT_ROWS = 8  # four points, two rows each for a rectangular sensor
MAX_LIMIT_ROWS = 64 * (1 + 8)  # the schema's largest polyhedron


def filter_work(n_soft_max: int = MAX_SOFT_ROWS, m_hard_max: int = MAX_LIMIT_ROWS) -> QPWork:
    """The QP work of the filter for up to ``n_soft_max`` soft and ``m_hard_max`` hard rows
    (:func:`shipland.numerics.slack_qp.make_soft_qp_work`)."""
    return make_soft_qp_work(n_soft_max, m_hard_max)


class VisibilityParams(NamedTuple):
    """The filter's parameters: ``controller.safety``, ``controller.limits`` and what it needs
    of the camera, the helicopter and the attitude command."""

    enabled: bool  # controller.safety.enabled
    gains: BarrierGains  # k1, k2 (1/s)
    margin_m: float  # tightening of the image bound (m on the image plane)
    every_point: bool  # safety.rows "every_point" or "commanded_attitude": the QP, a row per point
    commanded_attitude: bool  # safety.rows == "commanded_attitude": rows at R_c(U)
    angle_margin_rad: float
    preview_s: float
    slack_weight: float
    per_row_slack: bool
    nominal_length: bool  # commanded_attitude: U_con at the length closest to U
    strapdown: bool  # camera.model == "strapdown"
    mount: CameraMount  # R_bc, r_c (m), focal length (m)
    fov_radius_m: float
    fov_rectangle: bool
    fov_half_widths_m: np.ndarray  # (2,)
    sampled: bool  # the filter works on the camera's last frame
    limit_command: bool  # controller.limits.limit_command
    max_tilt_tan: float  # tan(controller.limits.max_tilt_deg)
    limit_rows: np.ndarray  # (K, 3) polyhedral thrust and tilt rows, K = 0 without the QP
    limit_bounds: np.ndarray  # (K,) m/s^2
    limit_ball: np.ndarray  # (4,) a ball inside those rows (control.limits.inner_ball)
    thrust_max_n: float
    mass_kg: float
    gravity_mps2: float
    inertia_kgm2: np.ndarray  # (3,) diagonal of J
    align_yaw: bool  # the attitude command turns a rectangular sensor along the target
    yaw_align_depths_m: np.ndarray  # (2,)
    stop_when_target_lost: bool  # camera.stop_when_target_lost: h < 0 ends the run


class GimbalViewInputs(NamedTuple):
    """What the filter of the gimbal camera reads (m, m/s, m/s^2)."""

    u_nominal: np.ndarray  # (3,) U of (28)
    q_ctrl: np.ndarray  # (3,) the features the controller uses (q_z: the depth)
    q_true: np.ndarray  # (3,) the true features (the logged h_dot's depth)
    image_u: np.ndarray  # (4,) the true virtual-plane image
    image_n: np.ndarray
    seen_u: np.ndarray  # (4,) the image points the camera delivered
    seen_n: np.ndarray
    v_a_hat: np.ndarray  # (3,) V_a_hat of (65)
    d_hat: np.ndarray  # (3,) D_hat of (29)


class StrapdownViewInputs(NamedTuple):
    """What the filter of the body-fixed camera reads: as :class:`GimbalViewInputs`, with the
    real image (true and delivered), the camera points, ``R(Q)`` and ``R(Q measured)`` and the
    derotated image (the target's yaw)."""

    u_nominal: np.ndarray
    q_ctrl: np.ndarray
    q_true: np.ndarray
    seen_u: np.ndarray
    seen_n: np.ndarray
    v_a_hat: np.ndarray
    d_hat: np.ndarray
    cam_u: np.ndarray  # (4,) the true real image
    cam_n: np.ndarray
    cam_points: np.ndarray  # (4, 3) the target points in camera axes
    r_true: np.ndarray  # (3, 3) R(Q)
    r_meas: np.ndarray  # (3, 3) R(Q measured)
    virt_u: np.ndarray  # (4,) the delivered points derotated onto the virtual plane
    virt_n: np.ndarray


class VisibilityWork(NamedTuple):
    """The filter's outputs (``u_applied`` and the logged scalars), its held torque (the
    applied torque of the last step: the body-fixed filter's model of ``Omega_dot``) and its
    work arrays."""

    u_applied: np.ndarray  # (3,) U_con (m/s^2)
    v_a: np.ndarray  # (3,) the true V_a (m/s), logged
    h: np.ndarray  # (1,) barrier of the worst point (m^2)
    h_dot: np.ndarray  # (1,)
    worst_point: np.ndarray  # (1,)
    barrier_bound: np.ndarray  # (1,)
    barrier_lhs: np.ndarray  # (1,)
    qp_active: np.ndarray  # (1,)
    command_limited: np.ndarray  # (1,)
    barrier_relaxed: np.ndarray  # (1,)
    barrier_slack: np.ndarray  # (1,)
    target_yaw: np.ndarray  # (1,) yaw of the target's edges (rad; attitude.yaw_command)
    torque_held: np.ndarray  # (3,) applied torque of the previous step (N m)
    l_row: np.ndarray  # (3,) the worst point's row
    l_dot_row: np.ndarray  # (3,)
    p_c: np.ndarray  # (3,) worst point in camera axes as the filter reconstructs it
    omega_dot_hat: np.ndarray  # (3,) model-based angular acceleration
    f_rows: np.ndarray  # (2, 3) rows of the worst point (two for a rectangular sensor)
    bounds: np.ndarray  # (2,)
    soft_rows: np.ndarray  # (8, 3) barrier rows of the QP filter, one or two per point
    soft_bounds: np.ndarray  # (8,)
    qp: QPWork  # work arrays of the QP
    slack_work: SlackWork  # and of its phase with a slack per row
    slacks: np.ndarray  # (8,) slack of each barrier row (m/s^2)
    line_of_sight: np.ndarray  # (3,) a target point from the centre of mass (m, inertial)


class WorstPointWork(NamedTuple):
    """The work record of the filter on the worst point's row (no QP with a row per point):
    the fields of :class:`VisibilityWork` it uses, and no more (every field of a record the loop
    passes is work for the compiler, about 1 s of a fresh machine's first run for the QP's)."""

    u_applied: np.ndarray
    v_a: np.ndarray
    h: np.ndarray
    h_dot: np.ndarray
    worst_point: np.ndarray
    barrier_bound: np.ndarray
    barrier_lhs: np.ndarray
    qp_active: np.ndarray
    command_limited: np.ndarray
    barrier_relaxed: np.ndarray
    barrier_slack: np.ndarray
    target_yaw: np.ndarray
    torque_held: np.ndarray
    l_row: np.ndarray
    l_dot_row: np.ndarray
    p_c: np.ndarray
    omega_dot_hat: np.ndarray
    f_rows: np.ndarray
    bounds: np.ndarray
    qp: QPWork  # phase 1's work, for a rectangular sensor's two rows


@inline_kernel
def rows_violated(params, work, bound) -> bool:
    """Whether the (limited) ``U_con`` violates a barrier row of the filter, relative to the
    row's scale (checked after every solve)."""
    if params.strapdown and params.fov_rectangle:
        for row in range(2):
            scale = 1e-9 * (abs(work.bounds[row]) + 1e-300)
            if dot3(work.f_rows[row], work.u_applied) > work.bounds[row] + scale:
                return True
        return False
    return dot3(work.l_row, work.u_applied) > bound + 1e-9 * (abs(bound) + 1e-300)


@inline_kernel
def _one_row_filter(inp, work, worst, h, h_true_dot, bound):
    """``U_con`` under the worst point's row ``work.l_row U <= bound``
    (:func:`~shipland.numerics.slack_qp.project_onto_rows_into`) and what the filters return:
    worst point, ``h``, ``h_dot``, ``E``, ``L U_con``, whether the row is active, whether the
    barrier had to be relaxed."""
    put(work.f_rows[0], 0, work.l_row)
    work.bounds[0] = bound
    active, solved = project_onto_rows_into(inp.u_nominal, work.f_rows, work.bounds, 1, work.qp,
                                            work.u_applied)
    return worst, h, h_true_dot, bound, dot3(work.l_row, work.u_applied), active, not solved


@inline_kernel
def gimbal_filter(params, inp, work):
    """Visibility filter (60)-(66) of the virtual-plane (gimbal) camera, worst point only.

    Returns the worst point, ``h`` (against ``iota``), the true ``h_dot = L V_a``, ``E``,
    ``L U_con``, whether the row is active and whether the barrier had to be relaxed;
    ``work.u_applied`` gets ``U_con``.
    """
    lam = params.mount.focal_length_m
    worst = worst_point(inp.image_u, inp.image_n)
    u_w = inp.image_u[worst]
    n_w = inp.image_n[worst]
    depth = inp.q_ctrl[2]
    h = barrier_value(u_w, n_w, params.fov_radius_m)
    barrier_gradient_into(u_w, n_w, inp.q_true[2], lam, work.l_dot_row)
    h_true_dot = dot3(work.l_dot_row, work.v_a)  # logged: true depth and velocity (63)
    if params.sampled:  # the filter works on the camera's last frame
        seen = worst_point(inp.seen_u, inp.seen_n)
        u_w = inp.seen_u[seen]
        n_w = inp.seen_n[seen]
    barrier_gradient_into(u_w, n_w, depth, lam, work.l_row)
    if not params.enabled:
        put(work.u_applied, 0, inp.u_nominal)
        return worst, h, h_true_dot, np.nan, np.nan, False, False
    if params.every_point:  # the QP filter (qp_filter) writes U_con and its row after this
        return worst, h, h_true_dot, np.nan, np.nan, False, False
    h_filter = barrier_value(u_w, n_w, params.fov_radius_m - params.margin_m)
    barrier_gradient_rate_into(u_w, n_w, depth, inp.v_a_hat, lam, work.l_dot_row)
    bound = barrier_bound(h_filter, work.l_row, work.l_dot_row, inp.v_a_hat, inp.d_hat,
                          params.gravity_mps2, params.gains)
    return _one_row_filter(inp, work, worst, h, h_true_dot, bound)


@inner_kernel
def strapdown_filter(params, inp, work, omega, d_tau_hat):
    """Visibility filter of the body-fixed camera on its real image (Remark 6):
    ``h_c = iota^2 - c_u^2 - c_n^2`` of the worst point (or the two sides of a rectangular
    sensor), rows from :mod:`shipland.vision.strapdown` with ``R`` measured, the worst point's
    depth from the ray meeting the deck plane at ``q_z``, ``Omega`` from the gyro and
    ``Omega_dot`` from the model with the previous step's torque (``work.torque_held``).
    Returns as :func:`gimbal_filter` (``h_dot`` from the true image motion)."""
    mount, gains, gravity = params.mount, params.gains, params.gravity_mps2
    if params.fov_rectangle:
        ku = worst_point_axis(inp.cam_u)
        kn = worst_point_axis(inp.cam_n)
        a, b = params.fov_half_widths_m[0], params.fov_half_widths_m[1]
        hu = a * a - inp.cam_u[ku] ** 2
        hn = b * b - inp.cam_n[kn] ** 2
        worst = ku if hu <= hn else kn
        h = min(hu, hn)
    else:
        worst = worst_point(inp.cam_u, inp.cam_n)
        h = barrier_value(inp.cam_u[worst], inp.cam_n[worst], params.fov_radius_m)
    # true h_dot (logging) from the true camera point and velocity
    angular_acceleration_estimate_into(omega, work.torque_held, d_tau_hat, params.inertia_kgm2,
                                       work.omega_dot_hat)
    if params.fov_rectangle:
        axis = 0 if worst == ku and hu <= hn else 1
        _, _, h_true_dot = fov_rectangle_constraint_into(
            inp.cam_points[worst], inp.r_true, mount, omega, work.omega_dot_hat, work.v_a,
            inp.d_hat, gravity, axis, params.fov_half_widths_m[axis], gains, work.l_row)
    else:
        _, _, h_true_dot = fov_circle_constraint_into(
            inp.cam_points[worst], inp.r_true, mount, omega, work.omega_dot_hat, work.v_a,
            inp.d_hat, gravity, params.fov_radius_m, gains, work.l_row)
    if not params.enabled:
        put(work.u_applied, 0, inp.u_nominal)
        return worst, h, h_true_dot, np.nan, np.nan, False, False
    if params.every_point:  # the QP filter (qp_filter) writes U_con and its row after this
        return worst, h, h_true_dot, np.nan, np.nan, False, False
    seen = worst
    if params.sampled:  # the filter works on the camera's last frame
        if params.fov_rectangle:
            ku = worst_point_axis(inp.seen_u)
            kn = worst_point_axis(inp.seen_n)
        else:
            seen = worst_point(inp.seen_u, inp.seen_n)
    if params.fov_rectangle:
        for row, (k, axis) in enumerate(((ku, 0), (kn, 1))):
            camera_point_from_ray_into(inp.seen_u[k], inp.seen_n[k], inp.q_ctrl[2], inp.r_meas,
                                       mount, work.p_c)
            bound, _, _ = fov_rectangle_constraint_into(
                work.p_c, inp.r_meas, mount, omega, work.omega_dot_hat, inp.v_a_hat, inp.d_hat,
                gravity, axis, params.fov_half_widths_m[axis] - params.margin_m, gains,
                work.l_row)
            put(work.f_rows[row], 0, work.l_row)
            work.bounds[row] = bound
        active, solved = project_onto_rows_into(inp.u_nominal, work.f_rows, work.bounds, 2,
                                                work.qp, work.u_applied)
        row = 0 if (row_margin(work.f_rows[0], work.bounds[0], work.u_applied)
                    <= row_margin(work.f_rows[1], work.bounds[1], work.u_applied)) else 1  # log
        # the row with the least margin
        return (worst, h, h_true_dot, work.bounds[row], dot3(work.f_rows[row], work.u_applied),
                active, not solved)
    camera_point_from_ray_into(inp.seen_u[seen], inp.seen_n[seen], inp.q_ctrl[2], inp.r_meas,
                               mount, work.p_c)
    bound, _, _ = fov_circle_constraint_into(
        work.p_c, inp.r_meas, mount, omega, work.omega_dot_hat, inp.v_a_hat, inp.d_hat, gravity,
        params.fov_radius_m - params.margin_m, gains, work.l_row)
    return _one_row_filter(inp, work, worst, h, h_true_dot, bound)


@inner_kernel
def gimbal_soft_rows(params, inp, work) -> int:
    """Barrier rows ``F_i U <= E_i`` of every point for the QP filter of the gimbal camera
    (``work.soft_rows``, ``work.soft_bounds``): (62)-(66) per point. Returns the number of
    rows."""
    iota = params.fov_radius_m - params.margin_m
    depth = inp.q_ctrl[2]
    lam = params.mount.focal_length_m
    count = 0
    for k in range(4):
        u_k, n_k = inp.seen_u[k], inp.seen_n[k]
        barrier_gradient_into(u_k, n_k, depth, lam, work.l_row)
        barrier_gradient_rate_into(u_k, n_k, depth, inp.v_a_hat, lam, work.l_dot_row)
        bound = barrier_bound(barrier_value(u_k, n_k, iota), work.l_row, work.l_dot_row,
                              inp.v_a_hat, inp.d_hat, params.gravity_mps2, params.gains)
        put(work.soft_rows[count], 0, work.l_row)
        work.soft_bounds[count] = bound
        count += 1
    return count


@inner_kernel
def strapdown_soft_rows(params, inp, work, omega) -> int:
    """Barrier rows ``F_i U <= E_i`` of every point for the QP filter of the body-fixed camera
    (``work.soft_rows``, ``work.soft_bounds``): the real-image rows of
    :mod:`shipland.vision.strapdown` per point (and per side of a rectangular sensor), or the
    rows at the commanded attitude (:func:`commanded_attitude_rows`). Uses the angular
    acceleration the worst point's filter left in ``work``. Returns the number of rows."""
    if params.commanded_attitude:
        return commanded_attitude_rows(params, inp, work)
    mount, gains, gravity = params.mount, params.gains, params.gravity_mps2
    iota = params.fov_radius_m - params.margin_m
    depth = inp.q_ctrl[2]
    count = 0
    for k in range(4):
        camera_point_from_ray_into(inp.seen_u[k], inp.seen_n[k], depth, inp.r_meas, mount,
                                   work.p_c)
        if params.fov_rectangle:
            for axis in range(2):
                bound, _, _ = fov_rectangle_constraint_into(
                    work.p_c, inp.r_meas, mount, omega, work.omega_dot_hat, inp.v_a_hat,
                    inp.d_hat, gravity, axis, params.fov_half_widths_m[axis] - params.margin_m,
                    gains, work.l_row)
                put(work.soft_rows[count], 0, work.l_row)
                work.soft_bounds[count] = bound
                count += 1
            continue
        bound, _, _ = fov_circle_constraint_into(
            work.p_c, inp.r_meas, mount, omega, work.omega_dot_hat, inp.v_a_hat, inp.d_hat,
            gravity, iota, gains, work.l_row)
        put(work.soft_rows[count], 0, work.l_row)
        work.soft_bounds[count] = bound
        count += 1
    return count


@inner_kernel
def commanded_attitude_rows(params, inp, work) -> int:
    """Rows ``F_i U <= E_i`` (unit ``F_i``, m/s^2) of every point on the image at the
    commanded attitude ``R_c(U)`` of (46) (``safety.rows = "commanded_attitude"``,
    (C1)-(C3) of :mod:`shipland.vision.strapdown`), linearised at the nominal ``U``, into
    ``work.soft_rows``, ``work.soft_bounds``. Each point's line of sight ``p = R (R_bc p_c +
    r_c)`` comes from its ray in the camera's last frame meeting the deck plane at ``q_z`` (as
    the other strapdown rows), carried ``preview_s`` ahead at ``V_a_hat`` (``p_dot = -V_a``).
    Returns the number of rows (4, or 8 for a rectangular sensor)."""
    mount = params.mount
    lam = mount.focal_length_m
    if params.fov_rectangle:
        half_u = np.arctan(params.fov_half_widths_m[0] / lam) - params.angle_margin_rad
        half_n = np.arctan(params.fov_half_widths_m[1] / lam) - params.angle_margin_rad
    else:
        half_u = np.arctan(params.fov_radius_m / lam) - params.angle_margin_rad
        half_n = half_u
    los = work.line_of_sight
    yaw = work.target_yaw[0] if params.align_yaw else 0.0  # the yaw the command will have
    count = 0
    for k in range(4):
        camera_point_from_ray_into(inp.seen_u[k], inp.seen_n[k], inp.q_ctrl[2], inp.r_meas,
                                   mount, work.p_c)
        line_of_sight_into(work.p_c, inp.r_meas, mount, params.preview_s, inp.v_a_hat, los)
        count += commanded_view_rows_into(los, inp.u_nominal, mount, params.fov_rectangle, half_u,
                                          half_n, yaw, work.soft_rows, work.soft_bounds, count)
    return count


@inline_kernel
def _limit_rows_at_nominal(u, rows, bounds, n, scale) -> tuple[bool, bool, bool]:
    """The hard rows at the nominal command, in one pass: ``(holds, limited, sound)`` with
    ``holds`` whether ``rows[i] u <= bounds[i]`` for all ``i < n`` (the test of phase 1), and,
    when it does, ``limited`` whether a margin ``bounds[i] - rows[i] u`` is ``<= scale`` and
    ``sound`` whether every margin is ``>= -scale`` (the check after the solve, with
    ``U_con = u``); each value is computed by the same operations as there."""
    limited = False
    sound = True
    for i in range(n):
        lhs = rows[i, 0] * u[0] + rows[i, 1] * u[1] + rows[i, 2] * u[2]
        if not lhs <= bounds[i]:
            return False, False, False
        margin = bounds[i] - lhs
        sound = sound and margin >= -scale
        limited = limited or margin <= scale
    return True, limited, sound


@inline_kernel
def _report(params, inp, work, n_soft, sound, limited, slack):
    """End of :func:`qp_filter`: the barrier row with the least margin at ``U_con``, the soft
    rows checked within their slacks, the fall-back to the exact limits when the answer does not
    check out, and whether ``U_con`` differs from ``U``."""
    scale = 1e-9 * (1.0 + np.sqrt(dot3(work.u_applied, work.u_applied)))
    best = 0
    best_margin = np.inf
    for i in range(n_soft):
        margin = row_margin(work.soft_rows[i], work.soft_bounds[i], work.u_applied)
        sound = sound and margin >= -(work.slacks[i] + scale)  # within its slack
        if margin < best_margin:
            best_margin = margin
            best = i
    relaxed = slack > 0.0
    if not sound:
        put(work.u_applied, 0, inp.u_nominal)
        limited = params.limit_command and limit_thrust_tilt_into(
            work.u_applied, params.thrust_max_n / params.mass_kg, params.max_tilt_tan)
        relaxed = True
        slack = np.nan
    elif params.nominal_length and params.commanded_attitude:
        nominal_length_into(inp.u_nominal, work.u_applied)
    acted = False
    for i in range(3):
        acted = acted or work.u_applied[i] != inp.u_nominal[i]
    return (work.soft_bounds[best], dot3(work.soft_rows[best], work.u_applied), acted, limited,
            relaxed, slack)


@kernel
def nominal_length_into(u_nominal: np.ndarray, u: np.ndarray) -> None:
    """``U_con`` (``u``, m/s^2, in place) at the length along its direction closest to ``U``:
    ``k U_con`` with ``k = U . U_con / ||U_con||^2`` at most 1 (``safety.nominal_length``);
    nothing where ``U_con = U``, and nothing where ``k <= 0`` (``U_con`` turned by 90 deg or
    more from ``U``, where the closest length would pass on no thrust at all).

    The barriers at the commanded attitude (C1)-(C3) of :mod:`shipland.vision.strapdown` depend
    on the direction of ``U`` only (the attitude (46) is that of the thrust axis), so every
    ``k U_con`` with ``k > 0`` sees the same image, and the tilt limit holds for all of them;
    ``k <= 1`` keeps the thrust limit. The rows, linearised at ``U``, are normal to ``U``
    (``grad h . U = 0``), so the QP turns ``U`` by moving it across: ``||U_con||^2 = ||U||^2 +
    ||U_con - U||^2``. Turned by the angle ``phi``, that is ``1 / cos(phi)`` times the thrust
    of ``U`` where ``cos(phi)`` is the length closest to it: the filter would climb (or brake a
    descent) whenever it turns the command, the more the more it turns (at the deck, a turn of
    27 deg took U_z from 8.8 to 10.7 m/s^2 and lifted the gear off the deck).

    Parameters
    ----------
    u_nominal : ndarray, shape (3,)
        The nominal ``U`` (28) (m/s^2, inertial).
    u : ndarray, shape (3,)
        The filter's ``U_con`` (m/s^2), scaled in place.
    """
    same = True
    for i in range(3):
        same = same and u[i] == u_nominal[i]
    if same:
        return
    uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2]
    if not uu > 0.0:
        return
    k = (u_nominal[0] * u[0] + u_nominal[1] * u[1] + u_nominal[2] * u[2]) / uu
    if not k > 0.0:  # turned by 90 deg or more: the closest length would be no thrust at all
        return
    k = min(k, 1.0)
    for i in range(3):
        u[i] *= k


@inline_kernel
def qp_filter(params, inp, work, n_soft):
    """QP filter (``safety.rows = "every_point"`` or ``"commanded_attitude"``): ``U_con``
    closest to ``U`` under the ``n_soft`` barrier rows in ``work.soft_rows`` and, with
    ``limits.limit_command``, the polyhedral thrust and tilt rows (hard), solved with a slack per
    row (or one shared slack) by :func:`~shipland.numerics.slack_qp.solve_soft_qp_into`. When
    the rows cannot all hold, the barrier rows are relaxed by penalised slacks; when the solver
    fails (or its answer does not check out), the hard limits are applied to ``U`` alone. Both
    are reported as a relaxed barrier; the logged slack is the largest one.

    When ``U`` already satisfies every row (most calls), the solver's short cut (``U`` bitwise,
    no QP) is taken here directly, with the same results: the hard rows are not read at all when
    ``U`` is inside ``limit_ball`` (:func:`~shipland.control.limits.inner_ball`: every hard
    margin then exceeds the tolerance of the check), otherwise once for the test and the check
    of the answer.

    Returns ``E`` and ``F U_con`` of the row with the least margin, whether the filter acted,
    whether a hard row is active, whether the barrier was relaxed, and the slack (m/s^2).
    """
    u = inp.u_nominal
    if rows_hold(work.soft_rows, work.soft_bounds, n_soft, u):
        if in_ball(u, params.limit_ball):  # every hard margin exceeds the tolerance
            holds, limited, sound = True, False, True
        else:
            scale = 1e-9 * (1.0 + np.sqrt(dot3(u, u)))
            holds, limited, sound = _limit_rows_at_nominal(u, params.limit_rows,
                                                           params.limit_bounds,
                                                           params.limit_rows.shape[0], scale)
        if holds:  # the solver's short cut: U_con = U, no slack
            put(work.u_applied, 0, u)
            for i in range(n_soft):
                work.slacks[i] = 0.0
            return _report(params, inp, work, n_soft, sound, limited, 0.0)
    sound, limited, slack = solve_soft_qp_into(
        u, work.soft_rows, work.soft_bounds, n_soft, params.limit_rows, params.limit_bounds,
        params.limit_ball, params.per_row_slack, params.slack_weight, work.qp, work.slack_work,
        work.u_applied, work.slacks)
    return _report(params, inp, work, n_soft, sound, limited, slack)
