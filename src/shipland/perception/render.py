"""Rendered camera: grey images of the deck target seen by a pixel sensor, for vision in the loop.

Scene
-----
The target of the simulation is four points on the deck (``s.corners`` of the loop's scratch,
written by the ship block, ``shipland.ship.ship_block``; inertial NED, m), the corners
``(+h, +h), (-h, +h), (-h, -h), (+h, -h)`` of a square of half side ``h`` in deck axes
(:func:`shipland.ship.motion.square_corners`, placed by
:func:`shipland.ship.motion.deck_points_into`). Here they are the four *outer* corners of the black
border of an AprilTag 36h11 marker, in that order (:data:`TARGET_FROM_ARUCO`). Around it: a white
quiet zone, then a textured deck (low-contrast noise and paint lines, from a seed), then the sea.
A second, *nested* marker sits at the centre of the big one so that the last part of the descent,
when the big marker overflows the image, still sees a marker (layout in :class:`MarkerBoard`).

The deck plane, its axes and its scale are taken from the four corners
(:func:`deck_frame_from_corners`): the deck's attitude is in them.

Camera
------
``camera_R_ic`` rotates camera axes into inertial axes, ``camera_pos_m`` is the camera centre
(inertial, m): a point ``P`` has camera coordinates ``R_ic^T (P - camera_pos_m)``. Camera axes:
``x`` image right, ``y`` image down, ``z`` optical axis. The gimbal camera of the paper (camera axes
= inertial axes, looking down +z) is ``camera_R_ic = I``; a strapdown camera is
``R(Q) R_bc`` with its position ``xi + R(Q) r_c`` (:mod:`shipland.vision.strapdown`).

Rendering (:class:`FrameRenderer`)
----------------------------------
1. The deck texture and the marker patch are mapped by the plane-to-image homography with
   :func:`cv2.warpPerspective` (bilinear), each from the level of its pyramid whose texels are
   about a pixel on the image (a mip-map: no aliasing far away, sharp edges near). The patch is
   warped only into the bounding box of its projection and composited with
   ``BORDER_TRANSPARENT``.
2. With a flight deck outline, the sea, then the outline in deck grey (its part at least
   :data:`_NEAR_DEPTH` in front of the camera), then the texture over it. Pixels whose ray
   misses the deck plane in front of the camera (above the horizon) are filled with the sky
   level; a camera below the deck plane sees a dark frame.
3. A distorting lens (``k1``, ``k2``) resamples this undistorted canvas with :func:`cv2.remap`
   (maps precomputed in the :class:`~shipland.perception.sensor.SensorModel`).
4. Motion blur: the image is convolved with a line of length ``|d|`` along ``d`` (px), the image
   displacement over the exposure (:func:`blur_displacement_px`). This treats the image motion
   during the exposure as one translation at constant speed, which is exact when the four
   corners move alike. What it leaves out is the spread of their displacements: the zoom of a
   descent and a turn about the optical axis, about ``T (|w| / z + |r|) rho`` for an exposure
   ``T``, a descent rate ``w`` at height ``z``, a rate ``r`` about the axis and a corner ``rho``
   px from the image of the landing point. For 5 ms, 0.5 m/s at 0.5 m (a marker 180 px across,
   corners 130 px out) and 0.2 rad/s that is 0.8 px, against 5 px and 1.1 px of translation for
   1 m/s of horizontal motion or 0.5 rad/s of pitch: the translation dominates except for long
   exposures close to the deck in a fast descent. Pass the pose at mid-exposure: the line is
   centred, so the blurred edges sit where the mid-exposure image has them.
5. A sensor with an image circle (:attr:`~shipland.perception.sensor.SensorModel.circle_radius_px`,
   a body-fixed camera's circular field of view) gets no light beyond it: black there, before
   the noise.
6. Pixel noise: per pixel, ``round(sigma N(0, 1))`` grey levels added with saturation, drawn from
   the given :class:`numpy.random.Generator` as one byte per pixel through a 256-entry inverse
   CDF (a Gaussian quantised to grey levels, tails cut at the 1/512 quantiles, +-2.9 sigma), a
   rise or a fall by one saturating uint8 operation each. This costs about a fifth of drawing
   floats.

The same inputs and the same generator state give the same bytes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtri

from shipland.perception.sensor import SensorModel, import_cv2

#: Marker dictionary (OpenCV's name).
DICTIONARY = "DICT_APRILTAG_36h11"
#: Cells across a 36h11 marker including its one-cell black border.
MARKER_CELLS = 8
#: ``target_corners = aruco_corners[TARGET_FROM_ARUCO]``. OpenCV orders a marker's corners
#: clockwise from the top-left of the upright marker image (TL, TR, BR, BL). The board texture
#: has columns along deck x and rows along deck y, so the upright image's TL is deck
#: ``(-h, -h)``: the target's corner 2. Target order ``(+h, +h), (-h, +h), (-h, -h), (+h, -h)``
#: is then BR, BL, TL, TR.
TARGET_FROM_ARUCO = (2, 3, 0, 1)
#: Default big marker: the first 36h11 id whose four central data cells are white, where the
#: nested marker sits (:class:`MarkerBoard`).
DEFAULT_BIG_ID = 77
DEFAULT_NESTED_ID = 0

#: Grey levels of the scene.
BLACK = 25
WHITE = 230
DECK_GREY = 110
PAINT = 185
SEA = 60
SKY = 200
DARK = 12


def _dictionary():
    cv2 = import_cv2()
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, DICTIONARY))


def central_cells_white(marker_id: int) -> bool:
    """Whether the four data cells around the centre of 36h11 marker ``marker_id`` are white."""
    cv2 = import_cv2()
    img = cv2.aruco.generateImageMarker(_dictionary(), marker_id, MARKER_CELLS, borderBits=1)
    return bool((img[3:5, 3:5] == 255).all())


def _pyramid(level0: np.ndarray, min_side: int = 8) -> tuple[np.ndarray, ...]:
    """Gaussian pyramid. Level ``L`` coordinate = level-0 coordinate / 2^L (OpenCV's
    :func:`cv2.pyrDown` keeps pixel ``2 i`` of the finer level at ``i``, pixel centres at
    integers)."""
    cv2 = import_cv2()
    levels = [level0]
    while min(levels[-1].shape) >= 2 * min_side:
        levels.append(cv2.pyrDown(levels[-1]))
    return tuple(levels)


@dataclass(frozen=True, eq=False)
class MarkerBoard:
    """Textures of the target and its metric layout (build with :meth:`create`).

    Layout (deck axes, m, origin at the landing point; ``h = half_side_m``, cell ``c = h / 4``)
    ---------------------------------------------------------------------------------------
    * Big marker: 36h11 ``big_id``, its black border's outer corners at ``(+-h, +-h)`` (the target
      points), 8 cells of ``c``.
    * Quiet zone: ``quiet_cells`` white cells around it (AprilTag's standard is one; two keep the
      edge profiles of a small, far marker clear of the deck texture).
    * Nested marker: 36h11 ``nested_id``, same orientation, centred at the landing point, black
      square of ``nested_cells`` big cells, so its half side is ``nested_half_side_m =
      nested_cells c / 2``. It lies on the big marker's four central data cells, which must be
      white (``big_id`` is checked). OpenCV reads a cell as white when more than half of it is
      white (on a perspective-free copy of the marker); with ``nested_cells <= 1.25`` the nested
      marker covers at most ``(1.25 / 2)^2 = 0.39`` of each of those cells and is about 70 %
      black, so they stay 70 % white or more: no bit of the big marker flips and both decode
      with no corrected bits (``tests/test_vision_render.py`` checks it). The big marker's white
      around it is the nested marker's quiet zone (``(2 - nested_cells) / 2`` big cells).
    * Deck: a square texture of half extent ``deck_half_extent_m``, grey with low-contrast noise,
      a touchdown circle (radius ``10 h``) and a centreline along deck x. With a flight deck
      outline (``deck_outline_m``, ``ship.flight_deck``) the deck is that rectangle: the
      texture within it, plain deck grey where the outline reaches beyond the texture, and the
      sea outside the outline (texels beyond it are sea). Without one, the sea lies beyond the
      texture.

    Textures: uint8 pyramids (:func:`cv2.pyrDown`), level 0 with ``texels_per_cell`` texels per
    big cell for the patch (quiet zone and markers) and ``deck_texel_m`` for the deck. Texture
    coordinates follow OpenCV's pixel-centre convention; columns run along deck x and rows along
    deck y, so the texture seen from above the deck (from -z, deck z is down) is not mirrored.

    Attributes
    ----------
    half_side_m, nested_half_side_m : float
        Half sides of the big and nested markers' black squares (m).
    big_id, nested_id : int
    patch_levels, deck_levels : tuple of ndarray
        Texture pyramids (uint8).
    patch_texel_m, deck_texel_m : float
        Level-0 texel sizes (m).
    patch_half_extent_m, deck_half_extent_m : float
        Half extents of the square textures (m).
    deck_outline_m : tuple of float or None
        The flight deck ``(x_min, x_max, y_min, y_max)`` (m, deck axes from the landing point).
    """

    half_side_m: float
    nested_half_side_m: float
    big_id: int
    nested_id: int
    patch_levels: tuple[np.ndarray, ...]
    patch_texel_m: float
    patch_half_extent_m: float
    deck_levels: tuple[np.ndarray, ...]
    deck_texel_m: float
    deck_half_extent_m: float
    deck_outline_m: tuple[float, float, float, float] | None = None

    @classmethod
    def create(cls, half_side_m: float = 0.1, *, big_id: int = DEFAULT_BIG_ID,
               nested_id: int = DEFAULT_NESTED_ID, nested_cells: float = 1.25,
               quiet_cells: int = 2, texels_per_cell: int = 64,
               deck_half_extent_m: float = 6.0, deck_texel_m: float = 0.01,
               seed: int = 0,
               deck_outline_m: tuple[float, float, float, float] | None = None
               ) -> MarkerBoard:
        """Build the textures.

        Parameters
        ----------
        half_side_m : float
            Target half side ``h`` (m), ``target.half_side_m``.
        big_id, nested_id : int
            36h11 ids; ``big_id`` must have white central cells (:func:`central_cells_white`).
        nested_cells : float
            Nested marker's side in big cells, in (0, 1.25]; ``nested_cells * texels_per_cell``
            must be a multiple of 8.
        quiet_cells : int
            White border around the big marker (cells).
        texels_per_cell : int
            Level-0 patch texels per big cell.
        deck_half_extent_m, deck_texel_m : float
            Deck texture half extent and texel size (m).
        seed : int
            Seed of the deck texture.
        deck_outline_m : tuple of float, optional
            The flight deck ``(x_min, x_max, y_min, y_max)`` (m, deck axes from the landing
            point, :meth:`shipland.config.schema.FlightDeckConfig.bounds_from_spot_m`); it must
            hold the marker patch.
        """
        cv2 = import_cv2()
        if half_side_m <= 0.0:
            raise ValueError("half_side_m: must be positive")
        if not 0.0 < nested_cells <= 1.25:
            raise ValueError("nested_cells: in (0, 1.25] (the big marker's central cells must "
                             "stay white)")
        nested_tex = nested_cells * texels_per_cell
        if abs(nested_tex - round(nested_tex)) > 1e-9 or round(nested_tex) % MARKER_CELLS:
            raise ValueError("nested_cells * texels_per_cell: must be a multiple of 8 texels")
        if big_id == nested_id:
            raise ValueError("nested_id: must differ from big_id")
        if not central_cells_white(big_id):
            raise ValueError(f"big_id {big_id}: its central data cells are not all white, the "
                             "nested marker would flip its bits")
        dictionary = _dictionary()
        t = int(texels_per_cell)
        side = (MARKER_CELLS + 2 * quiet_cells) * t
        patch = np.full((side, side), 255, np.uint8)
        big = cv2.aruco.generateImageMarker(dictionary, big_id, MARKER_CELLS * t, borderBits=1)
        o = quiet_cells * t
        patch[o:o + MARKER_CELLS * t, o:o + MARKER_CELLS * t] = big
        ns = int(round(nested_tex))
        nested = cv2.aruco.generateImageMarker(dictionary, nested_id, ns, borderBits=1)
        a = side // 2 - ns // 2
        patch[a:a + ns, a:a + ns] = nested
        patch = np.where(patch > 127, np.uint8(WHITE), np.uint8(BLACK))
        # a texel of blur: level 0 then has about the edge width (in its own texels) that the
        # pyramid has on its other levels, and is free of aliasing where its texels are a little
        # under a pixel (without it, close-up edges were rendered 0.1 px off, with it 0.04 px)
        patch = cv2.GaussianBlur(patch, (0, 0), 1.0)
        cell_m = half_side_m / 4.0
        patch_half_extent_m = 0.5 * (MARKER_CELLS + 2 * quiet_cells) * cell_m
        deck = _deck_texture(half_side_m, deck_half_extent_m, deck_texel_m, seed)
        if deck_outline_m is not None:
            outline = tuple(float(v) for v in deck_outline_m)
            x_min, x_max, y_min, y_max = outline
            e = patch_half_extent_m
            if not (x_min <= -e and x_max >= e and y_min <= -e and y_max >= e):
                raise ValueError(f"deck_outline_m: the deck must hold the marker and its quiet "
                                 f"zone, +-{e:g} m about the landing point (got {outline})")
            deck_outline_m = outline
            _sea_beyond(deck, outline, deck_half_extent_m, deck_texel_m)
        return cls(half_side_m=half_side_m, nested_half_side_m=0.5 * nested_cells * cell_m,
                   big_id=big_id, nested_id=nested_id, patch_levels=_pyramid(patch),
                   patch_texel_m=cell_m / t, patch_half_extent_m=patch_half_extent_m,
                   deck_levels=_pyramid(deck), deck_texel_m=deck_texel_m,
                   deck_half_extent_m=deck_half_extent_m, deck_outline_m=deck_outline_m)

    def texture_to_deck(self, which: str, level: int) -> np.ndarray:
        """Matrix (3, 3) from homogeneous texture pixels ``(col, row, 1)`` of a pyramid level to
        deck coordinates ``(x, y, 1)`` (m); ``which`` is ``"patch"`` or ``"deck"``.

        Level 0: ``x = (col + 1/2) t - e`` (texel ``t``, half extent ``e``); level ``L`` has
        ``col_L = col_0 / 2^L``.
        """
        if which == "patch":
            t, e = self.patch_texel_m, self.patch_half_extent_m
        elif which == "deck":
            t, e = self.deck_texel_m, self.deck_half_extent_m
        else:
            raise ValueError("which: 'patch' or 'deck'")
        s = t * 2.0 ** level
        c = 0.5 * t - e
        return np.array([[s, 0.0, c], [0.0, s, c], [0.0, 0.0, 1.0]])

    def corners_texture_px(self, level: int = 0, *, nested: bool = False) -> np.ndarray:
        """Outer corners of the big (or nested) marker in patch-texture pixels of ``level``,
        target order, shape (4, 2)."""
        h = self.nested_half_side_m if nested else self.half_side_m
        deck = np.array([[h, h], [-h, h], [-h, -h], [h, -h]])
        m = np.linalg.inv(self.texture_to_deck("patch", level))
        return deck @ m[:2, :2].T + m[:2, 2]


def _deck_texture(half_side_m: float, half_extent_m: float, texel_m: float,
                  seed: int) -> np.ndarray:
    """Deck grey with smooth and fine low-contrast noise, a touchdown circle and a centreline."""
    cv2 = import_cv2()
    rng = np.random.default_rng(seed)
    n = int(round(2.0 * half_extent_m / texel_m))
    coarse = rng.standard_normal((max(2, n // 32), max(2, n // 32)))
    smooth = cv2.resize(coarse, (n, n), interpolation=cv2.INTER_CUBIC)
    img = DECK_GREY + 7.0 * smooth + 4.0 * rng.standard_normal((n, n))
    deck = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    shift = 4  # cv2 drawing in 1/16 px

    def px(x_m: float) -> int:  # deck coordinate to fixed-point texel coordinate
        return int(round(((x_m + half_extent_m) / texel_m - 0.5) * (1 << shift)))

    width = max(1, int(round(0.4 * half_side_m / texel_m)))
    radius = int(round(10.0 * half_side_m / texel_m * (1 << shift)))
    cv2.circle(deck, (px(0.0), px(0.0)), radius, PAINT, width, cv2.LINE_AA, shift)
    gap = 12.0 * half_side_m
    for x0, x1 in ((gap, half_extent_m), (-half_extent_m, -gap)):
        cv2.line(deck, (px(x0), px(0.0)), (px(x1), px(0.0)), PAINT, width, cv2.LINE_AA, shift)
    return deck


def _sea_beyond(deck: np.ndarray, outline: tuple[float, float, float, float],
                half_extent_m: float, texel_m: float) -> None:
    """Set the texels of ``deck`` (columns along deck x, rows along deck y) whose centres lie
    outside the outline to the sea's grey, in place."""
    x_min, x_max, y_min, y_max = outline
    centres = (np.arange(deck.shape[0]) + 0.5) * texel_m - half_extent_m
    off_x = (centres < x_min) | (centres > x_max)
    off_y = (centres < y_min) | (centres > y_max)
    deck[:, off_x] = SEA
    deck[off_y, :] = SEA


