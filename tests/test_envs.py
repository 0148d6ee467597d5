"""``shipland/ShipLanding-v0`` (the ``gym`` extra): registered by its entry point, it passes
Gymnasium's environment checker, an episode is the same for the same seed bit for bit, it runs
vectorised, it renders the rendered camera's view, and its terminations say how it ended."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="the gym extra (gymnasium) is not installed")

from shipland.control.observation import MEASURED_SIZE  # noqa: E402
from shipland.envs import ENV_ID  # noqa: E402
from shipland.envs.landing import ShipLandingEnv  # noqa: E402

SHORT = {"simulation.t0_s": 95.0, "simulation.duration_s": 2.0}


def _hover(env) -> np.ndarray:
    """The action of a hover: the thrust of m g, level."""
    cfg = env.unwrapped.config
    fraction = cfg.helicopter.mass_kg * cfg.helicopter.gravity_mps2 / cfg.helicopter.thrust_max_n
    return np.array([2.0 * fraction - 1.0, 0.0, 0.0, 0.0], dtype=np.float32)


def test_the_entry_point_registers_the_environment_and_it_passes_check_env():
    from gymnasium.utils.env_checker import check_env

    env = gym.make(f"shipland.envs:{ENV_ID}", overrides=SHORT)  # imports it, which registers
    assert env.observation_space.shape == (MEASURED_SIZE,)
    check_env(env.unwrapped, skip_render_check=True)


def test_the_same_seed_gives_the_same_episode_bit_for_bit():
    def episode(seed):
        env = ShipLandingEnv(overrides=SHORT)
        obs, _ = env.reset(seed=seed)
        rows, rewards = [obs], []
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(_hover(env))
            rows.append(obs)
            rewards.append(reward)
            done = terminated or truncated
        return np.array(rows), np.array(rewards), info

    a, ra, info = episode(5)
    b, rb, _ = episode(5)
    c, _, _ = episode(6)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ra, rb)
    assert a.shape != c.shape or not np.array_equal(a, c)  # another seed, another noise
    assert info["outcome"] in ("time_limit", "target_lost", "diverged")


def test_a_policy_that_flies_away_loses_the_target_and_says_so():
    env = ShipLandingEnv(overrides={**SHORT, "simulation.duration_s": 10.0})
    env.reset(seed=0)
    away = _hover(env) + np.array([0.02, 0.3, 0.0, 0.0], dtype=np.float32)  # tilted 10 deg
    terminated = truncated = False
    while not (terminated or truncated):
        _, reward, terminated, truncated, info = env.step(away)
    assert terminated and info["outcome"] == "target_lost", info
    assert info["h_m2"] < 0.0 and info["constraint_violation"] >= 1
    assert reward < -50.0


def test_it_runs_vectorised():
    envs = gym.vector.SyncVectorEnv([lambda: ShipLandingEnv(overrides=SHORT)] * 2)
    obs, _ = envs.reset(seed=[1, 2])
    assert obs.shape == (2, MEASURED_SIZE)
    for _ in range(5):
        obs, reward, _, _, _ = envs.step(np.stack([_hover(envs.envs[0])] * 2))
    assert not np.array_equal(obs[0], obs[1])
    envs.close()


def test_rgb_array_is_the_rendered_camera_view():
    pytest.importorskip("cv2", reason="the vision extra (OpenCV) is not installed")
    env = ShipLandingEnv(overrides=SHORT, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    cfg = env.config.camera.rendered
    assert frame.shape == (cfg.height_px, cfg.width_px, 3) and frame.dtype == np.uint8
    assert frame.std() > 5.0  # the deck and its marker, not a blank image
