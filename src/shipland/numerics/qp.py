"""Small dense convex QP for the hot path: Goldfarb-Idnani dual active set, allocation free.

``solve_qp_into`` solves ``min 1/2 x^T H x + f^T x  s.t.  A x <= b`` for a symmetric positive
definite ``H`` (n up to a few, m up to about a hundred rows), by the dual method of Goldfarb and
Idnani (1983) in the product form that quadprog uses: with ``H = L L^T`` and the active normals
``N`` (one column per active row), ``J = L^-T Q`` where ``L^-1 N = Q [R; 0]``; the first ``q``
columns of ``J`` span the active normals, the others their ``H``-orthogonal complement. It starts
at the unconstrained minimum ``x = -H^-1 f`` and repeats, until no row is violated:

1. take the most violated row ``p`` (largest ``(a_p x - b_p) / ||a_p||``);
2. with ``d = J^T a_p``: primal direction ``z = J2 d2`` (``x`` moves by ``-t z``, which keeps the
   active rows at equality), dual direction ``r = R^-1 d1`` (the active multipliers move by
   ``-t r`` while the one of ``p`` grows by ``t``);
3. full step ``t2 = violation / (a_p z)``, partial step ``t1 = min u_j / r_j`` over ``r_j > 0``;
   ``t2 <= t1``: add ``p`` (Givens rotations of ``d`` into ``J`` and ``R``), back to 1; else drop
   the row that reached a zero multiplier (Givens rotations restore ``R``) and redo 2 with the
   same ``p``. When ``a_p`` depends linearly on the active normals (``z = 0``) only the dual step
   exists; when in addition no ``r_j`` is positive, ``a_p`` is a non-positive combination of
   the active normals and the rows are inconsistent: ``QP_INFEASIBLE``.

Rows are normalised inside the solver (each row and its bound divided by the row's norm when
violations, steps and tolerances are computed; a norm is computed the first time its row is
violated), so callers need not scale them: rows of norm 1e-5 or 1e5, or mixed, solve as well as
unit rows. A row of norm ``<= TINY_ROW`` is a zero row: satisfied when its bound is ``>= 0``,
otherwise the problem is infeasible. Tolerances (in the units of ``x``, relative):

* a row counts as violated when ``(a x - b) / ||a|| > 1e-12 (|b| / ||a|| + ||x||)
  + 1e-14 ||x_unconstrained||``;
* ``a_p`` counts as dependent on the active normals when ``||d2|| <= 1e-10 ||d||`` (an angle
  of 1e-10 rad in the metric of ``H``);
* ``r_j`` counts as positive when ``r_j > 1e-12 max |r|``.

Duplicate rows, positive multiples of a row, more rows through one vertex than variables and
linearly dependent active rows are handled (the dependent row is exchanged by a dual step). The
number of steps is capped at ``4 (m + n) + 10`` (``QP_MAX_ITER``).

The visibility filter's QP with slacks (:mod:`shipland.control.visibility`) and the thrust and
tilt polyhedron (:mod:`shipland.control.limits`) are built on it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba.extending import register_jitable

from shipland.jit import inline_kernel, kernel

QP_OPTIMAL = 0
QP_INFEASIBLE = 1
QP_MAX_ITER = 2
QP_NOT_CONVEX = 3  # the Cholesky factorisation of H failed: H is not positive definite

TINY_ROW = 1e-300  # rows of smaller norm are zero rows
FEAS_TOL = 1e-12  # violation tolerance, relative to |b| / ||a|| + ||x||
PATH_TOL = 1e-14  # violation tolerance, relative to ||x_unconstrained||
DEP_TOL = 1e-10  # ||d2|| / ||d|| below which a row depends on the active ones
DUAL_TOL = 1e-12  # r_j / max |r| above which a multiplier decreases


class QPWork(NamedTuple):
    """Work arrays of :func:`solve_qp_into` and :func:`filter_with_slack_into` for problems of up
    to ``n_max`` variables and ``m_max`` rows (:func:`make_qp_work`). After a solve, ``active``
    holds the indices of the ``n_active[0]`` active rows, ``lam`` their multipliers for the
    normalised rows, ``mult`` the multiplier of every row in the caller's scale (0 when
    inactive), so that ``H x + f + A^T mult = 0`` at the optimum."""

    chol: np.ndarray  # (n_max, n_max) L with H = L L^T (lower triangle)
    jmat: np.ndarray  # (n_max, n_max) J = L^-T Q
    rmat: np.ndarray  # (n_max, n_max) R, upper triangular, first n_active columns
    dvec: np.ndarray  # (n_max,) J^T a_p
    zvec: np.ndarray  # (n_max,) primal direction
    rvec: np.ndarray  # (n_max,) dual direction
    lam: np.ndarray  # (n_max,) multipliers of the active (normalised) rows
    active: np.ndarray  # (2 n_max + 1,) int64: [:n_active] the indices of the active rows;
    # [n_max] the size q of an active set kept to be tried first and [n_max + 1:][:q] its rows
    # (the safety filter's warm start, set_guess; a field of its own would enlarge the tuple
    # that the closed loop passes, which measurably slows every step)
    n_active: np.ndarray  # (1,) int64, number of active rows
    iterations: np.ndarray  # (1,) int64, steps taken by the last solve
    mult: np.ndarray  # (m_max,) multiplier of each row in the caller's scale
    inv_norm: np.ndarray  # (m_max,) 1 / ||a_i|| (0: zero row, -1: not computed)
    is_active: np.ndarray  # (m_max,) int64 flags
    residual: np.ndarray  # (m_max,) rows x - bounds at the current iterate
    hess3: np.ndarray  # (3, 3) phase-1 Hessian of the filter
    lin3: np.ndarray  # (3,) phase-1 linear term
    rows4: np.ndarray  # (m_max, 4) rows of the filter (hard first, then soft, then -s <= 0)
    bounds4: np.ndarray  # (m_max,)
    hess4: np.ndarray  # (4, 4) phase-2 Hessian diag(1, 1, 1, slack_weight)
    lin4: np.ndarray  # (4,)
    x4: np.ndarray  # (4,) phase-2 solution (u, s)
    ball: np.ndarray  # (4,) [c_x, c_y, c_z, r2]: see n_ball
    n_ball: np.ndarray  # (1,) int64: rows[:n_ball] of the problems solved with this work hold
    # strictly (negative computed residuals) wherever (x[:3] - c)^2 <= r2
    # (shipland.control.limits.inner_ball); 0: none known


@register_jitable  # callable from compiled code (make_slack_work); still plain Python
def make_qp_work(n_max: int, m_max: int) -> QPWork:
    """Allocate the work arrays for up to ``n_max`` variables and ``m_max`` rows (plain Python;
    it also compiles with ``numba.njit`` for work made inside compiled code).

    :func:`filter_with_slack_into` needs ``n_max >= 4`` and ``m_max >= n_soft + n_hard + 1``.
    """
    n_max = max(int(n_max), 1)
    m_max = max(int(m_max), 1)
    f8, i8 = np.float64, np.int64
    ball = np.zeros(4, f8)
    ball[3] = -1.0  # no ball (and n_ball = 0)
    return QPWork(
        np.zeros((n_max, n_max), f8), np.zeros((n_max, n_max), f8),
        np.zeros((n_max, n_max), f8), np.zeros(n_max, f8), np.zeros(n_max, f8),
        np.zeros(n_max, f8), np.zeros(n_max, f8), np.zeros(2 * n_max + 1, i8), np.zeros(1, i8),
        np.zeros(1, i8), np.zeros(m_max, f8), np.zeros(m_max, f8), np.zeros(m_max, i8),
        np.zeros(m_max, f8),
        np.zeros((3, 3), f8), np.zeros(3, f8), np.zeros((m_max, 4), f8), np.zeros(m_max, f8),
        np.zeros((4, 4), f8), np.zeros(4, f8), np.zeros(4, f8), ball, np.zeros(1, i8),
    )


@register_jitable
def set_guess(work: QPWork, rows: np.ndarray, count: int) -> None:
    """Keep ``rows[:count]`` as the active set to try first (``count = 0``: none; plain Python
    and compiled code alike). Where it is stored: :class:`QPWork`'s ``active``."""
    base = work.jmat.shape[0]
    work.active[base] = count
    for j in range(count):
        work.active[base + 1 + j] = rows[j]