# --- geometry -----------------------------------------------------------------------------------


def deck_frame_from_corners(corners_inertial_m: np.ndarray
                            ) -> tuple[np.ndarray, np.ndarray, float]:
    """Centre, axes and half side of the target square from its four corners.

    Parameters
    ----------
    corners_inertial_m : ndarray, shape (4, 3)
        Corners ``(+h, +h), (-h, +h), (-h, -h), (+h, -h)`` of the deck square (inertial, m).

    Returns
    -------
    centre : ndarray, shape (3,)
        Landing point (inertial, m).
    r_id : ndarray, shape (3, 3)
        Deck axes to inertial axes (columns: deck x, y, z; z down for a level deck).
    half_side : float
        ``h`` (m).
    """
    c = np.asarray(corners_inertial_m, dtype=float)
    centre = c.mean(axis=0)
    ex = (c[0] - c[1]) + (c[3] - c[2])  # 4 h along deck x
    ey = (c[0] - c[3]) + (c[1] - c[2])  # 4 h along deck y
    half_side = 0.125 * (np.linalg.norm(ex) + np.linalg.norm(ey))
    ex = ex / np.linalg.norm(ex)
    ey = ey - (ey @ ex) * ex
    ey = ey / np.linalg.norm(ey)
    return centre, np.column_stack([ex, ey, np.cross(ex, ey)]), float(half_side)


