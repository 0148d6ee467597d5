"""Scenario configuration: typed schema, built-in scenarios, loading and overrides."""

from shipland.config.loader import (
    BUILTIN_SCENARIOS,
    ConfigError,
    apply_overrides,
    dump_scenario,
    load_scenario,
    parse_override,
)
from shipland.config.schema import ScenarioConfig

__all__ = [
    "BUILTIN_SCENARIOS",
    "ConfigError",
    "ScenarioConfig",
    "apply_overrides",
    "dump_scenario",
    "load_scenario",
    "parse_override",
]
