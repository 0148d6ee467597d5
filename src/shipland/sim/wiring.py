"""The closed loop of the paper's Fig. 2 as a diagram of blocks, wired by name, for one scenario.

:func:`loop_blocks` picks each block's variant from the scenario: the ship (Section V or a
gridded deck), the disturbances (Section V, or the wind), the camera (gimbal or body-fixed, at
every evaluation or sampled with its latency, ideal or rendered), the latency compensation (when
asked for), the translational controller (with or without the literal freeze rule), the
visibility filter (the worst point's row or the QP, for each camera). :func:`loop_diagram` wires
them (:class:`shipland.framework.diagram.Diagram`) and compiles the loop of exactly these
blocks, once per machine (numba's cache): a scenario compiles only what it uses.

Order of evaluation (time-only blocks once per distinct time)::

    ship -> disturbance -> camera -> feature_filter -> observer -> [latency] -> set_point
         -> translational -> visibility -> attitude -> [wind] -> plant -> contact, log
         -> [recovery]

The observer's output is formed before the controller, so that a camera's latency can be
compensated from it before the controller reads the features.

A controller of one's own (:class:`~shipland.control.user_block.ControllerPlan`) takes the place
of the translational controller, the visibility filter and the attitude loop (a command of thrust
and torques) or of the first two (thrust and attitude, with the attitude loop turned to the
commanded yaw); the view block judges the target's visibility as the filter does::

    ship -> disturbance -> camera -> controller -> [attitude] -> [wind] -> plant -> contact,
         view, log

A World that looks at the loop with the built-in controller adds the clock block, a pause at
its period that changes nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from types import ModuleType
from typing import Any

import numpy as np

from shipland.control.attitude_block import ATTITUDE, attitude_params
from shipland.control.recovery_block import RECOVERY
from shipland.control.reference import builtin_controller_blocks
from shipland.control.user_block import CLOCK, ControllerPlan, clock_params, user_params
from shipland.dynamics.contact_block import CONTACT
from shipland.dynamics.disturbance_block import SECTION_V_DISTURBANCE
from shipland.dynamics.plant_block import PLANT
from shipland.framework.block import Block, RunContext
from shipland.framework.diagram import Diagram
from shipland.ship.ship_block import ship_block
from shipland.sim.layout import SIGNAL_FIELDS
from shipland.sim.log_block import LOG
from shipland.sim.view_block import view_block
from shipland.vision.camera_block import camera_block
from shipland.wind.wind_block import WIND

#: State fields logged as they are: signal -> "block.field".
STATE_LOG = {
    "position": "plant.position", "velocity": "plant.velocity",
    "quaternion": "plant.quaternion", "omega": "plant.omega",
    "zeta1": "translational.zeta1", "zeta1_dot": "translational.zeta1_dot",
    "zeta2": "translational.zeta2", "quaternion_filtered": "attitude.filter_x1",
    "d_tau_hat": "attitude.d_tau_hat",
}
#: Logged signals some diagrams have no block for, and the value they are logged with then.
SIGNAL_DEFAULTS = {"wind_mps": 0.0, "gust_mps": 0.0, "recovery_phase": 0.0}
#: Blocks evaluated in logged evaluations only.
LOG_ONLY = ("contact", "log")
#: With a controller of one's own: the state fields logged as they are (the attitude loop's
#: only with a thrust-and-attitude command), the blocks evaluated in logged evaluations only,
#: and the value of each signal of the built-in controller's blocks (NaN: it has none; 0 for
#: the flags of a filter that did not act).
USER_STATE_LOG = {k: v for k, v in STATE_LOG.items() if v.startswith("plant.")}
USER_ATTITUDE_STATE_LOG = {**USER_STATE_LOG, "quaternion_filtered": "attitude.filter_x1",
                           "d_tau_hat": "attitude.d_tau_hat"}
USER_LOG_ONLY = ("contact", "target_view", "log")
USER_SIGNAL_DEFAULTS = {
    **SIGNAL_DEFAULTS, **{name: float("nan") for name in (
        "zeta1", "zeta1_dot", "zeta2", "zeta2_dot", "delta1", "d_hat", "d_hat_raw",
        "v_a_hat", "u_nominal", "quaternion_cmd", "quaternion_filtered", "omega_cmd",
        "d_tau_hat", "barrier_bound", "barrier_lhs", "barrier_slack", "feature_control",
        "q_d")},
    "qp_active": 0.0, "command_limited": 0.0, "barrier_relaxed": 0.0, "frozen_rows": 0.0,
}


def _user_attitude_params(cfg, context: RunContext):
    """The attitude loop of a thrust-and-attitude command: turned to the commanded yaw."""
    return attitude_params(cfg, context)._replace(align_yaw=True)


#: The attitude loop (46)-(53) tracking a controller's commanded attitude, yaw included.
USER_ATTITUDE = replace(ATTITUDE, variant="(46)-(53), the commanded yaw",
                        make_params=_user_attitude_params)


def loop_blocks(cfg, plan: ControllerPlan | None = None,
                clock: bool = False) -> tuple[Block, ...]:
    """The blocks of a validated scenario's loop, in the order of evaluation: the built-in
    controller's, or with ``plan`` a controller of one's own; ``clock`` adds the World's pause
    at its period (:data:`~shipland.control.user_block.CLOCK`)."""
    wind = cfg.disturbance.model == "wind"
    blocks = [ship_block(cfg)]
    if not wind:
        blocks.append(SECTION_V_DISTURBANCE)
    if plan is None:
        blocks += [camera_block(cfg), *builtin_controller_blocks(cfg)]
    else:
        blocks += [camera_block(cfg), plan.block()]
        if not plan.torque:
            blocks.append(USER_ATTITUDE)
    if wind:
        blocks.append(WIND)
    blocks += [PLANT, CONTACT, LOG] if plan is None else [PLANT, CONTACT, view_block(cfg), LOG]
    if cfg.recovery.enabled and plan is None:  # held outputs only: the set-point reads its
        blocks.append(RECOVERY)  # mode before it (a controller of one's own decides itself)
    if clock:
        blocks.append(CLOCK)
    return tuple(blocks)


@lru_cache(maxsize=64)
def _diagram(blocks: tuple[Block, ...]) -> Diagram:
    names = {b.name for b in blocks}
    if "controller" not in names:
        return Diagram(blocks, SIGNAL_FIELDS, STATE_LOG, SIGNAL_DEFAULTS, LOG_ONLY)
    state_log = USER_ATTITUDE_STATE_LOG if "attitude" in names else USER_STATE_LOG
    return Diagram(blocks, SIGNAL_FIELDS, state_log, USER_SIGNAL_DEFAULTS, USER_LOG_ONLY)


def loop_diagram(cfg, plan: ControllerPlan | None = None, clock: bool = False) -> Diagram:
    """The wired diagram of a validated scenario's loop (arguments of :func:`loop_blocks`)."""
    return _diagram(loop_blocks(cfg, plan, clock))


