"""The safety filter's QP with soft rows: ``U_con`` closest to ``U`` under hard rows and soft
rows that are relaxed by penalised slacks only when they cannot all hold, on the dense solver of
:mod:`shipland.numerics.qp`. Nothing here knows of cameras: the visibility filter
(:mod:`shipland.control.visibility`) builds the rows.

Every set of rows is solved the same way: phase 1 (:func:`_phase_one_into`) returns ``U``
bitwise when no row is violated and otherwise solves the QP without slacks (first from the
active set of the last solve, :func:`_projection_from_guess_into`); the second phase with slacks
(one builder, :func:`_slack_phase_into`, for one shared slack and for a slack per row) runs only
when phase 1 finds the rows inconsistent:

- :func:`project_onto_rows_into`: one or two rows without slack (one row is a projection in
  closed form, :func:`project_halfspace_into`);
- :func:`filter_with_slack_into`: soft rows with one shared slack;
- :func:`filter_with_row_slacks_into`: soft rows with one slack each;
- :func:`solve_soft_qp_into`: either, with the hard rows known to hold inside a ball, and the
  answer checked against them.

With one shared slack, the row that is farthest from holding sets the slack for all: a soft row
that is violated by a large amount (with a camera fixed to the body, that of an image point deep
inside the field of view, whose value is driven by the vehicle's rotation, not by the command)
then relaxes the rows that could hold by as much; with a slack per row each row is relaxed only
as far as its own violation pays for. The closed-form projection onto two half-spaces is the
tests' oracle; quadprog and daqp are the references of the one-row projection.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.frames.quaternion import dot3
from shipland.jit import inline_kernel, inner_kernel, kernel
from shipland.numerics.arrays import put
from shipland.numerics.qp import (
    DEP_TOL,
    QP_INFEASIBLE,
    QP_NOT_CONVEX,
    QP_OPTIMAL,
    TINY_ROW,
    QPWork,
    active_count,
    first_row_to_check,
    guess_row,
    guess_size,
    make_qp_work,
    record_solution,
    row_norm,
    set_guess,
    solve_qp_into,
    violation_tolerance,
)


def make_soft_qp_work(n_soft_max: int, m_hard_max: int) -> QPWork:
    """The QP work of the filters for up to ``n_soft_max`` soft and ``m_hard_max`` hard rows:
    phase 1, the shared slack's phase 2 and the per-row slacks' phase 2 all solve with it
    (``3 + n_soft_max`` variables, at least 4; ``m_hard_max + 2 n_soft_max + 1`` rows)."""
    n_soft_max = max(int(n_soft_max), 0)
    m_hard_max = max(int(m_hard_max), 0)
    return make_qp_work(max(3 + n_soft_max, 4), m_hard_max + 2 * n_soft_max + 1)


class SlackWork(NamedTuple):
    """The phase-2 problem of :func:`filter_with_row_slacks_into` for up to ``n_soft_max`` soft
    rows and ``m_hard_max`` hard rows (:func:`make_slack_work`): ``n_max = 3 + n_soft_max``
    variables ``(u, s_0, ..., s_{n_soft - 1})``, ``m_max = m_hard_max + 2 n_soft_max`` rows (hard
    first, then the soft rows with their slacks, then ``-s_i <= 0``). It is solved with the
    filter's own :class:`~shipland.numerics.qp.QPWork`, which must be made for that size
    (:func:`filter_work`): one solver work for both phases keeps the closed loop's scratch
    small, which every step pays for. After a phase-2 solve ``x`` holds its solution."""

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
        np.zeros((n_max, n_max), f8), np.zeros(n_max, f8),
        np.zeros((m_max, n_max), f8), np.zeros(m_max, f8), np.zeros(n_max, f8),
    )


@kernel
def rows_hold(rows: np.ndarray, bounds: np.ndarray, m: int, u: np.ndarray) -> bool:
    """Whether ``rows[i] u <= bounds[i]`` holds exactly (in floating point) for all ``i < m``."""
    for i in range(m):
        if not rows[i, 0] * u[0] + rows[i, 1] * u[1] + rows[i, 2] * u[2] <= bounds[i]:
            return False
    return True


@inner_kernel
def _phase_one_into(u_nominal, soft_rows, soft_bounds, n_soft, hard_rows, hard_bounds, n_hard,
                    warm, work, out) -> int:
    """Phase 1 of the filters: ``out = u_nominal`` bitwise when no row is violated (no QP is
    solved), otherwise the projection of ``u_nominal`` onto the hard and soft rows. With
    ``warm``, the active set of the last optimal phase 1 solved with ``work`` is tried first
    (:func:`_projection_from_guess_into`); otherwise, or when it is not the solution, the rows
    are copied into ``work.rows4[:n_hard + n_soft, :3]`` (hard first, ``rows4[:n_hard, 3] =
    0``) and ``work.bounds4`` and the QP is solved (:func:`solve_qp_into`), its active set kept
    as the next guess. Returns the status of the QP (``QP_OPTIMAL`` for the short cut)."""
    m = n_soft + n_hard
    if rows_hold(soft_rows, soft_bounds, n_soft, u_nominal) and rows_hold(
            hard_rows, hard_bounds, n_hard, u_nominal):
        for i in range(3):
            out[i] = u_nominal[i]
        record_solution(0, m, 0, work)
        return QP_OPTIMAL
    if warm and _projection_from_guess_into(u_nominal, soft_rows, soft_bounds, n_soft,
                                            hard_rows, hard_bounds, n_hard, work, out):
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
    status = solve_qp_into(work.hess3, work.lin3, rows4, b4, m, work, out)
    if warm:
        set_guess(work, work.active, work.n_active[0] if status == QP_OPTIMAL else 0)
    return status


@inline_kernel
def _filter_row(soft_rows, soft_bounds, hard_rows, hard_bounds, n_hard, i):
    """Row ``i`` of the filters' numbering (hard first, then soft): ``(a_0, a_1, a_2, b)``."""
    if i < n_hard:
        return hard_rows[i, 0], hard_rows[i, 1], hard_rows[i, 2], hard_bounds[i]
    k = i - n_hard
    return soft_rows[k, 0], soft_rows[k, 1], soft_rows[k, 2], soft_bounds[k]


