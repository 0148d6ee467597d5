"""Controller profiles: named presets applied under the scenario file and the overrides.

``paper`` is the schema's defaults: the design as published. ``improved`` changes only what is
listed here; each entry is an ordinary config field, so any of them can be switched back to
show its effect (the README's ablation table does exactly that).
"""

from __future__ import annotations

from typing import Any

PROFILES: dict[str, dict[str, Any]] = {
    "paper": {},
    "improved": {
        # command filter (49) fast and damped, so X2 is a real feed-forward of Q_c_dot
        "controller.attitude.filter_damping": 0.7,
        "controller.attitude.filter_frequency_radps": 25.0,
        # Chebyshev inputs of order one instead of metres (T3(3.9) = 225 saturates D_hat)
        "controller.estimator.zeta1_scale_m": 5.0,
        "controller.estimator.zeta2_scale_m": 0.1,
        # features low-passed before the controller and the observer
        "camera.feature_filter_time_constant_s": 0.02,
        # barrier kept inside iota minus a margin for the estimation and attitude errors
        "controller.safety.margin_m": 0.5e-3,
        # the passed-on command respects thrust and tilt limits
        "controller.limits.limit_command": True,
        # descend only while aligned, then touch down and stop
        "controller.descent.enabled": True,
        "simulation.stop_at_contact": True,
    },
}


def _has(data: dict[str, Any], dotted: str) -> bool:
    node: Any = data
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return True


def profile_defaults(data: dict[str, Any]) -> dict[str, Any]:
    """The preset entries of ``data``'s profile that ``data`` does not set itself."""
    profile = data.get("simulation", {}).get("profile", "paper")
    preset = PROFILES.get(profile, {})
    return {key: value for key, value in preset.items() if not _has(data, key)}
