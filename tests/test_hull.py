"""The parametric hull: its closed-form hydrostatics against numerical quadrature of its own
half-breadth, and its panel mesh against both (no solver needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from shipland.ship.hull import ParametricHull

HULLS = [ParametricHull(), ParametricHull(100.0, 10.0, 6.25, 4.0 / 9.0),  # Wigley's L/B, p = q = 2
         ParametricHull(120.0, 14.5, 4.5, 0.50, midship_coefficient=0.80)]


def _quadrature(hull: ParametricHull) -> dict[str, float]:
    """Volume, centre of buoyancy, waterplane area and metacentric radii by integrating the
    half-breadth numerically (scipy), not by the closed forms."""
    half_l, t = 0.5 * hull.length_m, hull.draught_m

    def y(x, z):
        return float(hull.half_breadth(np.array(x), np.array(z)))

    def area(fn):  # fn(x, z) over the hull's centreplane: x inner, z outer
        return integrate.dblquad(fn, -t, 0.0, -half_l, half_l, epsabs=1e-6, epsrel=1e-10)[0]

    volume = 2.0 * area(lambda x, z: y(x, z))
    moment_z = 2.0 * area(lambda x, z: z * y(x, z))
    waterline = [integrate.quad(lambda x, n=n: y(x, 0.0) ** n, -half_l, half_l,
                                epsrel=1e-12)[0] for n in (1, 3)]
    i_l = 2.0 * integrate.quad(lambda x: x * x * y(x, 0.0), -half_l, half_l, epsrel=1e-12)[0]
    return {"volume": volume, "z_b": moment_z / volume, "a_wp": 2.0 * waterline[0],
            "bm_t": 2.0 / 3.0 * waterline[1] / volume, "bm_l": i_l / volume}


@pytest.mark.parametrize("hull", HULLS)
def test_closed_form_hydrostatics_match_quadrature(hull):
    q = _quadrature(hull)
    assert hull.displaced_volume_m3 == pytest.approx(q["volume"], rel=1e-7)
    assert hull.centre_of_buoyancy_z_m == pytest.approx(q["z_b"], rel=1e-7)
    assert hull.waterplane_area_m2 == pytest.approx(q["a_wp"], rel=1e-9)
    assert hull.transverse_metacentric_radius_m == pytest.approx(q["bm_t"], rel=1e-9)
    assert hull.longitudinal_metacentric_radius_m == pytest.approx(q["bm_l"], rel=1e-9)
    cm = hull.midship_coefficient or math.sqrt(hull.block_coefficient)
    assert hull.waterplane_coefficient * cm == pytest.approx(hull.block_coefficient, rel=1e-12)


def test_wigley_hull_has_the_published_block_coefficient():
    """p = q = 2 is Wigley's hull, block coefficient 4/9 (0.444)."""
    p, q = HULLS[1].exponents
    assert (p, q) == pytest.approx((2.0, 2.0), rel=1e-12)


def _panel_geometry(vertices, faces):
    quads = vertices[faces]  # (m, 4, 3)
    normal = 0.5 * np.cross(quads[:, 2] - quads[:, 0], quads[:, 3] - quads[:, 1])
    return quads.mean(axis=1), normal  # centre, normal times area


@pytest.mark.parametrize("hull", HULLS)
def test_the_mesh_encloses_the_hull_with_outward_normals(hull):
    vertices, faces = hull.half_mesh(20_000)
    centre, normal = _panel_geometry(vertices, faces)
    assert np.all(vertices[:, 1] >= 0.0) and np.all(vertices[:, 2] <= 0.0)
    assert np.all(normal[:, 1] >= -1e-12)  # the port half faces port
    # Gauss: V = integral of z n_z over the wetted surface (the waterplane has z = 0), twice
    volume = 2.0 * float(np.sum(centre[:, 2] * normal[:, 2]))
    assert volume == pytest.approx(hull.displaced_volume_m3, rel=2e-3)
    z_b = 2.0 * float(np.sum(0.5 * centre[:, 2] ** 2 * normal[:, 2])) / volume
    assert z_b == pytest.approx(hull.centre_of_buoyancy_z_m, rel=3e-3)
    on_waterline = vertices[vertices[:, 2] == 0.0]
    order = np.argsort(on_waterline[:, 0])
    area = 2.0 * np.trapezoid(on_waterline[order, 1], on_waterline[order, 0])
    assert area == pytest.approx(hull.waterplane_area_m2, rel=2e-3)


def test_panel_count_follows_the_request():
    for n in (300, 1000, 2000):
        n_length, n_depth = ParametricHull().grid_for(n)
        assert abs(2 * n_length * n_depth - n) <= 0.05 * n
    vertices, faces = ParametricHull().half_mesh(1000)
    assert faces.shape[1] == 4 and faces.max() < vertices.shape[0]


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"length_m": 0.0}, r"length_m: must be in \[1, 500\] m"),
    ({"beam_m": float("nan")}, "beam_m: must be in"),
    ({"block_coefficient": 1.2}, r"block_coefficient: must be in \[0.2, 0.9\]"),
    ({"block_coefficient": 0.5, "midship_coefficient": 0.45}, "midship_coefficient: must be in"),
])
def test_bad_dimensions_name_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ParametricHull(**kwargs)
    with pytest.raises(ValueError, match=r"n_panels: must be in \[20, 50000\]"):
        ParametricHull().grid_for(10)
