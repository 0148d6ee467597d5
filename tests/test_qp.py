"""The dense QP kernel against daqp and quadprog, its KKT conditions, the two-phase safety filter
with one shared slack and with a slack per soft row, and the polyhedral thrust/tilt limits."""

from __future__ import annotations

import math
from ctypes import c_int

import daqp
import numpy as np
import pytest
import quadprog
from numba import njit
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection

from shipland.control.limits import thrust_tilt_rows_into
from shipland.control.visibility import filter_work
from shipland.numerics.qp import (
    QP_INFEASIBLE,
    QP_NOT_CONVEX,
    QP_OPTIMAL,
    QPWork,
    active_count,
    make_qp_work,
    max_violation,
    set_guess,
    solve_qp_into,
)
from shipland.numerics.slack_qp import (
    SlackWork,
    filter_with_row_slacks_into,
    filter_with_slack_into,
    make_slack_work,
)

M_MAX = 96
WORK = make_qp_work(6, M_MAX)
INSTANCES = 10  # per seed


# --------------------------------------------------------------------------- helpers


def _solve(h, f, a, b, work=WORK):
    """Our solver on ``a x <= b``; rows padded to the work size so one compiled version
    serves every test."""
    n, m = f.shape[0], b.shape[0]
    rows = np.zeros((M_MAX, n))
    bounds = np.zeros(M_MAX)
    rows[:m] = a
    bounds[:m] = b
    x = np.full(n, np.nan)
    status = solve_qp_into(h, f, rows, bounds, m, work, x)
    return status, x


def _quadprog(h, f, a, b):
    """quadprog on ``a x <= b``: (True, x) or (False, None) when it reports inconsistency."""
    if b.shape[0] == 0:
        return True, np.linalg.solve(h, -f)
    try:
        return True, quadprog.solve_qp(h, -f, -a.T, -b)[0]
    except ValueError as err:
        assert "constraints are inconsistent" in str(err)
        return False, None


def _daqp(h, f, a, b):
    """daqp on ``a x <= b``: (exitflag, x). Its primal tolerance is tightened from the default
    1e-6 (with which it stops short on one of the dependent-row instances here)."""
    m = b.shape[0]
    if m == 0:
        return 1, np.linalg.solve(h, -f)
    x, _, exitflag, _ = daqp.solve(h, f, np.ascontiguousarray(a), b.copy(), np.full(m, -1e30),
                                   np.zeros(m, dtype=c_int), primal_tol=1e-10)
    return exitflag, x


def _random_spd(rng, n):
    g = rng.normal(size=(n, n))
    h = g @ g.T + rng.uniform(0.05, 1.0) * np.eye(n)
    return h * 10.0 ** rng.uniform(-2, 2)


def _random_instance(rng, n=None, m=None):
    """Random SPD H, f with the unconstrained minimum a few units from the origin, rows with
    bounds spread so that a few rows are active and some sets are infeasible."""
    n = int(rng.integers(1, 7)) if n is None else n
    m = int(rng.integers(0, 41)) if m is None else m
    h = _random_spd(rng, n)
    f = -h @ (rng.normal(size=n) * 3.0)
    a = rng.normal(size=(m, n))
    b = rng.normal(size=m) * rng.uniform(0.1, 3.0) + rng.uniform(-0.5, 2.0)
    return h, f, a, b


def _vertex_instance(rng, n):
    """``n + 2`` rows through one vertex ``v`` that is the optimum, the gradient a combination
    of some of them (multipliers not unique), plus a few loose random rows."""
    h = _random_spd(rng, n)
    v = rng.normal(size=n)
    a = rng.normal(size=(n + 2, n))
    b = a @ v
    lam = rng.uniform(0.0, 2.0, n + 2) * (rng.uniform(size=n + 2) < 0.7)
    f = -h @ v - a.T @ lam
    extra = rng.normal(size=(3, n))
    a = np.vstack([a, extra])
    b = np.r_[b, extra @ v + rng.uniform(0.1, 2.0, 3)]
    order = rng.permutation(b.shape[0])
    return h, f, a[order], b[order]


def _dependent_instance(rng, n):
    """Active rows that are linear combinations of two base rows through a common point (so
    up to four linearly dependent rows meet on an (n-2)-dimensional set), for n >= 2."""
    h = _random_spd(rng, n)
    v = rng.normal(size=n)
    base = rng.normal(size=(2, n))
    coef = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [2.0, -0.5]])
    a = coef @ base
    b = a @ v
    f = -h @ v - base.T @ rng.uniform(0.2, 2.0, 2)
    return h, f, a, b


def _degenerate(rng, family, n):
    """Degenerate variants of a random instance: duplicated rows, positive multiples of rows,
    reversed copies (slabs, equalities, gaps), more rows than variables through the optimal
    vertex, linearly dependent active rows, zero rows."""
    if family == "vertex":
        return _vertex_instance(rng, n)
    if family == "dependent":
        return _dependent_instance(rng, max(n, 2))
    h, f, a, b = _random_instance(rng, n, int(rng.integers(1, 25)))
    m = b.shape[0]
    if family == "duplicate":
        pick = rng.integers(0, m, size=m)
        a, b = np.vstack([a, a[pick]]), np.r_[b, b[pick]]
    elif family == "multiple":
        pick = rng.integers(0, m, size=m)
        c = 10.0 ** rng.uniform(-3, 3, m)
        a, b = np.vstack([a, c[:, None] * a[pick]]), np.r_[b, c * b[pick]]
    elif family == "opposite":
        # a reversed (and rescaled) copy of some rows: a slab, an equality (width 0) or a gap
        b = np.abs(b) + 0.1  # the origin is feasible before the copies
        k = int(rng.integers(1, min(m, n) + 1))
        pick = rng.choice(m, size=k, replace=False)
        c = 10.0 ** rng.uniform(-2, 2, k)
        width = rng.choice([0.0, 0.7], size=k) * rng.uniform(0.1, 1.0, k)
        if rng.uniform() < 0.4:
            width[0] = -rng.uniform(0.01, 1.0)  # a gap: infeasible
        a = np.vstack([a, -c[:, None] * a[pick]])
        b = np.r_[b, -c * (b[pick] - width * np.linalg.norm(a[pick], axis=1))]
    elif family == "zero":
        k = int(rng.integers(1, 4))
        a, b = np.vstack([a, np.zeros((k, n))]), np.r_[b, rng.uniform(0.0, 1.0, k)]
        b[m] = 0.0  # the boundary case: 0 <= 0 holds
        if rng.uniform() < 0.2:
            b[-1] = -rng.uniform(1e-9, 1.0)  # 0 <= negative: infeasible
    order = rng.permutation(b.shape[0])
    return h, f, a[order], b[order]


