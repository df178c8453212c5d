"""avsim: the reset-free driving simulator's five urban tasks as Gymnasium environments.

The simulator is the Rust ``sim`` crate, called through a PyO3 extension (``avsim._avsim``).
Importing this package registers one environment id per task::

    import gymnasium as gym
    import avsim

    env = gym.make("avsim/FourWay-v0")               # obs: {"policy": float32[128]}
    env = gym.make("avsim/FourWay-v0", obs_mode="both", render_mode="rgb_array")
    envs = gym.make_vec("avsim/FourWay-v0", num_envs=8)   # stepped in Rust, GIL released

Actions are ``Discrete(3)``: 0 go, 1 crawl, 2 stop. ``info`` carries the step's events.
The rule-based driving agent and the reset-free drive back are on ``env.unwrapped``:
``rule_based_action()``, ``continue_to_goal()``, ``begin_return(i)``, ``begin_episode(i)``.
"""

from __future__ import annotations

import gymnasium as _gym

from ._avsim import (
    ARRIVED,
    BEV_CHANNELS,
    BEV_SIZE,
    CENTRE_LINE,
    COLLISION,
    DYNAMICS_VERSION,
    GOAL,
    POLICY_OBS_LEN,
    TIMEOUT,
    UNSAFE_DISTANCE,
    EpisodeOver,
    Sim,
    VecSim,
    drive,
    mix_seed,
    tasks,
)
from .digest import TrajectoryDigest
from .env import ACTIONS, ENV_IDS, OBS_MODES, AvSimEnv
from .vector import AvSimVectorEnv

__all__ = [
    "ACTIONS",
    "ARRIVED",
    "BEV_CHANNELS",
    "BEV_SIZE",
    "CENTRE_LINE",
    "COLLISION",
    "DYNAMICS_VERSION",
    "ENV_IDS",
    "GOAL",
    "OBS_MODES",
    "POLICY_OBS_LEN",
    "TIMEOUT",
    "UNSAFE_DISTANCE",
    "AvSimEnv",
    "AvSimVectorEnv",
    "EpisodeOver",
    "Sim",
    "TrajectoryDigest",
    "VecSim",
    "drive",
    "mix_seed",
    "tasks",
]


def _register() -> None:
    for task, env_id in ENV_IDS.items():
        if env_id in _gym.registry:
            continue
        _gym.register(
            id=env_id,
            entry_point="avsim.env:AvSimEnv",
            vector_entry_point="avsim.vector:AvSimVectorEnv",
            kwargs={"task": task},
        )


_register()
