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


def pytest_configure(config):
    """``SHIPLAND_COMPILE_REPORT=FILE``: the suite's compile share, numba's compile time by
    function and the loops (diagrams) it compiled, written to FILE at the end."""
    import os

    path = os.environ.get("SHIPLAND_COMPILE_REPORT")
    if not path:
        return
    import time

    from numba.core import event

    stack: list[list[float]] = []
    rows: list[tuple[float, str]] = []

    class Recorder(event.Listener):
        def on_start(self, ev):
            stack.append([time.process_time(), 0.0])

        def on_end(self, ev):
            start, nested = stack.pop()
            total = time.process_time() - start
            if stack:
                stack[-1][1] += total
            func = ev.data["dispatcher"].py_func
            rows.append((total - nested, f"{func.__module__}.{func.__qualname__}"))

    event.register("numba:compile", Recorder())
    config._shipland_compile = (path, rows, time.process_time(), time.perf_counter())


def pytest_unconfigure(config):
    state = getattr(config, "_shipland_compile", None)
    if state is None:
        return
    import json
    import time

    path, rows, cpu0, wall0 = state
    loops = sorted({name for _, name in rows if name.startswith("shipland_loop_")})
    compile_s = sum(own for own, _ in rows)
    loop_s = sum(own for own, name in rows if name.startswith("shipland_loop_"))
    with open(path, "w") as stream:
        json.dump({"cpu_s": time.process_time() - cpu0, "wall_s": time.perf_counter() - wall0,
                   "compile_cpu_s": compile_s, "loop_compile_cpu_s": loop_s,
                   "loops_compiled": len(loops), "loops": loops}, stream, indent=1)
