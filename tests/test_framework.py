"""The diagram framework on small blocks (``framework_toys.py``): wiring by name, held outputs
read before their block, an algebraic loop refused by name, a sampled update at its period, and a
controller finished in Python at every sample, bit for bit the same as the compiled one."""

from __future__ import annotations

import numpy as np
import pytest
from framework_toys import (
    COMPILED_CONTROLLER,
    DISTURBANCE,
    PLANT,
    PYTHON_CONTROLLER,
    SIGNALS,
)

from shipland.framework.block import Block, Output, RunContext
from shipland.framework.diagram import Diagram, WiringError
from shipland.framework.runtime import RUN_PAUSED, RUN_RAN_AWAY

CFG = {"limit_m": 10.0, "gain": 2.0, "period_s": 0.05}
DT = 1e-3


def _run(blocks, n_steps, cfg=CFG, python_gain=None, x0=1.0):
    """Run a toy diagram from x = x0; with ``python_gain`` the controller's pauses are finished
    here (u = -gain x). Returns the log, the end code and the number of pauses."""
    diagram = Diagram(blocks, SIGNALS, state_log={"x": "plant.x"})
    module = diagram.compile()
    context = RunContext(0.0, DT, n_steps * DT, False)
    params = module.Params(*(b.make_params(cfg, context) for b in diagram.blocks))
    row = np.full(diagram.row_size, np.nan)
    work = module.Work(*(b.make_work(p, diagram.work_out(b, row))
                         for b, p in zip(diagram.blocks, params, strict=True)))
    clock = np.zeros(1 + len(diagram.periodic_updates()))
    clock[0] = np.nan
    carry = module.Carry(np.array([x0]), np.zeros((4, 1)), np.zeros(1), clock,
                         np.zeros(3, dtype=np.int64), row, work)
    log = np.full((n_steps + 2, diagram.row_size), np.nan)
    noise = np.zeros((n_steps + 1, 1))
    pauses = 0
    while True:
        n, code = module.integrate_from(carry, noise, params, DT, n_steps, log, 1,
                                        python_gain is not None)
        if code != RUN_PAUSED:
            return log[:n], code, pauses
        pauses += 1
        controller = work.controller
        controller.u[0] = -python_gain * controller.observed[0]


def test_a_python_controller_at_every_sample_is_the_compiled_one_bit_for_bit():
    compiled, code_c, _ = _run((DISTURBANCE, COMPILED_CONTROLLER, PLANT), 400)
    python, code_p, pauses = _run((DISTURBANCE, PYTHON_CONTROLLER, PLANT), 400,
                                  python_gain=CFG["gain"])
    assert code_c == code_p == 0
    assert pauses == 9  # samples at 0, 0.05, ..., 0.40 s
    np.testing.assert_array_equal(python, compiled)
    assert compiled[-1, 4] == 9  # the sampled update ran at its period ...
    u = compiled[:, 2]
    changes = np.flatnonzero(np.diff(u)) + 1
    np.testing.assert_array_equal(changes, np.arange(50, 401, 50))  # ... and u is held between
    assert abs(compiled[-1, 1]) < 0.5  # the loop is closed: x decays from 1


def test_a_held_output_is_read_by_a_block_before_its_own():
    """The plant reads the controller's held command though it comes first in the order."""
    log, code, _ = _run((DISTURBANCE, PLANT, COMPILED_CONTROLLER), 100)
    reference, _, _ = _run((DISTURBANCE, COMPILED_CONTROLLER, PLANT), 100)
    assert code == 0
    np.testing.assert_array_equal(log, reference)


def test_an_output_that_reads_what_a_later_block_writes_is_refused_by_name():
    from framework_toys import plant_params, plant_work

    def reader_output(u_plain, params, work) -> None:  # pragma: no cover - never compiled
        pass

    reader = Block(name="reader", variant="reads u_plain", summary="", output=reader_output,
                   make_params=plant_params, make_work=plant_work)
    writer = Block(name="writer", variant="writes u_plain", summary="",
                   make_params=plant_params, make_work=plant_work,
                   outputs=(Output("u_plain", 1),), output=reader_output)
    defaults = {f.name: 0.0 for f in SIGNALS}
    with pytest.raises(WiringError, match="reader .*reads 'u_plain'.*written by writer"):
        Diagram((reader, writer), SIGNALS, defaults=defaults)
    with pytest.raises(WiringError, match="no block of the diagram writes it"):
        Diagram((reader,), SIGNALS, defaults=defaults)


def test_a_check_ends_the_run_with_its_code():
    log, code, _ = _run((DISTURBANCE, COMPILED_CONTROLLER, PLANT), 2000,
                        cfg={**CFG, "gain": -5.0, "limit_m": 3.0})  # unstable: x grows
    assert code == RUN_RAN_AWAY and abs(log[-1, 1]) > 3.0


def test_a_logged_signal_no_block_writes_is_logged_with_its_default_nan_included():
    """A default of NaN (a controller of one's own has no estimate to log) is written into the
    generated source as ``np.nan``, and logged as NaN."""
    from shipland.framework.fields import Field

    signals = SIGNALS + (Field("estimate", 1, "m", "no block writes it"),
                         Field("flag", 1, "1", "nor this"))
    diagram = Diagram((DISTURBANCE, COMPILED_CONTROLLER, PLANT), signals,
                      state_log={"x": "plant.x"},
                      defaults={"estimate": float("nan"), "flag": 0.0})
    assert "= np.nan" in diagram.source() and "= 0.0" in diagram.source()
    module = diagram.compile()
    context = RunContext(0.0, DT, 0.01, False)
    params = module.Params(*(b.make_params(CFG, context) for b in diagram.blocks))
    row = np.full(diagram.row_size, -1.0)
    work = module.Work(*(b.make_work(p, diagram.work_out(b, row))
                         for b, p in zip(diagram.blocks, params, strict=True)))
    clock = np.zeros(1 + len(diagram.periodic_updates()))
    clock[0] = np.nan
    carry = module.Carry(np.array([1.0]), np.zeros((4, 1)), np.zeros(1), clock,
                         np.zeros(3, dtype=np.int64), row, work)
    log = np.full((12, diagram.row_size), -1.0)
    n, code = module.integrate_from(carry, np.zeros((11, 1)), params, DT, 10, log, 1, False)
    assert code == 0 and n == 11
    assert np.isnan(log[:n, diagram.row_slices["estimate"][0]]).all()
    assert (log[:n, diagram.row_slices["flag"][0]] == 0.0).all()