def _assert_kkt(h, f, a, b, x, work=WORK, tol=1e-9):
    """Optimality of ``x`` from first principles, with the multipliers the solver published."""
    m = b.shape[0]
    norms = np.maximum(np.linalg.norm(a, axis=1), 1e-300) if m else np.ones(0)
    xs = max(1.0, np.linalg.norm(x), np.linalg.norm(np.linalg.solve(h, f)))
    slack = (a @ x - b) / norms if m else np.zeros(0)
    assert np.all(slack <= tol * xs), "primal feasibility"
    lam = work.mult[:m]
    assert np.all(lam >= 0.0), "dual feasibility"
    q = active_count(work)
    assert 0 <= q <= x.shape[0]
    assert np.count_nonzero(lam) <= q
    assert set(np.flatnonzero(lam)) <= set(work.active[:q].tolist())
    scale = np.abs(h @ x).sum() + np.abs(f).sum() + (np.abs(a.T) @ lam).sum() + 1.0
    np.testing.assert_allclose(h @ x + f + a.T @ lam, 0.0, atol=tol * scale,
                               err_msg="stationarity")
    assert np.all(np.abs(lam * norms * slack) <= tol * scale * xs), "complementary slackness"


def _close(x, ref, rtol=1e-7):
    np.testing.assert_allclose(x, ref, rtol=0, atol=rtol * max(1.0, np.abs(ref).max()))


# --------------------------------------------------------------------------- the QP solver


@pytest.mark.parametrize("seed", range(200))
def test_random_against_quadprog_and_daqp(seed):
    rng = np.random.default_rng(seed)
    for _ in range(INSTANCES):
        h, f, a, b = _random_instance(rng)
        status, x = _solve(h, f, a, b)
        q_ok, xq = _quadprog(h, f, a, b)
        flag, xd = _daqp(h, f, a, b)
        assert status in (QP_OPTIMAL, QP_INFEASIBLE)
        assert (status == QP_OPTIMAL) == q_ok
        assert flag in (1, -1)
        assert (status == QP_OPTIMAL) == (flag == 1)
        if status == QP_OPTIMAL:
            _close(x, xq)
            _close(x, xd)
            _assert_kkt(h, f, a, b, x)
            assert max_violation(a if a.shape[0] else np.zeros((1, f.shape[0])), b,
                                 b.shape[0], x) <= 1e-9 * max(1.0, np.abs(x).max())


@pytest.mark.parametrize("seed", range(40))
@pytest.mark.parametrize("family", ["duplicate", "multiple", "opposite", "vertex", "dependent",
                                    "zero"])
def test_degenerate_against_quadprog_and_daqp(family, seed):
    rng = np.random.default_rng(1000 + seed)
    for i in range(INSTANCES):
        n = 1 + (seed + i) % 6
        h, f, a, b = _degenerate(rng, family, n)
        status, x = _solve(h, f, a, b)
        flag, xd = _daqp(h, f, a, b)
        assert status in (QP_OPTIMAL, QP_INFEASIBLE)
        if family in ("vertex", "dependent"):
            assert status == QP_OPTIMAL  # feasible by construction
        assert (status == QP_OPTIMAL) == (flag == 1)
        q_ok, xq = _quadprog(h, f, a, b)
        if family in ("vertex", "opposite"):
            # quadprog reports some of these feasible sets as inconsistent (about 2.5 % of the
            # vertices, and equalities written as two opposite rows); ours then passes the KKT
            # check below and agrees with daqp
            assert status == QP_OPTIMAL or not q_ok
        else:
            assert (status == QP_OPTIMAL) == q_ok
        if status == QP_OPTIMAL:
            _close(x, xd)
            if q_ok:
                _close(x, xq)
            _assert_kkt(h, f, a, b, x)


@pytest.mark.parametrize("seed", range(30))
@pytest.mark.parametrize("scale", [1e-5, 1e5, "mixed"])
def test_scaled_rows_solve_like_unit_rows(scale, seed):
    """Rows (and bounds) multiplied by 1e-5, 1e5 or 10^U(-10, 10) per row: the same solution and
    status as the normalised problem, which is compared with quadprog and daqp."""
    rng = np.random.default_rng(5000 + seed)
    for _ in range(INSTANCES):
        h, f, a, b = _random_instance(rng, m=int(rng.integers(1, 41)))
        norms = np.linalg.norm(a, axis=1)
        a_unit, b_unit = a / norms[:, None], b / norms
        c = 10.0 ** rng.uniform(-10, 10, b.shape[0]) if scale == "mixed" else np.full(
            b.shape[0], scale)
        status_unit, x_unit = _solve(h, f, a_unit, b_unit)
        status, x = _solve(h, f, c[:, None] * a_unit, c * b_unit)
        q_ok, xq = _quadprog(h, f, a_unit, b_unit)
        flag, xd = _daqp(h, f, a_unit, b_unit)
        assert status == status_unit
        assert (status == QP_OPTIMAL) == q_ok == (flag == 1)
        if status == QP_OPTIMAL:
            _close(x, x_unit, 1e-10)
            _close(x, xq)
            _close(x, xd)
            _assert_kkt(h, f, c[:, None] * a_unit, c * b_unit, x)


@pytest.mark.parametrize("seed", range(20))
def test_infeasible_sets_are_infeasible_for_linprog(seed):
    """Infeasibility agrees with an LP feasibility check (HiGHS), independent of QP solvers."""
    rng = np.random.default_rng(7000 + seed)
    for _ in range(INSTANCES):
        h, f, a, b = _random_instance(rng, m=int(rng.integers(1, 41)))
        status, _ = _solve(h, f, a, b)
        lp = linprog(np.zeros(f.shape[0]), A_ub=a, b_ub=b, bounds=(None, None), method="highs")
        assert lp.status in (0, 2)
        assert (status == QP_INFEASIBLE) == (lp.status == 2)


def test_zero_rows():
    """A zero row with bound >= 0 is ignored; with bound < 0 the problem is infeasible, as for
    daqp; quadprog refuses zero rows with a negative bound too."""
    h, f = np.eye(3), np.array([1.0, -2.0, 0.5])
    a = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    _, x_ref = _solve(h, f, a[1:], np.array([-1.0]))
    for b0 in (0.0, 1e-300, 3.0):
        status, x = _solve(h, f, a, np.array([b0, -1.0]))
        assert status == QP_OPTIMAL
        _close(x, x_ref, 1e-15)
        assert WORK.mult[0] == 0.0 and WORK.mult[1] > 0.0
    status, _ = _solve(h, f, a, np.array([-1e-9, -1.0]))
    assert status == QP_INFEASIBLE
    assert _daqp(h, f, a, np.array([-1e-9, -1.0]))[0] == -1
    assert not _quadprog(h, f, a, np.array([-1e-9, -1.0]))[0]


