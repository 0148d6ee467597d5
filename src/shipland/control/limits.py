"""Actuator-aware limits of the command the filter passes on: thrust and tilt.

``thrust_tilt_rows_into`` writes a polyhedron inside the thrust ball and the tilt cone as rows
``A U <= b`` (m/s^2) for the QP of the visibility filter (the proof of containment is in its
docstring); ``limit_thrust_tilt_into`` and ``relax_toward_nominal_into`` apply the exact ball and
cone to one command.
"""

from __future__ import annotations

import math

import numpy as np

from shipland.jit import kernel


@kernel
def limit_thrust_tilt_into(u: np.ndarray, accel_max_mps2: float, max_tilt_tan: float) -> bool:
    """Keep the thrust ``m ||U||`` within its limit and the tilt of ``U`` from the vertical within
    ``atan(max_tilt_tan)``, by shortening the horizontal part of ``U`` (m/s^2) in place and
    keeping its vertical part. Returns whether ``U`` changed."""
    uz = min(u[2], accel_max_mps2)
    changed = uz != u[2]
    horizontal = np.sqrt(u[0] * u[0] + u[1] * u[1])
    room = accel_max_mps2 * accel_max_mps2 - uz * uz
    allowed = min(max(uz, 0.0) * max_tilt_tan, np.sqrt(room) if room > 0.0 else 0.0)
    if horizontal > allowed:
        scale = allowed / horizontal
        u[0] *= scale
        u[1] *= scale
        changed = True
    u[2] = uz
    return changed


@kernel
def _inside(u0: float, u1: float, u2: float, accel_max_mps2: float, max_tilt_tan: float) -> bool:
    horizontal = np.sqrt(u0 * u0 + u1 * u1)
    return (u0 * u0 + u1 * u1 + u2 * u2 <= accel_max_mps2 * accel_max_mps2
            and horizontal <= max(u2, 0.0) * max_tilt_tan)


@kernel
def within_thrust_tilt(u: np.ndarray, accel_max_mps2: float, max_tilt_tan: float) -> bool:
    """Whether ``U`` (m/s^2) is inside the thrust ball and the tilt cone."""
    return _inside(u[0], u[1], u[2], accel_max_mps2, max_tilt_tan)


@kernel
def relax_toward_nominal_into(u_nominal: np.ndarray, u: np.ndarray, accel_max_mps2: float,
                              max_tilt_tan: float) -> bool:
    """Hard thrust and tilt limits over the barrier: when the filtered ``U`` (in ``u``) leaves
    them but the nominal one is inside, move ``u`` back towards the nominal command just enough
    (bisection on the segment; the feasible set is convex), which relaxes the barrier row the
    least along that segment; otherwise shorten the horizontal part
    (:func:`limit_thrust_tilt_into`). Returns whether ``u`` changed."""
    if within_thrust_tilt(u, accel_max_mps2, max_tilt_tan):
        return False
    if not within_thrust_tilt(u_nominal, accel_max_mps2, max_tilt_tan):
        return limit_thrust_tilt_into(u, accel_max_mps2, max_tilt_tan)
    lo, hi = 0.0, 1.0  # lo: feasible fraction of the filter's correction
    d0, d1, d2 = u[0] - u_nominal[0], u[1] - u_nominal[1], u[2] - u_nominal[2]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if _inside(u_nominal[0] + mid * d0, u_nominal[1] + mid * d1, u_nominal[2] + mid * d2,
                   accel_max_mps2, max_tilt_tan):
            lo = mid
        else:
            hi = mid
    u[0] = u_nominal[0] + lo * d0
    u[1] = u_nominal[1] + lo * d1
    u[2] = u_nominal[2] + lo * d2
    return True


@kernel
def _elevation_bound(alpha: float, half_width: float, kappa: float) -> float:
    """``c_j = f(alpha + half_width)`` with ``f(b) = cos(alpha - b) - kappa sin(alpha) sin(b)``,
    the minimum of ``f`` over the segment (see :func:`thrust_tilt_rows_into`)."""
    return math.cos(half_width) - kappa * math.sin(alpha) * math.sin(alpha + half_width)


