"""The boundary-element solver behind ``shipland rao`` against what no one here wrote: Hulme's
(1982) floating hemisphere, closed forms (a heaving hemisphere at infinite frequency, a surging
one at zero frequency, the Haskind relation, a box barge's hydrostatics), and the frigate
hull's roll peak at the roll period of its metacentric height.

Needs the ``hydro`` extra (Capytaine); skipped, saying so, without it."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

cpt = pytest.importorskip("capytaine", reason="the hydro extra (Capytaine) is not installed")

from shipland.ship.bem import (  # noqa: E402
    FRIGATE_HULL,
    FRIGATE_MASS,
    FRIGATE_SETTINGS,
    HEAVE,
    PITCH,
    ROLL,
    MassProperties,
    RAOSettings,
    file_mesh,
    hydrodynamics,
    motion_raos,
    parametric_mesh,
)
from shipland.ship.spectra import GRAVITY_MPS2  # noqa: E402

RHO = 1025.0
ROOT = Path(__file__).resolve().parents[1]

#: Hulme (1982), J. Fluid Mech. 121, 443-463, Table 2: the surging hemisphere's added mass
#: A11 / (rho 2/3 pi a^3) and damping B11 / (rho 2/3 pi a^3 omega) at K = omega^2 a / g
#: (the last added mass: K -> infinity).
HULME_SURGE_K = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0,
                 2.5, 3.0, 3.4, 4.0, 4.5, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, math.inf)
HULME_SURGE_A = (0.5223, 0.5515, 0.5848, 0.6175, 0.6439, 0.6586, 0.6682, 0.6421, 0.6127,
                 0.5740, 0.4860, 0.4038, 0.3371, 0.2866, 0.2493, 0.1961, 0.1720, 0.1634,
                 0.1620, 0.1641, 0.1679, 0.1772, 0.1865, 0.1949, 0.2022, 0.2085, 0.2732)
HULME_SURGE_B = (0.0010, 0.0082, 0.0255, 0.0557, 0.0987, 0.1516, 0.2092, 0.2653, 0.3145,
                 0.3535, 0.3978, 0.4060)  # K = 0.1 .. 1.4


def _hemisphere_coefficients(resolution, ks, dof, *, lid=False):
    """Added mass and damping of a floating hemisphere of unit radius (Hulme's scaling) at
    ``ks``, on Capytaine's axisymmetric sphere mesh of ``resolution`` (``lid``: with a disk on
    the waterplane that removes the irregular frequencies, which costs the axial symmetry)."""
    mesh = cpt.mesh_sphere(radius=1.0, resolution=resolution, axial_symmetry=True)
    disk = cpt.mesh_disk(radius=1.0, normal=(0.0, 0.0, -1.0), axial_symmetry=True,
                         resolution=(resolution[0] // 2, resolution[1])) if lid else None
    body = cpt.FloatingBody(mesh=mesh.immersed_part(), lid_mesh=disk,
                            dofs=cpt.rigid_body_dofs(rotation_center=(0.0, 0.0, 0.0)),
                            center_of_mass=(0.0, 0.0, 0.0))
    solver = cpt.BEMSolver()
    volume = 2.0 / 3.0 * math.pi
    added, damping = [], []
    for k in ks:
        omega = math.sqrt(k * GRAVITY_MPS2) if math.isfinite(k) else math.inf
        result = solver.solve(cpt.RadiationProblem(body=body, radiating_dof=dof, omega=omega,
                                                   rho=RHO, g=GRAVITY_MPS2))
        added.append(float(result.added_mass[dof]) / (RHO * volume))
        damping.append(float(result.radiation_damping[dof]) / (RHO * volume * omega)
                       if math.isfinite(omega) and omega > 0.0 else 0.0)
    return np.array(added), np.array(damping)


def _richardson(ks, dof, *, lid=False):
    """The coefficients extrapolated to zero panel size from two meshes, the second with
    panels half as large (the panel method converges linearly in the panel size), and the
    finer mesh's own."""
    coarse = _hemisphere_coefficients((20, 40), ks, dof, lid=lid)
    fine = _hemisphere_coefficients((40, 80), ks, dof, lid=lid)
    return tuple(2.0 * f - c for c, f in zip(coarse, fine, strict=True)), fine


