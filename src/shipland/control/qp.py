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

``filter_with_slack_into`` is the safety filter with soft rows (a slack ``s``, two phases) and
``thrust_tilt_rows_into`` writes a polyhedral inner approximation of the thrust ball and tilt
cone as rows for it. ``filter_with_row_slacks_into`` is the same filter with one slack per soft
row in its second phase. With one shared slack, the row that is farthest from holding sets the
slack for all: with a camera fixed to the body, the row of an image point deep inside the field
of view can be violated by a large amount (its value is driven by the vehicle's rotation, not by
the command), and the shared slack then relaxes the rows that could hold, such as that of the
point nearest the edge, by as much; with a slack per row each row is relaxed only as far as its
own violation pays for. All functions here are kernels (``shipland.jit``; the thin entry point
``filter_with_row_slacks_into`` is inlined into compiled callers) except the work allocators
:func:`make_qp_work` and :func:`make_slack_work` (plain Python that also compiles).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from numba.extending import register_jitable

from shipland.jit import ERROR_MODEL, kernel

# A kernel that numba inlines into compiled callers (in its IR): for a thin entry point whose
# many array arguments would otherwise all be passed on every call.
_inline_kernel = njit(cache=True, _nrt=False, inline="always", error_model=ERROR_MODEL)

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
    active: np.ndarray  # (n_max,) int64, indices of the active rows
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


@register_jitable  # callable from compiled code (make_slack_work); still plain Python
def make_qp_work(n_max: int, m_max: int) -> QPWork:
    """Allocate the work arrays for up to ``n_max`` variables and ``m_max`` rows (plain Python;
    it also compiles with ``numba.njit`` for work made inside compiled code).

    :func:`filter_with_slack_into` needs ``n_max >= 4`` and ``m_max >= n_soft + n_hard + 1``.
    """
    n_max = max(int(n_max), 1)
    m_max = max(int(m_max), 1)
    f8, i8 = np.float64, np.int64
    return QPWork(
        np.zeros((n_max, n_max), f8), np.zeros((n_max, n_max), f8),
        np.zeros((n_max, n_max), f8), np.zeros(n_max, f8), np.zeros(n_max, f8),
        np.zeros(n_max, f8), np.zeros(n_max, f8), np.zeros(n_max, i8), np.zeros(1, i8),
        np.zeros(1, i8), np.zeros(m_max, f8), np.zeros(m_max, f8), np.zeros(m_max, i8),
        np.zeros(m_max, f8),
        np.zeros((3, 3), f8), np.zeros(3, f8), np.zeros((m_max, 4), f8), np.zeros(m_max, f8),
        np.zeros((4, 4), f8), np.zeros(4, f8), np.zeros(4, f8),
    )


class SlackWork(NamedTuple):
    """Work arrays of the phase-2 QP of :func:`filter_with_row_slacks_into` for up to
    ``n_soft_max`` soft rows and ``m_hard_max`` hard rows (:func:`make_slack_work`): ``n_max = 3
    + n_soft_max`` variables ``(u, s_0, ..., s_{n_soft - 1})``, ``m_max = m_hard_max + 2
    n_soft_max`` rows (hard first, then the soft rows with their slacks, then ``-s_i <= 0``).
    After a phase-2 solve, ``qp`` holds its active set and multipliers and ``x`` its solution."""

    qp: QPWork  # work of solve_qp_into for n_max variables and m_max rows
    hess: np.ndarray  # (n_max, n_max) diag(1, 1, 1, slack_weight, ...)
    lin: np.ndarray  # (n_max,) (-u_nominal, 0, ...)
    rows: np.ndarray  # (m_max, n_max)
    bounds: np.ndarray  # (m_max,)
    x: np.ndarray  # (n_max,) phase-2 solution (u, s)