@kernel
def thrust_tilt_rows_into(accel_max_mps2: float, max_tilt_tan: float, n_azimuth: int,
                          n_elevation: int, rows: np.ndarray, bounds: np.ndarray,
                          start: int) -> int:
    """Rows of a polyhedron inside the thrust ball and tilt cone
    ``K = {U : ||U|| <= a, sqrt(U_x^2 + U_y^2) <= t U_z}`` (``a = accel_max_mps2``, m/s^2,
    ``t = max_tilt_tan``, ``theta = atan t < 90 deg``), written into ``rows[start:, :3]`` and
    ``bounds[start:]``. Returns the number of rows, ``N + N M`` (``N = n_azimuth >= 3``,
    ``M = n_elevation >= 1``): first the ``N`` tilt rows, then the thrust rows, azimuth-major.

    Tilt rows, ``phi_k = 2 pi k / N``: ``cos phi_k U_x + sin phi_k U_y - t cos(pi/N) U_z <= 0``.
    Write ``U_h = |U_h| (cos psi, sin psi)``. The nearest ``phi_k`` is within ``pi/N`` of
    ``psi``, so the rows give ``|U_h| cos(pi/N) <= t cos(pi/N) U_z``: ``|U_h| <= t U_z`` (and
    ``U_z >= 0``). Their section at ``U_z = 1`` is the regular N-gon inscribed in the circle of
    radius ``t``: the largest tilt kept in every azimuth is ``atan(t cos(pi/N))``.

    Thrust rows: ``[0, theta]`` is cut into ``M`` segments of width ``Delta = theta / M`` with
    centres ``alpha_j``; for each ``k, j`` the row ``n_kj U <= a c_j`` with
    ``n_kj = (cos phi_k sin alpha_j, sin phi_k sin alpha_j, cos alpha_j)`` and
    ``c_j = cos(Delta/2) - kappa sin(alpha_j) sin(alpha_j + Delta/2)``,
    ``kappa = 1 - cos(pi/N)``. Proof that every ``U`` satisfying all rows is in ``K``: by the
    tilt rows ``U = rho (sin b cos psi, sin b sin psi, cos b)`` with ``0 <= b <= theta``. Take
    ``k`` with ``|psi - phi_k| <= pi/N`` and ``j`` with ``|b - alpha_j| <= Delta/2``. Then
    ``n_kj U / rho = cos(alpha_j - b) - sin(alpha_j) sin(b) (1 - cos(psi - phi_k))
    >= cos(alpha_j - b) - kappa sin(alpha_j) sin(b) = f_j(b)`` (``sin alpha_j sin b >= 0``).
    ``f_j(b) = cos(alpha_j) cos(b) + (1 - kappa) sin(alpha_j) sin(b) = R cos(b - beta)`` with
    ``R > 0`` and ``beta`` in ``[0, alpha_j]`` (``0 < 1 - kappa <= 1``). On the segment
    ``|b - beta| <= alpha_j + Delta/2 - beta < pi/2``, and the upper end is the farthest from
    ``beta``, so ``f_j(b) >= f_j(alpha_j + Delta/2) = c_j > 0``. Hence
    ``rho c_j <= n_kj U <= a c_j``: ``rho <= a``. This ``c_j`` is at least the simpler
    ``cos(Delta/2) - sin^2(theta) kappa`` (``alpha_j + Delta/2 <= theta``).

    How much of ``K`` is kept: every ``U`` with ``||U|| <= a min_j c_j`` inside the tilt rows
    satisfies the thrust rows (``n_kj U <= ||U||``), so the polyhedron contains
    ``{||U|| <= a min_j c_j, tilt <= atan(t cos(pi/N))}``. ``c_j`` decreases with ``j``; when
    ``tan(theta - Delta/2) <= t cos(pi/N)`` the top faces touch that sphere at
    ``a c_j n_kj`` inside the tilt rows, and no larger set of that form is contained. At
    ``theta = 35 deg``: ``N = 8, M = 2``: ``min c_j = 0.9691`` (``0.9633`` with the simpler
    bound), tilt ``32.90 deg = 0.940 theta``, volume lost ``1 - vol(P)/vol(K) = 13.0 %``;
    ``N = 16, M = 2``: ``min c_j = 0.9835`` (``0.9820``), tilt ``34.48 deg = 0.985 theta``,
    volume lost ``5.1 %``. The bound is tight: the vertices of the polyhedron at the corners of
    the tilt polygon on the top segment (tilt ``theta``, azimuth ``phi_k + pi/N``) lie on the
    sphere ``||U|| = a``.
    """
    if not (accel_max_mps2 > 0.0 and max_tilt_tan > 0.0 and np.isfinite(max_tilt_tan)
            and np.isfinite(accel_max_mps2)):
        raise ValueError("thrust_tilt_rows_into: need a > 0 and 0 < t < inf")
    if n_azimuth < 3 or n_elevation < 1:
        raise ValueError("thrust_tilt_rows_into: need n_azimuth >= 3, n_elevation >= 1")
    count = n_azimuth * (1 + n_elevation)
    if start < 0 or start + count > rows.shape[0] or start + count > bounds.shape[0]:
        raise ValueError("thrust_tilt_rows_into: rows or bounds too short")
    theta = math.atan(max_tilt_tan)
    half_sector = math.pi / n_azimuth
    kappa = 1.0 - math.cos(half_sector)
    width = theta / n_elevation
    row = start
    for k in range(n_azimuth):
        phi = 2.0 * math.pi * k / n_azimuth
        rows[row, 0] = math.cos(phi)
        rows[row, 1] = math.sin(phi)
        rows[row, 2] = -max_tilt_tan * math.cos(half_sector)
        bounds[row] = 0.0
        row += 1
    for k in range(n_azimuth):
        phi = 2.0 * math.pi * k / n_azimuth
        for j in range(n_elevation):
            alpha = (j + 0.5) * width
            rows[row, 0] = math.cos(phi) * math.sin(alpha)
            rows[row, 1] = math.sin(phi) * math.sin(alpha)
            rows[row, 2] = math.cos(alpha)
            bounds[row] = accel_max_mps2 * _elevation_bound(alpha, 0.5 * width, kappa)
            row += 1
    return count


