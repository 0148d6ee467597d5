"""The plant block: the actuator limits and the helicopter's rigid body (11).

=================  ==========================================================================
reads              ``u_applied`` (the command passed on by the visibility filter, m/s^2),
                   ``torque_demand`` (attitude, N m), ``d_t``, ``d_tau`` (the disturbances);
                   its checks: ``deck_motion`` (ship)
writes             ``thrust_demand`` (1, N: ``m ||U_con||`` (31)), ``thrust`` (1, N: saturated),
                   ``torque`` (3, N m: saturated), ``saturated`` (1) (all logged)
keeps              ``position`` (m, inertial NED), ``velocity`` (m/s), ``quaternion`` (body to
                   inertial, renormalised after each step), ``omega`` (rad/s, body axes)
                   (continuous; its state outputs)
ends a run         farther than ``simulation.divergence_distance_m`` from the deck; a body rate
                   above ``simulation.divergence_rate_radps``
=================  ==========================================================================
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.dynamics.helicopter import (
    HELICOPTER_STATE,
    rigid_body_rates_into,
    saturate_actuators_into,
    thrust_from_input,
)
from shipland.framework.block import Block, Check, Output, RunContext
from shipland.framework.runtime import RUN_COMPLETED, RUN_RAN_AWAY, RUN_SPUN_UP
from shipland.jit import inline_kernel


class PlantParams(NamedTuple):
    """``helicopter`` and the divergence limits of ``simulation``."""

    mass_kg: float
    inertia_kgm2: np.ndarray  # (3,) diagonal of J
    gravity_mps2: float
    thrust_max_n: float
    torque_max_nm: float
    divergence_distance_m: float
    divergence_rate_radps: float


class PlantWork(NamedTuple):
    thrust_demand: np.ndarray  # (1,) N
    thrust: np.ndarray  # (1,) N
    torque: np.ndarray  # (3,) N m
    saturated: np.ndarray  # (1,)


def plant_params(cfg, context: RunContext) -> PlantParams:
    heli, sim = cfg.helicopter, cfg.simulation
    return PlantParams(
        mass_kg=heli.mass_kg,
        inertia_kgm2=np.asarray(heli.inertia_kgm2, dtype=np.float64).copy(),
        gravity_mps2=heli.gravity_mps2,
        thrust_max_n=heli.thrust_max_n,
        torque_max_nm=heli.torque_max_nm,
        divergence_distance_m=sim.divergence_distance_m,
        divergence_rate_radps=sim.divergence_rate_radps,
    )


def plant_work(params: PlantParams, out) -> PlantWork:
    return PlantWork(out("thrust_demand", 1), out("thrust", 1), out("torque", 3),
                     out("saturated", 1))


@inline_kernel
def plant_output(u_applied, torque_demand, params, work) -> None:
    """Thrust ``m ||U_con||`` (31) and the torque demand, saturated."""
    thrust_demand = thrust_from_input(u_applied, params.mass_kg)
    thrust, saturated = saturate_actuators_into(thrust_demand, torque_demand,
                                                params.thrust_max_n, params.torque_max_nm,
                                                work.torque)
    work.thrust_demand[0] = thrust_demand
    work.thrust[0] = thrust
    work.saturated[0] = 1.0 if saturated else 0.0


@inline_kernel
def plant_rates(x, xdot, d_t, d_tau, params, work) -> None:
    """The rigid body's derivatives (11) under the applied thrust and torque."""
    rigid_body_rates_into(x[3:6], x[6:10], x[10:13], work.thrust[0], work.torque, d_t, d_tau,
                          params.mass_kg, params.inertia_kgm2, params.gravity_mps2, xdot[0:3],
                          xdot[3:6], xdot[6:10], xdot[10:13])


@inline_kernel
def renormalize_quaternion(x) -> None:
    """After each step: ``Q / ||Q||`` (``||Q|| = 0`` gives nan: the next step ends the run
    diverged)."""
    qn = np.sqrt(x[6] ** 2 + x[7] ** 2 + x[8] ** 2 + x[9] ** 2)
    for i in range(4):
        x[6 + i] /= qn


@inline_kernel
def ran_away(position, deck_motion, params) -> int:
    dist2 = 0.0
    for i in range(3):
        dist2 += (position[i] - deck_motion[i]) ** 2
    return RUN_RAN_AWAY if dist2 > params.divergence_distance_m ** 2 else RUN_COMPLETED


@inline_kernel
def spun_up(omega, params) -> int:
    rate = max(abs(omega[0]), abs(omega[1]), abs(omega[2]))
    return RUN_SPUN_UP if rate > params.divergence_rate_radps else RUN_COMPLETED


PLANT = Block(
    name="plant", variant="rigid body (11)",
    summary="actuator limits and the helicopter's rigid body (11)",
    make_params=plant_params, make_work=plant_work, state=HELICOPTER_STATE,
    state_outputs={"position": "position", "velocity": "velocity",
                   "quaternion": "quaternion", "omega": "omega"},
    outputs=(Output("thrust_demand", 1, log="thrust_demand"), Output("thrust", 1, log="thrust"),
             Output("torque", 3, log="torque"), Output("saturated", 1, log="saturated")),
    output=plant_output, rates=plant_rates,
    checks=(Check(ran_away, order=1), Check(spun_up, order=2)),
    project=renormalize_quaternion)
