"""A diagram of blocks, wired by signal name, and the compiled loop generated from it.

:class:`Diagram` takes blocks in the order of evaluation (:class:`~shipland.framework.block.
Block`), connects every port by name, lays out the continuous state and the logged row, checks
that the wiring has no hole and no algebraic loop, and writes the loop of exactly these blocks
as the source of a Python module (:meth:`Diagram.source`), which numba compiles and caches:
a scenario compiles only the blocks it uses.

**Wiring.** A block's function reads a signal by naming it as a parameter. An output is read
from the latest block before the reader that writes that name (a later block may write a signal
of the same name: it *supersedes* it for the blocks after it and for the log, as a latency
compensation carries the features over the camera's latency). A rates function, a
``step_outputs`` update or a check may also read what a later block writes (once every output
is known); an output function may not (that would be an algebraic loop). A state output (a
block's state field, no feed-through) is read from the state at any point.

**The loop** (:meth:`Diagram.source`), for each step ``k`` at ``tau = k dt``:

1. the ``step_start`` updates in block order (a periodic one only when due; the time-only
   blocks it reads are evaluated first); an update that pauses returns ``RUN_PAUSED`` after it
   has run, and the call after resumes with the next one;
2. the first evaluation of the loop at ``(tau, x)``, logged: every block's ``output``, then
   every ``rates``, then (logged evaluations only) the logged state fields and the log-only
   blocks; time-only blocks once per distinct time;
3. the ``step_outputs`` updates that may change the derivative; if one did, the evaluation is
   made again;
4. the checks in their order (the first code that is not 0 ends the run), then the other
   ``step_outputs`` updates; the row is logged every ``log_every`` steps and at the last;
5. the three other RK4 stages (``tau + dt/2`` twice, ``(k + 1) dt``), the step, and each
   block's ``project`` of its own state slice (a quaternion's norm).

Every evaluation goes through one call site, so that numba inlines the evaluation once.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from shipland.framework.block import RESERVED, Block
from shipland.framework.fields import Field

#: Version of the generated source's template (part of its digest).
TEMPLATE_VERSION = 1


class WiringError(ValueError):
    """A diagram whose ports cannot be connected (the message names the block and the port)."""


@dataclass(frozen=True)
class Port:
    """Where a signal is read from: a block's work field, or a slice of the state."""

    block: str
    name: str
    state_slice: tuple[int, int] | None = None

    def expression(self, state: str) -> str:
        if self.state_slice is not None:
            a, b = self.state_slice
            return f"{state}[{a}:{b}]"
        return f"W_{self.block}.{self.name}"


def _function_name(fn: Callable[..., Any]) -> tuple[str, str]:
    py = getattr(fn, "py_func", fn)
    return py.__module__, py.__name__


def _parameters(fn: Callable[..., Any]) -> list[str]:
    py = getattr(fn, "py_func", fn)
    return list(inspect.signature(py).parameters)