@register_jitable
def guess_size(work: QPWork) -> int:
    """The size of the active set kept to be tried first (:func:`set_guess`)."""
    return work.active[work.jmat.shape[0]]


@register_jitable
def guess_row(work: QPWork, j: int) -> int:
    """Row ``j`` of the active set kept to be tried first (:func:`set_guess`)."""
    return work.active[work.jmat.shape[0] + 1 + j]


@kernel
def active_count(work: QPWork) -> int:
    """Number of rows active at the end of the last solve."""
    return work.n_active[0]


@kernel
def row_norm(rows: np.ndarray, i: int, n: int) -> float:
    """Euclidean norm of ``rows[i, :n]``, rescaled when the sum of squares could have under- or
    overflowed."""
    s = 0.0
    for j in range(n):
        s += rows[i, j] * rows[i, j]
    if 1e-280 < s < 1e280:
        return np.sqrt(s)
    big = 0.0
    for j in range(n):
        big = max(big, abs(rows[i, j]))
    if big == 0.0 or not np.isfinite(big):
        return big
    s = 0.0
    for j in range(n):
        v = rows[i, j] / big
        s += v * v
    return big * np.sqrt(s)


@kernel
def _row_dot(rows: np.ndarray, i: int, x: np.ndarray, n: int) -> float:
    s = 0.0
    for j in range(n):
        s += rows[i, j] * x[j]
    return s


