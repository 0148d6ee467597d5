"""The QP filter in the closed loop (``controller.safety.rows = "every_point"``): every barrier
row holds or the relaxation is flagged, the hard thrust and tilt limits always hold, and the
nominal command passes untouched when it is already safe."""

from __future__ import annotations

import numpy as np
import pytest

from shipland.config import load_scenario
from shipland.control.limits import (
    inner_ball,
    limit_thrust_tilt_into,
    thrust_tilt_rows_into,
)
from shipland.control.visibility_block import polyhedral_limits
from shipland.sim.simulate import simulate


def _within_limits(run, tol=1e-9):
    cfg = run.config
    u = run["u_applied"]
    accel_max = cfg.helicopter.thrust_max_n / cfg.helicopter.mass_kg
    tilt = np.degrees(np.arctan2(np.hypot(u[:, 0], u[:, 1]), u[:, 2]))
    return (np.linalg.norm(u, axis=1) <= accel_max * (1 + tol)).all() and (
        tilt <= cfg.controller.limits.max_tilt_deg + 1e-7).all()


@pytest.fixture(scope="module")
def qp_runs():
    """The improved profile (QP filter) on A and B, and the paper's design with the QP filter
    and hard limits on B, where the barrier cannot always hold within the thrust limit."""
    return {
        "A-improved": simulate("A", overrides={"simulation.profile": "improved",
                                               "simulation.t0_s": 95.0}),
        "B-improved": simulate("B", overrides={"simulation.profile": "improved",
                                               "simulation.t0_s": 130.0}),
        "B-paper-qp": simulate("B", overrides={"simulation.t0_s": 130.0,
                                               "controller.safety.rows": "every_point",
                                               "controller.limits.limit_command": True}),
        "B-paper-qp-shared": simulate("B", overrides={"simulation.t0_s": 130.0,
                                                      "controller.safety.rows": "every_point",
                                                      "controller.safety.slack": "shared",
                                                      "controller.limits.limit_command": True}),
    }


ALL = ["A-improved", "B-improved", "B-paper-qp", "B-paper-qp-shared"]


@pytest.mark.parametrize("name", ALL)
def test_hard_limits_always_hold(qp_runs, name):
    assert _within_limits(qp_runs[name])


@pytest.mark.parametrize("name", ALL)
def test_rows_hold_unless_the_relaxation_is_flagged(qp_runs, name):
    run = qp_runs[name]
    relaxed = run["barrier_relaxed"] > 0
    slack = run["barrier_slack"]
    # the slack is exactly zero whenever nothing is relaxed, positive (or NaN) when it is
    assert (slack[~relaxed] == 0.0).all()
    assert (~(slack[relaxed] <= 0.0)).all()
    bound, lhs = run["barrier_bound"], run["barrier_lhs"]
    ok = ~relaxed
    # the row with the least margin holds, relative to its own size
    assert (lhs[ok] <= bound[ok] + 1e-9 * (np.abs(bound[ok]) + np.abs(lhs[ok]))).all()
    assert run.metrics["time_barrier_relaxed_s"] == pytest.approx(
        relaxed[:-1].sum() * run.config.simulation.dt_s, abs=1e-12)


@pytest.mark.parametrize("name", ALL)
def test_nominal_passes_untouched_when_safe(qp_runs, name):
    """Where the filter left U alone, U was safe: inside the polyhedron and the logged row
    (the least margin of all) holds. Where it acted, U broke a limit row, or a barrier row is
    binding at U_con (the least margin is zero)."""
    run = qp_runs[name]
    rows, bounds = polyhedral_limits(run.config)
    u_nom, u_con = run["u_nominal"], run["u_applied"]
    nominal_in_limits = (u_nom @ rows.T <= bounds + 1e-12).all(axis=1)
    untouched = run["qp_active"] == 0
    assert untouched.any()
    np.testing.assert_array_equal(u_con[untouched], u_nom[untouched])
    assert nominal_in_limits[untouched].all()
    bound, lhs = run["barrier_bound"], run["barrier_lhs"]
    assert (lhs[untouched] <= bound[untouched]).all()
    acted = ~untouched & (run["barrier_relaxed"] == 0)
    assert acted.any()
    barrier_binding = np.isclose(lhs, bound, rtol=1e-9, atol=0.0)
    assert (~nominal_in_limits[acted] | barrier_binding[acted]).all()


@pytest.mark.parametrize("name", ["B-paper-qp", "B-paper-qp-shared"])
def test_the_infeasible_case_is_reported_not_hidden(qp_runs, name):
    """The paper's design asks for more than the thrust limit allows while the target nears the
    edge in B: the QP relaxes the barrier with a slack, flags it, and keeps the limits."""
    run = qp_runs[name]
    assert run.metrics["time_barrier_relaxed_s"] > 0.0
    assert run.metrics["max_barrier_slack_mps2"] == np.nanmax(run["barrier_slack"]) > 0.0
    assert qp_runs["A-improved"].metrics["max_barrier_slack_mps2"] == 0.0
    relaxed = run["barrier_relaxed"] > 0
    assert (run["command_limited"][relaxed] > 0).all()  # a hard row is what made it infeasible


