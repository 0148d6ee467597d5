"""The QP filter's short cuts give exactly the results of the plain path.

``qp_filter`` takes the common case (``U`` satisfies every row, so the filters return it bitwise
without a QP) itself: it skips the hard rows when ``U`` is inside the ball of
``control.limits.inner_ball``, and otherwise reads them once for the test and for the check of
the answer. Here it is compared, bit for bit, with the plain composition it replaces (the filter
with slacks, then the check over every row) on many random states: commands inside the ball,
outside the limits, and within a few ``1e-9`` of a face, where the ``limited`` flag and the
soundness check change; the ball's claim is checked on its own, and the solver told of it (it
then passes over the hard rows at iterates inside it) against the solver untold."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from shipland.config import load_scenario
from shipland.control.limits import inner_ball, thrust_tilt_rows_into
from shipland.control.visibility import (
    GimbalViewInputs,
    _report,
    gimbal_soft_rows,
    qp_filter,
)
from shipland.control.visibility_block import visibility_params, visibility_work
from shipland.frames.quaternion import dot3
from shipland.framework.block import RunContext
from shipland.numerics.qp import QP_OPTIMAL, make_qp_work, solve_qp_into
from shipland.numerics.slack_qp import filter_with_row_slacks_into, filter_with_slack_into

TRIALS = 600


def filter_records(cfg):
    """The visibility filter's parameters and a work record for a scenario, and its inputs
    (zeros) to set."""
    p = visibility_params(cfg, RunContext(95.0, 1e-3, 20.0, False))
    work = visibility_work(p, lambda name, shape: np.zeros(shape))
    inp = GimbalViewInputs(*(np.zeros(4 if name.startswith(("image", "seen")) else 3)
                             for name in GimbalViewInputs._fields))
    return p, inp, work


@njit(cache=False)
def _plain_qp_filter(p, inp, w):
    """``qp_filter`` without its short cut: the filter, then the check of its answer against
    every hard row, then ``qp_filter``'s own report."""
    n_soft = gimbal_soft_rows(p, inp, w)
    n_hard = p.limit_rows.shape[0]
    if p.per_row_slack:
        status, slack = filter_with_row_slacks_into(
            inp.u_nominal, w.soft_rows, w.soft_bounds, n_soft, p.limit_rows, p.limit_bounds,
            n_hard, p.slack_weight, w.qp, w.slack_work, w.u_applied, w.slacks)
    else:
        status, slack = filter_with_slack_into(inp.u_nominal, w.soft_rows, w.soft_bounds,
                                               n_soft, p.limit_rows, p.limit_bounds, n_hard,
                                               p.slack_weight, w.qp, w.u_applied)
        for i in range(n_soft):
            w.slacks[i] = slack
    scale = 1e-9 * (1.0 + np.sqrt(dot3(w.u_applied, w.u_applied)))
    sound = status == QP_OPTIMAL
    limited = False
    for i in range(n_hard):
        margin = p.limit_bounds[i] - dot3(p.limit_rows[i], w.u_applied)
        sound = sound and margin >= -scale
        limited = limited or margin <= scale
    # the report both paths end with (the barrier rows within their slacks, the fall-back)
    return _report(p, inp, w, n_soft, sound, limited, slack)


@njit(cache=False)
def _fast_qp_filter(p, inp, w):
    return qp_filter(p, inp, w, gimbal_soft_rows(p, inp, w))


def _command(rng, rows, bounds):
    """A command inside the limits, outside them, or within a few 1e-9 of a face."""
    hover = np.array([0.0, 0.0, 9.81])
    kind = rng.integers(4)
    u = hover + rng.normal(0.0, [1.5, 1.5, 1.0])
    if kind == 0 or rows.shape[0] == 0:
        return u
    if kind == 1:
        return hover + rng.normal(0.0, 5.0, 3)
    i = rng.integers(rows.shape[0])  # onto face i, then a few 1e-9 either side
    a = rows[i]
    u = u + (bounds[i] - a @ u) / (a @ a) * a
    return u + rng.choice([-3e-8, -1e-8, -5e-9, 0.0, 5e-9, 1e-8]) * a / np.linalg.norm(a)


def _same(a, b):
    return all((x == y) or (np.isnan(x) and np.isnan(y)) for x, y in zip(a, b, strict=True))