#: Hulme's wave numbers below the hemisphere's first irregular frequency (K near 4), where a
#: solution without a lid is sound, and infinity.
BELOW_IRREGULAR = [i for i, k in enumerate(HULME_SURGE_K) if k <= 3.0 or math.isinf(k)]


def test_hemisphere_in_surge_matches_hulme():
    """Within 1.5 % (the largest gap, 1.1 %, at Hulme's peak K = 0.7), damping within 0.004."""
    ks = [HULME_SURGE_K[i] for i in BELOW_IRREGULAR]
    (added, damping), (added_fine, _) = _richardson(ks, "Surge")
    reference = np.array([HULME_SURGE_A[i] for i in BELOW_IRREGULAR])
    np.testing.assert_allclose(added, reference, rtol=0.015)
    n = len(HULME_SURGE_B)
    np.testing.assert_allclose(damping[:n], HULME_SURGE_B, atol=0.004)
    # the finer mesh alone (1600 panels) is within 4 %, the extrapolation closer
    assert np.max(np.abs(added_fine / reference - 1.0)) < 0.04
    assert np.max(np.abs(added / reference - 1.0)) < np.max(np.abs(added_fine / reference - 1.0))


@pytest.mark.slow
def test_hemisphere_with_a_lid_matches_hulme_up_to_short_waves():
    """Over Hulme's whole table, K = 0.1 to 10: the lid removes the irregular frequencies
    (without it the added mass at K = 4 is 18 % off)."""
    (added, _), _ = _richardson(HULME_SURGE_K, "Surge", lid=True)
    np.testing.assert_allclose(added, HULME_SURGE_A, rtol=0.025)


def test_hemisphere_limits_are_the_closed_forms():
    """Heave at infinite frequency: the free surface is a node (phi = 0), the flow that of a
    whole sphere in unbounded fluid, added mass half the displaced mass. Surge at zero
    frequency: the free surface a rigid wall, again the whole sphere, again one half."""
    (heave, _), _ = _richardson((math.inf,), "Heave")
    (surge, _), _ = _richardson((0.0,), "Surge")
    assert heave[0] == pytest.approx(0.5, rel=0.006)
    assert surge[0] == pytest.approx(0.5, rel=0.006)


def test_hemisphere_heave_damping_obeys_the_haskind_relation():
    """Radiation damping from the radiation problem, against the excitation from the
    diffraction problem: for an axisymmetric body in deep water B33 = omega^3 |X3|^2 /
    (2 rho g^3) (Newman 1977, Marine Hydrodynamics, 6.18), two solutions of different problems."""
    mesh = cpt.mesh_sphere(radius=1.0, resolution=(32, 64), axial_symmetry=True).immersed_part()
    body = cpt.FloatingBody(mesh=mesh, dofs=cpt.rigid_body_dofs(rotation_center=(0, 0, 0)),
                            center_of_mass=(0, 0, 0))
    solver = cpt.BEMSolver()
    for k in (0.3, 1.0, 2.0):
        omega = math.sqrt(k * GRAVITY_MPS2)
        radiation = solver.solve(cpt.RadiationProblem(body=body, radiating_dof="Heave",
                                                      omega=omega, rho=RHO, g=GRAVITY_MPS2))
        diffraction = solver.solve(cpt.DiffractionProblem(body=body, wave_direction=0.0,
                                                          omega=omega, rho=RHO, g=GRAVITY_MPS2))
        force = (diffraction.forces["Heave"]
                 + cpt.bem.airy_waves.froude_krylov_force(diffraction.problem)["Heave"])
        haskind = omega**3 * abs(force) ** 2 / (2.0 * RHO * GRAVITY_MPS2**3)
        assert float(radiation.radiation_damping["Heave"]) == pytest.approx(haskind, rel=0.02)