def test_no_rows_and_one_variable():
    h = np.array([[4.0]])
    f = np.array([-2.0])
    status, x = _solve(h, f, np.zeros((0, 1)), np.zeros(0))
    assert status == QP_OPTIMAL and x[0] == 0.5 and active_count(WORK) == 0
    status, x = _solve(h, f, np.array([[2.0]]), np.array([0.5]))
    assert status == QP_OPTIMAL and x[0] == pytest.approx(0.25, abs=1e-15)
    assert WORK.mult[0] == pytest.approx(0.5)  # 4 x - 2 + 2 lam = 0
    status, _ = _solve(h, f, np.array([[1.0], [-1.0]]), np.array([1.0, -1.5]))
    assert status == QP_INFEASIBLE
    status, x = _solve(h, f, np.array([[1.0], [-1.0]]), np.array([1.0, -1.0]))  # x = 1 exactly
    assert status == QP_OPTIMAL and x[0] == pytest.approx(1.0, abs=1e-15)


def test_many_rows_and_active_set():
    """m = 90 rows on n = 6, and the published active set reproduces the solution as an
    equality-constrained QP."""
    rng = np.random.default_rng(11)
    done = 0
    while done < 20:
        h, f, a, b = _random_instance(rng, n=6, m=90)
        b = np.abs(b) + 0.5  # the origin is feasible
        status, x = _solve(h, f, a, b)
        assert status == QP_OPTIMAL
        _close(x, _quadprog(h, f, a, b)[1])
        q = active_count(WORK)
        act = WORK.active[:q]
        kkt = np.block([[h, a[act].T], [a[act], np.zeros((q, q))]])
        sol = np.linalg.solve(kkt, np.r_[-f, b[act]])
        _close(x, sol[:6], 1e-9)
        _close(WORK.mult[act], sol[6:], 1e-7)
        done += 1


def test_not_positive_definite():
    for h in (np.diag([1.0, 0.0]), np.array([[1.0, 2.0], [2.0, 1.0]]), -np.eye(2)):
        status, x = _solve(h, np.zeros(2), np.ones((1, 2)), np.ones(1))
        assert status == QP_NOT_CONVEX
        assert np.isnan(x).all()  # untouched


def test_work_from_compiled_code():
    work = njit(make_qp_work)(4, 9)
    assert isinstance(work, QPWork) and work.rows4.shape == (9, 4)
    assert work.active.dtype == np.int64 and work.jmat.shape == (4, 4)
    status, x = _solve(np.eye(2), np.array([-1.0, 0.0]), np.array([[1.0, 0.0]]),
                       np.array([0.5]), work)
    assert status == QP_OPTIMAL and x[0] == pytest.approx(0.5) and active_count(work) == 1


def test_size_checks():
    small = make_qp_work(2, 4)
    with pytest.raises(ValueError):
        solve_qp_into(np.eye(3), np.zeros(3), np.zeros((4, 3)), np.zeros(4), 0, small,
                      np.empty(3))
    with pytest.raises(ValueError):
        solve_qp_into(np.eye(2), np.zeros(2), np.zeros((8, 2)), np.zeros(8), 5, small,
                      np.empty(2))


def test_max_violation():
    rows = np.array([[3.0, 4.0], [0.0, 0.0], [1e-5, 0.0]])
    x = np.array([1.0, 1.0])
    assert max_violation(rows, np.array([2.0, 0.0, 1.0]), 3, x) == pytest.approx(1.0)
    assert max_violation(rows, np.array([10.0, 0.0, 1.0]), 3, x) == 0.0
    assert max_violation(rows, np.array([10.0, 0.0, 0.0]), 3, x) == pytest.approx(1.0)
    assert max_violation(rows, np.array([10.0, -1.0, 1.0]), 3, x) > 1e200
    assert max_violation(rows, np.array([10.0, -1.0, 1.0]), 0, x) == 0.0


# --------------------------------------------------------------------------- the filter


def _filter(u_nom, soft, soft_b, hard, hard_b, weight=100.0):
    work = make_qp_work(4, soft.shape[0] + hard.shape[0] + 1)
    out = np.full(3, np.nan)
    status, slack = filter_with_slack_into(u_nom, soft, soft_b, soft.shape[0], hard, hard_b,
                                           hard.shape[0], weight, work, out)
    return status, slack, out


def _slack_problem(u_nom, soft, soft_b, hard, hard_b, weight):
    """The phase-2 problem in (u, s), built independently for daqp and quadprog."""
    norms = np.linalg.norm(soft, axis=1)
    a = np.vstack([np.c_[hard, np.zeros(hard.shape[0])],
                   np.c_[soft / norms[:, None], -np.ones(soft.shape[0])],
                   [[0.0, 0.0, 0.0, -1.0]]])
    b = np.r_[hard_b, soft_b / norms, 0.0]
    return np.diag([1.0, 1.0, 1.0, weight]), np.r_[-u_nom, 0.0], a, b


def _limit_rows(accel=15.0, tilt_deg=35.0, n_az=8, n_el=2):
    rows = np.zeros((n_az * (n_el + 1), 3))
    bounds = np.zeros(n_az * (n_el + 1))
    count = thrust_tilt_rows_into(accel, math.tan(math.radians(tilt_deg)), n_az, n_el, rows,
                                  bounds, 0)
    assert count == rows.shape[0]
    return rows, bounds


@pytest.mark.parametrize("seed", range(40))
def test_filter_feasible_is_phase_one(seed):
    """Hard thrust/tilt rows and random soft rows that leave the hover command feasible: slack
    exactly 0.0, and the result is daqp's and quadprog's projection onto all rows."""
    rng = np.random.default_rng(9000 + seed)
    hard, hard_b = _limit_rows(n_az=int(rng.choice([4, 8, 16])))
    hover = np.array([0.0, 0.0, 9.81])
    for _ in range(INSTANCES):
        k = int(rng.integers(1, 12))
        soft = rng.normal(size=(k, 3)) * 10.0 ** rng.uniform(-5, 1)
        soft_b = soft @ hover + np.abs(rng.normal(size=k)) * np.linalg.norm(soft, axis=1)
        u_nom = hover + rng.normal(size=3) * 8.0
        status, slack, out = _filter(u_nom, soft, soft_b, hard, hard_b)
        assert status == QP_OPTIMAL
        assert slack == 0.0 and not math.copysign(1.0, slack) < 0
        a, b = np.vstack([hard, soft]), np.r_[hard_b, soft_b]
        flag, xd = _daqp(np.eye(3), -u_nom, a / np.linalg.norm(a, axis=1)[:, None],
                         b / np.linalg.norm(a, axis=1))
        assert flag == 1
        _close(out, xd, 1e-9)
        _close(out, _quadprog(np.eye(3), -u_nom, a, b)[1], 1e-9)


