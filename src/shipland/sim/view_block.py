"""The target-view block of a loop flown by a controller of one's own (evaluated in logged
evaluations only): the visibility constraint judged as for the built-in controllers, so that the
same metrics and goals apply (``h >= 0``: the target in view), and the true relative velocity.

=================  ==========================================================================
reads              ``image_u/n`` (the virtual plane) or ``cam_u/n`` (a body-fixed camera's
                   image), ``q_true`` (camera), ``velocity`` (the helicopter's state),
                   ``deck_motion`` (ship)
writes             ``h`` (1, m^2: (61) of the worst point of the true image, against
                   ``camera.fov_radius_m``, or the sides of a rectangular sensor), ``h_dot``
                   (1, m^2/s: ``L V_a`` (63) on the virtual plane; NaN for a body-fixed
                   camera), ``v_a`` (3, m/s: ``V - V_t``), ``worst_point`` (all logged)
keeps              nothing
=================  ==========================================================================
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.control.safety import barrier_gradient_into, barrier_value, worst_point
from shipland.framework.block import Block, Output, RunContext
from shipland.jit import inline_kernel
from shipland.vision.strapdown import worst_point_axis


class ViewParams(NamedTuple):
    focal_length_m: float
    fov_radius_m: float
    rectangle: bool
    half_widths_m: np.ndarray  # (2,)


class ViewWork(NamedTuple):
    h: np.ndarray
    h_dot: np.ndarray
    v_a: np.ndarray
    worst_point: np.ndarray
    row: np.ndarray  # (3,) scratch: L of (63)


def view_params(cfg, context: RunContext) -> ViewParams:
    cam = cfg.camera
    return ViewParams(cam.focal_length_m, cam.fov_radius_m,
                      cam.model == "strapdown" and cam.fov_shape == "rectangle",
                      np.asarray(cam.fov_half_widths_m, dtype=np.float64).copy())


def view_work(params: ViewParams, out) -> ViewWork:
    return ViewWork(out("h", 1), out("h_dot", 1), out("v_a", 3), out("worst_point", 1),
                    np.zeros(3))


@inline_kernel
def _relative_velocity(velocity, deck_motion, work) -> None:
    for i in range(3):
        work.v_a[i] = velocity[i] - deck_motion[3 + i]


@inline_kernel
def gimbal_view_output(image_u, image_n, q_true, velocity, deck_motion, params, work) -> None:
    """``h`` and ``h_dot = L V_a`` of the worst point of the virtual-plane image."""
    _relative_velocity(velocity, deck_motion, work)
    worst = worst_point(image_u, image_n)
    work.worst_point[0] = worst
    work.h[0] = barrier_value(image_u[worst], image_n[worst], params.fov_radius_m)
    barrier_gradient_into(image_u[worst], image_n[worst], q_true[2], params.focal_length_m,
                          work.row)
    work.h_dot[0] = (work.row[0] * work.v_a[0] + work.row[1] * work.v_a[1]
                     + work.row[2] * work.v_a[2])


@inline_kernel
def strapdown_view_output(cam_u, cam_n, velocity, deck_motion, params, work) -> None:
    """``h_c`` of the worst point of the body-fixed camera's image (circle or rectangle)."""
    _relative_velocity(velocity, deck_motion, work)
    if params.rectangle:
        ku = worst_point_axis(cam_u)
        kn = worst_point_axis(cam_n)
        hu = params.half_widths_m[0] ** 2 - cam_u[ku] ** 2
        hn = params.half_widths_m[1] ** 2 - cam_n[kn] ** 2
        work.worst_point[0] = ku if hu <= hn else kn
        work.h[0] = min(hu, hn)
    else:
        worst = worst_point(cam_u, cam_n)
        work.worst_point[0] = worst
        work.h[0] = barrier_value(cam_u[worst], cam_n[worst], params.fov_radius_m)
    work.h_dot[0] = np.nan


_OUTPUTS = (Output("h", 1, log="h"), Output("h_dot", 1, log="h_dot"),
            Output("v_a", 3, log="v_a"), Output("worst_point", 1, log="worst_point"))

VIEW_BLOCKS = {
    strapdown: Block(
        name="target_view", variant="body-fixed camera" if strapdown else "gimbal",
        summary="the target in view judged on the true image (61), (63)",
        make_params=view_params, make_work=view_work, outputs=_OUTPUTS,
        output=strapdown_view_output if strapdown else gimbal_view_output)
    for strapdown in (False, True)
}


def view_block(cfg) -> Block:
    return VIEW_BLOCKS[cfg.camera.model == "strapdown"]
