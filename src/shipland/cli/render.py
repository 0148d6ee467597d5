"""``shipland render``: the camera's frame at one instant of a landing, with the detection drawn
on it; and the contact sheet that ``shipland run`` writes for a rendered camera."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from shipland.cli.common import add_run_options, overrides_from_args, subcommand

#: Colours (BGR) of the drawing: the detected outline, the true corners.
DETECTED_BGR = (40, 40, 230)
TRUE_BGR = (60, 200, 60)


@subcommand
def _register_render(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render", help="write the camera's frame at one instant, with the detection drawn",
        description="Simulate SCENARIO up to --time and write the frame the rendered camera "
                    "sees then (camera.rendered: sensor, lens, blur and noise), with the "
                    "detector's corners (red outline) and the true projection of the target "
                    "(green crosses). Needs the vision extra.")
    add_run_options(p)
    p.add_argument("--time", type=float, required=True, metavar="T",
                   help="landing-phase time of the frame (s)")
    p.add_argument("--out", type=Path, default=None, metavar="PNG",
                   help="image to write (default render-SCENARIO-T.png)")
    p.set_defaults(func=_cmd_render)


def _cmd_render(args: argparse.Namespace) -> int:
    from shipland.config import ConfigError, load_scenario
    from shipland.metadata import require
    from shipland.perception.perception import corner_error_px
    from shipland.sim.simulate import simulate

    cv2 = require("cv2", "vision", "shipland render")
    if not (math.isfinite(args.time) and args.time > 0.0):
        raise ConfigError(f"--time: must be a time after the landing phase began, > 0 s "
                          f"(got {args.time})")
    overrides = overrides_from_args(args)
    overrides["simulation.duration_s"] = args.time
    cfg = load_scenario(args.scenario, overrides)  # bad input is named before any work
    out = args.out or Path(f"render-{Path(args.scenario).stem}-{args.time:g}.png")
    if out.parent and not out.parent.exists():
        raise ConfigError(f"--out {out}: the folder {out.parent} does not exist")
    result = simulate(cfg, stop_at_contact=False)
    row = {name: values[-1] for name, values in result.signals.items()}
    image, detection, truth = frame_at(cfg, row)
    drawn = draw_detection(image, None if detection is None else detection.corners_px, truth)
    if not cv2.imwrite(str(out), drawn):
        raise ConfigError(f"--out {out}: could not write the image")
    found = ("no detection" if detection is None
             else f"detected ({detection.marker} marker), corner error "
                  f"{corner_error_px(detection.corners_px, truth):.3f} px")
    print(f"frame at tau = {float(row['time']):.3f} s: {found}")
    print(f"written to        {out}")
    return 0


def frame_at(cfg, row: dict) -> tuple[np.ndarray, object, np.ndarray]:
    """The rendered frame of the logged ``row`` (signals of one instant), the detection in it
    (or None) and the true pixel corners. The pixel noise comes from the run's seed."""
    from shipland.perception.detect import MarkerDetector
    from shipland.perception.perception import (
        board_from_config,
        camera_pose,
        sensor_from_config,
        vision_stream,
    )
    from shipland.perception.render import FrameRenderer, true_corners_px
    from shipland.ship.motion import deck_points_into, deck_rotation_into
    from shipland.sim.params import build_params

    params = build_params(cfg, cfg.simulation.t0_s)
    rc = cfg.camera.rendered
    sensor = sensor_from_config(cfg.camera, exposure_s=0.0)  # one instant: no motion to blur
    board = board_from_config(cfg)
    r_ship = np.empty((3, 3))
    roll, pitch, yaw = (float(v) for v in row["ship_euler"])
    deck_rotation_into(roll, pitch, yaw, r_ship)
    corners = np.empty((4, 3))
    deck_points_into(np.ascontiguousarray(row["ship_position"]), r_ship,
                     params.target.corners_ship_m, corners)
    r_ic, camera_pos = camera_pose(params.camera, row["position"], row["quaternion"])
    image = FrameRenderer(sensor, board).render(r_ic, camera_pos, corners,
                                                rng=vision_stream(cfg.simulation.seed))
    detection = MarkerDetector(sensor, board, edge_margin_px=rc.edge_margin_px).detect(image)
    return image, detection, true_corners_px(sensor, r_ic, camera_pos, corners)


def draw_detection(image: np.ndarray, detected_px: np.ndarray | None,
                   truth_px: np.ndarray | None) -> np.ndarray:
    """A colour copy of a grey frame with the detected outline and the true corners."""
    from shipland.perception.sensor import import_cv2

    cv2 = import_cv2()
    colour = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    if truth_px is not None:
        for x, y in truth_px:
            if np.isfinite(x) and np.isfinite(y):
                cv2.drawMarker(colour, (int(round(x)), int(round(y))), TRUE_BGR,
                               cv2.MARKER_CROSS, 12, 1)
    if detected_px is not None:
        cv2.polylines(colour, [np.round(detected_px).astype(np.int32).reshape(-1, 1, 2)], True,
                      DETECTED_BGR, 1, cv2.LINE_AA)
    return colour


def write_contact_sheet(frames: list, path: Path, columns: int = 4) -> Path:
    """Tile the frames a rendered run kept (``SimResult.frames``: time s, image, detected
    corners) at half size, with the detection drawn and the time written on each."""
    from shipland.perception.sensor import import_cv2

    cv2 = import_cv2()
    tiles = []
    for tau, image, corners in frames:
        tile = draw_detection(image, corners, None)
        cv2.putText(tile, f"{tau:5.2f} s" + ("" if corners is not None else "  no detection"),
                    (8, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 220, 255), 2, cv2.LINE_AA)
        tiles.append(cv2.resize(tile, (tile.shape[1] // 2, tile.shape[0] // 2),
                                interpolation=cv2.INTER_AREA))
    blank = np.zeros_like(tiles[0])
    while len(tiles) % columns:
        tiles.append(blank)
    rows = [np.hstack(tiles[i:i + columns]) for i in range(0, len(tiles), columns)]
    cv2.imwrite(str(path), np.vstack(rows))
    return path


def write_video(frames: list, path: Path, fps: float) -> Path:
    """An MP4 of a rendered run's frames (``SimResult.video_frames``) with the detections drawn,
    written by OpenCV's video writer at the camera's frame rate."""
    from shipland.perception.sensor import import_cv2

    cv2 = import_cv2()
    height, width = frames[0][1].shape
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), float(fps),
                             (width, height))
    if not writer.isOpened():
        raise OSError(f"{path}: OpenCV cannot write an MP4 video here")
    try:
        for tau, image, corners in frames:
            tile = draw_detection(image, corners, None)
            cv2.putText(tile, f"{tau:5.2f} s", (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                        (0, 220, 255), 1, cv2.LINE_AA)
            writer.write(tile)
    finally:
        writer.release()
    return path