@kernel
def _norm(x: np.ndarray, n: int) -> float:
    s = 0.0
    for j in range(n):
        s += x[j] * x[j]
    return np.sqrt(s)


@kernel
def max_violation(rows: np.ndarray, bounds: np.ndarray, m: int, x: np.ndarray) -> float:
    """Largest violation ``(rows[i] x - bounds[i]) / max(||rows[i]||, TINY_ROW)`` over ``i < m``,
    0 when no row is violated: the distance (units of ``x``) by which ``x`` is outside the worst
    half-space. The residual check to run after a solve."""
    n = x.shape[0]
    worst = 0.0
    for i in range(m):
        v = (_row_dot(rows, i, x, n) - bounds[i]) / max(row_norm(rows, i, n), TINY_ROW)
        worst = max(worst, v)
    return worst


@kernel
def _factor_into(hessian: np.ndarray, n: int, chol: np.ndarray, jmat: np.ndarray) -> bool:
    """``H = L L^T`` (lower triangle of ``H`` read) and ``J = L^-T`` (upper triangular).
    Returns False when ``H`` is not positive definite."""
    for j in range(n):
        s = hessian[j, j]
        for k in range(j):
            s -= chol[j, k] * chol[j, k]
        if not s > 0.0:
            return False
        ljj = np.sqrt(s)
        inv = 1.0 / ljj
        chol[j, j] = ljj
        jmat[j, j] = inv
        for i in range(j + 1, n):
            t = hessian[i, j]
            for k in range(j):
                t -= chol[i, k] * chol[j, k]
            chol[i, j] = t * inv
    # column c of L^-1 by forward substitution, stored as row c of J = L^-T
    for c in range(n):
        for i in range(c):
            jmat[c, i] = 0.0
        for i in range(c + 1, n):
            t = 0.0
            for k in range(c, i):
                t -= chol[i, k] * jmat[c, k]
            jmat[c, i] = t * jmat[i, i]
    return True


@kernel
def _unconstrained_into(jmat: np.ndarray, linear: np.ndarray, n: int, tmp: np.ndarray,
                        x: np.ndarray) -> None:
    """``x = -H^-1 f = -J J^T f``."""
    for i in range(n):
        s = 0.0
        for k in range(n):
            s += jmat[k, i] * linear[k]
        tmp[i] = s
    for i in range(n):
        s = 0.0
        for k in range(n):
            s += jmat[i, k] * tmp[k]
        x[i] = -s


@kernel
def _inverse_norm(rows, i, n, inv_norm) -> float:
    """``1 / ||a_i||`` (0 for a zero row), computed on first use and kept in ``inv_norm``."""
    inv = inv_norm[i]
    if inv < 0.0:
        nrm = row_norm(rows, i, n)
        inv = 1.0 / nrm if nrm > TINY_ROW else 0.0
        inv_norm[i] = inv
    return inv