def make_slack_work(n_soft_max: int, m_hard_max: int) -> SlackWork:
    """Allocate the phase-2 work of :func:`filter_with_row_slacks_into` for up to
    ``n_soft_max`` soft rows and ``m_hard_max`` hard rows (plain Python; it also compiles with
    ``numba.njit`` for work made inside compiled code)."""
    n_soft_max = max(int(n_soft_max), 0)
    m_hard_max = max(int(m_hard_max), 0)
    n_max = 3 + n_soft_max
    m_max = max(m_hard_max + 2 * n_soft_max, 1)
    f8 = np.float64
    return SlackWork(
        make_qp_work(n_max, m_max), np.zeros((n_max, n_max), f8), np.zeros(n_max, f8),
        np.zeros((m_max, n_max), f8), np.zeros(m_max, f8), np.zeros(n_max, f8),
    )


@kernel
def active_count(work: QPWork) -> int:
    """Number of rows active at the end of the last solve."""
    return work.n_active[0]


@kernel
def _row_norm(rows: np.ndarray, i: int, n: int) -> float:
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
        v = (_row_dot(rows, i, x, n) - bounds[i]) / max(_row_norm(rows, i, n), TINY_ROW)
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
        nrm = _row_norm(rows, i, n)
        inv = 1.0 / nrm if nrm > TINY_ROW else 0.0
        inv_norm[i] = inv
    return inv


@kernel
def _residuals_into(rows, bounds, m, n, x, residual) -> None:
    """``residual[i] = rows[i] x - bounds[i]`` for ``i < m``; written out for 3 and 4 variables
    (with ``x`` in registers this is several times faster than the loop over ``n``)."""
    if n == 3:
        x0, x1, x2 = x[0], x[1], x[2]
        for i in range(m):
            residual[i] = rows[i, 0] * x0 + rows[i, 1] * x1 + rows[i, 2] * x2 - bounds[i]
    elif n == 4:
        x0, x1, x2, x3 = x[0], x[1], x[2], x[3]
        for i in range(m):
            residual[i] = (rows[i, 0] * x0 + rows[i, 1] * x1 + rows[i, 2] * x2
                           + rows[i, 3] * x3 - bounds[i])
    else:
        for i in range(m):
            residual[i] = _row_dot(rows, i, x, n) - bounds[i]


@kernel
def _most_violated(rows, bounds, m, n, x, inv_norm, is_active, residual,
                   x_unc_norm) -> tuple[int, float]:
    """Inactive row with the largest normalised violation beyond the tolerance, and that
    violation: ``(-1, 0.0)`` when none, ``(i, inf)`` for a zero row with a negative bound.
    Rows with ``a x <= b`` are passed over without computing their norm."""
    _residuals_into(rows, bounds, m, n, x, residual)
    x_norm = _norm(x, n)
    best = -1
    best_v = 0.0
    for i in range(m):
        v = residual[i]
        if not v > 0.0 or is_active[i] != 0:
            continue
        inv = _inverse_norm(rows, i, n, inv_norm)
        if inv == 0.0:
            if bounds[i] < 0.0:
                return i, np.inf
            continue
        v *= inv
        tol = FEAS_TOL * (abs(bounds[i]) * inv + x_norm) + PATH_TOL * x_unc_norm
        if v > tol and v > best_v:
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


@kernel
def _finish(q, m, it, work) -> None:
    """Publish the active set and the multipliers in the caller's row scale."""
    work.n_active[0] = q
    work.iterations[0] = it
    for i in range(m):
        work.mult[i] = 0.0
    for j in range(q):
        i = work.active[j]
        work.mult[i] = work.lam[j] * work.inv_norm[i]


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
        ``lam``, ``mult``, ``iterations``).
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
    if not _factor_into(hessian, n, work.chol, work.jmat):
        _finish(0, m, 0, work)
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
                                 x_unc_norm)
        if p < 0:
            break
        if viol == np.inf:  # zero row with a negative bound
            _finish(q, m, it, work)
            return QP_INFEASIBLE
        inv = inv_norm[p]
        u_plus = 0.0
        while True:
            it += 1
            if it > max_iter:
                _finish(q, m, it - 1, work)
                return QP_MAX_ITER
            d2, dd, az = _directions(rows, p, inv, n, q, jm, rm, d, z, r)
            k, t1 = _blocking_row(q, lam, r)
            if d2 <= DEP_TOL * DEP_TOL * dd or not az > 0.0:
                # a_p depends on the active normals: dual step only, or infeasible
                if k < 0:
                    _finish(q, m, it, work)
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
    _finish(q, m, it, work)
    return QP_OPTIMAL


