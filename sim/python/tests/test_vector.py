"""The vector environment agrees with N single environments, autoreset included."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import avsim


def run_both(task: str, n: int, obs_mode: str, steps: int, seed: int) -> int:
    """Steps a vector env and n single envs with the same actions, comparing everything;
    returns how many autoresets happened."""
    vec = gym.make_vec(avsim.ENV_IDS[task], num_envs=n, obs_mode=obs_mode)
    assert isinstance(vec.unwrapped, avsim.AvSimVectorEnv)
    singles = [gym.make(avsim.ENV_IDS[task], obs_mode=obs_mode) for _ in range(n)]
    vobs, vinfo = vec.reset(seed=seed)
    for j, env in enumerate(singles):
        obs, info = env.reset(seed=seed + j)
        assert vinfo["initial_state"][j] == info["initial_state"]
        for key in obs:
            np.testing.assert_array_equal(vobs[key][j], obs[key])
    rng = np.random.default_rng(seed)
    pending = [False] * n
    resets = 0
    for t in range(steps):
        actions = np.where(rng.random(n) < 0.7, 0, rng.integers(0, 3, n))
        vobs, vrew, vterm, vtrunc, vinfo = vec.step(actions)
        for j, env in enumerate(singles):
            if pending[j]:
                obs, _ = env.reset()
                reward, terminated, truncated, events = 0.0, False, False, 0
                pending[j] = False
                resets += 1
            else:
                obs, reward, terminated, truncated, info = env.step(int(actions[j]))
                events = info["events"]
                pending[j] = terminated or truncated
            for key in obs:
                np.testing.assert_array_equal(vobs[key][j], obs[key], err_msg=f"t={t} env={j}")
            assert vrew[j] == pytest.approx(reward, abs=0.0), (t, j)
            assert (vterm[j], vtrunc[j], vinfo["events"][j]) == (terminated, truncated, events)
    return resets


def test_vector_env_agrees_with_single_envs_policy() -> None:
    assert run_both("four-way", 4, "policy", 700, seed=11) >= 4


def test_vector_env_agrees_with_single_envs_bev() -> None:
    assert run_both("detour", 3, "both", 300, seed=3) >= 1


def test_vector_spaces_and_copy_semantics() -> None:
    vec = avsim.AvSimVectorEnv("five-way", num_envs=5)
    assert vec.action_space == gym.spaces.MultiDiscrete([3] * 5)
    assert vec.observation_space["policy"].shape == (5, avsim.POLICY_OBS_LEN)
    obs, _ = vec.reset(seed=0)
    assert obs in vec.observation_space
    a, *_ = vec.step(np.zeros(5, dtype=np.int64))
    b, *_ = vec.step([0, 1, 2, 0, 1])
    assert a["policy"] is not b["policy"] and b in vec.observation_space
    shared = avsim.AvSimVectorEnv("five-way", num_envs=2, copy=False)
    shared.reset(seed=0)
    c, *_ = shared.step([0, 0])
    d, *_ = shared.step([0, 0])
    assert c["policy"] is d["policy"]


def test_vector_rule_based_actions_drive_to_the_goal() -> None:
    vec = avsim.AvSimVectorEnv("four-way", num_envs=4)
    vec.reset(seed=2, options={"initial_state": [0, 1, 2, 3]})
    done = np.zeros(4, dtype=bool)
    success = np.zeros(4, dtype=bool)
    for _ in range(vec.step_limit):
        _, _, term, trunc, info = vec.step(vec.rule_based_actions())
        newly = (term | trunc) & ~done
        success |= newly & ((info["events"] & avsim.GOAL) != 0)
        done |= term | trunc
        if done.all():
            break
    assert success.all()


def test_vector_env_refuses_bad_input() -> None:
    vec = avsim.AvSimVectorEnv("four-way", num_envs=3)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="one per environment"):
        vec.step([0, 0])
    with pytest.raises(ValueError, match="action 3 is not one of"):
        vec.step([0, 3, 0])
    with pytest.raises(ValueError, match="initial state 8 does not exist"):
        vec.reset(options={"initial_state": 8})
    with pytest.raises(ValueError, match="num_envs must be at least 1"):
        avsim.AvSimVectorEnv("four-way", num_envs=0)
    # A refused step changed nothing: the batch still steps.
    vec.step([0, 0, 0])