class Diagram:
    """Blocks in their order of evaluation, wired by name (module docstring).

    Parameters
    ----------
    blocks
        The blocks, each with a unique name.
    signals
        The logged row: every signal with its size (the row's layout, in order).
    state_log
        Logged signal -> ``"block.state_field"``: state fields logged as they are.
    defaults
        Logged signal -> the value it is logged with when no block of this diagram writes it.
    log_only
        Names of blocks evaluated in logged evaluations only (after the rates).
    """

    def __init__(self, blocks: Sequence[Block], signals: Sequence[Field],
                 state_log: dict[str, str] | None = None,
                 defaults: dict[str, float] | None = None,
                 log_only: Sequence[str] = ()) -> None:
        self.blocks = list(blocks)
        names = [b.name for b in self.blocks]
        if len(set(names)) != len(names):
            raise WiringError(f"diagram: block names repeat: {names}")
        self.index = {b.name: i for i, b in enumerate(self.blocks)}
        self.signals = list(signals)
        self.state_log = dict(state_log or {})
        self.defaults = dict(defaults or {})
        self.log_only = set(log_only)
        for name in self.log_only:
            if name not in self.index:
                raise WiringError(f"diagram: log-only block {name!r} is not in the diagram")
        self._layout_state()
        self._layout_row()
        self._resolve()

    # ----------------------------------------------------------------------------- layouts

    def _layout_state(self) -> None:
        self.state_slices: dict[str, tuple[int, int]] = {}  # block -> its slice
        self.state_fields: dict[str, tuple[int, int]] = {}  # "block.field" -> slice
        start = 0
        for b in self.blocks:
            self.state_slices[b.name] = (start, start + b.state_size)
            for f in b.state:
                self.state_fields[f"{b.name}.{f.name}"] = (start, start + f.size)
                start += f.size
        self.state_size = start

    def _layout_row(self) -> None:
        self.row_slices: dict[str, tuple[int, int]] = {}
        start = 0
        for f in self.signals:
            self.row_slices[f.name] = (start, start + f.size)
            start += f.size
        self.row_size = start
        order = [f.name for f in self.signals]
        # logged outputs: the latest writer of a name fills its signal(s)
        self.logged: dict[tuple[str, str], tuple[int, int]] = {}
        filled: dict[str, str] = {}
        for b in self.blocks:
            for out in b.outputs:
                if out.log is None:
                    continue
                if out.log not in self.row_slices:
                    raise WiringError(f"block {b.name}: output {out.name!r} is logged as "
                                      f"{out.log!r}, which is not a logged signal")
                a = self.row_slices[out.log][0]
                covered, i, end = [], order.index(out.log), a
                while end - a < out.size and i < len(order):
                    covered.append(order[i])
                    end = self.row_slices[order[i]][1]
                    i += 1
                if end - a != out.size:
                    raise WiringError(f"block {b.name}: output {out.name!r} ({out.size}) does "
                                      f"not fill whole logged signals from {out.log!r}")
                for signal in covered:
                    if signal in filled:
                        previous = filled[signal]
                        self.logged = {k: v for k, v in self.logged.items() if k[0] != previous
                                       or not _overlaps(v, self.row_slices[signal])}
                    filled[signal] = b.name
                self.logged[(b.name, out.name)] = (a, end)
        for signal, where in self.state_log.items():
            if where not in self.state_fields:
                raise WiringError(f"diagram: logged state {where!r} ({signal}) is no block's "
                                  "state field")
            if signal in filled:
                raise WiringError(f"diagram: {signal} is logged from a state and an output")
            filled[signal] = where
        self.unwritten = [f.name for f in self.signals if f.name not in filled]
        missing = [s for s in self.unwritten if s not in self.defaults]
        if missing:
            raise WiringError(f"diagram: no block writes the logged signals {missing} and they "
                              "have no default")

    # ------------------------------------------------------------------------------ wiring

    def _producers(self, signal: str, before: int | None) -> Port | None:
        """The port of ``signal`` for a reader at position ``before`` (None: after every
        output)."""
        last = len(self.blocks) if before is None else before
        for i in range(last - 1, -1, -1):
            b = self.blocks[i]
            if any(o.name == signal for o in b.outputs):
                return Port(b.name, signal)
        for b in self.blocks:
            if signal in b.state_outputs:
                where = self.state_fields[f"{b.name}.{b.state_outputs[signal]}"]
                return Port(b.name, signal, where)
        return None

    def _held(self, signal: str) -> Port | None:
        """The port of ``signal`` where it is a held output of a block: changed only by that
        block's discrete updates, so any block may read it, before or after it."""
        for b in self.blocks:
            if signal in b.held_outputs:
                return Port(b.name, signal)
        return None

    def _resolve(self) -> None:
        """Every port of every function: ``(block, role) -> {parameter: expression kind}``."""
        self.ports: dict[tuple[str, str], dict[str, Port]] = {}
        for i, b in enumerate(self.blocks):
            for role, fn in b.functions():
                late = role != "output" and not (
                    role.startswith("update") and b.updates[int(role[7:-1])].when
                    == "step_start")
                ports: dict[str, Port] = {}
                for name in _parameters(fn):
                    if name in RESERVED:
                        continue
                    port = self._producers(name, i)
                    if port is None and late:
                        port = self._producers(name, None)
                    if port is None:  # a held output (its block's discrete state) of a later block
                        port = self._held(name)
                    if port is None and name in b.optional:
                        port = Port(b.name, name)  # the block's own default
                    if port is None:
                        later = self._producers(name, None)
                        why = (f"it is written by {later.block}, after {b.name}: an output "
                               "may read only what the blocks before it wrote"
                               if later is not None else "no block of the diagram writes it")
                        raise WiringError(f"block {b.name} ({b.variant}): {role} reads "
                                          f"{name!r}, but {why}")
                    ports[name] = port
                self.ports[(b.name, role)] = ports

    def reads(self, block: str) -> dict[str, str]:
        """The signals a block reads, each with the block it reads it from."""
        out: dict[str, str] = {}
        for (name, _), ports in self.ports.items():
            if name == block:
                out.update({signal: port.block for signal, port in ports.items()})
        return out

    # ---------------------------------------------------------------------------- records

    def work_out(self, block: Block, row: np.ndarray) -> Callable[..., np.ndarray]:
        """The ``out(name, shape)`` of ``block.make_work``: a logged output's view of ``row``,
        else a new array of zeros of that shape."""
        def out(name: str, shape: int | tuple[int, ...]) -> np.ndarray:
            if (block.name, name) in self.logged:
                a, b = self.logged[(block.name, name)]
                size = int(np.prod(shape))
                if b - a != size or np.ndim(np.empty(shape)) != 1:
                    raise WiringError(f"block {block.name}: output {name!r} has shape {shape}, "
                                      f"its logged signals {b - a} values")
                return row[a:b]
            return np.zeros(shape)
        return out

    # ----------------------------------------------------------------------------- source

    def _call(self, b: Block, role: str, fn: Callable[..., Any], state: str,
              deriv: str | None, time: str = "tau") -> str:
        ports = self.ports[(b.name, role)]
        a, e = self.state_slices[b.name]
        args = []
        for name in _parameters(fn):
            if name == "tau":
                args.append(time)
            elif name == "step":
                args.append("k")
            elif name == "dt":
                args.append("dt")
            elif name == "x":
                args.append(f"{state}[{a}:{e}]")
            elif name == "xdot":
                if deriv is None:
                    raise WiringError(f"block {b.name}: {role} takes xdot outside an evaluation")
                args.append(f"{deriv}[{a}:{e}]")
            elif name == "held":
                args.append("held")
            elif name == "params":
                args.append(f"P_{b.name}")
            elif name == "work":
                args.append(f"W_{b.name}")
            elif name == "pause":
                update = b.updates[int(role[7:-1])] if role.startswith("update") else None
                args.append("pause_enabled" if update is not None and update.pauses else "False")
            else:
                args.append(ports[name].expression(state))
        return f"{self._alias(b, role)}({', '.join(args)})"

    def _alias(self, b: Block, role: str) -> str:
        clean = role.replace("[", "_").replace("]", "")
        return f"{b.name}_{clean}"

    def periodic_updates(self) -> list[tuple[str, int]]:
        """``(block, update index)`` of each periodic update, in the order of their slots in
        the loop's clock (``clock[1 + slot]``)."""
        return [(b.name, i) for b in self.blocks for i, u in enumerate(b.updates)
                if u.period_field is not None]

    def new_carry(self, module: Any, params: Any, x0: np.ndarray, row: np.ndarray) -> Any:
        """A run's carry at its first step (``module``: this diagram's compiled loop, ``params``
        its blocks' records): the initial state ``x0``, fresh work records, the logged row
        ``row`` (which the work records' logged outputs write into) and a clock that has seen
        no time yet."""
        work = module.Work(*(b.make_work(p, self.work_out(b, row))
                             for b, p in zip(self.blocks, params, strict=True)))
        clock = np.zeros(1 + len(self.periodic_updates()))
        clock[0] = np.nan
        n_x = self.state_size
        return module.Carry(np.ascontiguousarray(x0, dtype=np.float64).copy(),
                            np.zeros((4, n_x)), np.zeros(n_x), clock,
                            np.zeros(3, dtype=np.int64), row, work)

    def step_start_phases(self) -> list[tuple[str, int]]:
        """``(block, update index)`` of each ``step_start`` update: the phases of a step."""
        return [(b.name, i) for b in self.blocks for i, u in enumerate(b.updates)
                if u.when == "step_start"]

    def source(self) -> str:
        """The Python source of this diagram's compiled loop (module docstring)."""
        lines: list[str] = []
        emit = lines.append
        imports: dict[str, list[tuple[str, str]]] = {}
        for b in self.blocks:
            for role, fn in b.functions():
                module, name = _function_name(fn)
                imports.setdefault(module, []).append((name, self._alias(b, role)))
            if b.project is not None:
                module, name = _function_name(b.project)
                imports.setdefault(module, []).append((name, self._alias(b, "project")))
        emit('"""The closed loop of one diagram, generated by shipland.framework.diagram from '
             'its blocks\nand their wiring (do not edit: it is made again from them).\n\n'
             'Blocks, in the order of evaluation:\n')
        for b in self.blocks:
            emit(f"    {b.name} ({b.variant}): {b.summary}")
        emit('"""\n')
        emit("from typing import Any, NamedTuple\n")
        emit("import numpy as np\n")
        emit("from shipland.framework.runtime import (RUN_COMPLETED, RUN_DIVERGED, RUN_PAUSED, "
             "finite_all,\n    schedule_advance, schedule_due)")
        emit("from shipland.jit import inline_kernel, kernel")
        for module in sorted(imports):
            for name, alias in imports[module]:
                emit(f"from {module} import {name} as {alias}")
        emit("\nBLOCKS = (" + ", ".join(repr(b.name) for b in self.blocks) + ",)")
        emit(f"STATE_SIZE = {self.state_size}")
        emit(f"ROW_SIZE = {self.row_size}\n\n")
        for record in ("Params", "Work"):
            emit(f"class {record}(NamedTuple):")
            emit(f'    """The blocks\' {record.lower()} records, by block."""\n')
            for b in self.blocks:
                emit(f"    {b.name}: Any")
            emit("\n")
        emit("class Carry(NamedTuple):")
        emit('    """Everything the loop keeps from one step to the next: the state, the RK4 '
             'stages,\n    the clock ([0] the time of the time-only outputs, [1:] the next sample '
             'of each periodic\n    update), where the run is (next step, next log row, next '
             'phase of the step), the\n    logged row and the blocks\' work records."""\n')
        for field_name in ("x", "stages", "stage", "clock", "cursor", "row", "work"):
            emit(f"    {field_name}: Any")
        emit("\n")
        self._emit_integrate(emit)
        return "\n".join(lines) + "\n"

    def _time_group(self, indent: str, time: str = "tau") -> list[str]:
        group = [b for b in self.blocks if b.time_only]
        if not group:
            return []
        out = [f"{indent}if {time} != clock[0]:  # the time-only blocks, once per distinct time"]
        for b in group:
            out.append(f"{indent}    {self._call(b, 'output', b.output, 'x', None, time)}")
        out.append(f"{indent}    clock[0] = {time}")
        return out

    def _evaluation_lines(self) -> list[str]:
        """One evaluation of the loop at ``(t_stage, point)`` into ``rates``: the blocks'
        outputs, their rates, and in logged evaluations (``log_now``) the logged row."""
        out = self._time_group("", "t_stage")
        for b in self.blocks:
            if b.output is None or b.time_only or b.name in self.log_only:
                continue
            out.append(self._call(b, "output", b.output, "point", "rates", "t_stage"))
        for b in self.blocks:
            if b.rates is not None:
                out.append(self._call(b, "rates", b.rates, "point", "rates", "t_stage"))
        out.append("if log_now:")
        for signal, where in self.state_log.items():
            a, e = self.state_fields[where]
            r0, _ = self.row_slices[signal]
            out.append(f"    for i in range({e - a}):  # {signal}")
            out.append(f"        y[{r0} + i] = point[{a} + i]")
        for signal in self.unwritten:
            r0, r1 = self.row_slices[signal]
            out.append(f"    for i in range({r0}, {r1}):  # {signal}: no block writes it here")
            out.append(f"        y[i] = {_literal(self.defaults[signal])}")
        for b in self.blocks:
            if b.name in self.log_only and b.output is not None:
                out.append("    " + self._call(b, "output", b.output, "point", "rates",
                                               "t_stage"))
        if out[-1] == "if log_now:":  # nothing logged (a diagram of no signals)
            out.append("    pass")
        return out

    def _end_code_lines(self) -> list[str]:
        """``code``: how the run ends at this step (RUN_COMPLETED: it goes on), from the
        blocks' checks in their order; a state that is not finite is diverged unless a check
        explains it."""
        checks = sorted(((c.order, b, i, c) for b in self.blocks
                         for i, c in enumerate(b.checks)), key=lambda t: t[0])
        out = ["code = RUN_COMPLETED", "if not (finite_all(x) and finite_all(k1)):"]
        for _, b, i, c in checks:
            if c.nonfinite:
                out.append("    if code == RUN_COMPLETED:")
                out.append("        code = " + self._call(b, f"check[{i}]", c.function, "x",
                                                          "k1"))
        out += ["    if code == RUN_COMPLETED:", "        code = RUN_DIVERGED", "else:"]
        for _, b, i, c in checks:
            if not c.nonfinite:
                out.append("    if code == RUN_COMPLETED:")
                out.append("        code = " + self._call(b, f"check[{i}]", c.function, "x",
                                                          "k1"))
        if out[-1] == "else:":  # no check: a finite state goes on
            out.append("    pass")
        return out

    def _emit_integrate(self, emit: Callable[[str], None]) -> None:
        phases = self.step_start_phases()
        emit("@kernel")
        emit("def integrate_from(carry, noise, P, dt, n_steps, log, log_every, pause_enabled):")
        emit('    """The run from the step, phase and state held in ``carry``, which it updates: '
             'RK4 over\n    the loop with the noise of each step held over its stages, until '
             'the last step or an end\n    code (a pausing update returns RUN_PAUSED). Returns '
             '``(rows logged, code)``."""')
        emit("    x = carry.x")
        emit("    n_x = x.shape[0]")
        emit("    stages = carry.stages")
        emit("    k1 = stages[0]")
        emit("    stage = carry.stage")
        emit("    clock = carry.clock")
        emit("    cursor = carry.cursor")
        emit("    y = carry.row")
        emit("    W = carry.work")
        emit("    tol_s = 1e-6 * dt")
        emit("    # the log flag as a runtime bool: as literals, numba would compile the "
             "evaluation twice")
        emit("    log_yes, log_no = np.bool_(True), np.bool_(False)")
        emit("    row = cursor[1]")
        emit("    phase = cursor[2]")
        emit("    # each block's records once, here: read from the whole tuples at every use, "
             "they would")
        emit("    # make every use a copy of them all (and the compiler's work grow with it)")
        for b in self.blocks:
            emit(f"    P_{b.name} = P.{b.name}")
            emit(f"    W_{b.name} = W.{b.name}")
        emit("    for k in range(cursor[0], n_steps + 1):")
        emit("        tau = k * dt")
        emit("        held = noise[k]")
        for p, (name, i) in enumerate(phases):
            b = self.blocks[self.index[name]]
            u = b.updates[i]
            what = getattr(u.function, "py_func", u.function).__name__
            emit(f"        if phase <= {p}:  # {name}: {what}")
            call = self._call(b, f"update[{i}]", u.function, "x", None)
            body = []
            for line in self._time_group("", "tau") if self._reads_time_only(b, i) else []:
                body.append(line)
            body.append(call)
            if u.pauses:
                body.append("if pause_enabled:  # Python makes the rest of this update")
                body.append("    cursor[0] = k")
                body.append("    cursor[1] = row")
                body.append(f"    cursor[2] = {p + 1}")
                body.append("    return row, RUN_PAUSED")
            for line in self._periodic(b, i, u, body):
                emit(f"            {line}")
        redo = [(b, i, u) for b in self.blocks for i, u in enumerate(b.updates)
                if u.when == "step_outputs" and u.reevaluate]
        latch = [(b, i, u) for b in self.blocks for i, u in enumerate(b.updates)
                 if u.when == "step_outputs" and not u.reevaluate]
        resumes = any(u.pauses for _, _, u in redo)  # Python finishes an update after the
        # step's evaluation: the call after the pause goes on from the next update
        n_start = len(phases)
        if resumes:
            emit(f"        after_pause = phase > {n_start}  # the step was evaluated before it")
            emit("        resume_phase = phase")
        emit("        phase = 0")
        emit("        j = 0")
        emit("        again = False  # the first stage evaluated again after an update")
        emit("        while True:")
        emit("            if j == 0:")
        emit("                t_stage = tau")
        emit("                point = x")
        emit("                log_now = log_yes")
        emit("            else:")
        emit("                advance = dt if j == 3 else 0.5 * dt")
        emit("                # k4's time is the next step's, (k + 1) dt, not tau + dt (one "
             "rounding more):")
        emit("                # the next step finds the time-only outputs of that time cached")
        emit("                t_stage = (k + 1) * dt if j == 3 else tau + advance")
        emit("                for i in range(n_x):")
        emit("                    stage[i] = x[i] + advance * stages[j - 1, i]")
        emit("                point = stage")
        emit("                log_now = log_no")
        emit("            rates = stages[j]")
        emit("            # the evaluation of the loop (one site, which every stage goes through)")
        evaluation = self._evaluation_lines()
        if resumes:
            evaluation = ["if not after_pause:", *(f"    {line}" for line in evaluation)]
        for line in evaluation:
            emit(f"            {line}")
        emit("            if j == 0:")
        if redo:
            emit("                if not again:")
            emit(f"                    changed = {'after_pause' if resumes else 'False'}")
            for m, (b, i, u) in enumerate(redo):
                call = self._call(b, f"update[{i}]", u.function, "x", None)
                if u.pauses:  # the compiled part, then Python's
                    body = [call, "if pause_enabled:", "    cursor[0] = k", "    cursor[1] = row",
                            f"    cursor[2] = {n_start + 1 + m}", "    return row, RUN_PAUSED"]
                else:
                    body = [f"if {call}:", "    changed = True"]
                body = self._periodic(b, i, u, body)
                if resumes:  # not again after a pause at a later update
                    body = [f"if resume_phase <= {n_start + m}:", *(f"    {x}" for x in body)]
                for line in body:
                    emit(f"                    {line}")
            if resumes:
                emit("                    after_pause = False")
                emit("                    resume_phase = 0")
            emit("                    if changed:")
            emit("                        again = True")
            emit("                        continue")
        emit("                # how the run ends, judged on the state and signals just computed")
        for line in self._end_code_lines():
            emit(f"                {line}")
        for b, i, u in latch:
            call = self._call(b, f"update[{i}]", u.function, "x", None)
            for line in self._periodic(b, i, u, [call]):
                emit(f"                {line}")
        emit("                last = code != RUN_COMPLETED or k == n_steps")
        emit("                if last or k % log_every == 0:  # the last step is always logged")
        emit("                    for i in range(y.size):")
        emit("                        log[row, i] = y[i]")
        emit("                    row += 1")
        emit("                if last:")
        emit("                    cursor[0] = k + 1")
        emit("                    cursor[1] = row")
        emit("                    cursor[2] = 0")
        emit("                    return row, code")
        emit("            if j == 3:")
        emit("                break")
        emit("            j += 1")
        emit("        for i in range(n_x):")
        emit("            x[i] += dt / 6.0 * (stages[0, i] + 2.0 * stages[1, i] + 2.0 * "
             "stages[2, i]")
        emit("                                 + stages[3, i])")
        for b in self.blocks:
            if b.project is not None:
                a, e = self.state_slices[b.name]
                emit(f"        {self._alias(b, 'project')}(x[{a}:{e}])")
        emit("    cursor[0] = n_steps + 1")
        emit("    cursor[1] = row")
        emit("    cursor[2] = 0")
        emit("    return row, RUN_COMPLETED")

    def _periodic(self, b: Block, i: int, u, body: list[str]) -> list[str]:
        """``body`` run every step, or at the update's period (its slot of the clock)."""
        if u.period_field is None:
            return body
        slot = 1 + self.periodic_updates().index((b.name, i))
        period = f"P_{b.name}.{u.period_field}"
        return [f"if schedule_due(clock, {slot}, tau, {period}, tol_s):",
                f"    schedule_advance(clock, {slot}, tau, {period}, tol_s)",
                *(f"    {line}" for line in body)]

    def _reads_time_only(self, b: Block, i: int) -> bool:
        ports = self.ports[(b.name, f"update[{i}]")]
        return any(self.blocks[self.index[p.block]].time_only for p in ports.values()
                   if p.state_slice is None)

    # ----------------------------------------------------------------------------- compile

    def digest(self) -> str:
        """SHA-256 of the generated source (names the module and its file), generated once per
        diagram: every run builds its loop from the same (cached) diagram."""
        if getattr(self, "_digest", None) is None:
            text = f"{TEMPLATE_VERSION}\n{self.source()}"
            self._digest = hashlib.sha256(text.encode()).hexdigest()
        return self._digest

    def compile(self, folder: Path | None = None) -> ModuleType:
        """The generated loop as a module, from ``folder`` (default: numba's cache folder, so
        that its compiled code is cached beside it); written there once, with a fixed time
        stamp, so that numba's cache finds it again in later processes."""
        digest = self.digest()[:20]
        name = f"shipland_loop_{digest}"
        if name in sys.modules:
            return sys.modules[name]
        if folder is None:
            import numba

            folder = Path(numba.config.CACHE_DIR) / "loops"
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"{name}.py"
        if not path.exists():
            text = self.source()
            fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}-", suffix=".py")
            with os.fdopen(fd, "w") as stream:
                stream.write(text)
            os.utime(tmp, (1_000_000_000, 1_000_000_000))  # the same stamp in every process
            os.replace(tmp, path)
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
        return module

    # ----------------------------------------------------------------------------- figure

    def describe(self) -> list[dict[str, str]]:
        """Each block as a newcomer reads it: its variant, what it reads (and from which
        block), what it writes, the state it keeps, and its updates with their rates."""
        rows = []
        for b in self.blocks:
            reads = self.reads(b.name)
            updates = []
            for u in b.updates:
                when = "before each step" if u.when == "step_start" else "after each step"
                rate = f"every {u.period_field}" if u.period_field else "every step"
                name = getattr(u.function, "py_func", u.function).__name__
                updates.append(f"{name} ({when}, {rate}{', in Python' if u.pauses else ''})")
            rows.append({
                "block": b.name,
                "variant": b.variant,
                "reads": ", ".join(f"{signal} ({source})" for signal, source in reads.items()
                                   if source != b.name) or "-",
                "writes": ", ".join(o.name for o in b.outputs) or "-",
                "keeps": "; ".join(part for part in (
                    ", ".join(f.name for f in b.state),
                    ", ".join(f"{d} (discrete)" for d in b.discrete)) if part) or "-",
                "updates": "; ".join(updates) or "-",
            })
        return rows

    def mermaid(self) -> str:
        """The diagram as Mermaid text: a node per block (its variant, state and rate), an
        edge per signal read."""
        lines = ["flowchart LR"]
        for b in self.blocks:
            extra = []
            if b.state:
                extra.append("state: " + ", ".join(f.name for f in b.state))
            if b.discrete:
                extra.append("discrete: " + ", ".join(b.discrete))
            rates = [u.period_field for u in b.updates if u.period_field]
            if rates:
                extra.append("sampled: every " + ", ".join(rates))
            if b.time_only:
                extra.append("time only")
            label = f"{b.name}<br/><i>{b.variant}</i>" + "".join(f"<br/>{e}" for e in extra)
            lines.append(f'    {b.name}["{label}"]')
        edges: dict[tuple[str, str], list[str]] = {}
        for b in self.blocks:
            for signal, source in self.reads(b.name).items():
                if source != b.name:
                    edges.setdefault((source, b.name), []).append(signal)
        for (a, c), signals in edges.items():
            lines.append(f"    {a} -->|{', '.join(sorted(signals))}| {c}")
        return "\n".join(lines) + "\n"


def _literal(value: float) -> str:
    """A default's value as source text (NaN and the infinities as numpy's names)."""
    value = float(value)
    if value != value:
        return "np.nan"
    if value in (float("inf"), float("-inf")):
        return "np.inf" if value > 0 else "-np.inf"
    return repr(value)


def _overlaps(a: tuple[int, int], b: tuple[int, int]) -> bool:
    return a[0] < b[1] and b[0] < a[1]


