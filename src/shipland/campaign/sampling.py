"""Per-run random draws of a Monte Carlo campaign: the paper's disturbances, a noise seed, and the
``--vary`` parameters.

Run ``i`` of a campaign with master seed ``M`` draws everything from one generator,
``numpy.random.default_rng(numpy.random.SeedSequence(M).spawn(N)[i])`` (the spawn key ``(i,)`` does
not depend on ``N``), in this order (sampling version 1):

1. the noise seed ``simulation.seed``: ``rng.integers(2**63 - 1)``;
2. unless the disturbance draw is off, the disturbances of Section V.B (docs/paper-corrections.md
   §11), each a 3-vector, in this order: ``force_sin_amplitude_mps2``,
   ``force_sin_frequency_radps``, ``force_cos_amplitude_mps2``, ``force_cos_frequency_radps``
   (amplitudes ``U(-0.5, 0.5)``, frequencies ``U(0, 1)``), then ``torque_sin_amplitude_nm``,
   ``torque_sin_frequency_radps``, ``torque_cos_amplitude_nm``, ``torque_cos_frequency_radps``
   (amplitudes ``U(-0.05, 0.05)``, frequencies ``U(0, 1)``), all under ``disturbance.``. The
   torque bias (0.3) and ``disturbance.scale`` (1.5 in Scenario B) are the scenario's, so the
   simulation scales the draws as the paper does;
3. each ``--vary`` in the order given, one draw per component.

``--vary`` forms (``KEY`` a dotted schema field, ``KEY[i]`` one component of a list field):

- ``uniform(a,b)``, ``normal(mu,sigma)``: the field is set to a sample;
- ``offset_uniform(a,b)``, ``offset_normal(mu,sigma)``: the scenario's value plus a sample;
- ``scale_uniform(a,b)``: the scenario's value times a sample;
- ``choice(v1,v2,...)``: one of the values (TOML values: numbers, true/false, bare words).

Numeric forms need a float field (or a list of floats: each component is drawn independently);
``choice`` works on any field and its values are checked against the schema up front. A sample that
the schema rejects (a negative mass from ``normal``) fails that run only, recorded as ``failed``.
"""

from __future__ import annotations

import math
import re
import tomllib
import types
import typing
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import BaseModel

from shipland.analysis.catalog import component_names
from shipland.config import ConfigError, ScenarioConfig, load_scenario

SAMPLING_VERSION = 1
NOISE_SEED_BOUND = 2**63 - 1

FORCE_AMPLITUDE = 0.5
TORQUE_AMPLITUDE = 0.05
FREQUENCY_RANGE = (0.0, 1.0)

#: (field under ``disturbance.``, low, high) in draw order (docs/paper-corrections.md §11).
DISTURBANCE_DRAWS: tuple[tuple[str, float, float], ...] = (
    ("force_sin_amplitude_mps2", -FORCE_AMPLITUDE, FORCE_AMPLITUDE),
    ("force_sin_frequency_radps", *FREQUENCY_RANGE),
    ("force_cos_amplitude_mps2", -FORCE_AMPLITUDE, FORCE_AMPLITUDE),
    ("force_cos_frequency_radps", *FREQUENCY_RANGE),
    ("torque_sin_amplitude_nm", -TORQUE_AMPLITUDE, TORQUE_AMPLITUDE),
    ("torque_sin_frequency_radps", *FREQUENCY_RANGE),
    ("torque_cos_amplitude_nm", -TORQUE_AMPLITUDE, TORQUE_AMPLITUDE),
    ("torque_cos_frequency_radps", *FREQUENCY_RANGE),
)

NUMERIC_FORMS = {
    "uniform": 2, "normal": 2, "offset_uniform": 2, "offset_normal": 2, "scale_uniform": 2,
}
ALLOWED_FORMS = ("uniform(a,b), normal(mu,sigma), offset_uniform(a,b), offset_normal(mu,sigma), "
                 "scale_uniform(a,b), choice(v1,v2,...)")
_SPEC_RE = re.compile(
    r"^\s*([A-Za-z_][\w.]*)\s*(?:\[\s*(\d+)\s*\])?\s*=\s*([a-z_]+)\s*\((.*)\)\s*$")


@dataclass(frozen=True)
class VarySpec:
    """One ``--vary KEY=DIST`` (or ``KEY[i]=DIST``), parsed and checked against the schema.

    Attributes
    ----------
    key : str
        Dotted schema field, e.g. ``helicopter.initial_position_m``.
    component : int or None
        Index into a list field, or ``None`` for the whole field.
    form : str
        ``uniform``, ``normal``, ``offset_uniform``, ``offset_normal``, ``scale_uniform`` or
        ``choice``.
    args : tuple
        The distribution's parameters (floats), or the choice values.
    kind : str
        ``float``, ``float_list`` or ``other``: what the field holds.
    text : str
        The canonical text, ``KEY=form(args)``; it identifies the campaign in its manifest.
    """

    key: str
    component: int | None
    form: str
    args: tuple
    kind: str
    text: str


