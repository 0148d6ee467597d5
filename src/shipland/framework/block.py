"""A block of the closed loop, declared: what it keeps, what it reads, what it writes, and when.

A :class:`Block` is the record a diagram (:mod:`shipland.framework.diagram`) wires: its
parameters (a ``NamedTuple`` built from the scenario, with the schema's names and units), its
slice of the continuous state, its work record (a ``NamedTuple`` of arrays: its outputs, its
discrete state and its scratch), and its compiled functions:

``output``
    The block's outputs at one evaluation of the loop (every RK4 stage).
``rates``
    The derivative of its state slice, once every block's output is known.
``updates``
    Discrete updates at step boundaries (:class:`Update`): before a step is evaluated (a
    camera's frame, the window of a latency ring), at the block's own period or every step; or
    after the step's first evaluation, from its outputs (a freeze rule, a held torque).
``checks``
    How a run ends (:class:`Check`): an end code from the block's signals, judged after each
    step's evaluation.

A function's parameters are its ports: each parameter is either one of the reserved names of
:data:`RESERVED` (the time, the block's own state slice and its derivative, the step's held
noise, the block's ``params`` and ``work``) or the name of a signal, which the diagram
connects to the block that writes it. A block writes its outputs into the fields of its work
record of the same names; a block's state fields that others read are its *state outputs*
(no direct feed-through: any block may read them at any point of an evaluation). Nothing else
passes between blocks: no block reads another's state or work by offset.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from shipland.framework.fields import Field

#: Parameter names a block's function may take that are not signals.
RESERVED = {
    "tau": "the landing-phase time of the evaluation (s)",
    "step": "the index of the step (updates only)",
    "dt": "the integration step (s) (updates only)",
    "x": "the block's own slice of the continuous state",
    "xdot": "the derivative of that slice (output and rates)",
    "held": "the noise samples of the step, held over its RK4 stages",
    "params": "the block's parameter record",
    "work": "the block's work record (outputs, discrete state, scratch)",
    "pause": "whether the loop pauses after this update for Python to finish it",
}


@dataclass(frozen=True)
class Update:
    """A discrete update of a block at step boundaries.

    Parameters
    ----------
    function
        The compiled update; its parameters are ports as for ``output``.
    when
        ``"step_start"``: before the step's first evaluation, on the state at the step (the
        blocks the update reads are evaluated first: its upstream); ``"step_outputs"``: after
        the step's first evaluation, from its outputs.
    period_field
        Name of the field of the block's parameters that holds its period (s): the update runs
        at the first step at or after each ``j * period``. ``None``: every step.
    reevaluate
        ``step_outputs`` only: the function returns True when it changed something the
        step's derivative depends on; the step is then evaluated again before the updates
        without ``reevaluate`` run and the row is logged.
    pauses
        The compiled loop stops once the update's function has run (with its ``pause``
        parameter True) and returns ``RUN_PAUSED``, its cursor at the next update of the step,
        so that Python finishes the update (a rendered camera's frame; a controller written in
        Python, whose command the update holds) and calls the loop again, which goes on from
        there. A paused ``step_outputs`` update must have ``reevaluate``: the step is
        evaluated again with what Python left in the block's work.
    """

    function: Callable[..., Any]
    when: str
    period_field: str | None = None
    reevaluate: bool = False
    pauses: bool = False

    def __post_init__(self) -> None:
        if self.when not in ("step_start", "step_outputs"):
            raise ValueError(f"Update.when: {self.when!r} (step_start, step_outputs)")
        if self.reevaluate and self.when != "step_outputs":
            raise ValueError("Update.reevaluate: only for step_outputs updates")
        if self.pauses and self.when == "step_outputs" and not self.reevaluate:
            raise ValueError("Update.pauses: a step_outputs update that pauses must reevaluate")


@dataclass(frozen=True)
class Check:
    """An end check: the function returns an end code (0: the run goes on) from the signals
    of the step just evaluated; ``order`` places it among the diagram's checks (the first
    code that is not 0 ends the run). A ``nonfinite`` check runs only when the state or its
    derivative is not finite, to say why (the run is otherwise ``diverged``); the others only
    when they are finite."""

    function: Callable[..., Any]
    order: int
    nonfinite: bool = False


@dataclass(frozen=True)
class Output:
    """A signal a block writes: ``name`` (the field of its work record and the name other
    blocks read it by), its size, and the logged signal it fills (``log``, a name of the
    diagram's signal table), if any."""

    name: str
    size: int
    log: str | None = None


class RunContext(NamedTuple):
    """What a block's parameters may need beyond the scenario: the landing phase's switching
    time ``t0_s`` (s), the step (s), the duration (s), and whether the run ends at contact."""

    t0_s: float
    dt_s: float
    duration_s: float
    stop_at_contact: bool


@dataclass(frozen=True, eq=False)  # blocks compare and hash by identity
class Block:
    """One block of a diagram (module docstring).

    Parameters
    ----------
    name
        Unique in its diagram; the field of the diagram's parameter and work records.
    variant
        Which of a block's forms this is (``"gimbal"``, ``"strapdown"``), for the diagram's
        figure and for errors.
    summary
        One line: what it computes, with the paper's equation numbers.
    state
        Its slice of the continuous state, in order.
    state_outputs
        Signal name -> the field of ``state`` it is.
    outputs
        The signals it writes (fields of its work record).
    output, rates
        Compiled functions (module docstring), or None.
    updates, checks
        Its discrete updates and end checks.
    discrete
        The fields of its work record that are discrete state (kept from step to step, changed
        by its updates or its outputs), for its description.
    held_outputs
        Outputs that only its discrete updates change (held between them, as a sampled
        controller's command or a recovery manager's phase): any block may read them, before
        it in the order too, since they do not depend on the evaluation.
    optional
        Signals it reads that a diagram may lack: then it reads the field of that name of its
        own work record (its default, e.g. no wave-off without a rendered camera).
    project
        ``project(x)``: after each step, the block's own state slice put back on its
        constraint (a quaternion's unit norm), or None.
    time_only
        Its outputs depend on ``tau`` alone: the diagram evaluates it once per distinct time.
    make_params
        ``make_params(cfg, context) -> params`` (plain Python).
    make_work
        ``make_work(params, out) -> work`` (plain Python); ``out(name, shape)`` gives the array
        an output lives in (a view into the log row for a logged signal, else zeros).
    """

    name: str
    variant: str
    summary: str
    make_params: Callable[..., Any]
    make_work: Callable[..., Any]
    state: tuple[Field, ...] = ()
    state_outputs: dict[str, str] = field(default_factory=dict)
    outputs: tuple[Output, ...] = ()
    output: Callable[..., Any] | None = None
    rates: Callable[..., Any] | None = None
    updates: tuple[Update, ...] = ()
    checks: tuple[Check, ...] = ()
    discrete: tuple[str, ...] = ()
    held_outputs: tuple[str, ...] = ()
    optional: tuple[str, ...] = ()
    project: Callable[..., Any] | None = None
    time_only: bool = False

    def __post_init__(self) -> None:
        names = [f.name for f in self.state]
        for signal, state_field in self.state_outputs.items():
            if state_field not in names:
                raise ValueError(f"block {self.name}: state output {signal!r} names no field "
                                 f"of its state ({', '.join(names) or 'none'})")
        outs = [o.name for o in self.outputs]
        if len(set(outs)) != len(outs):
            raise ValueError(f"block {self.name}: an output is declared twice")
        for name in self.held_outputs:
            if name not in outs:
                raise ValueError(f"block {self.name}: held output {name!r} is not an output")

    def functions(self) -> list[tuple[str, Callable[..., Any]]]:
        """Every compiled function of the block with its role (``output``, ``rates``,
        ``update[i]``, ``check[i]``)."""
        out: list[tuple[str, Callable[..., Any]]] = []
        if self.output is not None:
            out.append(("output", self.output))
        if self.rates is not None:
            out.append(("rates", self.rates))
        out += [(f"update[{i}]", u.function) for i, u in enumerate(self.updates)]
        out += [(f"check[{i}]", c.function) for i, c in enumerate(self.checks)]
        return out

    @property
    def state_size(self) -> int:
        return sum(f.size for f in self.state)
