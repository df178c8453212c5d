"""Gymnasium's own checker on every task and observation mode, and the spaces."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import avsim


@pytest.mark.parametrize("obs_mode", ["policy", "both"])
def test_check_env_passes_without_warnings(task: str, obs_mode: str) -> None:
    env = gym.make(avsim.ENV_IDS[task], obs_mode=obs_mode, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


def test_check_env_bev_only() -> None:
    env = gym.make("avsim/Roundabout-v0", obs_mode="bev")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


def test_spaces_and_observations_stay_inside_them(task: str) -> None:
    env = gym.make(avsim.ENV_IDS[task], obs_mode="both")
    assert env.action_space == gym.spaces.Discrete(3)
    space = env.observation_space
    assert space["policy"].shape == (avsim.POLICY_OBS_LEN,)
    assert space["bev"].shape == (avsim.BEV_SIZE, avsim.BEV_SIZE, avsim.BEV_CHANNELS)
    assert space["bev"].dtype == np.uint8
    rng = np.random.default_rng(7)
    obs, _ = env.reset(seed=1)
    assert obs in space
    ends = 0
    for t in range(1500):
        # Mostly go: collisions and goals, so both episode ends are seen.
        action = 0 if rng.random() < 0.8 else int(rng.integers(3))
        obs, reward, terminated, truncated, info = env.step(action)
        assert obs in space, f"step {t}: observation outside the space"
        assert isinstance(reward, float) and np.isfinite(reward)
        if terminated or truncated:
            ends += 1
            obs, _ = env.reset()
    assert ends >= 3


def test_render_is_an_rgb_picture_of_the_scene() -> None:
    env = gym.make("avsim/FourWay-v0", render_mode="rgb_array")
    env.reset(seed=2)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[0] > 100 and frame.shape[1] > 100
    for _ in range(30):
        env.step(0)
    moved = env.render()
    assert moved.shape == frame.shape and not np.array_equal(moved, frame)
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 5
    plain = gym.make("avsim/FourWay-v0")
    plain.reset(seed=0)
    assert plain.unwrapped.render() is None


def test_every_task_is_registered_with_its_name() -> None:
    assert set(avsim.ENV_IDS) == set(avsim.tasks())
    for task, env_id in avsim.ENV_IDS.items():
        assert gym.make(env_id).unwrapped.task == task
