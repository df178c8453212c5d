"""One task as a Gymnasium environment."""

from __future__ import annotations

import json
from typing import Any, Mapping

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ._avsim import (
    ARRIVED,
    BEV_CHANNELS,
    BEV_SIZE,
    CENTRE_LINE,
    COLLISION,
    GOAL,
    POLICY_OBS_LEN,
    TIMEOUT,
    UNSAFE_DISTANCE,
    Sim,
)

#: Action names by index: ``Discrete(3)``.
ACTIONS = ("go", "crawl", "stop")

#: Gymnasium id of each task (registered when ``avsim`` is imported).
ENV_IDS = {
    "detour": "avsim/Detour-v0",
    "three-way": "avsim/ThreeWay-v0",
    "four-way": "avsim/FourWay-v0",
    "five-way": "avsim/FiveWay-v0",
    "roundabout": "avsim/Roundabout-v0",
}

#: Observation modes: which keys the observation ``Dict`` has.
OBS_MODES = {"policy": ("policy",), "bev": ("bev",), "both": ("policy", "bev")}

# The policy vector's entries are scaled to about [-1, 1]; positions are clamped to ±3.
POLICY_BOUND = 3.0


def observation_space(obs_mode: str) -> spaces.Dict:
    """The observation space of one environment in ``obs_mode``."""
    keys = _mode_keys(obs_mode)
    parts: dict[str, spaces.Space[Any]] = {}
    if "policy" in keys:
        parts["policy"] = spaces.Box(
            -POLICY_BOUND, POLICY_BOUND, shape=(POLICY_OBS_LEN,), dtype=np.float32
        )
    if "bev" in keys:
        parts["bev"] = spaces.Box(
            0, 255, shape=(BEV_SIZE, BEV_SIZE, BEV_CHANNELS), dtype=np.uint8
        )
    return spaces.Dict(parts)


def _mode_keys(obs_mode: str) -> tuple[str, ...]:
    try:
        return OBS_MODES[obs_mode]
    except KeyError:
        raise ValueError(
            f"unknown obs_mode {obs_mode!r} (expected one of: {', '.join(OBS_MODES)})"
        ) from None


def config_json(config: Mapping[str, Any] | None) -> str | None:
    """An ``EnvConfig`` override (kebab-case keys, as in the TOML profiles) as JSON."""
    if config is None:
        return None
    if not isinstance(config, Mapping):
        raise TypeError(f"config must be a mapping, not {type(config).__name__}")
    return json.dumps(dict(config))


def initial_state_option(options: Mapping[str, Any] | None) -> Any:
    """``options["initial_state"]`` (or ``None``), refusing other keys."""
    if not options:
        return None
    unknown = set(options) - {"initial_state"}
    if unknown:
        raise ValueError(
            f"unknown reset option(s) {sorted(unknown)} (the one option is 'initial_state')"
        )
    return options.get("initial_state")


def step_info(events: int, phase: str) -> dict[str, Any]:
    """The ``info`` of a step: the event bits and each event by name."""
    goal = bool(events & GOAL)
    collision = bool(events & COLLISION)
    return {
        "events": events,
        "goal": goal,
        "collision": collision,
        "unsafe_distance": bool(events & UNSAFE_DISTANCE),
        "centre_line": bool(events & CENTRE_LINE),
        "timeout": bool(events & TIMEOUT),
        "arrived": bool(events & ARRIVED),
        "is_success": goal and not collision,
        "phase": phase,
    }