def camera_points(camera_R_ic: np.ndarray, camera_pos_m: np.ndarray,
                  points_inertial_m: np.ndarray) -> np.ndarray:
    """Camera coordinates ``R_ic^T (P - camera_pos)`` (m) of inertial points (k, 3)."""
    r = np.asarray(camera_R_ic, dtype=float)
    return (np.asarray(points_inertial_m, dtype=float) - np.asarray(camera_pos_m, dtype=float)) @ r


def true_corners_px(sensor: SensorModel, camera_R_ic: np.ndarray, camera_pos_m: np.ndarray,
                    corners_inertial_m: np.ndarray) -> np.ndarray:
    """Distorted pixel projection of the four corners, target order, shape (4, 2); NaN for a
    corner behind the camera. The reference of the corner error metrics."""
    return sensor.project(camera_points(camera_R_ic, camera_pos_m, corners_inertial_m))


def plane_homography(sensor: SensorModel, camera_R_ic: np.ndarray, camera_pos_m: np.ndarray,
                     corners_inertial_m: np.ndarray, board: MarkerBoard) -> np.ndarray:
    """Homography (3, 3) from board deck coordinates ``(x, y, 1)`` (m) to undistorted pixels.

    The board's metric layout is scaled to the corners' half side, so the big marker's corners
    land on the given corners whatever ``board.half_side_m``.
    """
    centre, r_id, h = deck_frame_from_corners(corners_inertial_m)
    rel = centre - np.asarray(camera_pos_m, dtype=float)
    return _homography(sensor.camera_matrix, np.asarray(camera_R_ic, dtype=float), r_id, rel,
                       h / board.half_side_m)


