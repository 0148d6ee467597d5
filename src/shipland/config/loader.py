"""Load a scenario from a built-in name or a TOML file, apply ``--set`` overrides, validate.

Errors are :class:`ConfigError` with one line that names the field and what is allowed.
"""

from __future__ import annotations

import copy
import functools
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import BaseModel, ValidationError

from shipland.config.profiles import PROFILES, profile_defaults, strip_preset
from shipland.config.schema import ScenarioConfig

BUILTIN_SCENARIOS = ("A", "B", "SS3", "SS4", "SS5", "SS6")


class ConfigError(ValueError):
    """A scenario configuration that cannot be used; the message is one line."""


class ScenarioValidationError(ConfigError):
    """A scenario the schema rejects. The message is one line (the first problem and how many
    more); :attr:`problems` holds every problem, one line each, ``FIELD: message (got VALUE)``.
    """

    def __init__(self, message: str, problems: list[str] | None = None) -> None:
        super().__init__(message)
        self.problems = list(problems) if problems else [message]


def validation_problems(err: ValidationError) -> list[str]:
    """Every problem of a pydantic validation error, one line each,
    ``FIELD: message (got VALUE)``."""
    return [_format_error_line(item) for item in err.errors()]


def _format_validation_error(err: ValidationError) -> str:
    text = _format_error_line(err.errors()[0])
    more = len(err.errors()) - 1
    if more:
        text += f" [+{more} more error{'s' if more > 1 else ''}]"
    return text


#: pydantic's error types of a number outside its range.
_RANGE_ERRORS = ("greater_than", "greater_than_equal", "less_than", "less_than_equal")


@functools.cache
def _json_schema() -> dict[str, Any]:
    return ScenarioConfig.model_json_schema()


def field_range(loc: tuple) -> str | None:
    """The range of the number at ``loc`` (a pydantic error location: field names, list
    indices) as text, ``[0.05, 50000]`` (a parenthesis where the bound itself is excluded);
    None where the schema gives none."""
    schema = _json_schema()
    node: dict[str, Any] = schema

    def resolve(n: dict[str, Any]) -> dict[str, Any]:
        if "$ref" in n:
            n = schema["$defs"][n["$ref"].rsplit("/", 1)[-1]]
        for option in n.get("anyOf", []):
            if option.get("type") != "null":
                return resolve(option)
        return n

    for part in loc:
        node = resolve(node)
        if isinstance(part, int):
            node = node.get("items", {})
        else:
            node = node.get("properties", {}).get(part)
            if node is None:
                return None
    node = resolve(node)
    low = ("(", node["exclusiveMinimum"]) if "exclusiveMinimum" in node else (
        ("[", node["minimum"]) if "minimum" in node else None)
    high = (")", node["exclusiveMaximum"]) if "exclusiveMaximum" in node else (
        ("]", node["maximum"]) if "maximum" in node else None)
    if low is None or high is None:
        return None
    return f"{low[0]}{low[1]:g}, {high[1]:g}{high[0]}"


def _format_error_line(first: dict[str, Any]) -> str:
    loc = ".".join(str(part) for part in first["loc"])
    msg = first["msg"]
    if first["type"] == "extra_forbidden":
        msg = "unknown key"
    elif first["type"] in _RANGE_ERRORS and (bounds := field_range(first["loc"])) is not None:
        msg = f"must be in {bounds}"
    given = first.get("input")
    if first["type"] == "value_error":  # a validator's own sentence, "field: why"
        msg = msg.removeprefix("Value error, ")
        field, sep, why = msg.partition(": ")
        if loc and sep and field.replace(".", "").replace("_", "").isalnum():
            loc, msg = f"{loc}.{field}", why
    text = f"{loc}: {msg}" if loc else msg
    if first["type"] != "extra_forbidden" and not isinstance(given, dict):
        text += f" (got {given!r})"
    return " ".join(text.split())


def builtin_scenario_text(name: str) -> str:
    """The TOML text of a built-in scenario (``"A"`` or ``"B"``)."""
    return resources.files("shipland.config").joinpath(f"scenarios/{name}.toml").read_text()