@kernel
def _satisfied(rows: np.ndarray, bounds: np.ndarray, m: int, u: np.ndarray) -> bool:
    """Whether ``rows[i] u <= bounds[i]`` holds exactly (in floating point) for all ``i < m``."""
    for i in range(m):
        if not rows[i, 0] * u[0] + rows[i, 1] * u[1] + rows[i, 2] * u[2] <= bounds[i]:
            return False
    return True


@kernel
def _phase_one_into(u_nominal, soft_rows, soft_bounds, n_soft, hard_rows, hard_bounds, n_hard,
                    work, out) -> int:
    """Phase 1 of the filters: ``out = u_nominal`` bitwise when no row is violated (no QP is
    solved), otherwise the projection of ``u_nominal`` onto the hard and soft rows, copied into
    ``work.rows4[:n_hard + n_soft, :3]`` (hard first, ``rows4[:n_hard, 3] = 0``) and
    ``work.bounds4``. Returns the status of that QP (``QP_OPTIMAL`` for the short cut)."""
    m = n_soft + n_hard
    if _satisfied(soft_rows, soft_bounds, n_soft, u_nominal) and _satisfied(
            hard_rows, hard_bounds, n_hard, u_nominal):
        for i in range(3):
            out[i] = u_nominal[i]
        _finish(0, m, 0, work)
        return QP_OPTIMAL
    rows4, b4 = work.rows4, work.bounds4
    for i in range(n_hard):
        for j in range(3):
            rows4[i, j] = hard_rows[i, j]
        rows4[i, 3] = 0.0
        b4[i] = hard_bounds[i]
    for i in range(n_soft):
        for j in range(3):
            rows4[n_hard + i, j] = soft_rows[i, j]
        b4[n_hard + i] = soft_bounds[i]
    for i in range(3):
        for j in range(3):
            work.hess3[i, j] = 1.0 if i == j else 0.0
        work.lin3[i] = -u_nominal[i]
    return solve_qp_into(work.hess3, work.lin3, rows4, b4, m, work, out)


