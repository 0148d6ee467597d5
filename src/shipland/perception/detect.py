"""Marker detection in rendered (or real) frames: the target corners in pixels, gated.

:class:`MarkerDetector` finds the big and the nested marker of a
:class:`~shipland.perception.render.MarkerBoard` with OpenCV's ArUco detector (AprilTag 36h11
dictionary), refines their outer corners, and returns the four target corners in the target's
order (``(+h, +h), (-h, +h), (-h, -h), (+h, -h)`` in deck axes, see
:data:`shipland.perception.render.TARGET_FROM_ARUCO`), or ``None``.

Corners
-------
OpenCV's ``CORNER_REFINE_SUBPIX`` (:func:`cv2.cornerSubPix`) puts the outer corner of a blurred
black square a few tenths of a pixel *inside* it (the blur rounds the corner). The corners are
therefore refined again from the four edges: along each side, away from the corners, the edge is
found on profiles across it (where the grey level crosses half-way between the black border and
the white quiet zone, which a symmetric blur leaves in place), a line is fitted to each side
(in undistorted coordinates when the lens distorts, where edges are straight) and the corners are
the intersections of consecutive lines. Markers too small for profiles (module under 1.2 px) keep
OpenCV's corners.

Gates (a frame fails rather than gives wrong corners)
-----------------------------------------------------
* a marker whose side is under ``min_side_px`` (the nested one: ``min_nested_side_px``, as its
  errors are magnified on the target's corners);
* a marker with a corner within ``edge_margin_px`` of the image border, or of the rim of the
  sensor's image circle (its edge may be cut);
* edges that do not fit lines (occlusion): RMS residual over ``max_edge_rms_px``, or the refined
  corners away from OpenCV's by more than a tenth of the side;
* blurred edges: a side whose median edge width exceeds ``max_edge_width_modules`` cells;
* an id found twice;
* a jump of the target corners from ``previous`` of more than ``max(max_jump_px,
  max_jump_fraction * side)``.
The big marker is preferred; the nested one is used when the big one fails, and its corners are
mapped to the big marker's by the homography of the deck plane it gives (the layout is known),
so that ``Detection.corners_px`` always holds the target's four corners (possibly outside the
image).

Nested markers and OpenCV
-------------------------
OpenCV 5.1 (and the 4.x releases with its candidate tree) drops a marker candidate that contains
an identified marker, so with both markers in view it returns only the nested one. The detector
then masks the nested marker with the white of the big marker's central cells (where it sits,
:class:`MarkerBoard`) and runs once more on the region where the big marker must be. Where the
parameters offer ``detectNestedMarkers`` it is switched on instead.

Speed
-----
With ``previous`` (the last detection), the search is confined to a region of interest around
its target corners, at half resolution when the marker is large (``half_res_side_px``) and at
double resolution when it is small (``upsample_side_px``: a 0.2 m marker seen by the default
sensor is then tracked out to 6 m, 15 px, against 4.8 m without; found from nothing, it needs
16 px, 5.7 m); the corners are always refined on the full-resolution image. A region that finds
nothing falls back to the whole frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shipland.perception.render import DICTIONARY, TARGET_FROM_ARUCO, MarkerBoard
from shipland.perception.sensor import SensorModel, import_cv2
from shipland.vision.camera import DETECTOR_MIN_SIDE_PX

#: White level estimate used to mask the nested marker: a high quantile of its surroundings.
_MASK_QUANTILE = 0.9
#: Smallest module (cell) size (px) whose edges are refined; smaller markers keep OpenCV's corners.
_MIN_MODULE_PX = 1.2
#: Edge profiles reach this many modules either side of the edge (1 px at least, 6 px at
#: most): the black border is one module wide.
_REACH_MODULES = 0.8
_MAX_REACH_PX = 6.0
#: The edge-width gate never goes under this (px): a sharp edge is about a pixel wide.
_MIN_BLUR_GATE_PX = 1.5
#: Profiles per side at most (more average the noise down but cost time).
_MAX_STATIONS = 40
#: Next and previous corner of each corner (cheaper than np.roll on four rows).
_NEXT = np.array([1, 2, 3, 0])
_PREV = np.array([3, 0, 1, 2])


@dataclass(frozen=True, eq=False)
class Detection:
    """One accepted marker detection.

    Attributes
    ----------
    corners_px : ndarray, shape (4, 2)
        The target's four corners (the big marker's outer corners), target order, distorted
        pixels; from the nested marker they are mapped through the deck plane and may lie outside
        the image.
    marker : str
        ``"big"`` or ``"nested"``: which marker was measured.
    marker_id : int
    marker_corners_px : ndarray, shape (4, 2)
        The measured corners of that marker, target order (px).
    marker_half_side_m : float
        Half side of that marker (m): with ``marker_corners_px`` it forms features directly.
    side_px : float
        Mean side of that marker in the image (px).
    """

    corners_px: np.ndarray
    marker: str
    marker_id: int
    marker_corners_px: np.ndarray
    marker_half_side_m: float
    side_px: float


def _side_px(corners: np.ndarray) -> float:
    """Mean side length (px) of a quadrilateral (4, 2)."""
    return float(np.mean(np.linalg.norm(corners - corners[_NEXT], axis=1)))


def _within(corners: np.ndarray, size: tuple[int, int], margin: float) -> bool:
    """All corners at least ``margin`` px inside the image (pixel-centre coordinates)."""
    w, h = size
    return bool(np.all(np.isfinite(corners))
                and corners[:, 0].min() >= margin and corners[:, 1].min() >= margin
                and corners[:, 0].max() <= w - 1 - margin and corners[:, 1].max() <= h - 1 - margin)


def _bilinear(image: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bilinear grey levels at continuous pixel coordinates (pixel centres at integers); the
    coordinates must lie within ``[0, W - 1] x [0, H - 1]``."""
    h, w = image.shape
    x0 = np.clip(np.floor(x).astype(np.intp), 0, w - 2)
    y0 = np.clip(np.floor(y).astype(np.intp), 0, h - 2)
    ax = x - x0
    ay = y - y0
    i00 = image[y0, x0].astype(np.float64)
    i01 = image[y0, x0 + 1]
    i10 = image[y0 + 1, x0]
    i11 = image[y0 + 1, x0 + 1]
    return ((1 - ay) * ((1 - ax) * i00 + ax * i01) + ay * ((1 - ax) * i10 + ax * i11))