def _homography(k: np.ndarray, r_ic: np.ndarray, r_id: np.ndarray, rel: np.ndarray,
                scale: float) -> np.ndarray:
    """``K [s R_ic^T e_x, s R_ic^T e_y, R_ic^T (centre - camera)]``: deck ``(x, y, 1)`` (m,
    board units times ``scale``) to pixels of the camera matrix ``k``."""
    return k @ np.column_stack([scale * (r_ic.T @ r_id[:, 0]), scale * (r_ic.T @ r_id[:, 1]),
                                r_ic.T @ rel])


def blur_displacement_px(sensor: SensorModel, camera_R_ic: np.ndarray, camera_pos_m: np.ndarray,
                         corners_inertial_m: np.ndarray, *, camera_velocity_mps: np.ndarray,
                         camera_omega_radps: np.ndarray | None = None,
                         corners_velocity_mps: np.ndarray | None = None) -> np.ndarray:
    """Mean image displacement of the corners over the exposure ``sensor.exposure_s`` (px, (2,)).

    The corners are projected at ``-/+ exposure / 2`` about the given (mid-exposure) pose with the
    camera moving at ``camera_velocity_mps`` (inertial, m/s) and turning at
    ``camera_omega_radps`` (camera axes, rad/s), the corners at ``corners_velocity_mps``
    ((3,) or (4, 3), inertial, m/s).
    """
    dt = sensor.exposure_s
    if dt == 0.0:
        return np.zeros(2)
    r = np.asarray(camera_R_ic, dtype=float)
    w = np.zeros(3) if camera_omega_radps is None else np.asarray(camera_omega_radps, float)
    vc = np.zeros(3) if corners_velocity_mps is None else np.asarray(corners_velocity_mps, float)
    ends = []
    for sign in (-0.5, 0.5):
        tau = sign * dt
        r_t = r @ _rotvec_matrix(w * tau)
        pos = np.asarray(camera_pos_m, float) + np.asarray(camera_velocity_mps, float) * tau
        ends.append(true_corners_px(sensor, r_t, pos, np.asarray(corners_inertial_m) + vc * tau))
    return (ends[1] - ends[0]).mean(axis=0)