class AvSimEnv(gym.Env[dict, np.int64]):
    """One of the five urban driving tasks (DETOUR, THREE-WAY, FOUR-WAY, FIVE-WAY,
    ROUNDABOUT), simulated in Rust at 10 Hz.

    Args:
        task: ``detour``, ``three-way``, ``four-way``, ``five-way`` or ``roundabout``.
        obs_mode: ``policy`` (the 128-float policy vector), ``bev`` (the 84×84×4 uint8
            bird's-eye-view mask: drivable area, route, vehicles, ego) or ``both``; the
            observation is a ``Dict`` with those keys.
        render_mode: ``None`` or ``rgb_array`` (the map with routes and vehicles, the BEV
            beside it).
        config: overrides of the simulator's ``EnvConfig`` in its kebab-case keys, e.g.
            ``{"traffic": {"scale": 0.5}, "reward": {"collision": 20.0}}``; unknown keys raise.

    Episodes end with ``terminated`` on reaching the goal or a collision and ``truncated`` at
    the task's step limit (``step_limit``). ``reset(seed=s)`` starts a seed stream: the
    ``k``-th reset since uses the episode seed ``mix_seed([s, k])`` (as ``sim drive --seed s``
    does for episode ``k``) and, unless ``options={"initial_state": i}`` names one, a drawn
    initial state.

    For reset-free loops: after an abort, ``continue_to_goal()`` lets the episode drive on
    (``rule_based_action()`` gives the rule-based agent's action); at the goal,
    ``begin_return(i)`` drives back towards initial state ``i`` and, on arrival,
    ``begin_episode(i)`` starts the next episode without a teleport.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        task: str = "four-way",
        obs_mode: str = "policy",
        render_mode: str | None = None,
        config: Mapping[str, Any] | None = None,
    ) -> None:
        keys = _mode_keys(obs_mode)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r} (expected None or 'rgb_array')"
            )
        self._sim = Sim(task, config_json(config))
        self.obs_mode = obs_mode
        self._want_policy = "policy" in keys
        self._want_bev = "bev" in keys
        self.render_mode = render_mode
        self.observation_space = observation_space(obs_mode)
        self.action_space = spaces.Discrete(3)
        self._seeded = False

    # -- Gymnasium API ------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Teleports to an initial state (``options={"initial_state": i}``, else drawn)."""
        super().reset(seed=seed)
        initial_state = initial_state_option(options)
        if seed is None and not self._seeded:
            seed = int(self.np_random.integers(2**63))
        i, episode_seed = self._sim.reset(seed, initial_state)
        self._seeded = True
        return self._observe(), {
            "initial_state": i,
            "episode_seed": episode_seed,
            "phase": "forward",
        }

    def step(
        self, action: int | np.integer
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """One 0.1 s step; raises ``EpisodeOver`` once the episode has ended."""
        policy, bev, reward, events, terminated, truncated = self._sim.step(
            action, self._want_policy, self._want_bev
        )
        obs: dict[str, np.ndarray] = {}
        if policy is not None:
            obs["policy"] = policy
        if bev is not None:
            obs["bev"] = bev
        return obs, reward, terminated, truncated, step_info(events, self._sim.phase)

    def render(self) -> np.ndarray | None:
        """An ``(H, W, 3)`` uint8 picture in ``rgb_array`` mode, else ``None``."""
        if self.render_mode != "rgb_array":
            return None
        return self._sim.render()

    # -- the simulator beyond Gymnasium -----------------------------------------------

    @property
    def sim(self) -> Sim:
        """The native environment (``avsim.Sim``)."""
        return self._sim

    @property
    def task(self) -> str:
        """The task's name."""
        return self._sim.task

    @property
    def step_limit(self) -> int:
        """Steps of a forward episode before ``truncated``."""
        return self._sim.step_limit

    @property
    def num_initial_states(self) -> int:
        """Number of numbered initial states (valid ``initial_state`` options)."""
        return self._sim.num_initial_states

    @property
    def phase(self) -> str:
        """``forward``, ``to-goal`` (after ``continue_to_goal``) or ``return``."""
        return self._sim.phase

    def rule_based_action(self) -> int:
        """The rule-based driving agent's action (0 go, 1 crawl, 2 stop) for this state;
        3 (back up) under ``config={"agent-backs-up": True}`` in a head-on standoff."""
        return self._sim.rule_based_action()

    def continue_to_goal(self) -> None:
        """After an abort: drive on to the goal on the same route (a fresh step budget,
        the simulator's ``reset-max-steps``); stepping is allowed again."""
        self._sim.continue_to_goal()

    def begin_return(self, initial_state: int) -> None:
        """At the goal: drive back towards ``initial_state`` (terminated on arrival)."""
        self._sim.begin_return(initial_state)

    def begin_episode(
        self, initial_state: int, seed: int | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Starts a forward episode where the ego stands (after a return drive; no
        teleport); traffic respawns from ``seed`` or the seed stream's next seed."""
        episode_seed = self._sim.begin_episode(initial_state, seed)
        return self._observe(), {
            "initial_state": self._sim.initial_state,
            "episode_seed": episode_seed,
            "phase": "forward",
        }

    def _observe(self) -> dict[str, np.ndarray]:
        policy, bev = self._sim.observe(self._want_policy, self._want_bev)
        obs: dict[str, np.ndarray] = {}
        if policy is not None:
            obs["policy"] = policy
        if bev is not None:
            obs["bev"] = bev
        return obs