def test_the_improved_profile_uses_the_qp_and_the_polyhedron():
    cfg = load_scenario("A", {"simulation.profile": "improved"})
    assert cfg.controller.safety.rows == "every_point"
    rows, bounds = polyhedral_limits(cfg)
    limits = cfg.controller.limits
    assert rows.shape == (limits.polytope_azimuths * (1 + limits.polytope_elevations), 3)
    again_rows, again_bounds = np.zeros_like(rows), np.zeros_like(bounds)
    thrust_tilt_rows_into(cfg.helicopter.thrust_max_n / cfg.helicopter.mass_kg,
                          np.tan(np.radians(limits.max_tilt_deg)), limits.polytope_azimuths,
                          limits.polytope_elevations, again_rows, again_bounds, 0)
    np.testing.assert_array_equal(rows, again_rows)
    np.testing.assert_array_equal(bounds, again_bounds)
    accel_max = cfg.helicopter.thrust_max_n / cfg.helicopter.mass_kg
    assert (bounds[:limits.polytope_azimuths] == 0).all()  # tilt rows through the origin
    assert (0.98 * accel_max < bounds[limits.polytope_azimuths:]).all()
    assert (bounds[limits.polytope_azimuths:] < accel_max).all()
    # no polyhedron without the QP filter or without the limits
    assert polyhedral_limits(load_scenario("A"))[0].shape == (0, 3)
    paper_qp = load_scenario("A", {"controller.safety.rows": "every_point"})
    assert polyhedral_limits(paper_qp)[0].shape == (0, 3)


def test_one_row_per_point_equals_the_worst_point_where_only_that_row_binds():
    """Scenario A with the paper's design: only the worst point's row is ever active, so the
    QP with every point's row gives the same landing as the projection (66)."""
    base = {"simulation.t0_s": 95.0, "simulation.duration_s": 12.0}
    projection = simulate("A", overrides=base)
    qp = simulate("A", overrides={**base, "controller.safety.rows": "every_point"})
    assert projection.metrics["time_qp_active_s"] > 1.0
    np.testing.assert_allclose(qp["position"], projection["position"], atol=1e-9)


def test_per_row_and_shared_slacks_differ_where_several_rows_cannot_hold():
    """Body-fixed camera with a row per point: at the start the attitude motion makes rows of
    several points infeasible within the limits. One shared slack and one slack per row then
    give different commands; both keep the hard limits and flag the relaxation."""
    base = {"simulation.profile": "improved", "simulation.t0_s": 95.0,
            "camera.model": "strapdown", "controller.safety.rows": "every_point",
            "simulation.duration_s": 0.05}
    runs = {slack: simulate("A", overrides={**base, "controller.safety.slack": slack})
            for slack in ("per_row", "shared")}
    for run in runs.values():
        assert _within_limits(run)
        assert run.metrics["time_barrier_relaxed_s"] > 0.0
    relaxed = runs["per_row"]["barrier_relaxed"] > 0
    assert not np.array_equal(runs["per_row"]["u_applied"][relaxed],
                              runs["shared"]["u_applied"][relaxed])


def test_solver_failure_falls_back_to_the_hard_limits_and_says_so():
    """Inconsistent hard rows (U_z <= -1 and U_z >= 1): the QP cannot be solved, so the loop
    applies the exact thrust and tilt limits to U alone, flags the barrier as relaxed, and logs
    the slack as NaN."""
    from test_qp_filter_fast_path import _fast_qp_filter, filter_records

    cfg = load_scenario("A", {"simulation.profile": "improved", "simulation.t0_s": 95.0})
    rows, bounds = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]), np.array([-1.0, -1.0])
    params, inp, work = filter_records(cfg)
    params = params._replace(limit_rows=rows, limit_bounds=bounds,
                             limit_ball=inner_ball(rows, bounds))
    inp.seen_u[:] = [2e-3, -2e-3, -2e-3, 2e-3]  # the image points the filter sees
    inp.seen_n[:] = [2e-3, 2e-3, -2e-3, -2e-3]
    inp.q_ctrl[:] = [0.0, 0.0, 3.0]
    inp.u_nominal[:] = [8.0, 0.0, 9.81]  # 39 deg of tilt: outside the 35 deg cone
    bound, lhs, acted, limited, relaxed, slack = _fast_qp_filter(params, inp, work)
    assert relaxed and np.isnan(slack) and acted and limited
    expected = inp.u_nominal.copy()
    limit_thrust_tilt_into(expected, cfg.helicopter.thrust_max_n / cfg.helicopter.mass_kg,
                           np.tan(np.radians(cfg.controller.limits.max_tilt_deg)))
    np.testing.assert_array_equal(work.u_applied, expected)


def test_a_point_on_the_optical_axis_is_a_zero_row_not_a_crash():
    """A point exactly at the image centre has the barrier row F = 0 (h_dot = 0 whatever U):
    the check after the solve treats it as a row that holds."""
    from test_qp_filter_fast_path import _fast_qp_filter, filter_records

    cfg = load_scenario("A", {"simulation.profile": "improved", "simulation.t0_s": 95.0})
    params, inp, work = filter_records(cfg)
    inp.seen_u[:] = [0.0, 2e-3, -2e-3, 2e-3]
    inp.seen_n[:] = [0.0, 2e-3, 2e-3, -2e-3]
    inp.q_ctrl[:] = [0.0, 0.0, 3.0]
    inp.u_nominal[:] = [0.0, 0.0, 9.81]
    bound, lhs, acted, limited, relaxed, slack = _fast_qp_filter(params, inp, work)
    assert not acted and not relaxed and slack == 0.0
    np.testing.assert_array_equal(work.u_applied, inp.u_nominal)
