"""Shared fixtures: simulations reused by several tests (module-scoped to keep the suite fast)."""

from __future__ import annotations

import matplotlib
import pytest

matplotlib.use("Agg")

from shipland.sim.simulate import simulate  # noqa: E402

LEVEL_DECK = {
    "ship.roll_rad.amplitudes": [],
    "ship.roll_rad.frequencies_radps": [],
    "ship.pitch_rad.amplitudes": [],
    "ship.pitch_rad.frequencies_radps": [],
    "ship.yaw": "zero",
}


@pytest.fixture(scope="session")
def run_a_clean():
    """Scenario A, t0 = 95 s, no noise, filter on (the paper's Section V.B setting)."""
    return simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.noise": "none"})


@pytest.fixture(scope="session")
def run_a_clean_nofilter():
    return simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.noise": "none",
                                    "controller.safety.enabled": False})


@pytest.fixture(scope="session")
def run_b_clean():
    return simulate("B", overrides={"simulation.t0_s": 130.0, "simulation.noise": "none"})


# The paper's estimator saturates at once and switches between +-Theta_D
# (docs/paper-corrections.md §6, finding): the loop is then a switched system whose acceleration
# jumps, and finite differences of its signals measure the jumps, not the derivatives. A weak
# learning rate keeps D_hat inside its bound, so the same equations run on smooth signals.
SMOOTH_LOOP = {"controller.estimator.chi": 1e-3}


@pytest.fixture(scope="session")
def run_level_deck():
    """Scenario A on a level deck that does not turn: every target point moves with the deck
    centre, so (12), (15) and (63) hold exactly and can be checked by finite differences
    (sampled at 0.1 ms so that the differences are accurate to about 1e-6 relative)."""
    return simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.noise": "none",
                                    "simulation.duration_s": 2.0, "simulation.dt_s": 1e-4,
                                    **LEVEL_DECK, **SMOOTH_LOOP})