def _crossing(prof: np.ndarray, level: np.ndarray, offs: np.ndarray) -> np.ndarray:
    """Offset (px) of the first up-crossing of ``level`` (k,) on each profile (k, n) sampled at
    ``offs`` (n,), linearly interpolated; NaN where there is none."""
    above = prof >= level[:, None]  # NaN (off the image) is never above
    first = np.argmax(above, axis=1)
    rows = np.arange(len(prof))
    k = np.maximum(first, 1)
    a = prof[rows, k - 1]
    b = prof[rows, k]
    frac = (level - a) / np.where(b > a, b - a, 1.0)
    e = offs[k - 1] + (offs[1] - offs[0]) * frac
    return np.where((first > 0) & above[rows, first] & np.isfinite(a), e, np.nan)


def _edge_points(image: np.ndarray, corners: np.ndarray, reach: float,
                 stations: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sub-pixel points of the four edges of a marker (corners clockwise, black inside).

    For each side (corner ``i`` to ``i + 1``), profiles across the edge, ``reach`` px either side,
    every 1/2 px, at ``stations`` stations spread over the central 76 % of the side; on each, the
    first crossing (from inside) of the half-way level between the darkest inner and the
    brightest outer sample (extremes rather than means: on a small marker the border and the
    quiet zone are barely wider than the blur). Stations whose profile leaves the image or has
    little contrast are dropped.

    Returns
    -------
    points : ndarray, shape (k, 2)
        Edge points (px).
    side : ndarray, shape (k,)
        Which side (0 to 3) each point belongs to.
    width : ndarray, shape (k,)
        Distance between the 25 % and 75 % crossings (px): the edge's blur.
    """
    h, w = image.shape
    ends = corners[_NEXT]
    length = np.linalg.norm(ends - corners, axis=1)
    d = (ends - corners) / length[:, None]
    normal = np.stack([d[:, 1], -d[:, 0]], axis=1)  # outward for a clockwise (image) order
    t = np.linspace(0.12, 0.88, stations)[None, :] * length[:, None]  # (4, m)
    offs = np.arange(-reach, reach + 1e-9, 0.5)
    base = (corners[:, None, :] + t[:, :, None] * d[:, None, :]).reshape(-1, 2)
    nrm = np.repeat(normal, stations, axis=0)
    side = np.repeat(np.arange(4), stations)
    px = base[:, 0:1] + offs[None, :] * nrm[:, 0:1]
    py = base[:, 1:2] + offs[None, :] * nrm[:, 1:2]
    # samples off the image are left out: an edge near the border keeps its inner part
    valid = (px >= 0) & (py >= 0) & (px <= w - 1) & (py <= h - 1)
    prof = _bilinear(image, np.clip(px, 0, w - 1).ravel(),
                     np.clip(py, 0, h - 1).ravel()).reshape(px.shape)
    inner, outer = offs < 0, offs > 0
    lo = np.where(valid & inner, prof, np.inf).min(axis=1)
    hi = np.where(valid & outer, prof, -np.inf).max(axis=1)
    enough = ((valid & inner).sum(axis=1) >= 2) & ((valid & outer).sum(axis=1) >= 2)
    lo, hi = np.where(enough, lo, 0.0), np.where(enough, hi, 0.0)
    prof = np.where(valid, prof, np.nan)
    e = _crossing(prof, lo + 0.5 * (hi - lo), offs)
    width = _crossing(prof, lo + 0.75 * (hi - lo), offs) - _crossing(prof, lo + 0.25 * (hi - lo),
                                                                      offs)
    good = enough & (hi - lo > 20.0) & np.isfinite(e) & np.isfinite(width)
    return base[good] + e[good, None] * nrm[good], side[good], width[good]


def _fit_lines(points: np.ndarray, which: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Total least-squares lines through the points (k, 2) of each of the four sides.

    Returns
    -------
    centroid : ndarray, shape (4, 2)
    normal : ndarray, shape (4, 2)
        Unit normals (the covariance's eigenvector of the smaller eigenvalue).
    rms : ndarray, shape (4,)
        RMS distance of the points to their line (px).
    count : ndarray, shape (4,)
        Points per side.
    """
    count = np.bincount(which, minlength=4).astype(float)
    n = np.maximum(count, 1.0)
    mx = np.bincount(which, points[:, 0], minlength=4) / n
    my = np.bincount(which, points[:, 1], minlength=4) / n
    dx, dy = points[:, 0] - mx[which], points[:, 1] - my[which]
    sxx = np.bincount(which, dx * dx, minlength=4) / n
    syy = np.bincount(which, dy * dy, minlength=4) / n
    sxy = np.bincount(which, dx * dy, minlength=4) / n
    # eigen-decomposition of [[sxx, sxy], [sxy, syy]]: the smaller eigenvalue and its vector
    half_tr, det = 0.5 * (sxx + syy), sxx * syy - sxy * sxy
    small = half_tr - np.sqrt(np.maximum(half_tr * half_tr - det, 0.0))
    vx, vy = sxy, small - sxx  # (A - small I) v = 0, first row
    alt = np.hypot(vx, vy) < 1e-12 * np.maximum(half_tr, 1e-300)  # already diagonal
    vx = np.where(alt, np.where(sxx <= syy, 1.0, 0.0), vx)
    vy = np.where(alt, np.where(sxx <= syy, 0.0, 1.0), vy)
    norm = np.hypot(vx, vy)
    normal = np.stack([vx / norm, vy / norm], axis=1)
    return np.stack([mx, my], axis=1), normal, np.sqrt(np.maximum(small, 0.0)), count


def _side_medians(values: np.ndarray, which: np.ndarray) -> np.ndarray:
    """Lower median of ``values`` over each of the four sides (NaN for an empty side)."""
    order = np.lexsort((values, which))
    count = np.bincount(which, minlength=4)
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    idx = start + np.maximum(count - 1, 0) // 2
    return np.where(count > 0, values[order][np.minimum(idx, len(values) - 1)], np.nan)


def _intersections(centroid: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Corner ``i`` where line ``i - 1`` meets line ``i`` (lines ``n . (x - c) = 0``), (4, 2)."""
    n1, n2 = normal[_PREV], normal
    c1, c2 = centroid[_PREV], centroid
    b1, b2 = np.sum(n1 * c1, axis=1), np.sum(n2 * c2, axis=1)
    det = n1[:, 0] * n2[:, 1] - n1[:, 1] * n2[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (b1 * n2[:, 1] - b2 * n1[:, 1]) / det
        y = (n1[:, 0] * b2 - n2[:, 0] * b1) / det
    return np.stack([x, y], axis=1)


class MarkerDetector:
    """Finds the board's markers in frames of one sensor (holds the OpenCV detector).

    Parameters
    ----------
    sensor : SensorModel
    board : MarkerBoard
    edge_margin_px : float
        Reject a marker with a corner closer than this to the image border (px).
    min_side_px : float
        Reject a marker smaller than this (mean side, px).
    min_nested_side_px : float
        Use the nested marker only from this side (px) on: its corners' errors grow about
        ``half_side_m / nested_half_side_m`` (6.4) times on the target's.
    max_jump_px, max_jump_fraction : float
        Reject target corners that moved from ``previous`` by more than
        ``max(max_jump_px, max_jump_fraction * side)`` px (side of the target, px).
    max_edge_rms_px : float
        Reject a marker whose edges fit their lines worse than this (RMS, px).
    max_edge_width_modules : float
        Reject a marker with a side whose median edge width (25 % to 75 % of the contrast) exceeds
        this many modules (cells), 1.5 px at least. A motion blur of length ``L`` widens edges
        across it by about ``L / 2``: this rejects blur of more than about 0.8 module, where the
        border and the bits next to it smear together and the corners drift (a 10 px blur on a
        46 px marker moved them 1.4 px before this gate).
    roi_margin_px, roi_margin_fraction : float
        Region of interest: the box of the previous target corners grown by
        ``max(roi_margin_px, roi_margin_fraction * side)``.
    half_res_side_px, upsample_side_px : float
        Search at half resolution when the previous marker's side exceeds the first, at double
        resolution when it is under the second (px). At half resolution a marker is still 40 px
        and more, well above OpenCV's 17 px limit; the corners are refined at full resolution.
    threshold_window_px : int
        Window of OpenCV's adaptive threshold (px at the search resolution, odd). One window,
        not OpenCV's three (3, 13, 23): a ring a few pixels wide along the black border is all a
        candidate needs, so one small window finds markers of any size from about 16 px, at a
        third of the cost (the three find a few more markers of 12 to 16 px).
    refine_edges : bool
        Refine OpenCV's corners from the edges (module docstring); off: OpenCV's
        ``CORNER_REFINE_SUBPIX`` corners.
    """

    def __init__(self, sensor: SensorModel, board: MarkerBoard, *, edge_margin_px: float = 2.0,
                 min_side_px: float = DETECTOR_MIN_SIDE_PX, min_nested_side_px: float = 40.0,
                 max_jump_px: float = 40.0,
                 max_jump_fraction: float = 0.25, max_edge_rms_px: float = 0.5,
                 max_edge_width_modules: float = 0.4,
                 roi_margin_px: float = 24.0, roi_margin_fraction: float = 0.5,
                 half_res_side_px: float = 80.0, upsample_side_px: float = 28.0,
                 threshold_window_px: int = 7, refine_edges: bool = True):
        cv2 = import_cv2()
        if threshold_window_px < 3 or threshold_window_px % 2 == 0:
            raise ValueError("threshold_window_px: odd, at least 3")
        self.sensor = sensor
        self.board = board
        self.edge_margin_px = float(edge_margin_px)
        self.min_side_px = float(min_side_px)
        self.min_nested_side_px = float(min_nested_side_px)
        self.max_jump_px = float(max_jump_px)
        self.max_jump_fraction = float(max_jump_fraction)
        self.max_edge_rms_px = float(max_edge_rms_px)
        self.max_edge_width_modules = float(max_edge_width_modules)
        self.roi_margin_px = float(roi_margin_px)
        self.roi_margin_fraction = float(roi_margin_fraction)
        self.half_res_side_px = float(half_res_side_px)
        self.upsample_side_px = float(upsample_side_px)
        self.refine_edges = bool(refine_edges)
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        params.minDistanceToBorder = 0  # OpenCV's own (3 px in 5.1) would drop edge markers
        params.adaptiveThreshWinSizeMin = int(threshold_window_px)
        params.adaptiveThreshWinSizeMax = int(threshold_window_px)
        self._nested_native = hasattr(params, "detectNestedMarkers")
        if self._nested_native:
            params.detectNestedMarkers = True
        self._params = params
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, DICTIONARY))
        self._aruco = cv2.aruco.ArucoDetector(dictionary, params)
        self._ratio = board.half_side_m / board.nested_half_side_m

    # --- public -------------------------------------------------------------------------------

    def detect(self, image: np.ndarray, *, previous: Detection | None = None,
               roi: tuple[int, int, int, int] | None = None) -> Detection | None:
        """The target's corners in ``image`` (uint8, (H, W)), or ``None``.

        Parameters
        ----------
        image : ndarray, uint8, shape (H, W)
        previous : Detection, optional
            Last accepted detection: sets the region of interest and the resolution of the search
            (unless ``roi`` is given) and gates the jump.
        roi : (x0, y0, x1, y1), optional
            Search only this box (px, ``x1``/``y1`` exclusive), at full resolution; no fall-back to
            the whole frame.
        """
        w, h = self.sensor.size
        if image.shape != (h, w) or image.dtype != np.uint8:
            raise ValueError(f"image: uint8 of {w}x{h} px (the sensor), got {image.dtype} "
                             f"{image.shape[::-1]}")
        if roi is not None:
            x0, y0, x1, y1 = (int(v) for v in roi)
            box = (max(0, x0), max(0, y0), min(w, x1), min(h, y1))
            if box[2] - box[0] < 8 or box[3] - box[1] < 8:
                return None
            return self._search(image, box, 1.0, None, previous)
        if previous is not None:
            target_side = _side_px(previous.corners_px)
            if previous.marker == "nested" and not _within(previous.corners_px, (w, h), 0.0):
                # the big marker overflows the image: look around the nested one only (the big
                # one is looked for where the nested one puts it, _find_big_behind)
                box = self._roi_around(previous.marker_corners_px, previous.side_px)
            else:
                box = self._roi_around(previous.corners_px, target_side)
            scale = self._search_scale(previous.side_px)
            det = self._search(image, box, scale, target_side, previous)
            if det is not None:
                return det
        return self._search(image, (0, 0, w, h), 1.0, None, previous)

    # --- steps --------------------------------------------------------------------------------

    def _roi_around(self, corners: np.ndarray, target_side: float) -> tuple[int, int, int, int]:
        """Box of the corners grown by the ROI margin, clipped to the image."""
        w, h = self.sensor.size
        grow = max(self.roi_margin_px, self.roi_margin_fraction * target_side)
        c = np.nan_to_num(corners, nan=0.0, posinf=1e9, neginf=-1e9)
        x0 = int(max(0, math.floor(c[:, 0].min() - grow)))
        y0 = int(max(0, math.floor(c[:, 1].min() - grow)))
        x1 = int(min(w, math.ceil(c[:, 0].max() + grow) + 1))
        y1 = int(min(h, math.ceil(c[:, 1].max() + grow) + 1))
        if x1 - x0 < 16 or y1 - y0 < 16:
            return (0, 0, w, h)
        return (x0, y0, x1, y1)

    def _search_scale(self, side_px: float) -> float:
        if side_px > self.half_res_side_px:
            return 0.5
        if side_px < self.upsample_side_px:
            return 2.0
        return 1.0

    def _aruco_in(self, image: np.ndarray, box: tuple[int, int, int, int], scale: float,
                  min_side_px: float) -> dict[int, np.ndarray | None]:
        """OpenCV's corners (target order, full-resolution px) of the board's ids found in the
        box at the given scale, markers from ``min_side_px`` (full resolution) up; ``None`` for
        an id found more than once."""
        cv2 = import_cv2()
        x0, y0, x1, y1 = box
        sub = image[y0:y1, x0:x1]
        if scale != 1.0:
            interp = cv2.INTER_AREA if scale < 1.0 else cv2.INTER_LINEAR
            sub = cv2.resize(sub, None, fx=scale, fy=scale, interpolation=interp)
        # the perimeter limit is relative to the searched image: keep it in pixels of markers
        self._params.minMarkerPerimeterRate = 4.0 * min_side_px * scale / max(sub.shape)
        self._aruco.setDetectorParameters(self._params)
        corners, ids, _ = self._aruco.detectMarkers(sub)
        out: dict[int, np.ndarray | None] = {}
        if ids is None:
            return out
        for c, i in zip(corners, ids.ravel(), strict=True):
            i = int(i)
            if i not in (self.board.big_id, self.board.nested_id):
                continue
            c = c.reshape(4, 2).astype(np.float64)[list(TARGET_FROM_ARUCO)]
            # resize keeps pixel centres: full = (scaled + 1/2) / scale - 1/2
            c = (c + 0.5) / scale - 0.5 + np.array([x0, y0])
            out[i] = None if i in out else c
        return out

    def _search(self, image: np.ndarray, box: tuple[int, int, int, int], scale: float,
                target_side: float | None, previous: Detection | None) -> Detection | None:
        """Markers in one box; the big one if it passes the gates, else the nested one."""
        min_side = self.min_side_px
        if target_side is not None:  # neither marker shrinks to half between frames
            min_side = max(min_side, 0.5 * target_side / self._ratio)
        found = self._aruco_in(image, box, scale, min_side)
        big_id, nested_id = self.board.big_id, self.board.nested_id
        nested = found.get(nested_id)
        if big_id not in found and nested is not None and not self._nested_native:
            big = self._find_big_behind(image, nested)
            if big is not None:
                found[big_id] = big
        candidates = []
        big = found.get(big_id)
        if big is not None:
            candidates.append(("big", big_id, big, self.board.half_side_m))
        if nested is not None:
            candidates.append(("nested", nested_id, nested, self.board.nested_half_side_m))
        for kind, marker_id, corners, half_side in candidates:
            det = self._accept(image, kind, marker_id, corners, half_side, previous)
            if det is not None:
                return det
        return None

    def _find_big_behind(self, image: np.ndarray, nested: np.ndarray) -> np.ndarray | None:
        """The big marker, looked for where the nested one puts it after masking the nested one
        with the white of the big one's central cells; ``None`` when it cannot be in view."""
        cv2 = import_cv2()
        guess = self._big_from_nested(nested)
        side = _side_px(guess)
        if not _within(guess, self.sensor.size, -0.1 * side):  # (a rough guess)
            return None
        x0, y0, x1, y1 = self._roi_around(guess, 0.5 * side)
        sub = image[y0:y1, x0:x1].copy()
        centre = nested.mean(axis=0)
        quad = centre + 1.25 * (nested - centre) - np.array([x0, y0])
        lo = np.maximum(np.floor(quad.min(axis=0)).astype(int) - 2, 0)
        hi = np.ceil(quad.max(axis=0)).astype(int) + 3
        ring = sub[lo[1]:hi[1], lo[0]:hi[0]]
        white = float(np.quantile(ring, _MASK_QUANTILE)) if ring.size else 255.0
        cv2.fillConvexPoly(sub, np.round(quad * 16).astype(np.int32), white, cv2.LINE_8, 4)
        again = self._aruco_in(sub, (0, 0, x1 - x0, y1 - y0), self._search_scale(side),
                               max(self.min_side_px, 0.5 * side))
        big = again.get(self.board.big_id)
        return None if big is None else big + np.array([x0, y0])

    def _big_from_nested(self, nested: np.ndarray) -> np.ndarray:
        """Target corners (px) from the nested marker's: the plane homography of the nested
        square maps the big square (undistorted coordinates, then back through the lens)."""
        cv2 = import_cv2()
        q = undistort_corners(self.sensor, nested)
        square = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
        hom = cv2.getPerspectiveTransform((square * self.board.nested_half_side_m
                                           ).astype(np.float32), q.astype(np.float32))
        big = cv2.perspectiveTransform((square * self.board.half_side_m).reshape(-1, 1, 2), hom)
        return self.sensor.normalised_to_pixel(big.reshape(4, 2))

    def _accept(self, image: np.ndarray, kind: str, marker_id: int, corners: np.ndarray,
                half_side: float, previous: Detection | None) -> Detection | None:
        """Refine and gate one marker (module docstring); the detection or ``None``."""
        side = _side_px(corners)
        least = self.min_side_px if kind == "big" else max(self.min_side_px,
                                                            self.min_nested_side_px)
        if side < least or not self.sensor.in_view(corners, self.edge_margin_px):
            return None
        if self.refine_edges and side / 8.0 >= _MIN_MODULE_PX:
            corners = self._refine(image, corners, side)
            if corners is None or not self.sensor.in_view(corners, self.edge_margin_px):
                return None
        target = corners if kind == "big" else self._big_from_nested(corners)
        if previous is not None:
            jump = float(np.max(np.linalg.norm(target - previous.corners_px, axis=1)))
            limit = max(self.max_jump_px, self.max_jump_fraction * _side_px(target))
            if not jump <= limit:
                return None
        return Detection(corners_px=target, marker=kind, marker_id=marker_id,
                         marker_corners_px=corners, marker_half_side_m=half_side, side_px=side)

    def _refine(self, image: np.ndarray, corners: np.ndarray, side: float) -> np.ndarray | None:
        """Corners from lines fitted to the four edges (module docstring), or ``None``."""
        reach = float(np.clip(_REACH_MODULES * side / 8.0, 1.0, _MAX_REACH_PX))
        stations = int(np.clip(side / 1.5, 6, _MAX_STATIONS))
        max_width = max(_MIN_BLUR_GATE_PX, self.max_edge_width_modules * side / 8.0)
        pts, which, width = _edge_points(image, corners, reach, stations)
        if len(pts) == 0:
            return None
        if self.sensor.has_distortion:  # straight edges in undistorted coordinates
            pts = self.sensor.undistort_pixels(pts) * self.sensor.f_px
        centroid, normal, rms, count = _fit_lines(pts, which)
        if (count.min() < 3 or rms.max() > self.max_edge_rms_px
                or not np.all(_side_medians(width, which) <= max_width)):
            return None
        out = _intersections(centroid, normal)
        if self.sensor.has_distortion:
            out = self.sensor.normalised_to_pixel(out / self.sensor.f_px)
        if not np.all(np.isfinite(out)) or np.max(np.linalg.norm(out - corners, axis=1)) > (
                0.1 * side):
            return None
        return out


def detect_marker(image: np.ndarray, sensor: SensorModel, board: MarkerBoard, *,
                  previous: Detection | None = None,
                  roi: tuple[int, int, int, int] | None = None,
                  detector: MarkerDetector | None = None) -> Detection | None:
    """The target's corners in ``image``, or ``None`` (:meth:`MarkerDetector.detect`).

    Pass ``detector`` (built once for the sensor and the board) in a loop; without it one with
    the default gates is built on each call.
    """
    if detector is None:
        detector = MarkerDetector(sensor, board)
    return detector.detect(image, previous=previous, roi=roi)


def undistort_corners(sensor: SensorModel, corners_px: np.ndarray) -> np.ndarray:
    """Normalised undistorted coordinates ``(x_c / z_c, y_c / z_c)`` of pixel corners (k, 2)
    (:func:`cv2.undistortPoints`, iterated to convergence). Times the focal length ``lambda`` (m)
    they are the metric image-plane coordinates ``(u, n)`` of :mod:`shipland.vision.camera`."""
    return sensor.undistort_pixels(np.asarray(corners_px, dtype=np.float64))


#: Deck axes from IPPE_SQUARE's object axes: deck ``(x, y, z) = (X, -Y, -Z)``.
_DECK_FROM_IPPE = np.diag([1.0, -1.0, -1.0])
#: Target corners in IPPE_SQUARE's required object-point order (see
#: :func:`deck_attitude_from_corners`).
_IPPE_ORDER = (2, 3, 0, 1)


def deck_attitude_from_corners(sensor: SensorModel, corners_px: np.ndarray,
                               half_side_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Deck attitude and position relative to the camera from the four target corners.

    :func:`cv2.solvePnP` with ``SOLVEPNP_IPPE_SQUARE``, which needs the object points
    ``[-L/2, L/2, 0], [L/2, L/2, 0], [L/2, -L/2, 0], [-L/2, -L/2, 0]`` (``L = 2 h``) in that order.
    With object axes ``X = x``, ``Y = -y``, ``Z = -z`` of the deck (deck z down), these are the
    deck points ``(-h, -h), (h, -h), (h, h), (-h, h)``: target corners 2, 3, 0, 1. The solver's
    rotation ``R_co`` is converted to deck axes, ``R_cd = R_co diag(1, -1, -1)``.

    Parameters
    ----------
    sensor : SensorModel
    corners_px : ndarray, shape (4, 2)
        Target corners, target order, distorted pixels.
    half_side_m : float
        ``h`` (m).

    Returns
    -------
    r_camera_from_deck : ndarray, shape (3, 3)
        Deck axes to camera axes: ``R_ic^T R_id`` in the renderer's terms.
    t_m : ndarray, shape (3,)
        The landing point (square centre) in camera axes (m).

    Notes
    -----
    A square seen nearly face-on has two poses (IPPE's pair) that differ by a tilt reflected
    about the line of sight; OpenCV returns the one with the lower reprojection error, so with
    pixel noise the tilt of a level deck seen straight down is uncertain by a few degrees while
    a deck tilted by more than that is found well (``tests/test_vision_render.py`` measures
    both).
    """
    cv2 = import_cv2()
    h = float(half_side_m)
    obj = np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])
    img = np.asarray(corners_px, dtype=np.float64)[list(_IPPE_ORDER)].reshape(-1, 1, 2)
    ok, rvec, tvec = cv2.solvePnP(obj, img, sensor.camera_matrix, sensor.dist_coeffs,
                                  flags=cv2.SOLVEPNP_IPPE_SQUARE)
    if not ok:
        raise ValueError("corners_px: no pose (degenerate corners)")
    r_co, _ = cv2.Rodrigues(rvec)
    return r_co @ _DECK_FROM_IPPE, tvec.reshape(3)