@inner_kernel
def _projection_from_guess_into(u_nominal, soft_rows, soft_bounds, n_soft, hard_rows,
                                hard_bounds, n_hard, work, out) -> bool:
    """Phase 1's QP ``min ||u - u_nominal||^2`` under the hard and soft rows, solved from a guessed
    active set (a warm start): the ``q`` rows kept by :func:`shipland.numerics.qp.set_guess`
    (numbered hard first, then soft), for which the optimality conditions are linear. With ``A``
    those rows and ``b`` their bounds, ``(A A^T) lam = A u_nominal - b`` (Cholesky, in
    ``work.chol``) and ``u = u_nominal - A^T lam``. The guess is the solution when ``lam >= 0``
    and no other row is violated by more than the solver's own tolerance
    (:func:`shipland.numerics.qp.violation_tolerance`: ``(a u - b) / ||a|| <= FEAS_TOL (|b| /
    ||a|| + ||u||) + PATH_TOL ||u_nominal||``; the hard rows are passed over inside the work's
    ball, as there); the problem being strictly convex, that solution is the solver's, to
    rounding. Then ``out = u``, the solution is recorded as the solver records its own
    (``iterations`` 0) and True is returned. False (``out`` untouched) for no guess, rows of the
    guess that depend on each other (a pivot below ``DEP_TOL^2`` of its diagonal), a negative
    multiplier or a violated row: the caller solves the QP.

    Between evaluations of the loop the active set rarely changes (after touchdown, the thrust
    cap and a barrier row), and this costs one pass over the rows where the solver takes one
    per row it adds and one more."""
    q = guess_size(work)
    m = n_hard + n_soft
    if q <= 0 or q > 3:
        return False
    gram, rhs, lam = work.chol, work.dvec, work.rvec
    for a in range(q):
        ia = guess_row(work, a)
        if ia < 0 or ia >= m:
            return False
        r0, r1, r2, b = _filter_row(soft_rows, soft_bounds, hard_rows, hard_bounds, n_hard, ia)
        rhs[a] = r0 * u_nominal[0] + r1 * u_nominal[1] + r2 * u_nominal[2] - b
        for c in range(a + 1):
            s0, s1, s2, _ = _filter_row(soft_rows, soft_bounds, hard_rows, hard_bounds, n_hard,
                                        guess_row(work, c))
            gram[a, c] = r0 * s0 + r1 * s1 + r2 * s2
    # Cholesky of the Gram matrix in its lower triangle, then the two triangular solves
    for j in range(q):
        diag = gram[j, j]
        piv = diag
        for k in range(j):
            piv -= gram[j, k] * gram[j, k]
        if not piv > DEP_TOL * DEP_TOL * diag:
            return False
        ljj = np.sqrt(piv)
        gram[j, j] = ljj
        for i in range(j + 1, q):
            t = gram[i, j]
            for k in range(j):
                t -= gram[i, k] * gram[j, k]
            gram[i, j] = t / ljj
    for i in range(q):
        t = rhs[i]
        for k in range(i):
            t -= gram[i, k] * lam[k]
        lam[i] = t / gram[i, i]
    for i in range(q - 1, -1, -1):
        t = lam[i]
        for k in range(i + 1, q):
            t -= gram[k, i] * lam[k]
        lam[i] = t / gram[i, i]
        if not lam[i] >= 0.0:
            return False
    x0, x1, x2 = u_nominal[0], u_nominal[1], u_nominal[2]
    for a in range(q):
        r0, r1, r2, _ = _filter_row(soft_rows, soft_bounds, hard_rows, hard_bounds, n_hard,
                                    guess_row(work, a))
        x0 -= lam[a] * r0
        x1 -= lam[a] * r1
        x2 -= lam[a] * r2
    x_norm = np.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    u_norm = np.sqrt(dot3(u_nominal, u_nominal))
    x = work.zvec  # the candidate as an array, for the solver's ball test
    x[0], x[1], x[2] = x0, x1, x2
    for i in range(first_row_to_check(x, n_hard, work.n_ball, work.ball), m):
        r0, r1, r2, b = _filter_row(soft_rows, soft_bounds, hard_rows, hard_bounds, n_hard, i)
        v = r0 * x0 + r1 * x1 + r2 * x2 - b
        if not v > 0.0:
            continue
        in_guess = False
        for a in range(q):
            in_guess = in_guess or guess_row(work, a) == i
        if in_guess:
            continue
        nrm = np.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        if not nrm > TINY_ROW:
            return False  # a zero row with a negative bound: the solver says infeasible
        inv = 1.0 / nrm
        if v * inv > violation_tolerance(b, inv, x_norm, u_norm):
            return False
    out[0], out[1], out[2] = x0, x1, x2
    for a in range(q):
        ia = guess_row(work, a)
        r0, r1, r2, _ = _filter_row(soft_rows, soft_bounds, hard_rows, hard_bounds, n_hard, ia)
        nrm = np.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        work.active[a] = ia
        work.inv_norm[ia] = 1.0 / nrm
        work.lam[a] = lam[a] * nrm  # the multiplier of the normalised row, as the solver's
    record_solution(q, m, 0, work)
    return True