def _rotvec_matrix(v: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector ``v`` (rad), Rodrigues."""
    theta = float(np.linalg.norm(v))
    if theta < 1e-15:
        return np.eye(3)
    k = v / theta
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(theta) * kx + (1.0 - math.cos(theta)) * (kx @ kx)


#: Longest blur (px) a kernel is made for: a faster image motion (a spinning or crashing
#: helicopter) gives a frame blurred this much, which no detector reads.
MAX_BLUR_PX = 64.0


def motion_blur_kernel(displacement_px: np.ndarray) -> np.ndarray | None:
    """Normalised line kernel of the displacement ``d`` (px), centred; ``None`` under 0.5 px;
    at most :data:`MAX_BLUR_PX` long (non-finite: that long).

    The segment ``[-d/2, d/2]`` is sampled every 1/4 px and splatted bilinearly: the kernel is the
    exposure-time average of a point moving at constant speed along ``d``.
    """
    d = np.asarray(displacement_px, dtype=float)
    if not np.all(np.isfinite(d)):  # a corner at or behind the camera: smear it all
        d = np.array([MAX_BLUR_PX, 0.0])
    length = float(np.hypot(d[0], d[1]))
    if length < 0.5:
        return None
    if length > MAX_BLUR_PX:  # far past what any detector reads: cap the kernel's size
        d = d * (MAX_BLUR_PX / length)
        length = MAX_BLUR_PX
    half = int(math.ceil(0.5 * length)) + 1
    k = np.zeros((2 * half + 1, 2 * half + 1))
    for f in np.linspace(-0.5, 0.5, int(math.ceil(4.0 * length)) + 1):
        x, y = half + f * d[0], half + f * d[1]
        x0, y0 = int(math.floor(x)), int(math.floor(y))
        ax, ay = x - x0, y - y0
        k[y0, x0] += (1 - ax) * (1 - ay)
        k[y0, x0 + 1] += ax * (1 - ay)
        k[y0 + 1, x0] += (1 - ax) * ay
        k[y0 + 1, x0 + 1] += ax * ay
    return (k / k.sum()).astype(np.float32)


def noise_table(noise_std: float) -> np.ndarray:
    """Inverse CDF (1, 256) int16 of a Gaussian of std ``noise_std`` (grey levels) quantised to
    integers: entry ``b`` is ``round(sigma' Phi^-1((b + 1/2) / 256))``, ``sigma'`` chosen so the
    256 unrounded values have std ``noise_std``."""
    z = ndtri((np.arange(256) + 0.5) / 256.0)
    z = z / z.std()
    return np.rint(noise_std * z).astype(np.int16).reshape(1, 256)


def _mip_level(h_tex_to_img: np.ndarray, centre_tex: np.ndarray, levels: int,
               texel_px: float) -> int:
    """Pyramid level whose texels cover about ``texel_px`` px at ``centre_tex``: the projected
    level-0 texel ``t0 = sqrt(|det J|)`` (J the homography's Jacobian there) times ``2^L``."""
    x = h_tex_to_img @ np.array([centre_tex[0], centre_tex[1], 1.0])
    if x[2] <= 0.0:
        return 0
    j = (h_tex_to_img[:2, :2] - np.outer(x[:2] / x[2], h_tex_to_img[2, :2])) / x[2]
    t0 = math.sqrt(abs(j[0, 0] * j[1, 1] - j[0, 1] * j[1, 0]))
    if t0 <= 0.0 or t0 >= texel_px:
        return 0
    return int(min(levels - 1, math.floor(math.log2(texel_px / t0))))


def _clip_half_plane(poly: list[tuple[float, float]], g: np.ndarray) -> list[tuple[float, float]]:
    """Part of a convex polygon where ``g . (x, y, 1) <= 0`` (Sutherland-Hodgman, one edge)."""
    out = []
    n = len(poly)
    for i in range(n):
        p, q = poly[i], poly[(i + 1) % n]
        fp = g[0] * p[0] + g[1] * p[1] + g[2]
        fq = g[0] * q[0] + g[1] * q[1] + g[2]
        if fp <= 0.0:
            out.append(p)
        if (fp < 0.0 < fq) or (fq < 0.0 < fp):
            a = fp / (fp - fq)
            out.append((p[0] + a * (q[0] - p[0]), p[1] + a * (q[1] - p[1])))
    return out


class FrameRenderer:
    """Renders frames of one sensor and one board, reusing its buffers (not thread-safe).

    Parameters
    ----------
    sensor : SensorModel
    board : MarkerBoard
    texel_px : float
        Target size of a texel on the image (px) when picking a pyramid level
        (:func:`_mip_level`): texels then cover ``[texel_px / 2, texel_px)`` px, or more close up.
    deck_half_res : bool
        Warp the deck texture at half resolution and upsample it (bilinear): a quarter of the
        work of the costliest step, for a background that carries no measured edge (the marker
        patch, quiet zone included, is always warped at full resolution).
    """

    def __init__(self, sensor: SensorModel, board: MarkerBoard, *, texel_px: float = 1.0,
                 deck_half_res: bool = True):
        self.sensor = sensor
        self.board = board
        self.texel_px = float(texel_px)
        self.deck_half_res = bool(deck_half_res)
        maps = sensor.distortion_maps()
        if maps is None:
            self._canvas_size = sensor.size
            self._offset = (0.0, 0.0)
            self._canvas = None
        else:
            self._canvas_size = maps.canvas_size
            self._offset = maps.canvas_offset
            self._canvas = np.empty(maps.canvas_size[::-1], np.uint8)
        k = sensor.camera_matrix
        k[0, 2] += self._offset[0]
        k[1, 2] += self._offset[1]
        self._k_canvas = k
        if sensor.noise_std > 0.0:
            table = noise_table(sensor.noise_std).astype(np.int32)
            # one byte per pixel picks either a rise or a fall, each a saturating uint8 op
            self._noise_up = np.clip(table, 0, 255).astype(np.uint8)
            self._noise_down = np.clip(-table, 0, 255).astype(np.uint8)
        else:
            self._noise_up = self._noise_down = None
        self._field = sensor.field_mask()  # the image circle's stop, or None
        self._deck_centre = np.linalg.inv(board.texture_to_deck("deck", 0))[:2, 2]
        self._patch_centre = np.linalg.inv(board.texture_to_deck("patch", 0))[:2, 2]

    def render(self, camera_R_ic: np.ndarray, camera_pos_m: np.ndarray,
               corners_inertial_m: np.ndarray, *, rng: np.random.Generator | None = None,
               blur_displacement_px: np.ndarray | None = None) -> np.ndarray:
        """One frame, a new uint8 array (H, W); see :func:`render_frame`. ``rng`` is needed when
        the sensor has noise."""
        if self._noise_up is not None and rng is None:
            raise ValueError("rng: the sensor has pixel noise, give a numpy Generator (or seed)")
        cv2 = import_cv2()
        sensor = self.sensor
        w, h = sensor.size
        maps = sensor.distortion_maps()
        canvas = np.empty((h, w), np.uint8) if maps is None else self._canvas
        centre, r_id, half_side = deck_frame_from_corners(corners_inertial_m)
        r_ic = np.asarray(camera_R_ic, dtype=float)
        rel = centre - np.asarray(camera_pos_m, dtype=float)
        if r_id[:, 2] @ rel <= 0.0:  # camera on or below the deck plane: no deck in sight
            canvas.fill(DARK)
        else:
            h_plane = _homography(self._k_canvas, r_ic, r_id, rel,
                                  half_side / self.board.half_side_m)
            self._draw_plane(cv2, canvas, h_plane)
            self._fill_sky(cv2, canvas, r_ic.T @ r_id[:, 2])
        if maps is None:
            image = canvas
        else:
            image = cv2.remap(canvas, maps.map1, maps.map2, cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_REPLICATE)
        if blur_displacement_px is not None:
            kernel = motion_blur_kernel(blur_displacement_px)
            if kernel is not None:
                cv2.filter2D(image, -1, kernel, dst=image, borderType=cv2.BORDER_REPLICATE)
        if self._field is not None:  # no light beyond the image circle
            cv2.bitwise_and(image, self._field, dst=image)
        if self._noise_up is not None:
            raw = np.frombuffer(rng.bytes(image.size), np.uint8).reshape(image.shape)
            cv2.add(image, cv2.LUT(raw, self._noise_up), dst=image)
            cv2.subtract(image, cv2.LUT(raw, self._noise_down), dst=image)
        return image

    def _draw_plane(self, cv2, canvas: np.ndarray, h_plane: np.ndarray) -> None:
        """Deck texture over the canvas (unless the patch covers it), then the patch into its
        bounding box."""
        board = self.board
        w, h = self._canvas_size
        lp = _mip_level(h_plane @ board.texture_to_deck("patch", 0), self._patch_centre,
                        len(board.patch_levels), self.texel_px)
        h_patch = h_plane @ board.texture_to_deck("patch", lp)
        side = board.patch_levels[lp].shape[0]
        edge = np.array([[-0.5, -0.5, 1.0], [side - 0.5, -0.5, 1.0],
                         [side - 0.5, side - 0.5, 1.0], [-0.5, side - 0.5, 1.0]])
        proj = edge @ h_patch.T
        in_front = bool(np.all(proj[:, 2] > 0.0))
        xy = proj[:, :2] / proj[:, 2:] if in_front else None
        if not (in_front and _covers(xy, w, h)):
            self._draw_deck(cv2, canvas, h_plane)
        if in_front:
            x0 = max(0, int(math.floor(xy[:, 0].min())) - 1)
            y0 = max(0, int(math.floor(xy[:, 1].min())) - 1)
            x1 = min(w, int(math.ceil(xy[:, 0].max())) + 2)
            y1 = min(h, int(math.ceil(xy[:, 1].max())) + 2)
        else:  # partly behind the camera: the whole canvas, the sky fill removes the mirror
            x0, y0, x1, y1 = 0, 0, w, h
        if x1 <= x0 or y1 <= y0:
            return
        to_box = np.array([[1.0, 0.0, -x0], [0.0, 1.0, -y0], [0.0, 0.0, 1.0]])
        cv2.warpPerspective(board.patch_levels[lp], to_box @ h_patch, (x1 - x0, y1 - y0),
                            dst=canvas[y0:y1, x0:x1], flags=cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_TRANSPARENT)

    def _draw_deck(self, cv2, canvas: np.ndarray, h_plane: np.ndarray) -> None:
        """The deck texture over the whole canvas, at half resolution if so set: a half-size
        pixel ``i`` is centred on full-size ``2 i + 1/2`` (as :func:`cv2.resize` has it)."""
        board = self.board
        w, h = self._canvas_size
        if self.deck_half_res:
            hw, hh = (w + 1) // 2, (h + 1) // 2
            to_half = np.array([[0.5, 0.0, -0.25], [0.0, 0.5, -0.25], [0.0, 0.0, 1.0]])
            h_half = to_half @ h_plane
            lv = _mip_level(h_half @ board.texture_to_deck("deck", 0), self._deck_centre,
                            len(board.deck_levels), self.texel_px)
            half = self._warp_deck(cv2, board.deck_levels[lv],
                                   h_half @ board.texture_to_deck("deck", lv), h_half, hw, hh)
            if 2 * hw == w and 2 * hh == h:
                cv2.resize(half, (w, h), dst=canvas, interpolation=cv2.INTER_LINEAR)
            else:  # odd size: upsample to even, keep the top-left part (same pixel centres)
                canvas[:] = cv2.resize(half, (2 * hw, 2 * hh),
                                       interpolation=cv2.INTER_LINEAR)[:h, :w]
            return
        lv = _mip_level(h_plane @ board.texture_to_deck("deck", 0), self._deck_centre,
                        len(board.deck_levels), self.texel_px)
        canvas[:] = self._warp_deck(cv2, board.deck_levels[lv],
                                    h_plane @ board.texture_to_deck("deck", lv), h_plane, w, h)

    def _warp_deck(self, cv2, texture: np.ndarray, h_tex: np.ndarray, h_deck: np.ndarray,
                   w: int, h: int) -> np.ndarray:
        """The deck of ``w`` x ``h`` px: the texture through ``h_tex`` (texture to image), the
        sea beyond it; with an outline (``board.deck_outline_m``), first the sea, then the
        outline in deck grey through ``h_deck`` (deck metres to image), then the texture over
        it."""
        outline = self.board.deck_outline_m
        if outline is None:
            return cv2.warpPerspective(texture, h_tex, (w, h), flags=cv2.INTER_LINEAR,
                                       borderMode=cv2.BORDER_CONSTANT, borderValue=SEA)
        out = np.full((h, w), SEA, np.uint8)
        polygon = _outline_in_image(outline, h_deck, w, h)
        if polygon is not None:
            cv2.fillConvexPoly(out, np.round(polygon * 16.0).astype(np.int32), DECK_GREY,
                               cv2.LINE_AA, 4)
        cv2.warpPerspective(texture, h_tex, (w, h), dst=out, flags=cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_TRANSPARENT)
        return out

    def _fill_sky(self, cv2, canvas: np.ndarray, n_c: np.ndarray) -> None:
        """Fill the pixels whose rays do not meet the deck plane in front of the camera.

        A canvas pixel ``p`` has the ray ``K'^-1 p``; it meets the plane (normal ``n_c`` = deck z
        in camera axes, pointing away from a camera above it) in front iff ``n_c . K'^-1 p > 0``,
        a half-plane of the canvas bounded by the horizon ``g = K'^-T n_c``.
        """
        w, h = self._canvas_size
        g = -np.linalg.solve(self._k_canvas.T, n_c)  # sky where g . p >= 0
        box = [(-0.5, -0.5), (w - 0.5, -0.5), (w - 0.5, h - 0.5), (-0.5, h - 0.5)]
        if all(g[0] * x + g[1] * y + g[2] < 0.0 for x, y in box):
            return
        sky = _clip_half_plane(box, -g)  # where -g . p <= 0
        if len(sky) >= 3:
            pts = np.round(np.array(sky) * 16.0).astype(np.int32)
            cv2.fillConvexPoly(canvas, pts, SKY, cv2.LINE_8, 4)


#: Nearest depth (m, in the deck homography's units) of the deck outline drawn: the part of
#: the deck nearer the camera's plane is cut off (it projects far beyond any image).
_NEAR_DEPTH = 0.05


def _outline_in_image(outline: tuple[float, float, float, float], h_deck: np.ndarray, w: int,
                      h: int) -> np.ndarray | None:
    """Image polygon (k, 2) of the deck outline ``(x_min, x_max, y_min, y_max)`` through the
    homography ``h_deck`` (deck metres to pixels, third row: the depth): its part at least
    :data:`_NEAR_DEPTH` in front of the camera, clipped to a box of three images around the
    image (convex, so one fill draws it); ``None`` when none of it is there."""
    x_min, x_max, y_min, y_max = outline
    poly = [(x_min, y_min), (x_max, y_min), (x_max, y_max), (x_min, y_max)]
    depth = h_deck[2]
    poly = _clip_half_plane(poly, np.array([-depth[0], -depth[1], _NEAR_DEPTH - depth[2]]))
    if len(poly) < 3:
        return None
    pts = np.array([[x, y, 1.0] for x, y in poly]) @ h_deck.T
    image = [(float(px / pz), float(py / pz)) for px, py, pz in pts]
    for g in ((-1.0, 0.0, -w), (1.0, 0.0, -2.0 * w), (0.0, -1.0, -h), (0.0, 1.0, -2.0 * h)):
        image = _clip_half_plane(image, np.array(g))  # x >= -w, x <= 2 w, y >= -h, y <= 2 h
        if len(image) < 3:
            return None
    return np.array(image)


def _covers(quad: np.ndarray, w: int, h: int) -> bool:
    """Whether the convex quadrilateral (4, 2), in either winding, contains the whole canvas."""
    box = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5]])
    e = quad[[1, 2, 3, 0]] - quad  # edges
    rel = box[:, None, :] - quad[None, :, :]  # (4 box corners, 4 edges, 2)
    cross = e[None, :, 0] * rel[..., 1] - e[None, :, 1] * rel[..., 0]
    return bool(np.all(cross > 0.0) or np.all(cross < 0.0))


