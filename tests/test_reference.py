"""The reference controllers (``shipland.control.reference``): the paper's and the improved
designs through the interface, in Python, against the built-in loop on Scenarios A and B.

They are not the built-in loop bit for bit, and cannot be: the built-in controller is
continuous, its states integrated with the plant and its command evaluated again at each RK4
stage, while a controller through the interface is sampled and its command held over the step.
So the tests show (1) the same law: the first command, made from the same state, is the
built-in one bit for bit; (2) that the difference that remains is the hold's: over half a
second it halves when the step halves (first order in dt); (3) the improved controller's
landings are the built-in ones within 2 ms and a millimetre (a run seed of the tuning,
``config.profiles.TUNING_RUN_SEEDS``)."""

from __future__ import annotations

import numpy as np
import pytest

from shipland import simulate
from shipland.config.loader import ConfigError
from shipland.config.profiles import TUNING_RUN_SEEDS
from shipland.control.interface import ControllerError, check_controller
from shipland.control.reference import (
    BuiltinController,
    ImprovedController,
    PaperController,
    reference_controller,
)

T0 = {"A": 95.0, "B": 130.0}
CASES = [(s, p) for s in ("A", "B") for p in ("paper", "improved")]


class Recording(BuiltinController):
    """A reference controller that keeps its commands."""

    def __init__(self, profile=None):
        super().__init__(profile)
        self.commands = []

    def __call__(self, observation):
        command = super().__call__(observation)
        self.commands.append(command.copy())
        return command


def _overrides(scenario, profile, **more):
    return {"simulation.profile": profile, "simulation.t0_s": T0[scenario], **more}


def test_the_reference_controllers_follow_the_protocol():
    for controller in (PaperController(), ImprovedController(), BuiltinController()):
        check_controller(controller)
    assert reference_controller("paper").profile == "paper"
    assert reference_controller(None).profile is None


@pytest.mark.parametrize("scenario, profile", CASES)
def test_the_first_command_is_the_built_in_one_bit_for_bit(scenario, profile):
    over = _overrides(scenario, profile, **{"simulation.duration_s": 0.01})
    built_in = simulate(scenario, overrides=over)
    controller = Recording()
    simulate(scenario, overrides=over, controller=controller)
    first = controller.commands[0]
    assert first[0] == built_in.signals["thrust_demand"][0]
    np.testing.assert_array_equal(first[1:], built_in.signals["torque_demand"][0])
    # and the next differ: the built-in states were carried over the step by the stages
    assert not np.array_equal(controller.commands[1][1:], built_in.signals["torque_demand"][1])


@pytest.mark.parametrize("scenario, profile", CASES)
def test_what_differs_is_the_hold_of_the_command_over_the_step(scenario, profile):
    """The largest position difference over 0.5 s halves when dt halves: the two are the same
    law discretised two ways (the built-in continuous in the RK4 stages, the reference held),
    whose difference is of first order in dt."""
    gaps = []
    for dt in (1e-3, 5e-4):
        over = _overrides(scenario, profile, **{"simulation.duration_s": 0.5,
                                                "simulation.dt_s": dt,
                                                "simulation.log_period_s": 1e-3})
        built_in = simulate(scenario, overrides=over)
        reference = simulate(scenario, overrides=over, controller=BuiltinController())
        assert reference.signals["position"].shape == built_in.signals["position"].shape
        gaps.append(np.abs(reference.signals["position"] - built_in.signals["position"]).max())
    assert 0.0 < gaps[0] < 0.01  # m
    assert 0.35 < gaps[1] / gaps[0] < 0.7


@pytest.mark.parametrize("scenario", ["A", "B"])
def test_the_improved_reference_lands_where_the_built_in_one_lands(scenario):
    over = _overrides(scenario, "improved", **{"simulation.seed": TUNING_RUN_SEEDS[0]})
    built_in = simulate(scenario, overrides=over)
    reference = simulate(scenario, overrides=over, controller=ImprovedController())
    assert built_in.status == reference.status == "landed"
    a, b = built_in.metrics["contact"], reference.metrics["contact"]
    assert abs(a["time_s"] - b["time_s"]) <= 2e-3
    assert abs(a["position_error_m"] - b["position_error_m"]) <= 1e-3
    n = min(len(built_in.signals["time"]), len(reference.signals["time"]))
    assert np.abs(built_in.signals["position"][:n] - reference.signals["position"][:n]).max() \
        < 5e-3
    assert reference.metrics["controller"] == "shipland.control.reference.ImprovedController"


def test_a_named_profile_is_flown_whatever_the_scenario_s_profile():
    """ImprovedController in a paper-profile world flies the improved gains: its first command
    is the improved built-in one, not the paper one."""
    over = {"simulation.t0_s": 95.0, "simulation.duration_s": 0.01}
    improved = simulate("A", overrides={**over, "simulation.profile": "improved"})
    paper = simulate("A", overrides={**over, "simulation.profile": "paper"})
    controller = Recording("improved")
    simulate("A", overrides={**over, "simulation.profile": "paper"}, controller=controller)
    first = controller.commands[0]
    np.testing.assert_array_equal(first[1:], improved.signals["torque_demand"][0])
    assert not np.array_equal(first[1:], paper.signals["torque_demand"][0])


def test_a_body_fixed_camera_is_refused_in_one_line():
    with pytest.raises(ControllerError, match="camera.model = 'strapdown'") as info:
        simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.duration_s": 0.01,
                                 "camera.model": "strapdown"}, controller=ImprovedController())
    assert "\n" not in str(info.value)
    assert isinstance(info.value, ConfigError)