@kernel
def project_halfspace_into(u_nominal: np.ndarray, row: np.ndarray, bound: float,
                           out: np.ndarray) -> tuple[bool, bool]:
    """The QP (66) with one row in closed form: ``out = argmin ||U_con - U||^2`` s.t.
    ``row U_con <= bound``, the projection ``U - max(0, row U - bound) row^T / ||row||^2``
    (m/s^2).

    Returns ``(active, solved)``: whether the row is active at ``U_con`` (``U`` violates it);
    ``solved`` False when it cannot hold at all (a zero row with a negative bound), where
    ``out`` is ``U``. ``U`` passes bitwise when it satisfies the row.
    """
    excess = dot3(row, u_nominal) - bound
    if not excess > 0.0:  # the common case: U holds the row
        put(out, 0, u_nominal)
        return False, True
    norm2 = dot3(row, row)
    if norm2 == 0.0:
        put(out, 0, u_nominal)
        return False, False
    scale = excess / norm2
    for i in range(3):
        out[i] = u_nominal[i] - scale * row[i]
    return True, True


@inline_kernel
def project_onto_rows_into(u_nominal: np.ndarray, rows: np.ndarray, bounds: np.ndarray,
                        n_rows: int, work: QPWork, out: np.ndarray) -> tuple[bool, bool]:
    """The QP (66) of the worst point without slack: ``out = argmin ||U_con - U||^2`` s.t.
    ``rows[i] U_con <= bounds[i]`` for ``i < n_rows`` (one row; two, one per side, for a
    rectangular sensor): one row by its projection in closed form
    (:func:`project_halfspace_into`), two by phase 1 of the filters (``U``
    bitwise when no row is violated).

    Returns ``(active, solved)``: whether a row is active at ``U_con``; and False for
    ``solved`` when the rows cannot hold together (opposite sides; a zero row with a negative
    bound), where ``out`` is ``U`` and the caller reports the barrier as relaxed. The common
    case, no row violated, is phase 1's short cut taken here (inlined, with the same result),
    so that the solver's work arrays are passed only when there is a QP to solve.
    """
    if n_rows == 1:
        return project_halfspace_into(u_nominal, rows[0], bounds[0], out)
    if rows_hold(rows, bounds, n_rows, u_nominal):
        put(out, 0, u_nominal)
        return False, True
    return _project_onto_rows_solve(u_nominal, rows, bounds, n_rows, work, out)


