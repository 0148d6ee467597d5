"""Response amplitude operators of a hull computed by a boundary-element solver (Capytaine,
``pip install "shipland[hydro]"``), written as an RAO table (:mod:`shipland.ship.rao_table`).

Hydrodynamics
-------------
Linear potential flow at zero speed in deep water, solved by Capytaine (the method of Nemoh:
a source distribution over the wetted panels, the Delhommeau free-surface Green function) for
the six rigid-body radiation problems and the diffraction problem of every heading, at every
frequency: added mass ``A(omega)``, radiation damping ``B(omega)`` and the wave excitation
``F(omega, chi)`` (Froude-Krylov plus diffraction), about the centre of gravity. A lid on the
waterplane removes the irregular frequencies (Capytaine's extended boundary integral
equation). A parametric hull (:class:`shipland.ship.hull.ParametricHull`) is meshed by shipland
and solved on its port half with the mirror symmetry; a mesh file (any format meshio reads) is
used as it is, clipped at the waterline ``z = 0`` (axes x forward, y to port, z up, m).

Mass
----
The mass is that of the displaced water, ``rho V`` of the mesh; the centre of gravity lies on
the vertical through the centre of buoyancy (the ship floats level), at the height given by the
transverse metacentric height ``GM`` (``z_G = z_B + BM_T - GM`` of the mesh's hydrostatics) or
by ``KG`` above the keel; the inertia about it has the radii of gyration ``k_xx, k_yy, k_zz``
(no products of inertia). The hydrostatic stiffness ``C`` is Capytaine's for that mass.

Motions
-------
At speed ``U`` a wave of frequency ``omega`` and heading ``chi`` is met at the encounter
frequency ``omega_e = omega - omega^2 U cos(chi) / g``
(:func:`shipland.ship.sea.encounter_frequency`), and the motions ``X`` (per metre of wave
amplitude, at the centre of gravity) solve

    [-omega_e^2 (M + A(|omega_e|)) + i omega_e (B(|omega_e|) + B_v) + C + C_c] X = F(omega, chi).

This **encounter-frequency correction** is an approximation: the hydrodynamics are those of
zero speed, the excitation that of the wave's own frequency (its shape along the hull is set by
the wave number), the radiation coefficients those at the encounter frequency (interpolated
linearly in frequency, held beyond the computed range); the speed-dependent terms of strip or
panel theories with forward speed (Salvesen, Tuck and Faltinsen 1970) are left out. ``B_v`` is
roll's viscous damping, which potential flow lacks: a linear term of ``roll_damping`` times the
critical damping ``2 sqrt(C_44 (M_44 + A_44))`` at the natural roll frequency (added to the
potential-flow damping, the same at every speed). ``C_c`` is a soft spring with a critically
damped dash-pot in surge, sway and yaw, of period ``course_keeping_period_s``, standing in for
the propulsion and the autopilot so that these motions stay finite as ``omega_e -> 0``; it is
no seakeeping prediction of them.

Conventions of the table (those of :mod:`shipland.ship.rao_table`): axes x forward, y to
starboard; heave positive up, roll positive starboard down, pitch positive bow up, yaw positive
bow to starboard; ``chi`` 180 deg head seas, 90 deg waves going to starboard; a phase lead over
the wave elevation at the centre of gravity, for time dependence ``exp(+i omega t)``. Capytaine's
are y to port, ``exp(-i omega t)`` and the propagation angle ``beta`` from x towards port: its
results are conjugated, sway, pitch and yaw change sign, and ``beta = -chi``.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shipland.ship.hull import ParametricHull
from shipland.ship.rao_table import format_rao_table
from shipland.ship.sea import FrigateModel, encounter_frequency
from shipland.ship.spectra import GRAVITY_MPS2

KNOT_MPS = 1852.0 / 3600.0
#: Capytaine's rigid-body degrees of freedom, in the order of :data:`shipland.ship.sea.DOFS`.
SOLVER_DOFS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")
#: Signs that turn Capytaine's axes (y to port, z up) into the table's (y to starboard,
#: heave up, pitch bow up, yaw bow to starboard).
TO_TABLE = np.array([1.0, -1.0, 1.0, 1.0, -1.0, -1.0])
SURGE, SWAY, HEAVE, ROLL, PITCH, YAW = range(6)


@dataclass(frozen=True)
class MassProperties:
    """Where the centre of gravity sits and how the mass is spread (module docstring): the
    transverse metacentric height ``GM`` or the height ``KG`` of the centre of gravity above
    the keel (m; exactly one of them), and the radii of gyration about it (m; None: ``0.40 B``
    in roll and ``0.25 L`` in pitch and yaw, of the waterplane's length and breadth)."""

    metacentric_height_m: float | None = None
    centre_of_gravity_above_keel_m: float | None = None
    radii_of_gyration_m: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        gm, kg = self.metacentric_height_m, self.centre_of_gravity_above_keel_m
        if (gm is None) == (kg is None):
            raise ValueError("metacentric_height_m / centre_of_gravity_above_keel_m: give "
                             "exactly one of GM and KG")
        if gm is not None and not (math.isfinite(gm) and 0.05 <= gm <= 20.0):
            raise ValueError(f"metacentric_height_m: must be in [0.05, 20] m (got {gm:g})")
        if kg is not None and not (math.isfinite(kg) and 0.0 <= kg <= 100.0):
            raise ValueError(f"centre_of_gravity_above_keel_m: must be in [0, 100] m "
                             f"(got {kg:g})")
        if self.radii_of_gyration_m is not None:
            radii = self.radii_of_gyration_m
            if len(radii) != 3 or not all(math.isfinite(r) and 0.1 <= r <= 500.0
                                          for r in radii):
                raise ValueError(f"radii_of_gyration_m: three radii in [0.1, 500] m "
                                 f"(got {radii})")


@dataclass(frozen=True)
class RAOSettings:
    """What to tabulate and how (module docstring): wave frequencies (rad/s), relative
    headings (deg, 0 to 180; the table mirrors the other side), ship speeds (m/s), roll's
    viscous damping (fraction of critical), the course-keeping period (s), the water density
    (kg/m^3) and whether a lid removes the irregular frequencies."""

    frequencies_radps: tuple[float, ...]
    headings_deg: tuple[float, ...] = tuple(float(h) for h in range(0, 181, 15))
    speeds_mps: tuple[float, ...] = (0.0,)
    roll_damping: float = 0.05
    course_keeping_period_s: float = 60.0
    water_density_kgpm3: float = 1025.0
    lid: bool = True

    def __post_init__(self) -> None:
        w = np.asarray(self.frequencies_radps, dtype=np.float64)
        if w.size < 2 or not np.all(np.isfinite(w)) or not np.all(np.diff(w) > 0.0) or not (
                0.01 <= w[0] and w[-1] <= 20.0):
            raise ValueError("frequencies_radps: at least two increasing frequencies in "
                             "[0.01, 20] rad/s")
        h = np.asarray(self.headings_deg, dtype=np.float64)
        if h.size < 1 or not np.all(np.diff(h) > 0.0) or not (0.0 <= h[0] and h[-1] <= 180.0):
            raise ValueError("headings_deg: increasing headings in [0, 180] deg")
        u = np.asarray(self.speeds_mps, dtype=np.float64)
        if u.size < 1 or not np.all(np.diff(u) > 0.0) or not (0.0 <= u[0] and u[-1] <= 25.0):
            raise ValueError("speeds_mps: increasing speeds in [0, 25] m/s")
        if not (math.isfinite(self.roll_damping) and 0.0 <= self.roll_damping <= 1.0):
            raise ValueError(f"roll_damping: must be in [0, 1] (fraction of critical; got "
                             f"{self.roll_damping:g})")
        if not (math.isfinite(self.course_keeping_period_s)
                and 10.0 <= self.course_keeping_period_s <= 1000.0):
            raise ValueError(f"course_keeping_period_s: must be in [10, 1000] s (got "
                             f"{self.course_keeping_period_s:g})")
        if not (math.isfinite(self.water_density_kgpm3)
                and 900.0 <= self.water_density_kgpm3 <= 1100.0):
            raise ValueError(f"water_density_kgpm3: must be in [900, 1100] kg/m^3 (got "
                             f"{self.water_density_kgpm3:g})")


@dataclass(frozen=True)
class Hydrodynamics:
    """Zero-speed hydrodynamics about the centre of gravity in the table's axes and time
    convention (module docstring): frequencies (F,) rad/s, headings (H,) deg; rigid-body mass
    (6, 6), hydrostatic stiffness (6, 6), added mass (F, 6, 6), radiation damping (F, 6, 6),
    excitation (F, H, 6) per metre of wave amplitude (SI: kg, kg m^2, N/m, N m/rad, N s/m, ...,
    N/m and N m/m); ``info``: the mesh, mass properties and solver, as recorded in a table."""

    frequency_radps: np.ndarray
    heading_deg: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    added_mass: np.ndarray
    damping: np.ndarray
    excitation: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    def radiation_at(self, omega_radps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Added mass and damping (..., 6, 6) at ``|omega|``, interpolated linearly in
        frequency and held beyond the computed range."""
        w = np.abs(np.asarray(omega_radps, dtype=np.float64))
        grid = self.frequency_radps
        x = np.clip(w, grid[0], grid[-1])
        hi = np.clip(np.searchsorted(grid, x, side="right"), 1, grid.size - 1)
        lo = hi - 1
        t = ((x - grid[lo]) / (grid[hi] - grid[lo]))[..., None, None]
        return ((1.0 - t) * self.added_mass[lo] + t * self.added_mass[hi],
                (1.0 - t) * self.damping[lo] + t * self.damping[hi])

    def natural_frequency(self, dof: int) -> float:
        """Undamped natural frequency (rad/s) of heave, roll or pitch alone,
        ``sqrt(C / (M + A(omega)))`` with the added mass at that frequency (fixed point)."""
        c, m = self.stiffness[dof, dof], self.mass[dof, dof]
        omega = math.sqrt(c / m)
        for _ in range(200):
            added, _ = self.radiation_at(np.array(omega))
            new = math.sqrt(c / (m + added[dof, dof]))
            if abs(new - omega) < 1e-12:
                return new
            omega = new
        return omega


@dataclass(frozen=True)
class RAOResult:
    """The motions of :func:`motion_raos`: ``values`` (speeds, headings, frequencies, 6)
    complex, in the table's conventions (m/m; rotations rad/m), and what the table records."""

    frequency_radps: np.ndarray
    heading_deg: np.ndarray
    speed_mps: np.ndarray
    values: np.ndarray
    info: dict[str, Any]


def _capytaine(purpose: str):
    from shipland.metadata import require

    return require("capytaine", "hydro", purpose)


def parametric_mesh(hull: ParametricHull, n_panels: int):
    """Capytaine mesh of a parametric hull: its port half
    (:meth:`~shipland.ship.hull.ParametricHull.half_mesh`) mirrored in ``y = 0``."""
    cpt = _capytaine("shipland rao")
    vertices, faces = hull.half_mesh(n_panels)
    half = cpt.Mesh(vertices, faces, auto_check=False, name="parametric hull")
    return cpt.ReflectionSymmetricMesh(half=half, plane="xOz", name="parametric hull")


def file_mesh(path: str | Path):
    """Capytaine mesh of a mesh file (any format meshio reads; triangles and quadrilaterals),
    clipped at the waterline ``z = 0`` (axes x forward, y to port, z up, m)."""
    cpt = _capytaine("shipland rao with a mesh file")
    from shipland.metadata import require

    meshio = require("meshio", "hydro", "shipland rao with a mesh file")
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(2, "no such mesh file", str(path))
    try:
        with warnings.catch_warnings():  # meshio's probe for a binary STL overflows on text ones
            warnings.simplefilter("ignore", RuntimeWarning)
            data = meshio.read(path)
    except Exception as exc:  # noqa: BLE001 - meshio raises many kinds; one line names the file
        raise ValueError(f"{path}: meshio cannot read it ({exc})") from None
    faces = [list(map(int, face)) for block in data.cells if block.type in ("triangle", "quad")
             for face in block.data]
    if not faces:
        raise ValueError(f"{path}: no triangle or quadrilateral faces in the mesh")
    mesh = cpt.Mesh(np.asarray(data.points, dtype=np.float64)[:, :3], faces, name=path.name)
    immersed = mesh.immersed_part()
    if immersed.nb_faces == 0:
        raise ValueError(f"{path}: no face below the waterline z = 0 (axes x forward, "
                         "y to port, z up)")
    return immersed


#: Degrees of freedom that the centreplane mirrors into themselves (surge, heave, pitch) and
#: into their opposites (sway, roll, yaw).
SYMMETRIC, ANTISYMMETRIC = (SURGE, HEAVE, PITCH), (SWAY, ROLL, YAW)


def hydrodynamics(mesh, mass: MassProperties, settings: RAOSettings, *,
                  description: str = "", symmetric: bool = False) -> Hydrodynamics:
    """Solve the radiation and diffraction problems of a Capytaine mesh (module docstring)
    at the settings' frequencies and headings; ``description`` names the mesh in ``info``.

    ``symmetric``: the hull is its own mirror image in its centreplane, so the couplings
    between :data:`SYMMETRIC` and :data:`ANTISYMMETRIC` motions and the excitation of the
    latter in head and following seas vanish; they are set to zero (the solver gives them at
    about 1e-4 of the others: the centre of a non-planar panel depends on its orientation,
    which the mirror reverses)."""
    cpt = _capytaine("shipland rao")
    rho, g = settings.water_density_kgpm3, GRAVITY_MPS2
    bare = cpt.FloatingBody(mesh=mesh, name="hull")
    volume = float(bare.disp_volume)
    if not volume > 0.0:
        raise ValueError("the mesh encloses no displaced volume (are its normals pointing out "
                         "of the hull, and is it below z = 0?)")
    centre_b = np.asarray(bare.center_of_buoyancy, dtype=np.float64)
    bm = float(bare.transversal_metacentric_radius)
    z_keel = float(np.min(mesh.vertices[:, 2]))
    if mass.metacentric_height_m is not None:
        z_g = centre_b[2] + bm - mass.metacentric_height_m
    else:
        z_g = z_keel + mass.centre_of_gravity_above_keel_m
    cog = np.array([centre_b[0], centre_b[1], z_g])
    length = float(np.ptp(mesh.vertices[:, 0]))
    breadth = float(np.ptp(mesh.vertices[:, 1]))
    radii = mass.radii_of_gyration_m or (0.40 * breadth, 0.25 * length, 0.25 * length)
    # the phase reference of the waves is the origin: put it under the centre of gravity
    shift = np.array([-cog[0], -cog[1], 0.0])
    mesh = mesh.translated(shift)
    cog = cog + shift
    displacement = rho * volume
    lid = mesh.generate_lid() if settings.lid else None
    body = cpt.FloatingBody(mesh=mesh, lid_mesh=lid, dofs=cpt.rigid_body_dofs(rotation_center=cog),
                            center_of_mass=cog, mass=displacement, name="hull")
    stiffness = body.compute_hydrostatic_stiffness(rho=rho, g=g)
    stiffness = np.array([[float(stiffness.sel(influenced_dof=i, radiating_dof=j))
                           for j in SOLVER_DOFS] for i in SOLVER_DOFS])
    inertia = np.diag([displacement] * 3 + [displacement * r * r for r in radii])
    omegas = [float(w) for w in settings.frequencies_radps]
    betas = [-math.radians(h) for h in settings.headings_deg]
    problems = []
    for omega in omegas:
        problems += [cpt.RadiationProblem(body=body, radiating_dof=dof, omega=omega, rho=rho, g=g)
                     for dof in SOLVER_DOFS]
        problems += [cpt.DiffractionProblem(body=body, wave_direction=beta, omega=omega, rho=rho,
                                            g=g) for beta in betas]
    solver = cpt.BEMSolver()
    results = solver.solve_all(problems, progress_bar=False)
    added = np.zeros((len(omegas), 6, 6))
    damping = np.zeros((len(omegas), 6, 6))
    excitation = np.zeros((len(omegas), len(betas), 6), dtype=np.complex128)
    froude_krylov = cpt.bem.airy_waves.froude_krylov_force
    index_of_omega = {omega: i for i, omega in enumerate(omegas)}
    index_of_beta = {beta: j for j, beta in enumerate(betas)}
    for result in results:
        i = index_of_omega[float(result.omega)]
        if isinstance(result.problem, cpt.RadiationProblem):
            j = SOLVER_DOFS.index(result.radiating_dof)
            for k, dof in enumerate(SOLVER_DOFS):
                added[i, k, j] = result.added_mass[dof]
                damping[i, k, j] = result.radiation_damping[dof]
        else:
            j = index_of_beta[float(result.wave_direction)]
            incident = froude_krylov(result.problem)
            excitation[i, j] = [result.forces[dof] + incident[dof] for dof in SOLVER_DOFS]
    if symmetric:
        for i in SYMMETRIC:
            for j in ANTISYMMETRIC:
                added[:, i, j] = added[:, j, i] = damping[:, i, j] = damping[:, j, i] = 0.0
                stiffness[i, j] = stiffness[j, i] = 0.0
        for j, heading in enumerate(settings.headings_deg):
            if heading in (0.0, 180.0):
                excitation[:, j, list(ANTISYMMETRIC)] = 0.0
    sign = np.outer(TO_TABLE, TO_TABLE)
    settings_of_solver = {key: (value if isinstance(value, int | float | str | bool | None)
                                else str(value))
                          for key, value in solver.exportable_settings.items()}
    info = {
        "mesh": description or getattr(mesh, "name", None) or "mesh",
        "panels": int(mesh.nb_faces),
        "lid_panels": int(lid.nb_faces) if lid is not None else 0,
        "minimal_wavelength_m": float(body.minimal_computable_wavelength),
        "displacement_kg": displacement,
        "displaced_volume_m3": volume,
        "centre_of_buoyancy_z_m": float(centre_b[2]),
        "transverse_metacentric_radius_m": bm,
        "centre_of_gravity_z_m": float(cog[2]),
        "keel_z_m": z_keel,
        "metacentric_height_m": float(centre_b[2] + bm - cog[2]),
        "radii_of_gyration_m": [float(r) for r in radii],
        "solver": f"capytaine {cpt.__version__}",
        "solver_settings": settings_of_solver,
    }
    return Hydrodynamics(np.array(omegas), np.asarray(settings.headings_deg, dtype=np.float64),
                         inertia * sign, stiffness * sign, added * sign, damping * sign,
                         np.conj(excitation) * TO_TABLE, info)


def motion_raos(hydro: Hydrodynamics, settings: RAOSettings) -> RAOResult:
    """The motions of the ship at every speed, heading and frequency of ``settings`` (module
    docstring), with roll's viscous damping and the course-keeping spring added."""
    omega = hydro.frequency_radps
    chi = np.radians(hydro.heading_deg)
    mass = hydro.mass
    stiffness = hydro.stiffness.copy()
    extra_damping = np.zeros((6, 6))
    w_c = 2.0 * math.pi / settings.course_keeping_period_s
    for dof in (SURGE, SWAY, YAW):
        stiffness[dof, dof] += mass[dof, dof] * w_c**2
        extra_damping[dof, dof] += 2.0 * mass[dof, dof] * w_c
    w_roll = hydro.natural_frequency(ROLL)
    added_roll, damping_roll = hydro.radiation_at(np.array(w_roll))
    critical = 2.0 * math.sqrt(stiffness[ROLL, ROLL] * (mass[ROLL, ROLL] + added_roll[ROLL, ROLL]))
    extra_damping[ROLL, ROLL] += settings.roll_damping * critical
    speeds = np.asarray(settings.speeds_mps, dtype=np.float64)
    values = np.zeros((speeds.size, chi.size, omega.size, 6), dtype=np.complex128)
    for s, speed in enumerate(speeds):
        for h, heading in enumerate(chi):
            w_e = encounter_frequency(omega, heading, float(speed))
            added, damping = hydro.radiation_at(w_e)
            impedance = (-(w_e**2)[:, None, None] * (mass + added)
                         + 1j * w_e[:, None, None] * (damping + extra_damping) + stiffness)
            values[s, h] = np.linalg.solve(impedance, hydro.excitation[:, h, :, None])[..., 0]
    periods = {name: 2.0 * math.pi / hydro.natural_frequency(dof)
               for name, dof in (("heave", HEAVE), ("roll", ROLL), ("pitch", PITCH))}
    info = dict(hydro.info)
    info.update({
        "natural_periods_s": periods,
        "roll_damping_potential": float(damping_roll[ROLL, ROLL] / critical),
        "roll_damping_viscous": settings.roll_damping,
        "roll_viscous_damping_nms": float(settings.roll_damping * critical),
    })
    return RAOResult(omega.copy(), hydro.heading_deg.copy(), speeds, values, info)


def table_header(result: RAOResult, settings: RAOSettings) -> list[str]:
    """The comment lines a table records (solver, mesh, mass, settings), without ``#``."""
    info = result.info
    periods = info["natural_periods_s"]
    return [
        "RAO table of shipland.ship.rao_table, computed by shipland rao (shipland.ship.bem)",
        f"solver: {info['solver']}, zero-speed linear potential flow in deep water, "
        f"rho {settings.water_density_kgpm3:g} kg/m^3, g {GRAVITY_MPS2} m/s^2; solver settings "
        f"{json.dumps(info['solver_settings'], sort_keys=True)}",
        "forward speed: encounter-frequency correction (zero-speed hydrodynamics, radiation "
        "at the encounter frequency, excitation at the wave frequency; an approximation)",
        f"mesh: {info['mesh']}; {info['panels']} panels, lid {info['lid_panels']} panels, "
        f"shortest wavelength for accuracy {info['minimal_wavelength_m']:.1f} m",
        f"mass: displacement {info['displacement_kg'] / 1000.0:.1f} t, GM "
        f"{info['metacentric_height_m']:.3f} m, centre of gravity "
        f"{info['centre_of_gravity_z_m']:.3f} m above the waterline (keel at "
        f"{info['keel_z_m']:.3f} m), radii of gyration "
        + " / ".join(f"{r:.2f}" for r in info["radii_of_gyration_m"]) + " m (roll/pitch/yaw)",
        f"roll damping: {info['roll_damping_viscous']:g} of critical added (viscous, linear) to "
        f"the potential flow's {info['roll_damping_potential']:.4f} at the natural roll period",
        "natural periods: " + ", ".join(f"{name} {value:.2f} s" for name, value in periods.items()),
        "settings: " + json.dumps(asdict(settings), sort_keys=True),
    ]


def compute_rao_table(hull: ParametricHull | str | Path, mass: MassProperties,
                      settings: RAOSettings, *, n_panels: int = 1000) -> tuple[RAOResult, str]:
    """RAOs of a parametric hull (meshed with about ``n_panels`` panels) or of a mesh file,
    and the text of their table file (:func:`shipland.ship.rao_table.format_rao_table`)."""
    if isinstance(hull, ParametricHull):
        mesh = parametric_mesh(hull, n_panels)
        p, q = hull.exponents
        description = (f"parametric hull y = B/2 (1 - |2x/L|^p)(1 - |z/T|^q), L {hull.length_m:g}"
                       f" m, B {hull.beam_m:g} m, T {hull.draught_m:g} m, Cb "
                       f"{hull.block_coefficient:g} (p {p:.4f}, q {q:.4f}), port half mirrored")
    else:
        mesh = file_mesh(hull)
        description = f"mesh file {Path(hull).name}"
    hydro = hydrodynamics(mesh, mass, settings, description=description,
                          symmetric=isinstance(hull, ParametricHull))
    result = motion_raos(hydro, settings)
    text = format_rao_table(result.frequency_radps, result.heading_deg, result.speed_mps,
                            result.values, header=table_header(result, settings))
    return result, text


#: The BEM frigate of ``ship.spectral.rao = "frigate-bem"``: the parametric frigate's principal
#: dimensions (:class:`shipland.ship.sea.FrigateModel`), a block coefficient of 0.46, GM 1.3 m,
#: radii of gyration 0.40 B, 0.25 L, 0.25 L.
FRIGATE_HULL = ParametricHull(FrigateModel.length_m, FrigateModel.beam_m, FrigateModel.draft_m,
                              block_coefficient=0.46)
FRIGATE_MASS = MassProperties(metacentric_height_m=1.3, radii_of_gyration_m=(
    0.40 * FrigateModel.beam_m, 0.25 * FrigateModel.length_m, 0.25 * FrigateModel.length_m))
FRIGATE_PANELS = 2000
FRIGATE_SETTINGS = RAOSettings(
    frequencies_radps=tuple(
        [round(0.10 + 0.05 * i, 3) for i in range(4)]          # 0.10 .. 0.25
        + [round(0.30 + 0.015 * i, 3) for i in range(61)]      # 0.30 .. 1.20, the roll peak
        + [round(1.25 + 0.05 * i, 3) for i in range(20)]),     # 1.25 .. 2.20
    speeds_mps=tuple(kn * KNOT_MPS for kn in (0.0, 10.0, 15.0, 20.0)),
    roll_damping=0.05)