@dataclass
class Loop:
    """One scenario's loop: its diagram, the compiled module generated from it and the
    parameters of a run (:meth:`new_carry` makes the state of a run)."""

    diagram: Diagram
    module: ModuleType
    params: Any

    def new_carry(self, x0: np.ndarray) -> Any:
        """A run's carry at its first step from the initial state ``x0`` (fresh work records;
        the logged row NaN until the first evaluation)."""
        return self.diagram.new_carry(self.module, self.params, x0,
                                      np.full(self.diagram.row_size, np.nan))

    def integrate(self, carry: Any, noise: np.ndarray, dt: float, n_steps: int,
                  log: np.ndarray, log_every: int, pause: bool = False) -> tuple[int, int]:
        """The run from ``carry`` (which it updates) to step ``n_steps``, an end code or, with
        ``pause``, a paused update; returns ``(rows logged, code)``."""
        n_logged, code = self.module.integrate_from(carry, noise, self.params, dt, n_steps, log,
                                                    log_every, pause)
        return int(n_logged), int(code)

    def state_slice(self, name: str) -> slice:
        """The slice of the state of the field ``name`` (unique across the blocks)."""
        matches = [v for k, v in self.diagram.state_fields.items() if k.split(".")[1] == name]
        if len(matches) != 1:
            raise KeyError(f"state field {name!r}")
        return slice(*matches[0])

    def paused_update(self, carry: Any) -> tuple[str, int]:
        """``(block, update index)`` of the update a paused run stopped at (its cursor's
        phase: the ``step_start`` updates first, then the ``step_outputs`` ones that
        reevaluate)."""
        d = self.diagram
        starts = d.step_start_phases()
        phase = int(carry.cursor[2])
        if 1 <= phase <= len(starts):
            return starts[phase - 1]
        redo = [(b.name, i) for b in d.blocks for i, u in enumerate(b.updates)
                if u.when == "step_outputs" and u.reevaluate]
        return redo[phase - len(starts) - 1]

    def work(self, carry: Any, block: str) -> Any:
        """The work record of ``block`` in ``carry``."""
        return getattr(carry.work, block)


def build_loop(cfg, t0_s: float, stop_at_contact: bool, plan: ControllerPlan | None = None,
               clock_hz: float | None = None) -> Loop:
    """The compiled loop of a validated scenario and the parameters of its run: with the
    built-in controller, or with ``plan`` a controller of one's own; ``clock_hz`` adds the
    World's pause at that rate (Hz)."""
    diagram = loop_diagram(cfg, plan, clock_hz is not None)
    module = diagram.compile()
    context = RunContext(float(t0_s), cfg.simulation.dt_s, cfg.simulation.duration_s,
                         bool(stop_at_contact))

    def params_of(b: Block):
        if b.name == "controller":
            return user_params(cfg, context, plan.memory, plan.rate_hz, plan.torque)
        if b.name == "clock":
            return clock_params(cfg, context, clock_hz)
        return b.make_params(cfg, context)

    params = module.Params(*(params_of(b) for b in diagram.blocks))
    return Loop(diagram, module, params)
