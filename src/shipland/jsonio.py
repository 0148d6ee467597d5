"""JSON for shipland's output files: strict JSON, with a non-finite number written as ``null``.

Python's ``json`` writes ``NaN`` and ``Infinity``, which are not JSON and which most readers
reject; a metric that a run could not give (a diverged run's peak thrust, say) is ``null``.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np


def finite_or_none(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None, through dicts, lists and tuples
    (numpy scalars become Python numbers, numpy arrays lists)."""
    if isinstance(value, dict):
        return {key: finite_or_none(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [finite_or_none(item) for item in value]
    if isinstance(value, np.ndarray):
        return finite_or_none(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value: Any, **kwargs: Any) -> str:
    """Strict JSON text of ``value``: non-finite numbers as null, other values that JSON does
    not know (TOML dates in overrides) by their ``str``; ``kwargs`` as ``json.dumps``."""
    return json.dumps(finite_or_none(value), allow_nan=False, default=str, **kwargs)