def render_frame(sensor: SensorModel, board: MarkerBoard, camera_R_ic: np.ndarray,
                 camera_pos_m: np.ndarray, corners_inertial_m: np.ndarray, *,
                 rng: np.random.Generator | None = None, seed: int | None = None,
                 blur_displacement_px: np.ndarray | None = None) -> np.ndarray:
    """Render one grey frame of the target seen by ``sensor``.

    Parameters
    ----------
    sensor : SensorModel
    board : MarkerBoard
    camera_R_ic : ndarray, shape (3, 3)
        Camera axes to inertial axes.
    camera_pos_m : ndarray, shape (3,)
        Camera centre (inertial, m).
    corners_inertial_m : ndarray, shape (4, 3)
        Target corners, target order (inertial, m); they set the deck plane.
    rng, seed
        Noise source: a Generator, or a seed for a fresh one (one is needed with noise).
    blur_displacement_px : ndarray, shape (2,), optional
        Image displacement over the exposure (px), e.g. :func:`blur_displacement_px`.

    Returns
    -------
    ndarray, uint8, shape (H, W)

    Notes
    -----
    Builds a :class:`FrameRenderer` each call; a loop should keep one.
    """
    if rng is None and seed is not None:
        rng = np.random.default_rng(seed)
    return FrameRenderer(sensor, board).render(camera_R_ic, camera_pos_m, corners_inertial_m,
                                               rng=rng, blur_displacement_px=blur_displacement_px)