@kernel
def filter_with_slack_into(u_nominal: np.ndarray, soft_rows: np.ndarray,
                           soft_bounds: np.ndarray, n_soft: int, hard_rows: np.ndarray,
                           hard_bounds: np.ndarray, n_hard: int, slack_weight: float,
                           work: QPWork, out: np.ndarray) -> tuple[int, float]:
    """Safety filter with soft rows: ``u`` (m/s^2) closest to ``u_nominal`` under hard rows,
    with the soft rows relaxed by one slack only when they cannot all hold.

    Phase 1: ``min ||u - u_nominal||^2  s.t.  soft_rows[i] u <= soft_bounds[i] (i < n_soft),
    hard_rows[i] u <= hard_bounds[i] (i < n_hard)``. Phase 2 (only when phase 1 is not
    optimal): ``min ||u - u_nominal||^2 + slack_weight s^2`` over ``(u, s)`` subject to the hard
    rows, the soft rows normalised with the slack subtracted,
    ``soft_rows[i] u / ||soft_rows[i]|| - s <= soft_bounds[i] / ||soft_rows[i]||`` (so ``s`` is
    a distance, m/s^2; a zero soft row reads ``-s <= soft_bounds[i]``), and ``-s <= 0``.

    Parameters
    ----------
    u_nominal : (3,) nominal command, m/s^2.
    soft_rows, soft_bounds : (>= n_soft, 3) and (>= n_soft,), any row scale.
    hard_rows, hard_bounds : (>= n_hard, 3) and (>= n_hard,).
    slack_weight : weight of ``s^2`` against ``||u - u_nominal||^2``, > 0.
    work : :class:`make_qp_work` with ``n_max >= 4``, ``m_max >= n_soft + n_hard + 1``; after
        the call it holds the active set of the last QP solved (rows numbered hard first, then
        soft, then ``-s <= 0``).
    out : (3,) filtered command.

    Returns
    -------
    ``(status, slack)``:

    * no row violated by ``u_nominal``: ``(QP_OPTIMAL, 0.0)``, ``out`` is ``u_nominal``
      bitwise (no QP is solved);
    * phase 1 optimal: ``(QP_OPTIMAL, 0.0)``, ``out`` its solution;
    * phase 2 optimal: ``(QP_OPTIMAL, s)`` with ``s >= 0``, ``out`` the ``u`` of phase 2 (hard
      rows hold, soft rows within ``s``);
    * phase 2 at the step cap: ``(QP_MAX_ITER, s)``, ``out`` and ``s`` its last iterate;
    * phase 2 infeasible (the hard rows alone are inconsistent): ``(QP_INFEASIBLE, nan)``,
      ``out`` the projection of ``u_nominal`` onto the hard rows if that QP solves, otherwise
      ``u_nominal``;
    * phase 2 needed but ``slack_weight <= 0``: ``(QP_NOT_CONVEX, nan)``, ``out`` is
      ``u_nominal``.
    """
    m = n_soft + n_hard
    if work.jmat.shape[0] < 4 or work.rows4.shape[0] < m + 1:
        raise ValueError("filter_with_slack_into: work needs n_max >= 4, m_max >= m + 1")
    if _phase_one_into(u_nominal, soft_rows, soft_bounds, n_soft, hard_rows, hard_bounds,
                       n_hard, work, out) == QP_OPTIMAL:
        return QP_OPTIMAL, 0.0
    rows4, b4 = work.rows4, work.bounds4
    if not slack_weight > 0.0:
        for i in range(3):
            out[i] = u_nominal[i]
        return QP_NOT_CONVEX, np.nan

    for i in range(n_soft):
        row = n_hard + i
        nrm = _row_norm(rows4, row, 3)
        inv = 1.0 / nrm if nrm > TINY_ROW else 0.0
        for j in range(3):
            rows4[row, j] *= inv
        rows4[row, 3] = -1.0
        if inv != 0.0:
            b4[row] *= inv
    for j in range(3):
        rows4[m, j] = 0.0
    rows4[m, 3] = -1.0
    b4[m] = 0.0
    for i in range(4):
        for j in range(4):
            work.hess4[i, j] = 0.0
        work.hess4[i, i] = 1.0
        work.lin4[i] = -u_nominal[i] if i < 3 else 0.0
    work.hess4[3, 3] = slack_weight
    status = solve_qp_into(work.hess4, work.lin4, rows4, b4, m + 1, work, work.x4)
    if status == QP_INFEASIBLE:
        if solve_qp_into(work.hess3, work.lin3, rows4, b4, n_hard, work, out) != QP_OPTIMAL:
            for i in range(3):
                out[i] = u_nominal[i]
        return QP_INFEASIBLE, np.nan
    for i in range(3):
        out[i] = work.x4[i]
    return status, max(work.x4[3], 0.0)


