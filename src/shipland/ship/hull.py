"""A parametric ship hull of principal dimensions, its closed-form hydrostatics and its panel
mesh for a boundary-element solver (:mod:`shipland.ship.bem`).

The hull is a generalised Wigley hull: the half-breadth at ``x`` (forward of amidships) and
``z`` (up from the waterline, ``-T <= z <= 0``) is

    y(x, z) = B / 2 (1 - |2 x / L|^p) (1 - |z / T|^q),

so every waterline is the same curve scaled by the section's breadth, and every section the
same curve scaled by the waterline's breadth. Its form coefficients are closed forms of the
exponents: the waterplane coefficient ``C_wp = p / (p + 1)``, the midship section coefficient
``C_m = q / (q + 1)`` and the block coefficient ``C_b = C_wp C_m``. Given the block coefficient
alone, ``p = q = sqrt(C_b) / (1 - sqrt(C_b))``; given also the midship coefficient, ``q``
follows from it and ``p`` from ``C_b / C_m``. ``p = q = 2`` with ``L / B = 10`` is Wigley's
benchmark hull. The hull is symmetric fore and aft, so its centre of buoyancy lies amidships.

Closed forms (``V = C_b L B T``; ``J_3 = int_0^1 (1 - u^p)^3 du``):

* centre of buoyancy ``z_B = -T (q + 1) / (2 (q + 2))`` (below the waterline);
* waterplane area ``A_wp = C_wp L B``;
* transverse metacentric radius ``BM_T = J_3 L B^3 / (12 V)``, with
  ``J_3 = 1 - 3 / (p + 1) + 3 / (2 p + 1) - 1 / (3 p + 1)``;
* longitudinal metacentric radius ``BM_L = B L^3 (1/3 - 1/(p + 3)) / (4 V)``.

Axes of the mesh (those of the solver): x forward, y to port, z up, origin on the waterline
amidships. :meth:`ParametricHull.half_mesh` gives the port half (``y >= 0``), quadrilateral
panels on a grid in ``2 x / L`` (cosine-spaced, finer at the sharp ends) and ``z / T``
(uniform), with normals out of the hull; the starboard half is its mirror image in ``y = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ParametricHull:
    """A generalised Wigley hull (module docstring): length, beam and draught at the waterline
    (m), block coefficient and, optionally, midship section coefficient (None: ``p = q``).
    Out-of-range values raise ``ValueError`` naming the field."""

    length_m: float = 120.0
    beam_m: float = 14.5
    draught_m: float = 4.5
    block_coefficient: float = 0.46
    midship_coefficient: float | None = None

    def __post_init__(self) -> None:
        for name, low, high in (("length_m", 1.0, 500.0), ("beam_m", 0.1, 100.0),
                                ("draught_m", 0.05, 40.0)):
            value = getattr(self, name)
            if not (math.isfinite(value) and low <= value <= high):
                raise ValueError(f"{name}: must be in [{low:g}, {high:g}] m (got {value:g})")
        cb = self.block_coefficient
        if not (math.isfinite(cb) and 0.2 <= cb <= 0.9):
            raise ValueError(f"block_coefficient: must be in [0.2, 0.9] (got {cb:g})")
        cm = self.midship_coefficient
        if cm is not None and not (math.isfinite(cm) and cb / 0.95 <= cm <= 0.98):
            raise ValueError(f"midship_coefficient: must be in [block_coefficient / 0.95, "
                             f"0.98] = [{cb / 0.95:.3f}, 0.98] (got {cm:g})")

    @property
    def exponents(self) -> tuple[float, float]:
        """``(p, q)``: the exponents of the waterlines and the sections."""
        cm = (math.sqrt(self.block_coefficient) if self.midship_coefficient is None
              else self.midship_coefficient)
        cwp = self.block_coefficient / cm
        return cwp / (1.0 - cwp), cm / (1.0 - cm)

    @property
    def waterplane_coefficient(self) -> float:
        p, _ = self.exponents
        return p / (p + 1.0)

    @property
    def displaced_volume_m3(self) -> float:
        """``V = C_b L B T`` (m^3)."""
        return self.block_coefficient * self.length_m * self.beam_m * self.draught_m

    @property
    def waterplane_area_m2(self) -> float:
        """``A_wp = C_wp L B`` (m^2)."""
        return self.waterplane_coefficient * self.length_m * self.beam_m

    @property
    def centre_of_buoyancy_z_m(self) -> float:
        """Height of the centre of buoyancy above the waterline (m; negative)."""
        _, q = self.exponents
        return -self.draught_m * (q + 1.0) / (2.0 * (q + 2.0))

    @property
    def transverse_metacentric_radius_m(self) -> float:
        """``BM_T = I_T / V`` (m)."""
        p, _ = self.exponents
        j3 = 1.0 - 3.0 / (p + 1.0) + 3.0 / (2.0 * p + 1.0) - 1.0 / (3.0 * p + 1.0)
        return j3 * self.length_m * self.beam_m**3 / (12.0 * self.displaced_volume_m3)

    @property
    def longitudinal_metacentric_radius_m(self) -> float:
        """``BM_L = I_L / V`` (m)."""
        p, _ = self.exponents
        i_l = self.beam_m * self.length_m**3 * (1.0 / 3.0 - 1.0 / (p + 3.0)) / 4.0
        return i_l / self.displaced_volume_m3

    def keel_to_metacentre_m(self) -> float:
        """``KM_T = KB + BM_T`` (m above the keel)."""
        return self.draught_m + self.centre_of_buoyancy_z_m + self.transverse_metacentric_radius_m

    def half_breadth(self, x_m: np.ndarray, z_m: np.ndarray) -> np.ndarray:
        """Half-breadth ``y(x, z)`` (m) at ``x`` forward of amidships and ``z`` up from the
        waterline (m); zero outside the hull."""
        p, q = self.exponents
        xi = np.clip(np.abs(2.0 * np.asarray(x_m, dtype=np.float64) / self.length_m), 0.0, 1.0)
        zeta = np.clip(-np.asarray(z_m, dtype=np.float64) / self.draught_m, 0.0, 1.0)
        return 0.5 * self.beam_m * (1.0 - xi**p) * (1.0 - zeta**q)

    def grid_for(self, n_panels: int) -> tuple[int, int]:
        """Panels along the length and down the depth of each half for about ``n_panels`` on
        the whole hull, with panels about as long as they are deep amidships."""
        if not 20 <= n_panels <= 50_000:
            raise ValueError(f"n_panels: must be in [20, 50000] (got {n_panels})")
        zeta = np.linspace(0.0, 1.0, 201)
        y = self.half_breadth(np.zeros_like(zeta), -zeta * self.draught_m)
        girth = float(np.sum(np.hypot(np.diff(y), np.diff(zeta) * self.draught_m)))
        n_depth = max(2, round(math.sqrt(0.5 * n_panels * girth / self.length_m)))
        n_length = max(4, round(0.5 * n_panels / n_depth))
        return n_length, n_depth

    def half_mesh(self, n_panels: int = 1000) -> tuple[np.ndarray, np.ndarray]:
        """Vertices (n, 3) (m; x forward, y to port, z up) and quadrilateral faces (m, 4)
        (vertex indices, normals out of the hull) of the port half (module docstring); the
        whole hull has ``2 m`` panels, ``m`` as :meth:`grid_for` gives it."""
        n_length, n_depth = self.grid_for(n_panels)
        xi = -np.cos(np.linspace(0.0, math.pi, n_length + 1))
        zeta = np.linspace(0.0, 1.0, n_depth + 1)
        x = np.repeat(xi * 0.5 * self.length_m, n_depth + 1)
        z = np.tile(-zeta * self.draught_m, n_length + 1)
        vertices = np.stack([x, self.half_breadth(x, z), z], axis=1)
        index = np.arange(vertices.shape[0]).reshape(n_length + 1, n_depth + 1)
        faces = np.stack([index[:-1, :-1], index[1:, :-1], index[1:, 1:], index[:-1, 1:]],
                         axis=-1).reshape(-1, 4)
        return vertices, faces