@kernel
def _residuals_into(rows, bounds, first, m, n, x, residual) -> None:
    """``residual[i] = rows[i] x - bounds[i]`` for ``first <= i < m``; written out for 3 and 4
    variables (with ``x`` in registers this is several times faster than the loop over ``n``)."""
    if n == 3:
        x0, x1, x2 = x[0], x[1], x[2]
        for i in range(first, m):
            residual[i] = rows[i, 0] * x0 + rows[i, 1] * x1 + rows[i, 2] * x2 - bounds[i]
    elif n == 4:
        x0, x1, x2, x3 = x[0], x[1], x[2], x[3]
        for i in range(first, m):
            residual[i] = (rows[i, 0] * x0 + rows[i, 1] * x1 + rows[i, 2] * x2
                           + rows[i, 3] * x3 - bounds[i])
    else:
        for i in range(first, m):
            residual[i] = _row_dot(rows, i, x, n) - bounds[i]


@kernel
def first_row_to_check(x: np.ndarray, m: int, n_ball: np.ndarray, ball: np.ndarray) -> int:
    """First row that may be violated at ``x``: ``min(n_ball[0], m)`` when ``x[:3]`` is inside
    ``ball`` (the rows before hold strictly there, so their residuals are negative and they are
    passed over anyway), else 0 (:class:`QPWork`'s ``n_ball`` and ``ball``)."""
    first = n_ball[0]
    if first <= 0:
        return 0
    e0, e1, e2 = x[0] - ball[0], x[1] - ball[1], x[2] - ball[2]
    if e0 * e0 + e1 * e1 + e2 * e2 <= ball[3]:
        return min(first, m)
    return 0


@kernel
def violation_tolerance(bound: float, inv_norm: float, x_norm: float,
                        x_unc_norm: float) -> float:
    """The normalised violation beyond which a row counts as violated (module docstring):
    ``FEAS_TOL (|b| / ||a|| + ||x||) + PATH_TOL ||x_unconstrained||``, with ``1 / ||a||`` given."""
    return FEAS_TOL * (abs(bound) * inv_norm + x_norm) + PATH_TOL * x_unc_norm


@kernel
def _most_violated(rows, bounds, m, n, x, inv_norm, is_active, residual, x_unc_norm,
                   n_ball, ball) -> tuple[int, float]:
    """Inactive row with the largest normalised violation beyond the tolerance, and that
    violation: ``(-1, 0.0)`` when none, ``(i, inf)`` for a zero row with a negative bound.
    Rows with ``a x <= b`` are passed over without computing their norm, and rows the work's
    ball proves to hold (:func:`first_row_to_check`) without computing their residual."""
    first = first_row_to_check(x, m, n_ball, ball)
    _residuals_into(rows, bounds, first, m, n, x, residual)
    x_norm = _norm(x, n)
    best = -1
    best_v = 0.0
    for i in range(first, m):
        v = residual[i]
        if not v > 0.0 or is_active[i] != 0:
            continue
        inv = _inverse_norm(rows, i, n, inv_norm)
        if inv == 0.0:
            if bounds[i] < 0.0:
                return i, np.inf
            continue
        v *= inv
        if v > violation_tolerance(bounds[i], inv, x_norm, x_unc_norm) and v > best_v:
            best = i
            best_v = v
    return best, best_v


@kernel
def _directions(rows, p, inv, n, q, jm, rm, d, z, r) -> tuple[float, float, float]:
    """``d = J^T a_p`` (normalised row), ``z = J2 d2``, ``r = R^-1 d1``. Returns
    ``(||d2||^2, ||d||^2, a_p z)``."""
    dd = 0.0
    d2 = 0.0
    for j in range(n):
        s = 0.0
        for k in range(n):
            s += jm[k, j] * rows[p, k]
        s *= inv
        d[j] = s
        dd += s * s
        if j >= q:
            d2 += s * s
    az = 0.0
    for i in range(n):
        s = 0.0
        for j in range(q, n):
            s += jm[i, j] * d[j]
        z[i] = s
        az += rows[p, i] * s
    for i in range(q - 1, -1, -1):
        s = d[i]
        for j in range(i + 1, q):
            s -= rm[i, j] * r[j]
        r[i] = s / rm[i, i]
    return d2, dd, az * inv