@inner_kernel
def _project_onto_rows_solve(u_nominal, rows, bounds, n_rows, work, out) -> tuple[bool, bool]:
    """:func:`project_onto_rows_into` when a row is violated: phase 1's QP."""
    work.n_ball[0] = 0  # no rows known to hold inside a ball
    status = _phase_one_into(u_nominal, rows, bounds, n_rows, rows, bounds, 0, False, work,
                             out)
    if status != QP_OPTIMAL:
        put(out, 0, u_nominal)
        return False, False
    return active_count(work) > 0, True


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
                       n_hard, True, work, out) == QP_OPTIMAL:
        return QP_OPTIMAL, 0.0
    if not slack_weight > 0.0:
        for i in range(3):
            out[i] = u_nominal[i]
        return QP_NOT_CONVEX, np.nan
    status = _slack_phase_into(u_nominal, soft_rows, soft_bounds, n_soft, hard_rows,
                               hard_bounds, n_hard, slack_weight, False, work, work.rows4,
                               work.bounds4, work.hess4, work.lin4, work.x4, work, out)
    if status == QP_INFEASIBLE:
        return status, np.nan
    return status, max(work.x4[3], 0.0)


@inner_kernel
def _slack_phase_into(u_nominal, soft_rows, soft_bounds, n_soft, hard_rows, hard_bounds, n_hard,
                      slack_weight, per_row, qp, rows, bounds, hess, lin, x, work, out) -> int:
    """Phase 2 of the filters, for one slack shared by the soft rows or one slack per soft row
    (``per_row``): ``min ||u - u_nominal||^2 + slack_weight sum_j s_j^2`` over ``(u, s)``
    subject to the hard rows, each soft row normalised with its slack subtracted and
    ``-s_j <= 0``. Built in ``rows``, ``bounds``, ``hess``, ``lin`` (rows numbered hard first,
    then soft, then ``-s_j <= 0``) and solved with ``qp`` into ``x``; ``out = x[:3]``. When the
    hard rows alone are inconsistent (``QP_INFEASIBLE``), ``out`` is the projection onto them
    with phase 1's ``work`` (phase 1 left them in ``work.rows4``), or ``u_nominal``. Returns
    the solver's status."""
    n_slack = n_soft if per_row else 1
    n2 = 3 + n_slack
    for i in range(n_hard):
        for j in range(3):
            rows[i, j] = hard_rows[i, j]
        for j in range(3, n2):
            rows[i, j] = 0.0
        bounds[i] = hard_bounds[i]
    for i in range(n_soft):
        row = n_hard + i
        nrm = row_norm(soft_rows, i, 3)
        inv = 1.0 / nrm if nrm > TINY_ROW else 0.0
        for j in range(3):
            rows[row, j] = soft_rows[i, j] * inv
        for j in range(3, n2):
            rows[row, j] = 0.0
        rows[row, 3 + (i if per_row else 0)] = -1.0
        bounds[row] = soft_bounds[i] * inv if inv != 0.0 else soft_bounds[i]
    for k in range(n_slack):
        row = n_hard + n_soft + k
        for j in range(n2):
            rows[row, j] = 0.0
        rows[row, 3 + k] = -1.0
        bounds[row] = 0.0
    for i in range(n2):
        for j in range(n2):
            hess[i, j] = 0.0
        hess[i, i] = 1.0 if i < 3 else slack_weight
        lin[i] = -u_nominal[i] if i < 3 else 0.0
    status = solve_qp_into(hess, lin[:n2], rows, bounds, n_hard + n_soft + n_slack, qp, x)
    if status == QP_INFEASIBLE:
        if solve_qp_into(work.hess3, work.lin3, work.rows4, work.bounds4, n_hard, work,
                         out) != QP_OPTIMAL:
            for i in range(3):
                out[i] = u_nominal[i]
        return status
    for i in range(3):
        out[i] = x[i]
    return status


