"""shipland: vision-based autonomous landing of an unmanned helicopter on a moving ship.

Implements the constrained image-based visual servoing of Huang, Zhu, Zheng and Low ("Linear
Velocity-free Visual Servoing Control for Unmanned Helicopter Landing on a Ship with Visibility
Constraint"), equation numbers as in the paper; where the printed equations are wrong or
incomplete, ``docs/paper-corrections.md`` says what shipland computes instead.

>>> import shipland
>>> result = shipland.simulate("A", overrides={"simulation.t0_s": 95.0})  # doctest: +SKIP
>>> result.metrics["status"]  # doctest: +SKIP
"""

import shipland.jit  # noqa: F401  (first: it keys numba's disk cache before anything compiles)
from shipland.config import ConfigError, ScenarioConfig, load_scenario
from shipland.metadata import __version__
from shipland.sim.result import RunStatus, SimResult
from shipland.sim.simulate import simulate
from shipland.sim.world import World

__all__ = ["ConfigError", "RunStatus", "ScenarioConfig", "SimResult", "World", "__version__",
           "load_scenario", "simulate"]