@kernel
def _rotate_columns(mat, n, c0, c1, c, s) -> None:
    """Columns ``c0, c1`` of ``mat[:n]`` <- ``(c col0 + s col1, -s col0 + c col1)``."""
    for i in range(n):
        a = mat[i, c0]
        b = mat[i, c1]
        mat[i, c0] = c * a + s * b
        mat[i, c1] = -s * a + c * b


@kernel
def _add_row(p, n, q, d, jm, rm, active, is_active) -> None:
    """Append row ``p`` as active row ``q``: rotate ``d[q:]`` into ``d[q]`` (and ``J`` along),
    then ``R[:q+1, q] = d[:q+1]``."""
    for j in range(n - 1, q, -1):
        b = d[j]
        if b == 0.0:
            continue
        a = d[j - 1]
        h = np.sqrt(a * a + b * b)
        c = a / h
        s = b / h
        d[j - 1] = h
        d[j] = 0.0
        _rotate_columns(jm, n, j - 1, j, c, s)
    for i in range(q + 1):
        rm[i, q] = d[i]
    active[q] = p
    is_active[p] = 1


@kernel
def _drop_row(k, n, q, jm, rm, active, lam, is_active) -> None:
    """Remove active row number ``k`` of ``q``: shift the later columns of ``R`` left and
    restore its triangular form by Givens rotations (applied to ``J`` as well)."""
    is_active[active[k]] = 0
    for j in range(k, q - 1):
        for i in range(j + 2):
            rm[i, j] = rm[i, j + 1]
        active[j] = active[j + 1]
        lam[j] = lam[j + 1]
    for j in range(k, q - 1):
        a = rm[j, j]
        b = rm[j + 1, j]
        if b == 0.0:
            continue
        h = np.sqrt(a * a + b * b)
        c = a / h
        s = b / h
        rm[j, j] = h
        rm[j + 1, j] = 0.0
        for col in range(j + 1, q - 1):
            t0 = rm[j, col]
            t1 = rm[j + 1, col]
            rm[j, col] = c * t0 + s * t1
            rm[j + 1, col] = -s * t0 + c * t1
        _rotate_columns(jm, n, j, j + 1, c, s)


@kernel
def _blocking_row(q, lam, r) -> tuple[int, float]:
    """Partial step ``t1 = min u_j / r_j`` over the ``r_j`` that count as positive, and its
    row number (``-1, inf`` when none)."""
    r_max = 0.0
    for j in range(q):
        r_max = max(r_max, abs(r[j]))
    k = -1
    t1 = np.inf
    for j in range(q):
        if r[j] > DUAL_TOL * r_max:
            t = lam[j] / r[j]
            if t < t1:
                t1 = t
                k = j
    return k, t1


@kernel
def _dual_step(q, t, lam, r) -> None:
    """Active multipliers ``u_j <- max(u_j - t r_j, 0)``."""
    for j in range(q):
        lam[j] = max(lam[j] - t * r[j], 0.0)


@inline_kernel
def record_solution(q, m, it, work) -> None:
    """Publish the active set and the multipliers in the caller's row scale."""
    _record_solution(q, m, it, work.n_active, work.iterations, work.mult, work.active, work.lam,
                     work.inv_norm)


@kernel
def _record_solution(q, m, it, n_active, iterations, mult, active, lam, inv_norm) -> None:
    """:func:`record_solution` on the arrays it writes and reads (a call given the whole work
    tuple passes every one of its arrays)."""
    n_active[0] = q
    iterations[0] = it
    for i in range(m):
        mult[i] = 0.0
    for j in range(q):
        i = active[j]
        mult[i] = lam[j] * inv_norm[i]


