"""Rust errors arrive as Python exceptions with the Rust message, never a crash."""

from __future__ import annotations

import gymnasium as gym
import pytest

import avsim


def test_unknown_task() -> None:
    with pytest.raises(ValueError, match="unknown task 'seven-way'"):
        avsim.AvSimEnv("seven-way")
    with pytest.raises(ValueError, match="unknown task"):
        avsim.Sim("")


def test_bad_config_key_and_value() -> None:
    with pytest.raises(ValueError, match="unknown field `trafic`"):
        gym.make("avsim/FourWay-v0", config={"trafic": {"scale": 2}})
    with pytest.raises(ValueError, match="invalid environment config"):
        avsim.AvSimEnv(config={"dt": "fast"})
    with pytest.raises(TypeError):
        avsim.AvSimEnv(config=[1, 2])


def test_bad_initial_state() -> None:
    env = gym.make("avsim/Detour-v0")
    with pytest.raises(ValueError, match=r"initial state 8 does not exist \(the task has 8"):
        env.reset(seed=0, options={"initial_state": 8})
    with pytest.raises(ValueError, match="initial state -1 does not exist"):
        env.reset(options={"initial_state": -1})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"start": 1})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="initial state 99 does not exist"):
        env.unwrapped.begin_return(99)


def test_step_after_termination() -> None:
    env = gym.make("avsim/FourWay-v0", config={"max-steps": 5})
    env.reset(seed=0)
    for _ in range(5):
        _, _, terminated, truncated, info = env.step(2)
    assert truncated and not terminated and info["timeout"]
    with pytest.raises(avsim.EpisodeOver, match="step after the episode ended"):
        env.step(2)
    assert issubclass(avsim.EpisodeOver, RuntimeError)
    env.reset()
    env.step(2)


def test_bad_action_and_modes() -> None:
    env = gym.make("avsim/FourWay-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action 3 is not one of 0 \\(go\\)"):
        env.step(3)
    with pytest.raises(ValueError, match="action -1"):
        env.step(-1)
    with pytest.raises(TypeError):
        env.step("go")
    with pytest.raises(ValueError, match="unknown obs_mode 'pixels'"):
        avsim.AvSimEnv(obs_mode="pixels")
    with pytest.raises(ValueError, match="unknown render_mode"):
        avsim.AvSimEnv(render_mode="human")


def test_begin_episode_away_from_the_initial_state() -> None:
    env = gym.make("avsim/FourWay-v0")
    env.reset(seed=0, options={"initial_state": 0})
    for _ in range(30):  # crawl a few metres on from the approach's first initial state
        _, _, terminated, truncated, _ = env.step(1)
        assert not (terminated or truncated)
    with pytest.raises(ValueError, match="m from initial state 0; drive there first"):
        env.unwrapped.begin_episode(0)


def test_back_up_is_an_action_only_with_agent_backs_up() -> None:
    # 3 (back up) is the rule-based agent's command in a head-on standoff, accepted only
    # where the configuration lets the agent back up.
    env = gym.make("avsim/Detour-v0", config={"agent-backs-up": True})
    env.reset(seed=0)
    for _ in range(5):
        env.step(3)
    assert env.unwrapped.sim.ego_speed < -0.3
    with pytest.raises(ValueError, match="action 4 is not one of .*3 \\(back up\\)"):
        env.step(4)
