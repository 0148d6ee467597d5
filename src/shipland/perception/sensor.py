"""Pixel sensor behind the metric image plane: intrinsics, radial distortion, exposure, noise.

The rest of :mod:`shipland.vision` works on a metric image plane: ``u = lambda x_c / z_c``,
``n = lambda y_c / z_c`` (m) with the focal length ``lambda`` (m) and camera axes ``x_c`` (image
right), ``y_c`` (image down), ``z_c`` (optical axis, towards the scene). A :class:`SensorModel`
turns this plane into pixels.

Pixel convention (OpenCV's)
---------------------------
Pixel ``(col, row)`` has its centre at the continuous coordinate ``(col, row)``: the top-left
pixel covers ``[-0.5, 0.5] x [-0.5, 0.5]``. Column ``x_px`` grows with ``u``, row ``y_px`` with
``n``. The default principal point is the image centre, ``((W - 1) / 2, (H - 1) / 2)``, so the
optical axis passes between the middle pixels of an even-sized image.

Lens model
----------
OpenCV's radial model with ``k1, k2`` (``p1 = p2 = k3 = 0``): the normalised undistorted point
``(x, y) = (x_c / z_c, y_c / z_c)`` goes to ``(x, y) (1 + k1 r^2 + k2 r^4)``, ``r^2 = x^2 + y^2``,
then to pixels with the camera matrix ``K``. With ``k1 = k2 = 0`` the metric plane and the pixel
plane are related by the pixel pitch ``lambda / f_px`` (m per pixel).

Rendering with distortion (:mod:`shipland.perception.render`) draws the undistorted image on a
*canvas* large enough to cover every distorted pixel's undistorted position, then resamples it
with :func:`cv2.remap`; the maps are computed once, in :meth:`SensorModel.distortion_maps`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: Iteration criteria of the point undistortion: to convergence, not OpenCV's fixed 5 steps.
UNDISTORT_CRITERIA = (3, 50, 1e-12)  # cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS


def import_cv2():
    """OpenCV, imported on first use so that ``shipland`` itself does not need it.

    Raises
    ------
    ImportError
        When OpenCV is not installed, naming the extra to install.
    """
    try:
        import cv2
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("rendered perception needs OpenCV: pip install 'shipland[vision]'"
                          ) from exc
    return cv2


@dataclass(frozen=True)
class DistortionMaps:
    """Maps of :func:`cv2.remap` from the undistorted canvas to the distorted image.

    Attributes
    ----------
    map1, map2 : ndarray
        Fixed-point maps (``CV_16SC2`` and ``CV_16UC1``, 1/32 px) giving, for each distorted image
        pixel, its position on the canvas.
    canvas_size : (int, int)
        Canvas width and height (px).
    canvas_offset : (float, float)
        Canvas coordinate of the undistorted image's pixel ``(0, 0)``: canvas = undistorted +
        offset (px).
    """

    map1: np.ndarray
    map2: np.ndarray
    canvas_size: tuple[int, int]
    canvas_offset: tuple[float, float]


@dataclass(frozen=True)
class SensorModel:
    """A pixel sensor: size, intrinsics, radial distortion, exposure and noise.

    Parameters
    ----------
    width_px, height_px : int
        Image size (px).
    hfov_deg : float
        Horizontal field of view (deg) of the undistorted pinhole; sets the focal length in pixels
        ``f_px = (W / 2) / tan(hfov / 2)`` unless ``focal_px`` is given.
    focal_px : float or None
        Focal length (px, square pixels); overrides ``hfov_deg``.
    cx_px, cy_px : float or None
        Principal point (px, pixel-centre convention); ``None``: the image centre.
    k1, k2 : float
        Radial distortion coefficients (OpenCV model, dimensionless).
    exposure_s : float
        Exposure time (s); the image motion over it blurs the frame
        (:func:`shipland.perception.render.blur_displacement_px`).
    noise_std : float
        Standard deviation of the pixel noise (grey levels).
    circle_radius_px : float or None
        Radius (px) of an image circle about the principal point, on the undistorted image: a
        circular field stop (the circular field of view of a body-fixed camera,
        ``camera.fov_radius_m``). No light reaches the sensor beyond it, and a point there is out
        of view (:meth:`in_view`). ``None``: the whole rectangle sees.
    """

    width_px: int = 640
    height_px: int = 480
    hfov_deg: float = 70.0
    focal_px: float | None = None
    cx_px: float | None = None
    cy_px: float | None = None
    k1: float = 0.0
    k2: float = 0.0
    exposure_s: float = 0.0
    noise_std: float = 2.0
    circle_radius_px: float | None = None
    _maps: DistortionMaps | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.width_px < 16 or self.height_px < 16:
            raise ValueError("width_px, height_px: at least 16 px")
        if self.focal_px is None and not 1.0 < self.hfov_deg < 170.0:
            raise ValueError("hfov_deg: between 1 and 170 deg")
        if self.focal_px is not None and self.focal_px <= 0.0:
            raise ValueError("focal_px: must be positive")
        if self.exposure_s < 0.0 or self.noise_std < 0.0:
            raise ValueError("exposure_s, noise_std: must be non-negative")
        if self.circle_radius_px is not None and not self.circle_radius_px > 0.0:
            raise ValueError("circle_radius_px: must be positive")
        if self.has_distortion:
            object.__setattr__(self, "_maps", _distortion_maps(self))

    # --- intrinsics -------------------------------------------------------------------------

    @property
    def f_px(self) -> float:
        """Focal length (px)."""
        if self.focal_px is not None:
            return float(self.focal_px)
        return 0.5 * self.width_px / math.tan(math.radians(0.5 * self.hfov_deg))

    @property
    def principal_point_px(self) -> tuple[float, float]:
        """``(cx, cy)`` (px, pixel-centre convention)."""
        cx = 0.5 * (self.width_px - 1) if self.cx_px is None else float(self.cx_px)
        cy = 0.5 * (self.height_px - 1) if self.cy_px is None else float(self.cy_px)
        return cx, cy

    @property
    def size(self) -> tuple[int, int]:
        """``(width, height)`` (px), OpenCV's order."""
        return self.width_px, self.height_px

    @property
    def camera_matrix(self) -> np.ndarray:
        """``K`` (3, 3): normalised coordinates to pixels."""
        cx, cy = self.principal_point_px
        f = self.f_px
        return np.array([[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]])

    @property
    def dist_coeffs(self) -> np.ndarray:
        """OpenCV's ``(k1, k2, p1, p2, k3)``."""
        return np.array([self.k1, self.k2, 0.0, 0.0, 0.0])

    @property
    def has_distortion(self) -> bool:
        return self.k1 != 0.0 or self.k2 != 0.0

    def distortion_maps(self) -> DistortionMaps | None:
        """The remap maps of a distorting lens (computed at construction), ``None`` without."""
        return self._maps

    def in_view(self, pixels: np.ndarray, margin_px: float = 0.0) -> bool:
        """Whether every point (k, 2) (distorted pixels) is finite and at least ``margin_px``
        inside the image: the rectangle's border (pixel-centre coordinates) and, with an image
        circle, its rim (on the undistorted image)."""
        p = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
        w, h = self.size
        if not (np.all(np.isfinite(p)) and p[:, 0].min() >= margin_px
                and p[:, 1].min() >= margin_px and p[:, 0].max() <= w - 1 - margin_px
                and p[:, 1].max() <= h - 1 - margin_px):
            return False
        if self.circle_radius_px is None:
            return True
        radius = np.hypot(*self.undistort_pixels(p).T) * self.f_px
        return bool(radius.max() <= self.circle_radius_px - margin_px)

    def field_mask(self) -> np.ndarray | None:
        """uint8 (H, W): 255 where the image circle lets light through, 0 beyond it (``None``
        without a circle)."""
        if self.circle_radius_px is None:
            return None
        w, h = self.size
        cols, rows = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
        grid = np.stack([cols.ravel(), rows.ravel()], axis=-1)
        radius = np.hypot(*self.undistort_pixels(grid).T) * self.f_px
        return np.where(radius <= self.circle_radius_px, 255, 0).astype(np.uint8).reshape(h, w)

    def pixel_pitch_m(self, focal_length_m: float) -> float:
        """Size of a pixel on the metric image plane (m) for the metric focal length (m)."""
        return focal_length_m / self.f_px

    # --- conversions ------------------------------------------------------------------------

    def metric_to_pixel(self, u_m: np.ndarray, n_m: np.ndarray,
                        focal_length_m: float) -> np.ndarray:
        """Metric image-plane coordinates (m) to undistorted pixels.

        Returns
        -------
        ndarray, shape (..., 2)
            ``(x_px, y_px) = (cx + u f_px / lambda, cy + n f_px / lambda)``.
        """
        s = self.f_px / focal_length_m
        cx, cy = self.principal_point_px
        return np.stack([cx + np.asarray(u_m) * s, cy + np.asarray(n_m) * s], axis=-1)

    def pixel_to_metric(self, pixels: np.ndarray, focal_length_m: float) -> np.ndarray:
        """Undistorted pixels (..., 2) to metric image-plane coordinates ``(u, n)`` (m)."""
        return self.pixel_to_normalised(pixels) * focal_length_m

    def pixel_to_normalised(self, pixels: np.ndarray) -> np.ndarray:
        """Undistorted pixels (..., 2) to normalised coordinates ``(x_c / z_c, y_c / z_c)``."""
        p = np.asarray(pixels, dtype=float)
        cx, cy = self.principal_point_px
        return np.stack([(p[..., 0] - cx) / self.f_px, (p[..., 1] - cy) / self.f_px], axis=-1)

    def normalised_to_pixel(self, normalised: np.ndarray, *, distort: bool = True) -> np.ndarray:
        """Normalised undistorted coordinates (..., 2) to pixels, through the lens by default."""
        q = np.asarray(normalised, dtype=float)
        if distort:
            q = self.distort_normalised(q)
        cx, cy = self.principal_point_px
        return np.stack([cx + self.f_px * q[..., 0], cy + self.f_px * q[..., 1]], axis=-1)

    def distort_normalised(self, normalised: np.ndarray) -> np.ndarray:
        """The radial model: ``q (1 + k1 r^2 + k2 r^4)`` for normalised ``q`` (..., 2)."""
        q = np.asarray(normalised, dtype=float)
        r2 = q[..., 0] ** 2 + q[..., 1] ** 2
        return q * (1.0 + self.k1 * r2 + self.k2 * r2 * r2)[..., None]

    def undistort_pixels(self, pixels: np.ndarray) -> np.ndarray:
        """Distorted pixels (k, 2) to normalised undistorted coordinates (k, 2), iterated to
        convergence (:data:`UNDISTORT_CRITERIA`)."""
        p = np.asarray(pixels, dtype=np.float64).reshape(-1, 1, 2)
        if not self.has_distortion:
            return self.pixel_to_normalised(p.reshape(-1, 2))
        cv2 = import_cv2()
        out = cv2.undistortPoints(p, self.camera_matrix, self.dist_coeffs,
                                  criteria=UNDISTORT_CRITERIA)
        return out.reshape(-1, 2)

    def project(self, points_camera_m: np.ndarray) -> np.ndarray:
        """Distorted pixel projection of camera-frame points (k, 3) (m); NaN behind the camera."""
        pc = np.asarray(points_camera_m, dtype=float)
        z = pc[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            q = pc[..., :2] / z[..., None]
        q[z <= 0.0] = np.nan
        return self.normalised_to_pixel(q)


def _distortion_maps(sensor: SensorModel) -> DistortionMaps:
    """For each distorted pixel its undistorted position, shifted onto a canvas that holds them
    all with a 2 px margin (bilinear sampling needs the neighbours)."""
    cv2 = import_cv2()
    w, h = sensor.size
    cols, rows = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    grid = np.stack([cols.ravel(), rows.ravel()], axis=-1)
    und = sensor.normalised_to_pixel(sensor.undistort_pixels(grid), distort=False)
    lo = np.floor(und.min(axis=0)) - 2.0
    hi = np.ceil(und.max(axis=0)) + 2.0
    offset = (-float(lo[0]), -float(lo[1]))
    size = (int(hi[0] - lo[0]) + 1, int(hi[1] - lo[1]) + 1)
    mapx = (und[:, 0] + offset[0]).reshape(h, w).astype(np.float32)
    mapy = (und[:, 1] + offset[1]).reshape(h, w).astype(np.float32)
    map1, map2 = cv2.convertMaps(mapx, mapy, cv2.CV_16SC2)
    return DistortionMaps(map1, map2, size, offset)