@kernel
def _row_slacks_phase_two(u_nominal, soft_rows, soft_bounds, n_soft, hard_rows, hard_bounds,
                          n_hard, slack_weight, work, slack_work, out,
                          slacks) -> tuple[int, float]:
    """Phase 2 of :func:`filter_with_row_slacks_into` (a function of its own, so that the
    phase-1 path stays as small as that of :func:`filter_with_slack_into`)."""
    n2 = 3 + n_soft
    m2 = n_hard + 2 * n_soft
    sw = slack_work
    rows, bnd = sw.rows, sw.bounds
    for i in range(n_hard):
        for j in range(3):
            rows[i, j] = hard_rows[i, j]
        for j in range(3, n2):
            rows[i, j] = 0.0
        bnd[i] = hard_bounds[i]
    for i in range(n_soft):
        row = n_hard + i
        nrm = _row_norm(soft_rows, i, 3)
        inv = 1.0 / nrm if nrm > TINY_ROW else 0.0
        for j in range(3):
            rows[row, j] = soft_rows[i, j] * inv
        for j in range(3, n2):
            rows[row, j] = 0.0
        rows[row, 3 + i] = -1.0
        bnd[row] = soft_bounds[i] * inv if inv != 0.0 else soft_bounds[i]
        row = n_hard + n_soft + i
        for j in range(n2):
            rows[row, j] = 0.0
        rows[row, 3 + i] = -1.0
        bnd[row] = 0.0
    hess, lin = sw.hess, sw.lin
    for i in range(n2):
        for j in range(n2):
            hess[i, j] = 0.0
        hess[i, i] = 1.0 if i < 3 else slack_weight
        lin[i] = -u_nominal[i] if i < 3 else 0.0
    status = solve_qp_into(hess, lin[:n2], rows, bnd, m2, sw.qp, sw.x)
    if status == QP_INFEASIBLE:
        # phase 1 copied the hard rows into work.rows4[:n_hard] and -u_nominal into work.lin3
        if solve_qp_into(work.hess3, work.lin3, work.rows4, work.bounds4, n_hard, work,
                         out) != QP_OPTIMAL:
            for i in range(3):
                out[i] = u_nominal[i]
        for i in range(n_soft):
            slacks[i] = np.nan
        return QP_INFEASIBLE, np.nan
    for i in range(3):
        out[i] = sw.x[i]
    worst = 0.0
    for i in range(n_soft):
        si = sw.x[3 + i]
        si = si if si > 0.0 else 0.0
        slacks[i] = si
        worst = max(worst, si)
    return status, worst