CASES = {
    "improved": {},
    "shared-slack": {"controller.safety.slack": "shared"},
    "no-limits": {"controller.limits.limit_command": False},
    "fine-polytope": {"controller.limits.polytope_azimuths": 32,
                      "controller.limits.polytope_elevations": 3},
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_fast_path_is_the_plain_path_bitwise(case):
    cfg = load_scenario("A", {"simulation.profile": "improved", "simulation.t0_s": 95.0,
                              **CASES[case]})
    p, inp_fast, fast = filter_records(cfg)
    _, inp_plain, plain = filter_records(cfg)
    rng = np.random.default_rng(sorted(CASES).index(case))
    kinds = set()
    in_ball = 0
    for _ in range(TRIALS):
        seen_u = rng.uniform(-5.5e-3, 5.5e-3, 4)
        seen_n = rng.uniform(-5.5e-3, 5.5e-3, 4)
        q_ctrl = np.array([*rng.normal(0.0, 0.2, 2), rng.uniform(0.5, 4.0)])
        v_a_hat = rng.normal(0.0, 1.0, 3)
        d_hat = rng.normal(0.0, 0.5, 3)
        u_nominal = _command(rng, p.limit_rows, p.limit_bounds)
        for inp, w in ((inp_fast, fast), (inp_plain, plain)):
            inp.seen_u[:], inp.seen_n[:], inp.q_ctrl[:] = seen_u, seen_n, q_ctrl
            inp.v_a_hat[:], inp.d_hat[:], inp.u_nominal[:] = v_a_hat, d_hat, u_nominal
            w.u_applied[:] = np.nan
            w.slacks[:] = np.nan
        got = _fast_qp_filter(p, inp_fast, fast)
        want = _plain_qp_filter(p, inp_plain, plain)
        assert _same(got, want), (got, want)
        np.testing.assert_array_equal(fast.u_applied, plain.u_applied)
        np.testing.assert_array_equal(fast.slacks[:4], plain.slacks[:4])
        kinds.add((got[2], got[3], got[4]))  # acted, limited, relaxed
        e = u_nominal - p.limit_ball[:3]
        in_ball += e @ e <= p.limit_ball[3]
    # the trials reach the short cut (untouched), a limit row within the tolerance of U
    # (limited, untouched), and the QP (acted)
    assert (False, False, False) in kinds
    assert any(acted for acted, _, _ in kinds)
    if p.limit_rows.shape[0]:
        assert (False, True, False) in kinds
        assert in_ball > TRIALS // 10


def _polytope(rng):
    """Thrust and tilt rows of a random size and shape, in a random row scale."""
    accel = rng.uniform(5.0, 30.0)
    tilt = np.radians(rng.uniform(5.0, 70.0))
    n_az, n_el = int(rng.integers(3, 65)), int(rng.integers(1, 9))
    rows = np.zeros((n_az * (1 + n_el), 3))
    bounds = np.zeros(rows.shape[0])
    thrust_tilt_rows_into(accel, np.tan(tilt), n_az, n_el, rows, bounds, 0)
    scale = 10.0 ** rng.uniform(-4.0, 4.0, rows.shape[0])
    return rows * scale[:, None], bounds * scale


@pytest.mark.parametrize("seed", range(20))
def test_inner_ball_proves_every_row_with_room(seed):
    """The claim the short cut rests on: wherever the computed ball test passes (at its boundary
    too, and towards the nearest face), every computed margin ``b_i - a_i U`` (same operations
    as the filter) exceeds the tolerance ``1e-9 (1 + ||U||)`` of the filter's check."""
    rng = np.random.default_rng(seed)
    rows, bounds = _polytope(rng)
    ball = inner_ball(rows, bounds)
    assert ball[3] > 0.0
    c, r = ball[:3], np.sqrt(ball[3])
    norm = np.linalg.norm(rows, axis=1)
    nearest = np.argsort((bounds - rows @ c) / norm)[:8]
    directions = np.vstack([rng.normal(size=(400, 3)), rows[nearest]])
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    radii = r * np.r_[1.0 + 1e-15 * rng.integers(-2, 3, 200), rng.uniform(0.0, 1.0, 208)]
    tested = 0
    for d, rad in zip(directions, radii, strict=True):
        u = c + rad * d
        e = u - c
        if not e[0] * e[0] + e[1] * e[1] + e[2] * e[2] <= ball[3]:
            continue  # the filter would not take the short cut here
        tested += 1
        lhs = rows[:, 0] * u[0] + rows[:, 1] * u[1] + rows[:, 2] * u[2]
        scale = 1e-9 * (1.0 + np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]))
        assert (bounds - lhs > scale).all()
    assert tested > 250


