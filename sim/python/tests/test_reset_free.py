"""A reset-free loop from Python: drive to the goal, back to an initial state, and on."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import avsim


def drive_agent(env: gym.Env) -> dict:
    """The rule-based agent drives the current phase to its end; returns the last info."""
    while True:
        _, _, terminated, truncated, info = env.step(env.unwrapped.rule_based_action())
        if terminated or truncated:
            return info


def test_goal_return_and_next_episode_without_teleport() -> None:
    env = gym.make("avsim/ThreeWay-v0")
    env.reset(seed=4, options={"initial_state": 2})
    u = env.unwrapped
    assert u.phase == "forward"
    info = drive_agent(env)
    assert info["is_success"] and info["goal"] and not info["collision"]
    u.begin_return(5)
    assert u.phase == "return"
    info = drive_agent(env)
    assert info["arrived"] and info["phase"] == "return"
    obs, info = u.begin_episode(5)
    assert info["initial_state"] == 5 and u.phase == "forward"
    assert obs in env.observation_space
    info = drive_agent(env)
    assert info["is_success"]


def test_abort_then_continue_to_goal() -> None:
    env = gym.make("avsim/FiveWay-v0")
    env.reset(seed=9, options={"initial_state": 1})
    rng = np.random.default_rng(0)
    for _ in range(15):
        _, _, terminated, truncated, _ = env.step(int(rng.integers(3)))
        assert not (terminated or truncated)
    env.unwrapped.continue_to_goal()
    assert env.unwrapped.phase == "to-goal"
    info = drive_agent(env)
    assert info["goal"] and info["phase"] == "to-goal"


def test_truncation_is_the_tasks_step_limit() -> None:
    env = gym.make("avsim/Roundabout-v0")
    env.reset(seed=0)
    limit = env.unwrapped.step_limit
    assert limit == avsim.drive("roundabout", "always-stop", 1, 0)["step_limit"]
    for t in range(1, limit + 1):
        _, _, terminated, truncated, info = env.step(2)
        assert not terminated
        assert truncated == (t == limit), t
    assert info["timeout"] and not info["is_success"]