#: Margin (m/s^2, relative to 1 + ||U||) that :func:`inner_ball` keeps from every face: far
#: above the tolerance ``1e-9 (1 + ||U||)`` of the QP filter's check and the rounding errors.
BALL_MARGIN = 1e-6


def inner_ball(rows: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """A ball ``||U - c||^2 <= r2`` inside the polyhedron ``rows U <= bounds`` with room to
    spare, as ``[c_x, c_y, c_z, r2]`` (``r2 = -1``: none, the test never passes).

    The QP filter (:func:`shipland.control.visibility.qp_filter`) reads it to skip the rows at
    a command ``U`` inside it: when the computed ``(U_x - c_x)^2 + (U_y - c_y)^2 +
    (U_z - c_z)^2 <= r2``, every row's computed margin ``bounds[i] - rows[i] U`` exceeds
    ``1e-9 (1 + ||U||)``, so every row holds and none is within that tolerance. Proof: with
    ``s_i = (b_i - a_i c) / ||a_i||`` and ``W = ||c|| + max(min_i s_i, 0)`` (a bound on
    ``||U||``), the radius is ``r = min_i (s_i - delta_i)`` with ``||a_i|| delta_i =
    BALL_MARGIN (1 + W) + 1e-12 (|b_i| + ||a_i|| W)``, shrunk by ``1e-12`` (relative) before
    squaring. The computed test passing gives ``||U - c|| <= r`` (its rounding is relative,
    about ``1e-16``); then ``b_i - a_i U >= ||a_i|| (s_i - r) >= ||a_i|| delta_i`` exactly, up
    to the rounding of ``s_i`` (covered by the ``1e-12`` term). The computed ``a_i U`` is within
    about ``1e-15 ||a_i|| W`` of the exact one and the subtraction rounds relatively, so the
    computed margin exceeds ``BALL_MARGIN (1 + W) (1 - 1e-9) > 1e-9 (1 + ||U||)``.

    The centre is on the ``U_z`` axis (the axis of the thrust and tilt polyhedron of
    :func:`thrust_tilt_rows_into`), at the height that maximises the smallest ``s_i`` (over the
    crossings of the lines ``s_i(z)``). No ball when there are no rows, a row is not finite or
    (nearly) zero, or no such point is inside with room to spare. Plain Python, run once per
    run (:func:`shipland.control.visibility_block.visibility_params`); the ball belongs to these
    rows and must be rebuilt with them.
    """
    rows = np.asarray(rows, dtype=np.float64)
    bounds = np.asarray(bounds, dtype=np.float64)
    none = np.array([0.0, 0.0, 0.0, -1.0])
    if rows.shape[0] == 0 or not (np.isfinite(rows).all() and np.isfinite(bounds).all()):
        return none
    norm = np.linalg.norm(rows[:, :3], axis=1)
    if not (norm > 1e-150).all():
        return none
    beta = bounds / norm  # s_i(z) = beta_i - gamma_i z at c = (0, 0, z)
    gamma = rows[:, 2] / norm
    up, down = gamma < 0.0, gamma > 0.0
    if not (up.any() and down.any()):
        return none
    # the maximum of min_i s_i(z) is where a rising line crosses a falling one
    bi, gi = beta[up][:, None], gamma[up][:, None]
    bj, gj = beta[down][None, :], gamma[down][None, :]
    candidates = ((bi - bj) / (gi - gj)).ravel()
    heights = np.min(beta[None, :] - gamma[None, :] * candidates[:, None], axis=1)
    z = float(candidates[np.argmax(heights)])
    centre = np.array([0.0, 0.0, z])
    s = (bounds - rows[:, :3] @ centre) / norm
    w = abs(z) + max(float(s.min()), 0.0)
    delta = (BALL_MARGIN * (1.0 + w) + 1e-12 * (np.abs(bounds) + norm * w)) / norm
    radius = float(np.min(s - delta)) * (1.0 - 1e-12)
    if not radius > 0.0:
        return none
    return np.array([0.0, 0.0, z, radius * radius])