def read_scenario_dict(scenario: str | Path) -> dict[str, Any]:
    """Raw dictionary of a built-in scenario name or a TOML file path."""
    if isinstance(scenario, str) and scenario.upper() in BUILTIN_SCENARIOS:
        return tomllib.loads(builtin_scenario_text(scenario.upper()))
    path = Path(scenario)
    if not path.is_file():
        raise ConfigError(
            f"scenario: no such file {str(path)!r} (give A, B, SS3-SS6 or the path of a TOML file)"
        )
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a UTF-8 text file (a scenario is TOML text)") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot be read: {exc.strerror}") from None


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``KEY=VALUE``; VALUE is read as a TOML value (number, bool, list, "string")."""
    if "=" not in text:
        raise ConfigError(f"--set {text!r}: expected KEY=VALUE, e.g. helicopter.mass_kg=8.0")
    key, raw = text.split("=", 1)
    key = key.strip()
    raw = raw.strip()
    if not key:
        raise ConfigError(f"--set {text!r}: empty key")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw  # bare word: take it as a string (e.g. noise=none)
    return key, value


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """Return a copy of ``data`` with dotted keys (``controller.safety.k1``) set."""
    out = copy.deepcopy(data)
    for dotted, value in overrides.items():
        parts = dotted.split(".")
        node = out
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ConfigError(f"{dotted}: {part!r} is a value, not a section")
            node = child
        node[parts[-1]] = value
    return out


def settings_of(model: BaseModel) -> dict[str, Any]:
    """The fields of a configuration that are set or differ from their defaults, nested.

    Unlike ``model_dump(exclude_unset=True)``, a field assigned inside a default section
    (``cfg.simulation.t0_s = 95.0`` on a scenario whose file has no ``[simulation]``) or a
    list edited in place is kept, so a configuration object runs exactly as it reads; fields
    left at their defaults stay out, so a profile's presets can still apply under them.
    """
    out: dict[str, Any] = {}
    for name, info in type(model).model_fields.items():
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            nested = settings_of(value)
            if nested or name in model.model_fields_set:
                out[name] = nested
            continue
        default = info.get_default(call_default_factory=True)
        if name in model.model_fields_set or value != default:
            out[name] = copy.deepcopy(value)
    return out


def validate_scenario(data: dict[str, Any]) -> ScenarioConfig:
    """Validate a raw dictionary against :class:`ScenarioConfig`."""
    try:
        return ScenarioConfig.model_validate(data)
    except ValidationError as exc:
        raise ScenarioValidationError(_format_validation_error(exc),
                                      validation_problems(exc)) from None


def load_scenario(
    scenario: str | Path | ScenarioConfig, overrides: dict[str, Any] | None = None
) -> ScenarioConfig:
    """Load and validate a scenario.

    Parameters
    ----------
    scenario : str, Path or ScenarioConfig
        ``"A"``, ``"B"``, the path of a TOML file, or an already validated configuration.
    overrides : dict, optional
        Dotted field names to values, applied before validation.

    Returns
    -------
    ScenarioConfig

    Raises
    ------
    ConfigError
        One line naming the field and what is allowed.
    """
    if isinstance(scenario, ScenarioConfig):
        data = settings_of(scenario)
    else:
        data = read_scenario_dict(scenario)
    if overrides:
        data = apply_overrides(data, overrides)
    if isinstance(scenario, ScenarioConfig):
        old = (scenario.simulation.profile, scenario.camera.model)
        sim, cam = data.get("simulation", {}), data.get("camera", {})
        new = (sim.get("profile", "paper") if isinstance(sim, dict) else old[0],
               cam.get("model", "gimbal") if isinstance(cam, dict) else old[1])
        if new != old:  # the old presets are not the user's settings
            data = strip_preset(data, *old)
    if isinstance(data.get("simulation"), dict) and data["simulation"].get("profile") not in (
            None, *PROFILES):
        return validate_scenario(data)  # let the schema name the bad profile
    preset = profile_defaults(data)
    if preset:
        data = apply_overrides(data, preset)
    return validate_scenario(data)


def dump_scenario(config: ScenarioConfig) -> str:
    """TOML text of a resolved configuration (``None`` fields left out)."""
    return tomli_w.dumps(config.model_dump(exclude_none=True))