def _box_stl(path: Path, length=20.0, beam=8.0, draught=2.0, freeboard=1.0, size=1.0) -> Path:
    """A closed box of triangles (STL through meshio), from the keel at -draught to the deck
    at +freeboard; the solver clips it at the waterline."""
    meshio = pytest.importorskip("meshio")
    nx, ny, nz = (round(d / size) for d in (length, beam, draught + freeboard))
    points, triangles = [], []

    def face(origin, u, v, nu, nv):
        base = len(points)
        for i in range(nu + 1):
            for j in range(nv + 1):
                points.append(np.asarray(origin) + np.asarray(u) * i / nu
                              + np.asarray(v) * j / nv)
        for i in range(nu):
            for j in range(nv):
                a, b = base + i * (nv + 1) + j, base + (i + 1) * (nv + 1) + j
                triangles.extend([[a, b, b + 1], [a, b + 1, a + 1]])

    x0, y0, z0, z1 = -length / 2, -beam / 2, -draught, freeboard
    height = z1 - z0
    face((x0, y0, z0), (0, beam, 0), (length, 0, 0), ny, nx)  # keel, normal down
    face((x0, y0, z1), (length, 0, 0), (0, beam, 0), nx, ny)  # deck, normal up
    face((x0, y0, z0), (length, 0, 0), (0, 0, height), nx, nz)  # starboard side, -y
    face((x0, -y0, z0), (0, 0, height), (length, 0, 0), nz, nx)  # port side, +y
    face((x0, y0, z0), (0, 0, height), (0, beam, 0), nz, ny)  # stern, -x
    face((-x0, y0, z0), (0, beam, 0), (0, 0, height), ny, nz)  # bow, +x
    meshio.write(path, meshio.Mesh(np.array(points), [("triangle", np.array(triangles))]))
    return path


def test_a_box_barge_from_an_stl_file_has_its_closed_form_hydrostatics(tmp_path):
    """Volume and waterplane area exactly (flat panels); the metacentric radii to the panel
    quadrature's error (the solver integrates y^2 at the panels' centres: -1.2 % in BM_T
    with 1 m panels on an 8 m beam)."""
    length, beam, draught, kg = 20.0, 8.0, 2.0, 2.5
    mesh = file_mesh(_box_stl(tmp_path / "box.stl", length, beam, draught))
    settings = RAOSettings(frequencies_radps=(0.2, 0.3), headings_deg=(90.0, 180.0))
    hydro = hydrodynamics(mesh, MassProperties(centre_of_gravity_above_keel_m=kg), settings)
    volume = length * beam * draught
    bm, bm_long = beam**2 / (12.0 * draught), length**2 / (12.0 * draught)
    gm, gm_long = draught / 2.0 + bm - kg, draught / 2.0 + bm_long - kg
    weight = RHO * GRAVITY_MPS2
    assert hydro.info["displaced_volume_m3"] == pytest.approx(volume, rel=1e-9)
    assert hydro.info["centre_of_buoyancy_z_m"] == pytest.approx(-draught / 2.0, rel=1e-9)
    assert hydro.stiffness[HEAVE, HEAVE] == pytest.approx(weight * length * beam, rel=1e-9)
    assert hydro.info["transverse_metacentric_radius_m"] == pytest.approx(bm, rel=0.015)
    assert hydro.info["metacentric_height_m"] == pytest.approx(gm, rel=0.04)
    assert hydro.stiffness[ROLL, ROLL] == pytest.approx(weight * volume * gm, rel=0.04)
    assert hydro.stiffness[PITCH, PITCH] == pytest.approx(weight * volume * gm_long, rel=0.005)
    # long waves lift the box with the water: heave 1 m/m, in phase
    raos = motion_raos(hydro, settings).values[0]
    np.testing.assert_allclose(raos[:, 0, HEAVE], 1.0, atol=0.03)


