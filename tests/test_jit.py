"""The dispatchers of ``shipland.jit``: an inner kernel refuses a call from Python (it has no
Python entry point), and a compiled caller's constant arguments share one specialization."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from shipland.jit import InnerDispatcher, inner_kernel, kernel

pytestmark = pytest.mark.skipif(numba.config.DISABLE_JIT, reason="needs numba's compiler")


@inner_kernel
def _twice(x):
    return 2.0 * x


@kernel
def _entry(v, i):
    return v[i]


@kernel
def _caller(v):
    return _entry(v, 0) + _entry(v, 1) + _twice(v[2])


def test_inner_kernel_refuses_a_call_from_python():
    assert isinstance(_twice, InnerDispatcher)
    with pytest.raises(TypeError, match="without a Python entry point"):
        _twice(1.0)


def test_constant_arguments_share_one_specialization():
    assert _caller(np.arange(3.0)) == 0.0 + 1.0 + 4.0
    # compiled for _caller (unless _caller came from the disk cache): for int64, not for the
    # literals 0 and 1
    assert not any("Literal" in str(t) for sig in _entry.signatures for t in sig)
    assert len(_entry.signatures) <= 1
