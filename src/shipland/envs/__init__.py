"""Gymnasium environments on shipland's world (the ``gym`` extra): ``shipland/ShipLanding-v0``,
or :class:`~shipland.envs.landing.ShipLandingEnv` made directly.

The environment is registered when this package is imported (``import shipland.envs``, or
``gymnasium.make("shipland.envs:shipland/ShipLanding-v0")``, which imports it), and through the
``gymnasium.envs`` entry point for the Gymnasium releases that load plugins (before 1.0)."""

from __future__ import annotations

ENV_ID = "shipland/ShipLanding-v0"


def register_envs() -> None:
    """Register ``shipland/ShipLanding-v0`` with Gymnasium (the ``gymnasium.envs`` entry point
    calls it when Gymnasium is imported)."""
    from gymnasium.envs.registration import register, registry

    if ENV_ID not in registry:
        register(id=ENV_ID, entry_point="shipland.envs.landing:ShipLandingEnv",
                 disable_env_checker=False)


try:  # Gymnasium 1.x loads no plugins: importing this package registers the environment
    import gymnasium  # noqa: F401
except ImportError:  # pragma: no cover - the gym extra is not installed
    pass
else:
    register_envs()
