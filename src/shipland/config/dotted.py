"""Dotted field names (``"camera.model"``, the form of ``--set`` and of the profile presets) in
nested mappings such as a loaded TOML configuration."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

_MISSING = object()


def nested(config: Mapping[str, Any], dotted: str, default: Any = None) -> Any:
    """``config["a"]["b"]`` for ``"a.b"``; ``default`` where a level is missing."""
    value: Any = config
    for key in dotted.split("."):
        if not isinstance(value, Mapping) or key not in value:
            return default
        value = value[key]
    return value


def has(config: Mapping[str, Any], dotted: str) -> bool:
    """Whether ``config`` sets the field ``dotted`` (at any value, ``None`` included)."""
    return nested(config, dotted, _MISSING) is not _MISSING