@pytest.mark.parametrize("seed", range(10))
def test_filter_passes_a_safe_nominal_bitwise(seed):
    rng = np.random.default_rng(9500 + seed)
    hard, hard_b = _limit_rows()
    for _ in range(INSTANCES):
        u_nom = np.array([0.0, 0.0, 9.81]) + rng.normal(size=3) * 1e-3 * np.pi
        soft = rng.normal(size=(5, 3))
        soft_b = soft @ u_nom + rng.uniform(0.0, 1.0, 5)
        soft_b[0] = soft[0] @ u_nom  # on the boundary counts as not violated
        status, slack, out = _filter(u_nom, soft, soft_b, hard, hard_b)
        assert (status, slack) == (QP_OPTIMAL, 0.0)
        assert out.tobytes() == u_nom.tobytes()


@pytest.mark.parametrize("seed", range(40))
def test_filter_infeasible_soft_rows_use_slack(seed):
    """Two opposing soft half-spaces with a gap (plus random soft rows) inside the thrust/tilt
    rows: slack > 0, hard rows hold to 1e-9, and (u, s) is daqp's and quadprog's solution of the
    same 4-variable problem."""
    rng = np.random.default_rng(9800 + seed)
    hard, hard_b = _limit_rows()
    hover = np.array([0.0, 0.0, 9.81])
    for _ in range(INSTANCES):
        c = rng.normal(size=3)
        c /= np.linalg.norm(c)
        gap = rng.uniform(0.01, 2.0)
        scale = 10.0 ** rng.uniform(-5, 2, 2)
        soft = np.vstack([scale[0] * c, -scale[1] * c, rng.normal(size=(3, 3))])
        soft_b = np.r_[scale[0] * (c @ hover - gap / 2), scale[1] * (-c @ hover - gap / 2),
                       soft[2:] @ hover + rng.uniform(0.0, 2.0, 3)]
        weight = 10.0 ** rng.uniform(-1, 3)
        u_nom = hover + rng.normal(size=3) * 5.0
        status, slack, out = _filter(u_nom, soft, soft_b, hard, hard_b, weight)
        assert status == QP_OPTIMAL
        assert slack > 0.0
        assert np.all(hard @ out - hard_b <= 1e-9 * np.linalg.norm(hard, axis=1))
        h4, f4, a4, b4 = _slack_problem(u_nom, soft, soft_b, hard, hard_b, weight)
        flag, xd = _daqp(h4, f4, a4, b4)
        q_ok, xq = _quadprog(h4, f4, a4, b4)
        assert flag == 1 and q_ok
        ours = np.r_[out, slack]
        _close(ours, xd, 1e-9)
        _close(ours, xq, 1e-9)
        assert slack >= gap / 2 - 1e-12  # the gap is split at best


def test_filter_zero_soft_row_and_inconsistent_hard_rows():
    hard, hard_b = _limit_rows()
    u_nom = np.array([1.0, -2.0, 12.0])
    soft = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    status, slack, out = _filter(u_nom, soft, np.array([-0.25, 20.0]), hard, hard_b, 4.0)
    assert status == QP_OPTIMAL
    assert slack == pytest.approx(0.25, abs=1e-12)  # -s <= -0.25
    # hard rows alone inconsistent: U_z <= -1 against the tilt rows (U_z >= 0)
    bad = np.vstack([hard, [[0.0, 0.0, 1.0]]])
    bad_b = np.r_[hard_b, -1.0]
    status, slack, out = _filter(u_nom, soft, np.array([-0.25, 20.0]), bad, bad_b)
    assert status == QP_INFEASIBLE and math.isnan(slack)
    assert out.tobytes() == u_nom.tobytes()
    status, slack, out = _filter(np.array([10.0, 0.0, 12.0]), soft[1:], np.array([20.0]),
                                 hard, hard_b, 0.0)
    assert (status, slack) == (QP_OPTIMAL, 0.0)  # phase 1 solves: the weight does not matter
    assert np.all(hard @ out <= hard_b + 1e-12) and out[0] < 10.0
    status, slack, out = _filter(u_nom, soft, np.array([-1.0, 20.0]), hard, hard_b, 0.0)
    assert status == QP_NOT_CONVEX and out.tobytes() == u_nom.tobytes()


def test_filter_downward_nominal_lands_on_the_apex():
    """A nominal command pointing down: the projection onto the cone is the apex U = 0 where
    all N tilt rows meet (a vertex of N > 3 rows)."""
    for n_az in (3, 4, 8, 16, 32):
        hard, hard_b = _limit_rows(n_az=n_az)
        u_nom = np.array([0.0, 0.0, -3.0])
        status, slack, out = _filter(u_nom, np.zeros((0, 3)), np.zeros(0), hard, hard_b)
        assert status == QP_OPTIMAL and slack == 0.0
        np.testing.assert_allclose(out, 0.0, atol=1e-14)
        u_nom = np.array([0.3, -0.2, -3.0])
        status, _, out = _filter(u_nom, np.zeros((0, 3)), np.zeros(0), hard, hard_b)
        assert status == QP_OPTIMAL
        _close(out, _quadprog(np.eye(3), -u_nom, hard, hard_b)[1], 1e-9)
        _close(out, _daqp(np.eye(3), -u_nom, hard, hard_b)[1], 1e-9)


# --------------------------------------------------------------------------- thrust and tilt


def _in_k(u, accel, tilt_tan, rel=1e-12):
    rho = np.linalg.norm(u, axis=1)
    horizontal = np.hypot(u[:, 0], u[:, 1])
    return (rho <= accel * (1 + rel)) & (horizontal <= tilt_tan * u[:, 2] + rel * accel)


def _inner_limits(accel, tilt_tan, n_az, n_el):
    """Largest radius and tilt tangent kept in every direction (docstring of the rows)."""
    rows, bounds = np.zeros((n_az * (n_el + 1), 3)), np.zeros(n_az * (n_el + 1))
    thrust_tilt_rows_into(accel, tilt_tan, n_az, n_el, rows, bounds, 0)
    return bounds[n_az:].min(), tilt_tan * math.cos(math.pi / n_az), rows, bounds