def test_inner_ball_none():
    """No ball (the test never passes) where none is proved: no rows, rows that cannot all hold,
    a zero or non-finite row, no face above or below the axis."""
    up = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    cases = [
        (np.zeros((0, 3)), np.zeros(0)),
        (up, np.array([-1.0, -1.0])),  # U_z <= -1 and U_z >= 1
        (up, np.array([1.0, -1.0])),  # a single point: no room
        (np.vstack([up, np.zeros((1, 3))]), np.array([1.0, 1.0, 1.0])),
        (up, np.array([1.0, np.inf])),
        (up[:1], np.array([1.0])),
    ]
    for rows, bounds in cases:
        assert inner_ball(rows, bounds)[3] == -1.0
    ball = inner_ball(up, np.array([3.0, -1.0]))  # 1 <= U_z <= 3
    np.testing.assert_allclose(ball, [0.0, 0.0, 2.0, 1.0], rtol=1e-5)
    assert np.sqrt(ball[3]) < 1.0 - 1e-6


def test_the_improved_runs_take_the_ball():
    """The improved profile's limits have a ball, and hover is inside it."""
    cfg = load_scenario("A", {"simulation.profile": "improved"})
    p, _, _ = filter_records(cfg)
    e = np.array([0.0, 0.0, cfg.helicopter.gravity_mps2]) - p.limit_ball[:3]
    assert e @ e <= p.limit_ball[3]


@njit(cache=False)
def _solve_both(hess, lin, rows, bounds, m, plain, told, x_plain, x_told):
    return (solve_qp_into(hess, lin, rows, bounds, m, plain, x_plain),
            solve_qp_into(hess, lin, rows, bounds, m, told, x_told))


@pytest.mark.parametrize("n_extra", [0, 1, 4])
def test_solver_told_of_the_ball_solves_alike(n_extra):
    """``solve_qp_into`` told that the first rows hold inside a ball (``QPWork.n_ball``)
    returns what it returns untold, bit for bit (solution, status, active set, multipliers,
    steps), with 3, 4 and 7 variables (the extra ones with zero columns in the ball's rows,
    as the slacks of the filter)."""
    rng = np.random.default_rng(n_extra)
    n = 3 + n_extra
    hard, hard_b = _polytope(rng)
    ball = inner_ball(hard, hard_b)
    k = hard.shape[0]
    plain, told = make_qp_work(n, k + 12), make_qp_work(n, k + 12)
    told.ball[:] = ball
    told.n_ball[0] = k
    c, r = ball[:3], np.sqrt(ball[3])
    reached = 0
    for _ in range(300):
        n_soft = int(rng.integers(1, 6))
        rows = np.zeros((k + 12, n))
        bounds = np.zeros(k + 12)
        rows[:k, :3], bounds[:k] = hard, hard_b
        soft = rng.normal(size=(n_soft, n))
        target = c + r * rng.uniform(0.0, 1.3) * rng.normal(size=3) / np.sqrt(3.0)
        rows[k:k + n_soft] = soft
        bounds[k:k + n_soft] = soft[:, :3] @ target + rng.normal(0.0, 0.5, n_soft)
        if n_extra:  # -s_i <= 0
            for i in range(n_extra):
                rows[k + n_soft + i, 3 + i] = -1.0
        m = k + n_soft + n_extra
        hess = np.diag(np.r_[np.ones(3), rng.uniform(1.0, 1e4, n_extra)])
        lin = np.r_[-(c + r * rng.uniform(0.0, 1.2) * rng.normal(size=3) / np.sqrt(3.0)),
                    np.zeros(n_extra)]
        x_plain, x_told = np.zeros(n), np.zeros(n)
        status = _solve_both(hess, lin, rows, bounds, m, plain, told, x_plain, x_told)
        assert status[0] == status[1]
        np.testing.assert_array_equal(x_plain, x_told)
        assert plain.iterations[0] == told.iterations[0]
        q = plain.n_active[0]
        assert q == told.n_active[0]
        np.testing.assert_array_equal(plain.active[:q], told.active[:q])
        np.testing.assert_array_equal(plain.mult[:m], told.mult[:m])
        e = x_told[:3] - c
        reached += plain.iterations[0] > 0 and e @ e <= ball[3]
    assert reached > 30  # solutions inside the ball, where the hard rows were passed over
