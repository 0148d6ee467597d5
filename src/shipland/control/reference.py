"""The paper's and the improved controllers as controllers of one's own: reference
implementations of the interface (:mod:`shipland.control.interface`) that fly the built-in
design from the observation alone.

A reference controller runs the built-in controller's own blocks (the feature filter, the
observer (65), the latency compensation where the scenario asks for it, the set-point, the
translational controller (22)-(33), the visibility filter (60)-(66) with the limits, and the
attitude loop (46)-(53)) as a diagram of their own (:class:`~shipland.framework.diagram.
Diagram`), fed by a source block that holds the observation's fields and a rotor block that
applies the plant's limits to the thrust (the observer's input, as in the built-in loop). At each
sample the controller writes the observation into the source, evaluates the blocks there (the
command: the plant's thrust demand ``m ||U_con||`` (31) and the torque demand (52)), and
integrates their states by RK4 over its period with the observation held.

So the command is the built-in loop's at the same state, but held over the step: the built-in
controller is continuous, its states integrated with the plant and its command evaluated again
at each RK4 stage of a step; a sampled controller's command is held over the step (zero-order
hold). The two flights therefore agree to within the difference of the two discretisations of
the same law, not bit for bit (``tests/test_reference.py`` states the tolerance).

The reference controllers run at one sample a step (``rate_hz = 1 / simulation.dt_s``, set by
``reset``), in Python (the World pauses at every step). They need the gimbal camera (a body-fixed
camera's filter reads the camera's own image and the rotation, which the observation does not
give), and a rendered camera's wave-off (the recovery of a lost target) is not in the
observation, so its set-point does not climb.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, NamedTuple

import numpy as np

from shipland.control.attitude_block import ATTITUDE
from shipland.control.feature_filter_block import FEATURE_FILTER
from shipland.control.latency_block import LATENCY
from shipland.control.observation import OBS, THRUST_TORQUE
from shipland.control.observer_block import compensates_latency, observer_block
from shipland.control.set_point_block import SET_POINT
from shipland.control.translational_block import translational_block
from shipland.control.visibility_block import visibility_block
from shipland.dynamics.helicopter import thrust_from_input
from shipland.dynamics.plant_block import PLANT
from shipland.framework.block import Block, Output, RunContext, Update
from shipland.framework.diagram import Diagram
from shipland.framework.runtime import RUN_PAUSED
from shipland.jit import inline_kernel


def start_from_features(x: np.ndarray, at, q0: np.ndarray, cfg) -> None:
    """The built-in controller's initial state in ``x`` (``at``: a state field's slice) from
    the first measured features ``q0`` (docs/paper-corrections.md §3 and §6-§8): the filtered
    features and the observer at ``q(0)`` (and the height that sets the rate of (30), where it
    has one), ``zeta1(0) = q(0) - q_d`` (the gated descent's
    height set-point at the initial height), and the command filter at a unit quaternion until
    a first evaluation gives its ``Q_c(0)``."""
    x[at("feature_filtered")] = q0
    q_d0 = np.array([0.0, 0.0, cfg.camera.desired_depth_m])
    if cfg.controller.descent.enabled:  # the height set-point starts at the initial height
        q_d0[2] = q0[2]
        x[at("descent_ref")] = q0[2]
    x[at("zeta1")] = q0 - q_d0
    x[at("q_hat")] = q0
    x[at("q_f_hat")] = q0
    if cfg.controller.estimator.full_rate_height_m is not None:  # the rate of (30) from q(0)
        x[at("rate_height")] = q0[2]
    x[at("filter_x1")] = (1.0, 0.0, 0.0, 0.0)


def builtin_controller_blocks(cfg) -> tuple[Block, ...]:
    """The blocks of the built-in controller of a validated scenario, in the loop's order (the
    loop of :mod:`shipland.sim.wiring` and the reference controllers use these)."""
    blocks = [FEATURE_FILTER, observer_block(cfg)]
    if compensates_latency(cfg):
        blocks.append(LATENCY)
    return (*blocks, SET_POINT, translational_block(cfg), visibility_block(cfg), ATTITUDE)


# --------------------------------------------------------------------------------------------
# The source: the observation's fields as the signals the blocks read, held by Python
# --------------------------------------------------------------------------------------------

#: The signals the source holds and the observation field each is taken from (the deck's motion:
#: its position and velocity, the first six of the ship block's nine values; the true image,
#: which the filter reads only for its logged h, is the image seen).
SOURCE_SIGNALS: tuple[tuple[str, int, str], ...] = (
    ("q_meas", 3, "features"), ("seen_u", 4, "image_u"), ("seen_n", 4, "image_n"),
    ("image_u", 4, "image_u"), ("image_n", 4, "image_n"), ("q_meas_att", 4, "attitude"),
    ("omega", 3, "body_rates"), ("q_true", 3, "truth_features"),
    ("velocity", 3, "truth_velocity"), ("deck_motion", 6, "truth_deck_position"),
    ("blind", 1, "detected"),
)


class SourceParams(NamedTuple):
    mass_kg: float


class SourceWork(NamedTuple):
    q_meas: np.ndarray
    seen_u: np.ndarray
    seen_n: np.ndarray
    image_u: np.ndarray
    image_n: np.ndarray
    q_meas_att: np.ndarray
    omega: np.ndarray
    q_true: np.ndarray
    velocity: np.ndarray
    deck_motion: np.ndarray
    blind: np.ndarray
    command: np.ndarray  # (4,) the command of the step's first evaluation


def _source_params(cfg, context: RunContext) -> SourceParams:
    return SourceParams(cfg.helicopter.mass_kg)


def _source_work(params: SourceParams, out) -> SourceWork:
    return SourceWork(*(np.zeros(9 if name == "deck_motion" else size)
                        for name, size, _ in SOURCE_SIGNALS), np.zeros(4))


@inline_kernel
def source_pause(pause) -> None:
    """Before each step: the loop stops for Python, which writes the next observation."""


@inline_kernel
def latch_command(u_applied, torque_demand, params, work) -> None:
    """After the step's first evaluation: its command, thrust demand ``m ||U_con||`` (31) and
    the torque demand (52), kept (the RK4 stages that follow evaluate the blocks again)."""
    work.command[0] = thrust_from_input(u_applied, params.mass_kg)
    for i in range(3):
        work.command[1 + i] = torque_demand[i]


SOURCE = Block(
    name="source", variant="the observation, held",
    summary="the observation's fields as the signals the controller's blocks read",
    make_params=_source_params, make_work=_source_work,
    outputs=tuple(Output(name, 9 if name == "deck_motion" else size)
                  for name, size, _ in SOURCE_SIGNALS),
    updates=(Update(source_pause, when="step_start", pauses=True),
             Update(latch_command, when="step_outputs")),
    held_outputs=tuple(name for name, _, _ in SOURCE_SIGNALS), discrete=("command",))

#: The plant's actuator limits alone: the thrust the observer (65) is fed, as in the loop.
ROTOR = replace(PLANT, name="rotor", variant="actuator limits", state=(), state_outputs={},
                rates=None, checks=(), project=None,
                summary="the plant's thrust and torque limits (the thrust the observer reads)")


def _unlogged(block: Block) -> Block:
    """``block`` with no logged output and no end check (the World judges the run)."""
    return replace(block, outputs=tuple(Output(o.name, o.size) for o in block.outputs),
                   checks=())


def reference_diagram(cfg) -> Diagram:
    """The diagram of a reference controller for a validated scenario: the source, the built-in
    controller's blocks, the rotor."""
    blocks = (SOURCE, *(_unlogged(b) for b in builtin_controller_blocks(cfg)), _unlogged(ROTOR))
    return Diagram(blocks, ())