@pytest.mark.parametrize("tilt_deg", [5.0, 20.0, 35.0, 60.0, 85.0])
@pytest.mark.parametrize("n_az,n_el", [(3, 1), (4, 2), (8, 2), (16, 2), (12, 5)])
def test_thrust_tilt_polytope_is_inside(tilt_deg, n_az, n_el):
    accel = 14.7
    tilt_tan = math.tan(math.radians(tilt_deg))
    _, _, rows, bounds = _inner_limits(accel, tilt_tan, n_az, n_el)
    rng = np.random.default_rng(n_az * 100 + n_el + int(tilt_deg))
    # uniform samples in a box around K
    width = min(accel, accel * tilt_tan)
    u = rng.uniform([-width, -width, 0.0], [width, width, accel], size=(200_000, 3))
    keep = np.all(u @ rows.T <= bounds, axis=1)
    assert keep.sum() > 1000
    assert np.all(_in_k(u[keep], accel, tilt_tan))
    # the vertices of the polytope
    vertices = HalfspaceIntersection(np.c_[rows, -bounds],
                                     np.array([0.0, 0.0, 0.3 * accel])).intersections
    assert np.all(_in_k(vertices, accel, tilt_tan))
    # exit points of random rays from the origin
    d = rng.normal(size=(50_000, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    proj = d @ rows.T
    with np.errstate(divide="ignore", invalid="ignore"):
        exit_t = np.where(proj > 0, bounds / proj, np.inf).min(axis=1)
    finite = np.isfinite(exit_t)
    assert finite.all()  # bounded
    assert np.all(_in_k(exit_t[:, None] * d, accel, tilt_tan))


def test_thrust_tilt_polytope_keeps_most_of_k():
    """N = 8, M = 2, 35 deg: the documented inner limits (0.9691 a, 32.90 deg = 0.940 theta) are
    kept in every direction, so the shrunk K (0.95 a, 0.93 theta) satisfies every row; a point
    just beyond either limit, on a face, does not; and the volume lost is as documented."""
    accel, tilt = 15.0, math.radians(35.0)
    r_in, tan_in, rows, bounds = _inner_limits(accel, math.tan(tilt), 8, 2)
    assert r_in / accel == pytest.approx(0.9691, abs=5e-5)
    assert math.degrees(math.atan(tan_in)) == pytest.approx(32.90, abs=5e-3)
    rng = np.random.default_rng(3)
    for radius, cone in ((0.95 * accel, 0.93 * tilt), (r_in, math.atan(tan_in))):
        b = np.arccos(1 - rng.uniform(size=100_000) * (1 - math.cos(cone)))
        b[:1000] = cone
        psi = rng.uniform(0, 2 * math.pi, b.shape[0])
        rho = radius * rng.uniform(size=b.shape[0]) ** (1 / 3)
        rho[:2000] = radius
        u = rho[:, None] * np.c_[np.sin(b) * np.cos(psi), np.sin(b) * np.sin(psi), np.cos(b)]
        assert np.all(u @ rows.T <= bounds + 1e-12 * accel)
    # beyond the inner limits: along a thrust face normal, and at a tilt-face midline
    j = 8 + int(np.argmin(bounds[8:]))
    assert np.any(rows @ (rows[j] * r_in * (1 + 1e-6)) > bounds)
    b_out = math.atan(tan_in) * (1 + 1e-6)
    assert np.any(rows @ (5.0 * np.array([math.sin(b_out), 0.0, math.cos(b_out)])) > bounds)
    for n_az, lost in ((8, 0.130), (16, 0.051)):
        _, _, rows, bounds = _inner_limits(1.0, math.tan(tilt), n_az, 2)
        vertices = HalfspaceIntersection(np.c_[rows, -bounds],
                                         np.array([0.0, 0.0, 0.3])).intersections
        vol_k = 2 * math.pi / 3 * (1 - math.cos(tilt))
        assert 1 - ConvexHull(vertices).volume / vol_k == pytest.approx(lost, abs=5e-4)


def test_thrust_tilt_rows_offset_and_checks():
    rows, bounds = np.full((30, 4), 7.0), np.full(30, 7.0)
    count = thrust_tilt_rows_into(10.0, 0.5, 4, 2, rows, bounds, 3)
    assert count == 12
    assert np.all(rows[:3] == 7.0) and np.all(rows[15:] == 7.0) and np.all(rows[:, 3] == 7.0)
    np.testing.assert_allclose(np.linalg.norm(rows[3:15, :3][4:], axis=1), 1.0)
    with pytest.raises(ValueError):
        thrust_tilt_rows_into(10.0, 0.5, 4, 2, rows, bounds, 20)
    with pytest.raises(ValueError):
        thrust_tilt_rows_into(10.0, 0.5, 2, 2, rows, bounds, 0)
    with pytest.raises(ValueError):
        thrust_tilt_rows_into(-1.0, 0.5, 4, 2, rows, bounds, 0)


# --------------------------------------------------------------------------- a slack per soft row

SOFT_MAX, HARD_MAX = 8, 48
ROW_WORK = filter_work(SOFT_MAX, HARD_MAX)  # both phases solve with it
SLACK_WORK = make_slack_work(SOFT_MAX, HARD_MAX)
HOVER = np.array([0.0, 0.0, 9.81])


def _row_filter(u_nom, soft, soft_b, hard, hard_b, weight=100.0):
    """The per-row filter on one work for every test (``SLACK_WORK`` keeps the phase-2 active
    set and multipliers for the KKT check); slacks past ``n_soft`` must stay untouched."""
    out = np.full(3, np.nan)
    slacks = np.full(SOFT_MAX + 1, -7.0)
    k = soft.shape[0]
    set_guess(ROW_WORK, np.zeros(0, np.int64), 0)  # no warm start from another instance
    status, worst = filter_with_row_slacks_into(u_nom, soft, soft_b, k, hard, hard_b,
                                                hard.shape[0], weight, ROW_WORK, SLACK_WORK,
                                                out, slacks)
    assert np.all(slacks[k:] == -7.0)
    return status, worst, out, slacks[:k]


def _row_slack_problem(u_nom, soft, soft_b, hard, hard_b, weight):
    """The phase-2 problem in ``(u, s_0, ..., s_{k-1})``, built independently for daqp,
    quadprog and the KKT check: hard rows, normalised soft rows each with its own slack
    (a zero row reads ``-s_i <= b_i``), ``-s_i <= 0``."""
    k = soft.shape[0]
    norms = np.linalg.norm(soft, axis=1)
    inv = np.where(norms > 0.0, 1.0 / np.where(norms > 0.0, norms, 1.0), 0.0)
    a = np.vstack([np.c_[hard, np.zeros((hard.shape[0], k))],
                   np.c_[soft * inv[:, None], -np.eye(k)],
                   np.c_[np.zeros((k, 3)), -np.eye(k)]])
    b = np.r_[hard_b, np.where(norms > 0.0, soft_b * inv, soft_b), np.zeros(k)]
    return np.diag(np.r_[1.0, 1.0, 1.0, np.full(k, weight)]), np.r_[-u_nom, np.zeros(k)], a, b


def _hard_rows(rng):
    """0 rows, the thrust/tilt rows (11.5 m/s^2, 35 deg, N = 16 or 8, M = 2: 48 or 24 rows) or
    up to 48 random unit rows that hover satisfies."""
    kind = int(rng.integers(0, 4))
    if kind == 0:
        return np.zeros((0, 3)), np.zeros(0)
    if kind < 3:
        return _limit_rows(accel=11.5, n_az=16 if kind == 1 else 8)
    m = int(rng.integers(1, HARD_MAX + 1))
    a = rng.normal(size=(m, 3))
    a /= np.linalg.norm(a, axis=1)[:, None]
    return a, a @ HOVER + rng.uniform(0.5, 8.0, m)


def _soft_rows(rng):
    """1 to 8 soft rows around hover, most of them violated by a nominal a few m/s^2 away:
    random half-spaces, opposing pairs with a gap (inconsistent), rows that need ``|u| >
    1000`` and zero rows, each scaled like the application's (1e-5) or by 10^U(-5, 1)."""
    k = int(rng.integers(1, SOFT_MAX + 1))
    c = rng.normal(size=(k, 3))
    c /= np.linalg.norm(c, axis=1)[:, None]
    offset = rng.normal(size=k) * 2.0
    for i in range(k - 1):
        if rng.uniform() < 0.25:  # an opposing pair with a gap
            c[i + 1] = -c[i]
            offset[i + 1] = -offset[i] - rng.uniform(0.01, 2.0)
    far = rng.uniform(size=k) < 0.1
    offset[far] = -1000.0 - rng.uniform(0.0, 100.0, far.sum())  # c u >= 1000 + ...
    b = c @ HOVER + offset
    zero = rng.uniform(size=k) < 0.05
    c[zero] = 0.0
    b[zero] = rng.normal(size=zero.sum())
    scale = np.full(k, 1e-5) if rng.uniform() < 0.5 else 10.0 ** rng.uniform(-5, 1, k)
    return c * scale[:, None], b * scale


def _assert_phase_two(u_nom, soft, soft_b, hard, hard_b, weight, status, worst, out, slacks):
    """Hard rows hold to 1e-9, each soft row within its slack, KKT of ``(u, s)`` from first
    principles (with the multipliers the solver published in ``ROW_WORK``, which phase 2
    solves with)."""
    k = soft.shape[0]
    assert status == QP_OPTIMAL
    assert np.all(slacks >= 0.0) and worst == slacks.max()
    x = SLACK_WORK.x[:3 + k].copy()
    assert out.tobytes() == x[:3].tobytes()
    assert np.array_equal(np.maximum(x[3:], 0.0), slacks)
    scale = max(1.0, np.linalg.norm(out))
    if hard.shape[0]:
        hard_norm = np.linalg.norm(hard, axis=1)
        assert np.all((hard @ out - hard_b) / hard_norm <= 1e-9 * scale)
    h, f, a, b = _row_slack_problem(u_nom, soft, soft_b, hard, hard_b, weight)
    _assert_kkt(h, f, a, b, x, work=ROW_WORK)
    soft_norm = np.linalg.norm(soft, axis=1)
    live = soft_norm > 0.0
    viol = (soft[live] @ out - soft_b[live]) / soft_norm[live]
    assert np.all(viol <= slacks[live] + 1e-9 * max(scale, slacks.max()))


@pytest.mark.parametrize("seed", range(30))
def test_row_slacks_against_quadprog_and_daqp(seed):
    """Random nominals, soft rows (satisfiable or not) and hard rows: when phase 1 is feasible
    (daqp) the slacks are exactly 0.0 and the result is that of the shared-slack filter
    bitwise; otherwise ``(u, s)`` is daqp's and quadprog's solution of the same per-row-slack QP
    (4 to 11 variables, up to 64 rows) to 1e-7."""
    rng = np.random.default_rng(12000 + seed)
    phase_two = 0
    for _ in range(INSTANCES):
        hard, hard_b = _hard_rows(rng)
        soft, soft_b = _soft_rows(rng)
        u_nom = HOVER + rng.normal(size=3) * 5.0
        weight = 10.0 ** rng.uniform(-1, 4)
        status, worst, out, slacks = _row_filter(u_nom, soft, soft_b, hard, hard_b, weight)
        a1, b1 = np.vstack([hard, soft]), np.r_[hard_b, soft_b]
        norm1 = np.maximum(np.linalg.norm(a1, axis=1), 1e-300)
        flag1, x1 = _daqp(np.eye(3), -u_nom, a1 / norm1[:, None], b1 / norm1)
        if flag1 == 1:
            shared = _filter(u_nom, soft, soft_b, hard, hard_b, weight)
            assert (status, worst) == (QP_OPTIMAL, 0.0) == shared[:2]
            assert np.all(slacks == 0.0) and not np.any(np.signbit(slacks))
            assert out.tobytes() == shared[2].tobytes()
            _close(out, x1, 1e-9)
            continue
        phase_two += 1
        _assert_phase_two(u_nom, soft, soft_b, hard, hard_b, weight, status, worst, out,
                          slacks)
        h, f, a, b = _row_slack_problem(u_nom, soft, soft_b, hard, hard_b, weight)
        ours = np.r_[out, slacks]
        flag, xd = _daqp(h, f, a, b)
        assert flag == 1
        _close(ours, xd)
        q_ok, xq = _quadprog(h, f, a, b)
        if q_ok:  # quadprog can call a degenerate instance inconsistent (zero soft rows)
            _close(ours, xq)
        else:
            assert np.any(np.linalg.norm(soft, axis=1) == 0.0)
    assert phase_two >= 3


@pytest.mark.parametrize("seed", range(10))
def test_row_slacks_phase_one_is_shared_filter(seed):
    """Soft rows that hover satisfies, nominals inside and outside: the same answer as the
    shared-slack filter bitwise, slacks exactly 0.0; a nominal that violates no row (one row on
    its boundary) comes back bitwise without a QP."""
    rng = np.random.default_rng(12500 + seed)
    hard, hard_b = _limit_rows(accel=11.5, n_az=16)
    for _ in range(INSTANCES):
        k = int(rng.integers(1, SOFT_MAX + 1))
        soft = rng.normal(size=(k, 3)) * 10.0 ** rng.uniform(-5, 1)
        soft_b = soft @ HOVER + np.abs(rng.normal(size=k)) * np.linalg.norm(soft, axis=1)
        u_nom = HOVER + rng.normal(size=3) * 6.0
        status, worst, out, slacks = _row_filter(u_nom, soft, soft_b, hard, hard_b)
        shared = _filter(u_nom, soft, soft_b, hard, hard_b)
        assert (status, worst) == (QP_OPTIMAL, 0.0) == shared[:2]
        assert np.all(slacks == 0.0) and out.tobytes() == shared[2].tobytes()
        u_safe = HOVER + rng.normal(size=3) * 1e-3 * np.pi
        soft_b = soft @ u_safe + rng.uniform(0.0, 1.0, k) * np.linalg.norm(soft, axis=1)
        soft_b[0] = soft[0] @ u_safe
        status, worst, out, slacks = _row_filter(u_safe, soft, soft_b, hard, hard_b, 0.0)
        assert (status, worst) == (QP_OPTIMAL, 0.0) and np.all(slacks == 0.0)
        assert out.tobytes() == u_safe.tobytes()


@pytest.mark.parametrize("seed", range(5))
def test_one_row_slack_is_the_shared_slack(seed):
    """With one soft row both filters solve the same phase-2 QP, row for row: bitwise equal."""
    rng = np.random.default_rng(12800 + seed)
    for _ in range(INSTANCES):
        hard, hard_b = _hard_rows(rng)
        soft, soft_b = _soft_rows(rng)
        soft, soft_b = soft[:1], soft_b[:1] - 3.0 * np.abs(soft[:1, 2])
        u_nom = HOVER + rng.normal(size=3) * 5.0
        weight = 10.0 ** rng.uniform(-1, 4)
        status, worst, out, slacks = _row_filter(u_nom, soft, soft_b, hard, hard_b, weight)
        shared = _filter(u_nom, soft, soft_b, hard, hard_b, weight)
        assert status == shared[0] and worst == shared[1] == slacks[0]
        assert out.tobytes() == shared[2].tobytes()


@pytest.mark.parametrize("weight", [1e2, 1e4])
def test_row_slacks_keep_the_satisfiable_row(weight):
    """Row B needs ``n_f u >= 1000`` while the hard face ``n_f u <= 11.5 c_1`` of the
    thrust/tilt rows stops it; row A (normal in that face, violated by 0.5 at the nominal) could
    hold with the hard rows alone. The shared slack, set by B (about 988), relaxes A completely:
    A is violated by 0.5 as if it were absent. With a slack per row, B's slack is the same but A
    is relaxed only by its own trade-off, 0.5 / (1 + weight): a 1 / (1 + weight) fraction of the
    shared filter's violation (the squared penalty relaxes every row that pushes ``u`` a little;
    A alone holds exactly)."""
    hard, hard_b = _limit_rows(accel=11.5, n_az=16)
    face = 16 + 1  # azimuth 0, upper elevation segment
    n_f, c_f = hard[face], hard_b[face]
    along = np.array([n_f[2], 0.0, -n_f[0]])  # in the face, orthogonal to y
    y = np.array([0.0, 1.0, 0.0])
    soft = 1e-5 * np.vstack([y, -n_f])  # A: u_y <= -0.2, B: n_f u >= 1000
    soft_b = 1e-5 * np.array([-0.2, -1000.0])
    u_nom = c_f * n_f + 0.3 * y + 0.2 * along + 1.0 * n_f
    on_face = c_f * n_f + 0.3 * y + 0.2 * along  # the projection of u_nom onto the face

    # u along the face to 1e-8 only: the face row carries a multiplier of weight * 988
    status, shared_s, shared_u = _filter(u_nom, soft, soft_b, hard, hard_b, weight)
    assert status == QP_OPTIMAL
    assert shared_s == pytest.approx(1000.0 - c_f, rel=1e-12)
    _close(shared_u, on_face, 1e-8)
    assert shared_u[1] - -0.2 == pytest.approx(0.5, rel=1e-9)  # A violated by 0.5

    status, worst, out, slacks = _row_filter(u_nom, soft, soft_b, hard, hard_b, weight)
    _assert_phase_two(u_nom, soft, soft_b, hard, hard_b, weight, status, worst, out, slacks)
    s_a = 0.5 / (1.0 + weight)
    assert slacks[0] == pytest.approx(s_a, rel=1e-9)
    assert slacks[1] == pytest.approx(1000.0 - c_f, rel=1e-12) and worst == slacks[1]
    _close(out, on_face - (0.5 - s_a) * y, 1e-8)
    assert out[1] - -0.2 == pytest.approx(s_a, rel=1e-9)  # A violated by its slack only
    assert out[1] - -0.2 <= (shared_u[1] - -0.2) / (1.0 + weight) * (1.0 + 1e-9)

    status, worst, out, slacks = _row_filter(u_nom, soft[:1], soft_b[:1], hard, hard_b, weight)
    assert (status, worst) == (QP_OPTIMAL, 0.0) and slacks[0] == 0.0
    assert out[1] == pytest.approx(-0.2, abs=1e-15)  # A alone: phase 1, A holds exactly


def test_row_slacks_zero_row_infeasible_hard_rows_and_weight():
    hard, hard_b = _limit_rows(accel=11.5, n_az=16)
    u_nom = np.array([1.0, -2.0, 12.0])
    soft = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1e-5], [0.0, 0.0, -1e-5]])
    soft_b = np.array([-0.25, 2e-4, -1.3e-4])  # -s_0 <= -0.25, U_z <= 20, U_z >= 13 > 11.5
    status, worst, out, slacks = _row_filter(u_nom, soft, soft_b, hard, hard_b, 4.0)
    _assert_phase_two(u_nom, soft, soft_b, hard, hard_b, 4.0, status, worst, out, slacks)
    assert slacks[0] == pytest.approx(0.25, abs=1e-12)
    assert slacks[1] == 0.0
    assert slacks[2] == pytest.approx(13.0 - out[2], rel=1e-12) and worst == slacks[2]
    # hard rows alone inconsistent: U_z <= -1 against the tilt rows (U_z >= 0)
    bad, bad_b = np.vstack([hard, [[0.0, 0.0, 1.0]]]), np.r_[hard_b, -1.0]
    status, worst, out, slacks = _row_filter(u_nom, soft, soft_b, bad[-HARD_MAX:],
                                             bad_b[-HARD_MAX:])
    assert status == QP_INFEASIBLE and math.isnan(worst) and np.isnan(slacks).all()
    assert out.tobytes() == u_nom.tobytes()
    status, worst, out, slacks = _row_filter(u_nom, soft, soft_b, hard, hard_b, 0.0)
    assert status == QP_NOT_CONVEX and math.isnan(worst) and np.isnan(slacks).all()
    assert out.tobytes() == u_nom.tobytes()