@_inline_kernel
def filter_with_row_slacks_into(u_nominal: np.ndarray, soft_rows: np.ndarray,
                                soft_bounds: np.ndarray, n_soft: int, hard_rows: np.ndarray,
                                hard_bounds: np.ndarray, n_hard: int, slack_weight: float,
                                work: QPWork, slack_work: SlackWork, out: np.ndarray,
                                slacks: np.ndarray) -> tuple[int, float]:
    """Safety filter with soft rows like :func:`filter_with_slack_into`, but with one slack per
    soft row when they cannot all hold.

    Phase 1 is that of :func:`filter_with_slack_into` (the same code, the same results):
    ``min ||u - u_nominal||^2`` under the soft and hard rows. Phase 2 (only when phase 1 is not
    optimal): ``min ||u - u_nominal||^2 + slack_weight sum_i s_i^2`` over ``(u, s_0, ...,
    s_{n_soft - 1})`` subject to the hard rows, each soft row normalised with its own slack
    subtracted, ``soft_rows[i] u / ||soft_rows[i]|| - s_i <= soft_bounds[i] / ||soft_rows[i]||``
    (so ``s_i`` is a distance, m/s^2; a zero soft row reads ``-s_i <= soft_bounds[i]``), and
    ``-s_i <= 0``. A soft row is relaxed only as far as its own violation pays for, so a row
    that cannot hold does not relax the others. Since ``s_i`` is its row's multiplier over
    ``2 slack_weight``, a soft row that pushes ``u`` away from ``u_nominal`` is relaxed by a
    little (of order its violation at ``u_nominal`` over ``1 + slack_weight``).

    Parameters
    ----------
    u_nominal : (3,) nominal command, m/s^2.
    soft_rows, soft_bounds : (>= n_soft, 3) and (>= n_soft,), any row scale.
    hard_rows, hard_bounds : (>= n_hard, 3) and (>= n_hard,).
    slack_weight : weight of each ``s_i^2`` against ``||u - u_nominal||^2``, > 0.
    work : :class:`make_qp_work` with ``n_max >= 3``, ``m_max >= n_soft + n_hard``: phase 1
        (rows numbered hard first, then soft), and the projection onto the hard rows when they
        are inconsistent.
    slack_work : :func:`make_slack_work` with ``n_soft_max >= n_soft`` and ``m_hard_max >=
        n_hard`` (precisely: ``3 + n_soft`` variables and ``n_hard + 2 n_soft`` rows): phase 2;
        after it, ``slack_work.qp`` holds its active set (rows numbered hard first, then soft,
        then ``-s_i <= 0``) and ``slack_work.x`` its ``(u, s)``.
    out : (3,) filtered command.
    slacks : (>= n_soft,) the slack ``s_i`` of each soft row (entries past ``n_soft`` untouched).

    Returns
    -------
    ``(status, max_i s_i)``:

    * no row violated by ``u_nominal``: ``(QP_OPTIMAL, 0.0)``, ``out`` is ``u_nominal``
      bitwise (no QP is solved), ``slacks[:n_soft] = 0.0``;
    * phase 1 optimal: ``(QP_OPTIMAL, 0.0)``, ``out`` its solution, ``slacks[:n_soft] = 0.0``;
    * phase 2 optimal: ``(QP_OPTIMAL, max_i s_i)`` with every ``s_i >= 0``, ``out`` the ``u``
      of phase 2 (hard rows hold, soft row ``i`` within ``s_i``);
    * phase 2 at the step cap: ``(QP_MAX_ITER, max_i s_i)``, ``out`` and ``slacks`` its last
      iterate (negative slacks written as 0);
    * phase 2 infeasible (the hard rows alone are inconsistent): ``(QP_INFEASIBLE, nan)``,
      ``out`` the projection of ``u_nominal`` onto the hard rows if that QP solves, otherwise
      ``u_nominal``; ``slacks[:n_soft]`` nan;
    * phase 2 needed but ``slack_weight <= 0``: ``(QP_NOT_CONVEX, nan)``, ``out`` is
      ``u_nominal``, ``slacks[:n_soft]`` nan.
    """
    m = n_soft + n_hard
    n2 = 3 + n_soft
    m2 = n_hard + 2 * n_soft
    sw = slack_work
    if work.jmat.shape[0] < 3 or work.rows4.shape[0] < m:
        raise ValueError("filter_with_row_slacks_into: work needs n_max >= 3, m_max >= m")
    if (sw.rows.shape[0] < m2 or sw.rows.shape[1] < n2 or sw.qp.jmat.shape[0] < n2
            or sw.qp.mult.shape[0] < m2 or slacks.shape[0] < n_soft):
        raise ValueError("filter_with_row_slacks_into: slack_work or slacks too small")
    if _phase_one_into(u_nominal, soft_rows, soft_bounds, n_soft, hard_rows, hard_bounds,
                       n_hard, work, out) == QP_OPTIMAL:
        for i in range(n_soft):
            slacks[i] = 0.0
        return QP_OPTIMAL, 0.0
    if not slack_weight > 0.0:
        for i in range(3):
            out[i] = u_nominal[i]
        for i in range(n_soft):
            slacks[i] = np.nan
        return QP_NOT_CONVEX, np.nan
    return _row_slacks_phase_two(u_nominal, soft_rows, soft_bounds, n_soft, hard_rows,
                                 hard_bounds, n_hard, slack_weight, work, slack_work, out,
                                 slacks)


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