def _error(text: str, why: str) -> ConfigError:
    return ConfigError(f"--vary {text!r}: {why} (allowed: KEY=DIST with DIST one of "
                       f"{ALLOWED_FORMS}; KEY a dotted field such as helicopter.mass_kg, "
                       "or KEY[i] for one component of a list)")


def _field_annotation(key: str, text: str) -> Any:
    """The annotation of the leaf field ``key`` of :class:`ScenarioConfig`."""
    model: type[BaseModel] = ScenarioConfig
    parts = key.split(".")
    for depth, part in enumerate(parts):
        field = model.model_fields.get(part)
        if field is None:
            raise _error(text, f"{'.'.join(parts[:depth + 1])} is not a field of the schema")
        annotation = field.annotation
        if depth == len(parts) - 1:
            if isinstance(annotation, type) and issubclass(annotation, BaseModel):
                raise _error(text, f"{key} is a section, not a field")
            return annotation
        if not (isinstance(annotation, type) and issubclass(annotation, BaseModel)):
            raise _error(text, f"{'.'.join(parts[:depth + 1])} is a field, not a section")
        model = annotation
    raise _error(text, "empty key")  # pragma: no cover - the regex needs one name


def _strip_optional(annotation: Any) -> Any:
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        kept = [a for a in args if a is not type(None)]
        if len(kept) == 1:
            return kept[0]
    return annotation


def _field_kind(annotation: Any) -> str:
    """``float``, ``float_list`` or ``other`` (bool, int, str, Literal, ...)."""
    annotation = _strip_optional(annotation)
    if annotation is float:
        return "float"
    if typing.get_origin(annotation) is list:
        (item,) = typing.get_args(annotation) or (Any,)
        item = typing.get_args(item)[0] if typing.get_origin(item) is typing.Annotated else item
        if item is float:
            return "float_list"
    return "other"


def _split_args(body: str) -> list[str]:
    """Split on the commas that are not inside brackets or quotes."""
    parts, depth, quote, start = [], 0, "", 0
    for i, char in enumerate(body):
        if quote:
            quote = "" if char == quote else quote
        elif char in "\"'":
            quote = char
        elif char in "[(":
            depth += 1
        elif char in "])":
            depth -= 1
        elif char == "," and depth == 0:
            parts.append(body[start:i].strip())
            start = i + 1
    parts.append(body[start:].strip())
    return parts if any(parts) else []


def _parse_value(raw: str) -> Any:
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


def _numeric_args(form: str, raw: list[str], text: str) -> tuple[float, float]:
    if len(raw) != NUMERIC_FORMS[form]:
        raise _error(text, f"{form}() takes {NUMERIC_FORMS[form]} numbers, got {len(raw)}")
    try:
        a, b = (float(v) for v in raw)
    except ValueError:
        raise _error(text, f"{form}() arguments must be numbers") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise _error(text, f"{form}() arguments must be finite")
    if form.endswith("uniform") and a > b:
        raise _error(text, f"{form}(a,b) needs a <= b")
    if form.endswith("normal") and b < 0:
        raise _error(text, f"{form}(mu,sigma) needs sigma >= 0")
    return a, b


def parse_vary(text: str, base: ScenarioConfig | None = None) -> VarySpec:
    """Parse and check one ``--vary`` argument.

    Parameters
    ----------
    text : str
        ``KEY=DIST`` or ``KEY[i]=DIST``, e.g. ``helicopter.mass_kg=uniform(7,8)``.
    base : ScenarioConfig, optional
        The campaign's configuration; when given, a component index is checked against the
        length of the list and every ``choice`` value is validated with the schema.

    Returns
    -------
    VarySpec

    Raises
    ------
    ConfigError
        One line naming the key and the allowed forms.
    """
    match = _SPEC_RE.match(text)
    if match is None:
        raise _error(text, "expected KEY=DIST(ARGS)")
    key, index, form, body = match.groups()
    component = int(index) if index is not None else None
    kind = _field_kind(_field_annotation(key, text))
    if key == "simulation.seed":
        raise _error(text, "simulation.seed is the per-run noise seed, drawn from --seed MASTER")
    if component is not None and kind != "float_list":
        raise _error(text, f"{key} is not a list of numbers, so it takes no [i]")
    raw = _split_args(body)
    if form == "choice":
        if not raw:
            raise _error(text, "choice() needs at least one value")
        args: tuple = tuple(_parse_value(v) for v in raw)
    elif form in NUMERIC_FORMS:
        if kind == "other":
            raise _error(text, f"{form}() needs a float field; {key} takes choice(...) only")
        args = _numeric_args(form, raw, text)
    else:
        raise _error(text, f"unknown distribution {form!r}")
    shown = ",".join(repr(a) if isinstance(a, str) else str(a) for a in args)
    canonical = f"{key}{'' if component is None else f'[{component}]'}={form}({shown})"
    spec = VarySpec(key, component, form, args, kind, canonical)
    if base is not None:
        _check_against(spec, base, text)
    return spec