@pytest.fixture(scope="module")
def frigate_beam_seas():
    """The frigate hull on 600 panels in beam seas at zero speed, finely in frequency around
    its roll peak."""
    settings = replace(FRIGATE_SETTINGS, frequencies_radps=tuple(
        round(0.50 + 0.004 * i, 3) for i in range(41)), headings_deg=(90.0,), speeds_mps=(0.0,))
    hydro = hydrodynamics(parametric_mesh(FRIGATE_HULL, 600), FRIGATE_MASS, settings,
                          symmetric=True)
    return hydro, motion_raos(hydro, settings)


def test_roll_peaks_at_the_roll_period_of_the_metacentric_height(frigate_beam_seas):
    """The roll response in beam seas peaks at omega = sqrt(rho g V GM / (I44 + A44)) with
    the closed-form hydrostatics of the hull (GM = KB + BM - KG, shipland.ship.hull), the
    radius of gyration and the roll added inertia at that frequency: the one-degree-of-
    freedom period, met by the six coupled motions within 1 % (measured 0.96 %, most of it
    the mesh's GM, 2 % below the closed form's on 600 panels: its waterline is a polygon)."""
    hydro, result = frigate_beam_seas
    hull = FRIGATE_HULL
    kg = hydro.info["centre_of_gravity_z_m"] - hydro.info["keel_z_m"]
    gm = hull.keel_to_metacentre_m() - kg
    stiffness = RHO * GRAVITY_MPS2 * hull.displaced_volume_m3 * gm
    inertia = RHO * hull.displaced_volume_m3 * FRIGATE_MASS.radii_of_gyration_m[0] ** 2
    omega = math.sqrt(stiffness / inertia)
    for _ in range(50):
        added, _ = hydro.radiation_at(np.array(omega))
        omega = math.sqrt(stiffness / (inertia + added[ROLL, ROLL]))
    roll = np.abs(result.values[0, 0, :, ROLL])
    peak = result.frequency_radps[int(np.argmax(roll))]
    assert peak == pytest.approx(omega, rel=0.01)
    assert 0.45 < omega < 0.70  # a frigate's 9 to 14 s


def test_heave_tends_to_one_and_pitch_to_the_wave_slope_in_long_waves():
    settings = replace(FRIGATE_SETTINGS, frequencies_radps=(0.08, 0.1, 0.15),
                       headings_deg=(0.0, 45.0, 90.0, 135.0, 180.0), speeds_mps=(0.0,))
    hydro = hydrodynamics(parametric_mesh(FRIGATE_HULL, 400), FRIGATE_MASS, settings,
                          symmetric=True)
    raos = motion_raos(hydro, settings).values[0]  # (headings, frequencies, 6)
    k = np.array(settings.frequencies_radps) ** 2 / GRAVITY_MPS2
    np.testing.assert_allclose(np.abs(raos[:, 0, HEAVE]), 1.0, atol=0.01)
    np.testing.assert_allclose(np.abs(raos[-1, :, PITCH]), k, rtol=0.05)


def test_the_reduced_table_is_regenerated_bit_for_bit():
    """The shipped table's script makes a coarse table of the same hull whose SHA-256 it
    records (scripts/frigate_bem_table.py); the whole table: the slow test below."""
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "frigate_bem_table.py"),
                          "--reduced", "--check"], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr


@pytest.mark.slow
def test_the_shipped_table_is_regenerated_bit_for_bit():
    from shipland.ship.rao_table import builtin_table_path, read_table_comments

    solver = next(line for line in read_table_comments(builtin_table_path("frigate-bem"))
                  if line.startswith("solver:"))
    if f"capytaine {cpt.__version__}," not in solver:
        pytest.skip(f"the table was made by another Capytaine ({solver.split(',')[0]})")
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "frigate_bem_table.py"),
                          "--check"], capture_output=True, text=True, timeout=3000)
    assert run.returncode == 0, run.stdout + run.stderr
