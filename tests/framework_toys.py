"""Small blocks for the tests of the diagram framework (``tests/test_framework.py``): a first-
order plant ``x_dot = u + d``, a disturbance ``d`` of time alone, and a controller ``u = -gain x``
sampled at its own period, compiled or finished in Python."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.framework.block import Block, Check, Output, RunContext, Update
from shipland.framework.fields import Field
from shipland.framework.runtime import RUN_COMPLETED, RUN_RAN_AWAY
from shipland.jit import inline_kernel

SIGNALS = (Field("time", 1, "s", "time"), Field("x", 1, "m", "the plant's state"),
           Field("u", 1, "m/s", "the command"), Field("d", 1, "m/s", "the disturbance"),
           Field("samples", 1, "1", "controller updates so far"))


class PlantParams(NamedTuple):
    limit_m: float


class PlantWork(NamedTuple):
    time: np.ndarray


class ControllerParams(NamedTuple):
    gain: float
    period_s: float


class ControllerWork(NamedTuple):
    u: np.ndarray  # (1,) held between samples
    samples: np.ndarray  # (1,)
    observed: np.ndarray  # (1,) what a Python controller reads


class DisturbanceWork(NamedTuple):
    d: np.ndarray


def plant_params(cfg, context: RunContext) -> PlantParams:
    return PlantParams(cfg["limit_m"])


def plant_work(params, out) -> PlantWork:
    return PlantWork(out("time", 1))


def controller_params(cfg, context: RunContext) -> ControllerParams:
    return ControllerParams(cfg["gain"], cfg["period_s"])


def controller_work(params, out) -> ControllerWork:
    work = ControllerWork(out("u", 1), out("samples", 1), np.zeros(1))
    work.u[0] = work.samples[0] = 0.0  # held outputs: the block's own state from the start
    return work


def disturbance_params(cfg, context: RunContext) -> tuple:
    return ()


def disturbance_work(params, out) -> DisturbanceWork:
    return DisturbanceWork(out("d", 1))


@inline_kernel
def plant_output(tau, work) -> None:
    work.time[0] = tau


@inline_kernel
def plant_rates(x, xdot, u, d, params, work) -> None:
    xdot[0] = u[0] + d[0]


@inline_kernel
def ran_away(x, params) -> int:
    return RUN_RAN_AWAY if abs(x[0]) > params.limit_m else RUN_COMPLETED


@inline_kernel
def disturbance_output(tau, params, work) -> None:
    work.d[0] = 0.1 * np.sin(3.0 * tau)


@inline_kernel
def control_update(x_plant, params, work) -> bool:
    """The compiled controller: ``u = -gain x`` at its sample times."""
    work.u[0] = -params.gain * x_plant[0]
    work.samples[0] += 1.0
    return True


@inline_kernel
def observe_update(x_plant, pause, params, work) -> bool:
    """The compiled part of a controller written in Python: what it observes."""
    work.observed[0] = x_plant[0]
    work.samples[0] += 1.0
    return True


PLANT = Block(name="plant", variant="x_dot = u + d", summary="first-order plant",
              make_params=plant_params, make_work=plant_work,
              state=(Field("x", 1, "m", "the state"),), state_outputs={"x_plant": "x"},
              outputs=(Output("time", 1, log="time"),), output=plant_output, rates=plant_rates,
              checks=(Check(ran_away, order=1),))
DISTURBANCE = Block(name="disturbance", variant="sine", summary="d of time alone",
                    make_params=disturbance_params, make_work=disturbance_work,
                    outputs=(Output("d", 1, log="d"),), output=disturbance_output,
                    time_only=True)
_CONTROLLER = dict(name="controller", summary="u = -gain x, sampled",
                   make_params=controller_params, make_work=controller_work,
                   outputs=(Output("u", 1, log="u"), Output("samples", 1, log="samples")),
                   held_outputs=("u", "samples"))
COMPILED_CONTROLLER = Block(variant="compiled", **_CONTROLLER, updates=(
    Update(control_update, when="step_outputs", period_field="period_s", reevaluate=True),))
PYTHON_CONTROLLER = Block(variant="in Python", **_CONTROLLER, updates=(
    Update(observe_update, when="step_outputs", period_field="period_s", reevaluate=True,
           pauses=True),))