def base_value(config: ScenarioConfig, key: str) -> Any:
    """The value of the dotted field ``key`` in ``config``."""
    node: Any = config
    for part in key.split("."):
        node = getattr(node, part)
    return node


def _check_against(spec: VarySpec, base: ScenarioConfig, text: str) -> None:
    value = base_value(base, spec.key)
    if spec.component is not None:
        if not isinstance(value, list) or spec.component >= len(value):
            size = len(value) if isinstance(value, list) else 0
            raise _error(text, f"{spec.key} has {size} components, no [{spec.component}]")
    if spec.form.startswith(("offset", "scale")) and value is None:
        raise _error(text, f"{spec.key} has no value in the scenario to {spec.form.split('_')[0]}")
    if spec.form == "choice":
        for choice in spec.args:
            trial = choice
            if spec.component is not None:
                trial = list(value)
                trial[spec.component] = choice
            try:
                load_scenario(base, {spec.key: trial})
            except ConfigError as exc:
                raise _error(text, f"choice value {choice!r} is not allowed: {exc}") from None


def run_generator(master_seed: int, index: int) -> np.random.Generator:
    """The generator of run ``index``: ``default_rng(SeedSequence(master_seed).spawn(N)[index])``
    for any ``N > index`` (the spawn key is ``(index,)``)."""
    return np.random.default_rng(np.random.SeedSequence(master_seed, spawn_key=(index,)))


def _as_field_type(spec: VarySpec, value: Any) -> Any:
    """Numbers of a float field as floats, so a column keeps one type across runs."""

    def number(v: Any) -> Any:
        return float(v) if isinstance(v, int) and not isinstance(v, bool) else v

    if spec.kind == "float" or (spec.kind == "float_list" and spec.component is not None):
        return number(value)
    if spec.kind == "float_list" and isinstance(value, list):
        return [number(v) for v in value]
    return value


def _draw(spec: VarySpec, rng: np.random.Generator, current: Any) -> Any:
    """One sample of ``spec``; ``current`` is the field's value before it (list or scalar)."""
    target = current[spec.component] if spec.component is not None else current
    if spec.form == "choice":
        return _as_field_type(spec, spec.args[int(rng.integers(len(spec.args)))])
    size = len(target) if isinstance(target, list) else None
    a, b = spec.args
    if spec.form.endswith("uniform"):
        sample = rng.uniform(a, b, size=size)
    else:
        sample = rng.normal(a, b, size=size)
    if spec.form.startswith("offset"):
        sample = np.asarray(target, dtype=float) + sample
    elif spec.form.startswith("scale"):
        sample = np.asarray(target, dtype=float) * sample
    return sample.tolist() if size is not None else float(sample)


def sample_run(
    index: int,
    master_seed: int,
    base: ScenarioConfig,
    vary: typing.Sequence[VarySpec] = (),
    *,
    random_disturbance: bool = True,
) -> dict[str, Any]:
    """Overrides of run ``index``: the noise seed, the disturbances, the ``--vary`` samples.

    Parameters
    ----------
    index : int
        Run index, ``0 <= index < N``.
    master_seed : int
        The campaign's master seed.
    base : ScenarioConfig
        The campaign's configuration (the scenario with its ``--set`` overrides).
    vary : sequence of VarySpec
        Parsed ``--vary`` specifications, drawn in this order.
    random_disturbance : bool
        Draw the disturbances of Section V.B (default); ``False`` keeps the scenario's.

    Returns
    -------
    dict
        Dotted field names to values, ``simulation.seed`` first; list fields are whole lists.
    """
    rng = run_generator(master_seed, index)
    out: dict[str, Any] = {"simulation.seed": int(rng.integers(NOISE_SEED_BOUND))}
    if random_disturbance:
        for name, low, high in DISTURBANCE_DRAWS:
            out[f"disturbance.{name}"] = rng.uniform(low, high, size=3).tolist()
    for spec in vary:
        current = out.get(spec.key, base_value(base, spec.key))
        value = _draw(spec, rng, current)
        if spec.component is not None:
            value, whole = list(current), value
            value[spec.component] = whole
        out[spec.key] = value
    return out


def parameter_columns(overrides: dict[str, Any]) -> dict[str, Any]:
    """The sampled overrides as scalar columns (``simulation.seed`` becomes ``noise_seed``; a
    list by component, :func:`shipland.analysis.catalog.component_names`)."""
    columns: dict[str, Any] = {}
    for key, value in overrides.items():
        if key == "simulation.seed":
            columns["noise_seed"] = value
        elif isinstance(value, list):
            columns.update(zip(component_names(key, len(value)), value, strict=True))
        else:
            columns[key] = value
    return columns