@pytest.mark.parametrize("seed", range(10))
def test_solver_general_path_seven_to_eleven_variables(seed):
    """n = 7 to 11 (the per-row phase 2 with 4 to 8 soft rows), up to 60 rows, vertices of
    more than n rows included: daqp's answer and the KKT conditions, and quadprog's on the
    random instances (on the vertices it can be off by 3e-7 at an equal objective, where ours
    and daqp's agree to 1e-13); n = 1 to 6 are above."""
    rng = np.random.default_rng(13000 + seed)
    work = make_qp_work(11, 60)
    for i in range(INSTANCES):
        n = 7 + (seed + i) % 5
        vertex = i % 3 == 2
        if vertex:
            h, f, a, b = _vertex_instance(rng, n)
        else:
            h, f, a, b = _random_instance(rng, n, int(rng.integers(0, 61)))
        status, x = _solve(h, f, a, b, work)
        flag, xd = _daqp(h, f, a, b)
        assert status in (QP_OPTIMAL, QP_INFEASIBLE)
        assert status == QP_OPTIMAL or not vertex
        assert (status == QP_OPTIMAL) == (flag == 1)
        q_ok, xq = _quadprog(h, f, a, b)
        if not vertex:
            assert (status == QP_OPTIMAL) == q_ok
        if status == QP_OPTIMAL:
            _close(x, xd)
            if q_ok and not vertex:
                _close(x, xq)
            _assert_kkt(h, f, a, b, x, work)