@inline_kernel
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
    work : :func:`filter_work` (``make_qp_work`` with ``n_max >= 3 + n_soft`` and ``m_max >=
        n_hard + 2 n_soft`` and ``>= n_soft + n_hard``): phase 1 (rows numbered hard first,
        then soft), phase 2 (after it, ``work`` holds its active set, rows numbered hard
        first, then soft, then ``-s_i <= 0``), and the projection onto the hard rows when they
        are inconsistent.
    slack_work : :func:`make_slack_work` with ``n_soft_max >= n_soft`` and ``m_hard_max >=
        n_hard``: phase 2's rows; after it, ``slack_work.x`` holds its ``(u, s)``.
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
    if (sw.rows.shape[0] < m2 or sw.rows.shape[1] < n2 or work.jmat.shape[0] < n2
            or work.mult.shape[0] < m2 or slacks.shape[0] < n_soft):
        raise ValueError("filter_with_row_slacks_into: work, slack_work or slacks too small")
    if _phase_one_into(u_nominal, soft_rows, soft_bounds, n_soft, hard_rows, hard_bounds,
                       n_hard, True, work, out) == QP_OPTIMAL:
        for i in range(n_soft):
            slacks[i] = 0.0
        return QP_OPTIMAL, 0.0
    if not slack_weight > 0.0:
        for i in range(3):
            out[i] = u_nominal[i]
        for i in range(n_soft):
            slacks[i] = np.nan
        return QP_NOT_CONVEX, np.nan
    status = _slack_phase_into(u_nominal, soft_rows, soft_bounds, n_soft, hard_rows,
                               hard_bounds, n_hard, slack_weight, True, work, sw.rows,
                               sw.bounds, sw.hess, sw.lin, sw.x, work, out)
    if status == QP_INFEASIBLE:
        for i in range(n_soft):
            slacks[i] = np.nan
        return status, np.nan
    worst = 0.0
    for i in range(n_soft):
        si = sw.x[3 + i]
        si = si if si > 0.0 else 0.0
        slacks[i] = si
        worst = max(worst, si)
    return status, worst


@kernel
def row_margin(row, bound, u) -> float:
    """``(E - F U) / ||F||`` (m/s^2): how far ``u`` is inside the half-space ``F U <= E``; a
    zero row is ``+inf`` when it holds (``E >= 0``) and ``-inf`` when it cannot."""
    norm = np.sqrt(dot3(row, row))
    if norm == 0.0:
        return np.inf if bound >= 0.0 else -np.inf
    return (bound - dot3(row, u)) / norm


@inline_kernel
def in_ball(u, ball) -> bool:
    """Whether ``u`` is inside ``ball = [c, r2]`` (:func:`shipland.control.limits.inner_ball`)."""
    d0, d1, d2 = u[0] - ball[0], u[1] - ball[1], u[2] - ball[2]
    return d0 * d0 + d1 * d1 + d2 * d2 <= ball[3]


@inner_kernel
def _set_ball(work, ball, n_rows) -> None:
    """Tell the solver that the first ``n_rows`` rows of the problems it solves with ``work``
    hold strictly inside ``ball`` (:class:`shipland.numerics.qp.QPWork`)."""
    for i in range(4):
        work.ball[i] = ball[i]
    work.n_ball[0] = n_rows


@inner_kernel
def solve_soft_qp_into(u_nominal, rows, bounds, n_soft, hard_rows, hard_bounds, hard_ball,
                     per_row_slack, slack_weight, work, slack_work, out,
                     slacks) -> tuple[bool, bool, float]:
    """:func:`qp_filter` when ``U`` violates a row: the filter's QP and the check of its answer
    against the hard rows, ``(sound, limited, slack)`` (a function of its own, called only
    then, so that the common path stays small; it is given only the arrays it needs, since
    every array passed costs on every call). Every QP of the filter has the hard rows first, so
    the solver is told that they hold inside ``hard_ball`` (it then passes them over there,
    with the same result)."""
    n_hard = hard_rows.shape[0]
    _set_ball(work, hard_ball, n_hard)
    if per_row_slack:
        status, slack = filter_with_row_slacks_into(
            u_nominal, rows, bounds, n_soft, hard_rows, hard_bounds, n_hard, slack_weight, work,
            slack_work, out, slacks)
    else:
        status, slack = filter_with_slack_into(u_nominal, rows, bounds, n_soft, hard_rows,
                                               hard_bounds, n_hard, slack_weight, work, out)
        for i in range(n_soft):
            slacks[i] = slack
    # check the answer: hard rows hold (the barrier rows are checked by _report)
    scale = 1e-9 * (1.0 + np.sqrt(dot3(out, out)))
    sound = status == QP_OPTIMAL
    limited = False
    if not in_ball(out, hard_ball):  # else every hard margin exceeds the scale
        for i in range(n_hard):
            margin = hard_bounds[i] - dot3(hard_rows[i], out)
            sound = sound and margin >= -scale
            limited = limited or margin <= scale
    return sound, limited, slack
