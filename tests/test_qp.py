"""The dense QP kernel against daqp and quadprog, its KKT conditions, the two-phase safety filter
with slack and the polyhedral thrust/tilt limits."""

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

from shipland.control.qp import (
    QP_INFEASIBLE,
    QP_NOT_CONVEX,
    QP_OPTIMAL,
    QPWork,
    active_count,
    filter_with_slack_into,
    make_qp_work,
    max_violation,
    solve_qp_into,
    thrust_tilt_rows_into,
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
