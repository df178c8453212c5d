"""A short training run with Stable-Baselines3 (DQN on FOUR-WAY's policy vector)."""

from __future__ import annotations

import os

import gymnasium as gym
import numpy as np
import pytest

import avsim

if os.environ.get("AVSIM_REQUIRE_SB3"):
    import stable_baselines3  # noqa: F401  (CI installs it: a missing one must fail)
sb3 = pytest.importorskip("stable_baselines3")


def test_dqn_trains_a_few_thousand_steps() -> None:
    import torch
    from stable_baselines3 import DQN
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    torch.set_num_threads(1)
    env = gym.make("avsim/FourWay-v0")
    sb3_check_env(env.unwrapped, warn=True)
    model = DQN(
        "MultiInputPolicy",
        env,
        learning_starts=500,
        buffer_size=5_000,
        train_freq=4,
        target_update_interval=500,
        policy_kwargs={"net_arch": [64, 64]},
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=3_000)
    assert model.num_timesteps >= 3_000
    obs, _ = env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    assert int(action) in (0, 1, 2)
    _, reward, *_ = env.step(int(action))
    assert np.isfinite(reward)