@kernel
def solve_qp_into(hessian: np.ndarray, linear: np.ndarray, rows: np.ndarray,
                  bounds: np.ndarray, m: int, work: QPWork, x: np.ndarray) -> int:
    """``min 1/2 x^T H x + f^T x  s.t.  rows[i] x <= bounds[i], i < m`` (Goldfarb-Idnani).

    Parameters
    ----------
    hessian : (n, n) symmetric positive definite ``H`` (its lower triangle is read).
    linear : (n,) ``f``; ``n = linear.shape[0]`` must not exceed the work's ``n_max``.
    rows : (m_max, >= n) rows ``a_i`` (first ``m`` used, columns past ``n`` ignored), any scale.
    bounds : (m_max,) ``b_i``, in the units of ``a_i x``.
    m : number of rows used, ``0 <= m <= min(m_max, work m_max)``.
    work : :class:`QPWork`; gets the active set and multipliers (``n_active``, ``active``,
        ``lam``, ``mult``, ``iterations``). When its ``n_ball`` is positive, the caller knows
        that ``rows[:n_ball]`` hold strictly wherever ``||x[:3] - c||^2 <= r2`` (``ball =
        [c, r2]``, computed as ``(x_0 - c_0)^2 + (x_1 - c_1)^2 + (x_2 - c_2)^2``; see
        :func:`shipland.control.limits.inner_ball`): at an iterate inside the ball they are
        not read (they could not be chosen), which changes nothing in the result.
    x : (n,) output.

    Returns
    -------
    ``QP_OPTIMAL`` (``x`` optimal to the tolerances of the module docstring),
    ``QP_INFEASIBLE`` (the rows are inconsistent; ``x`` is the last iterate: it satisfies the
    active rows but not all rows), ``QP_MAX_ITER`` (step cap reached; ``x`` is the last iterate)
    or ``QP_NOT_CONVEX`` (``H`` not positive definite; ``x`` untouched).
    """
    n = linear.shape[0]
    if (hessian.shape[0] < n or hessian.shape[1] < n or x.shape[0] < n
            or work.jmat.shape[0] < n):
        raise ValueError("solve_qp_into: n exceeds the work arrays or the Hessian")
    if m < 0 or m > rows.shape[0] or m > bounds.shape[0] or m > work.mult.shape[0]:
        raise ValueError("solve_qp_into: m exceeds the rows, bounds or work arrays")
    if m > 0 and rows.shape[1] < n:
        raise ValueError("solve_qp_into: rows have fewer than n columns")
    if work.n_ball[0] > 0 and n < 3:
        raise ValueError("solve_qp_into: a ball of rows needs n >= 3")
    if not _factor_into(hessian, n, work.chol, work.jmat):
        record_solution(0, m, 0, work)
        return QP_NOT_CONVEX
    _unconstrained_into(work.jmat, linear, n, work.dvec, x)
    x_unc_norm = _norm(x, n)
    jm, rm, d, z, r = work.jmat, work.rmat, work.dvec, work.zvec, work.rvec
    lam, active, is_active, inv_norm = work.lam, work.active, work.is_active, work.inv_norm
    for i in range(m):
        is_active[i] = 0
        inv_norm[i] = -1.0  # not computed yet
    q = 0
    it = 0
    max_iter = 4 * (m + n) + 10
    while True:
        p, viol = _most_violated(rows, bounds, m, n, x, inv_norm, is_active, work.residual,
                                 x_unc_norm, work.n_ball, work.ball)
        if p < 0:
            break
        if viol == np.inf:  # zero row with a negative bound
            record_solution(q, m, it, work)
            return QP_INFEASIBLE
        inv = inv_norm[p]
        u_plus = 0.0
        while True:
            it += 1
            if it > max_iter:
                record_solution(q, m, it - 1, work)
                return QP_MAX_ITER
            d2, dd, az = _directions(rows, p, inv, n, q, jm, rm, d, z, r)
            k, t1 = _blocking_row(q, lam, r)
            if d2 <= DEP_TOL * DEP_TOL * dd or not az > 0.0:
                # a_p depends on the active normals: dual step only, or infeasible
                if k < 0:
                    record_solution(q, m, it, work)
                    return QP_INFEASIBLE
                _dual_step(q, t1, lam, r)
                u_plus += t1
                _drop_row(k, n, q, jm, rm, active, lam, is_active)
                q -= 1
                continue
            t2 = max(viol, 0.0) / az
            if t2 <= t1:
                for i in range(n):
                    x[i] -= t2 * z[i]
                _dual_step(q, t2, lam, r)
                lam[q] = u_plus + t2
                _add_row(p, n, q, d, jm, rm, active, is_active)
                q += 1
                break
            for i in range(n):
                x[i] -= t1 * z[i]
            _dual_step(q, t1, lam, r)
            u_plus += t1
            _drop_row(k, n, q, jm, rm, active, lam, is_active)
            q -= 1
            viol = (_row_dot(rows, p, x, n) - bounds[p]) * inv
    record_solution(q, m, it, work)
    return QP_OPTIMAL