def test_slack_work_from_compiled_code_and_size_checks():
    work = njit(make_slack_work)(5, 7)
    assert isinstance(work, SlackWork)
    assert work.rows.shape == (17, 8) and work.hess.shape == (8, 8) and work.x.shape == (8,)
    assert work.rows.dtype == np.float64
    plain = make_slack_work(5, 7)
    assert all(p.shape == c.shape and p.dtype == c.dtype
               for p, c in zip(plain, work, strict=True))
    qp = filter_work(5, 7)  # both phases: 3 + 5 variables, 7 + 2 * 5 rows (and one more)
    assert isinstance(qp, QPWork) and qp.jmat.shape == (8, 8) and qp.mult.shape == (18,)
    u, out, slacks = np.array([0.0, 0.0, 5.0]), np.empty(3), np.empty(8)
    soft = np.tile([[0.0, 0.0, 1.0]], (6, 1))
    hard = np.zeros((8, 3))
    hard[0, 2] = -1.0  # U_z >= 2 against the soft U_z <= 0
    args = (u, soft, np.zeros(6), 6, hard, np.r_[-2.0, np.ones(7)], 7, 1.0, filter_work(6, 7))
    with pytest.raises(ValueError):  # 6 soft rows, slack work for 5
        filter_with_row_slacks_into(*args, work, out, slacks)
    args = (u, soft, np.zeros(6), 5, hard, np.r_[-2.0, np.ones(7)], 8, 1.0, filter_work(5, 8))
    with pytest.raises(ValueError):  # 8 hard rows, slack work for 7
        filter_with_row_slacks_into(*args, work, out, slacks)
    args = (u, soft, np.zeros(6), 5, hard, np.r_[-2.0, np.ones(7)], 7, 1.0, make_qp_work(4, 12))
    with pytest.raises(ValueError):  # a solver work too small for phase 2 (4 of 8 variables)
        filter_with_row_slacks_into(*args, work, out, slacks)
    args = (u, soft, np.zeros(6), 5, hard, np.r_[-2.0, np.ones(7)], 7, 1.0, make_qp_work(8, 16))
    with pytest.raises(ValueError):  # 16 of 17 rows
        filter_with_row_slacks_into(*args, work, out, slacks)
    args = (u, soft, np.zeros(6), 5, hard, np.r_[-2.0, np.ones(7)], 7, 1.0, qp)
    status, worst = filter_with_row_slacks_into(*args, work, out, slacks)
    assert status == QP_OPTIMAL and worst == pytest.approx(2.0, rel=1e-12)
    np.testing.assert_allclose(out, [0.0, 0.0, 2.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(slacks[:5], 2.0, rtol=1e-12)  # five equal rows, each its own


# --------------------------------------------------------------------------- warm start of phase 1


def _drifting_problems(rng, count=200):
    """A sequence of phase-1 problems as the loop sees them after touchdown: the thrust/tilt
    rows, four soft rows and a nominal that drift slowly, most nominals beyond the thrust cap."""
    hard, hard_b = _limit_rows(accel=11.5, n_az=16)
    u0 = np.array([3.0, -2.0, 11.0])
    inside = np.array([0.0, 0.0, 9.0])  # holds every row throughout: phase 1 is feasible
    normals = (u0 - inside) / np.linalg.norm(u0 - inside) + 0.7 * rng.normal(size=(4, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    offsets = normals @ inside + rng.uniform(1.0, 2.0, 4)
    for k in range(count):
        phase = 2.0 * np.pi * k / count
        soft = 1e-5 * (normals + 0.05 * np.sin(phase + np.arange(12).reshape(4, 3)))
        soft_b = 1e-5 * (offsets + 0.1 * np.cos(phase + np.arange(4)))
        u_nom = u0 + np.array([0.5 * np.sin(phase), 0.5 * np.cos(phase), 0.3 * np.sin(2 * phase)])
        yield u_nom, soft, soft_b, hard, hard_b


def _phase_one(u_nom, soft, soft_b, hard, hard_b, work):
    out = np.full(3, np.nan)
    slacks = np.full(4, -7.0)
    status, worst = filter_with_row_slacks_into(u_nom, soft, soft_b, 4, hard, hard_b,
                                                hard.shape[0], 1e4, work, SLACK_WORK, out, slacks)
    assert status == QP_OPTIMAL and worst == 0.0  # phase 1 solved it
    return out, int(work.iterations[0])


@pytest.mark.parametrize("seed", range(4))
def test_warm_start_is_the_cold_solution(seed):
    """Phase 1 from the last active set (one work through the sequence) against the same
    problems solved cold (a fresh guess each) and against daqp: the guess is taken for most
    problems (no solver step) and gives the solver's solution to rounding."""
    rng = np.random.default_rng(9100 + seed)
    warm_work = filter_work(4, 48)
    cold_work = filter_work(4, 48)
    warm_steps = []
    for u_nom, soft, soft_b, hard, hard_b in _drifting_problems(rng):
        warm, steps = _phase_one(u_nom, soft, soft_b, hard, hard_b, warm_work)
        set_guess(cold_work, np.zeros(0, np.int64), 0)
        cold, cold_steps = _phase_one(u_nom, soft, soft_b, hard, hard_b, cold_work)
        warm_steps.append(steps)
        if cold_steps == 0:  # the nominal itself was feasible: no QP either way
            assert warm.tobytes() == cold.tobytes()
            continue
        np.testing.assert_allclose(warm, cold, rtol=1e-13, atol=1e-13)
        a = np.vstack([hard, soft])
        b = np.r_[hard_b, soft_b]
        feasible, ref = _daqp(np.eye(3), -u_nom, a, b)
        assert feasible
        np.testing.assert_allclose(warm, ref, rtol=1e-9, atol=1e-9)
    assert np.mean(np.array(warm_steps) == 0) > 0.8  # the guess held for most problems


def test_wrong_guess_falls_back_to_the_solver():
    """A guess that is not the active set (an inactive row; a row whose multiplier would be
    negative; an index past the rows) is rejected: the solver runs and the result is the cold
    solve's, bit for bit."""
    rng = np.random.default_rng(9200)
    u_nom, soft, soft_b, hard, hard_b = next(_drifting_problems(rng))
    cold_work = filter_work(4, 48)
    cold, steps = _phase_one(u_nom, soft, soft_b, hard, hard_b, cold_work)
    assert steps > 0
    active = set(cold_work.active[: cold_work.n_active[0]].tolist())
    inactive = next(i for i in range(48 + 4) if i not in active)
    # the opposite face of the thrust cap: inactive, its multiplier would be negative
    for guess in ([inactive], [*active, inactive], [48 + 4 + 3]):
        work = filter_work(4, 48)
        set_guess(work, np.array(guess, dtype=np.int64), len(guess))
        out, steps = _phase_one(u_nom, soft, soft_b, hard, hard_b, work)
        assert steps > 0, guess  # the solver ran
        assert out.tobytes() == cold.tobytes()