# --------------------------------------------------------------------------------------------
# The controllers
# --------------------------------------------------------------------------------------------


class BuiltinController:
    """The built-in controller of a profile through the interface (module docstring).

    Parameters
    ----------
    profile : str, optional
        ``"paper"`` or ``"improved"``: the design flown, whatever the scenario's profile (its
        gains and settings over the scenario's, as ``simulation.profile`` gives them); None:
        the scenario's own profile and settings, so that it flies what the built-in loop
        flies.
    """

    command = THRUST_TORQUE
    rate_hz = 20.0  # reset sets one sample a step of simulation.dt_s (20 Hz passes any step)

    def __init__(self, profile: str | None = None) -> None:
        self.profile = profile
        self.module = None

    def reset(self, config, seed: int) -> None:
        """Build the blocks' parameters for ``config`` (the design of :attr:`profile`) and
        start afresh at the next call.

        Raises
        ------
        ConfigError
            A body-fixed camera (``camera.model = "strapdown"``).
        """
        from shipland.config.loader import ConfigError, load_scenario

        if config.camera.model != "gimbal":
            raise ConfigError(f"{type(self).__name__}: camera.model = "
                              f"{config.camera.model!r}: the reference controllers fly the "
                              "gimbal camera (the body-fixed filter reads the camera's own "
                              "image, which the observation does not give)")
        design = config
        if self.profile is not None and config.simulation.profile != self.profile:
            design = load_scenario(config, {"simulation.profile": self.profile})
        self.design = design
        sim = design.simulation
        self.dt_s = sim.dt_s
        self.rate_hz = 1.0 / sim.dt_s
        diagram = reference_diagram(design)
        self.diagram = diagram
        self.module = diagram.compile()
        context = RunContext(0.0 if sim.t0_s is None else float(sim.t0_s), sim.dt_s,
                             sim.duration_s, False)
        self.params = self.module.Params(*(b.make_params(design, context)
                                           for b in diagram.blocks))
        self.n_steps = int(round(sim.duration_s / sim.dt_s)) + 2
        self.noise = np.zeros((self.n_steps + 1, 1))
        self.log = np.empty((2, 0))
        self.carry = None
        self.command_out = np.zeros(4)
        return None

    # ---------------------------------------------------------------------------- the call

    def _new_carry(self, x: np.ndarray):
        return self.diagram.new_carry(self.module, self.params, x, np.zeros(0))

    def _at(self, name: str) -> slice:
        matches = [v for k, v in self.diagram.state_fields.items() if k.split(".")[1] == name]
        return slice(*matches[0])

    @staticmethod
    def _feed(carry, vector: np.ndarray) -> None:
        """The observation's fields into the source's held outputs."""
        work = carry.work.source
        for name, size, field in SOURCE_SIGNALS:
            start = getattr(OBS, field)
            getattr(work, name)[:size] = vector[start:start + size]
        work.blind[0] = 1.0 - vector[OBS.detected]

    def _integrate(self, carry, n_steps: int, pause: bool) -> int:
        _, code = self.module.integrate_from(carry, self.noise, self.params, self.dt_s,
                                             n_steps, self.log, 1 << 40, pause)
        return int(code)

    def _start(self, vector: np.ndarray) -> None:
        """The blocks' initial state from the first observation, as the built-in loop's
        (docs/paper-corrections.md §3 and §6-§8): ``zeta1(0) = q(0) - q_d``, the filtered
        features and the observer at ``q(0)``, the command filter at the ``Q_c(0)`` of a first
        evaluation, the rest zero."""
        cfg, at = self.design, self._at
        x = np.zeros(self.diagram.state_size)
        start_from_features(x, at, vector[OBS.features:OBS.features + 3].copy(), cfg)
        first = self._new_carry(x)
        self._feed(first, vector)
        self._integrate(first, 0, False)
        x[at("filter_x1")] = first.work.attitude.q_c
        self.carry = self._new_carry(x)
        self._feed(self.carry, vector)
        self._integrate(self.carry, self.n_steps, True)  # to the pause before step 0

    def __call__(self, observation) -> np.ndarray:
        """The command (thrust (N), torques (N m)) for ``observation``: the blocks evaluated
        there, then their states carried over one step with the observation held."""
        vector = observation.vector
        if self.carry is None:
            self._start(vector)
        else:
            self._feed(self.carry, vector)
        code = self._integrate(self.carry, self.n_steps, True)
        self.command_out[:] = self.carry.work.source.command
        if code != RUN_PAUSED:  # its state became non-finite: no command
            self.command_out[:] = np.nan
        return self.command_out


class PaperController(BuiltinController):
    """The paper's controller (the ``paper`` profile) through the interface."""

    def __init__(self) -> None:
        super().__init__("paper")


class ImprovedController(BuiltinController):
    """The improved controller (the ``improved`` profile) through the interface."""

    def __init__(self) -> None:
        super().__init__("improved")


def reference_controller(profile: str | None = None) -> Any:
    """The reference controller of ``profile`` (``"paper"``, ``"improved"``; None: the
    scenario's own)."""
    return {"paper": PaperController, "improved": ImprovedController}.get(
        profile, lambda: BuiltinController(profile))()
