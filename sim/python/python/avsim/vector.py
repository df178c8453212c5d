"""A batch of environments of one task, stepped in Rust as one call."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._avsim import BEV_CHANNELS, BEV_SIZE, POLICY_OBS_LEN, VecSim
from .env import _mode_keys, config_json, initial_state_option, observation_space


class AvSimVectorEnv(VectorEnv):
    """``num_envs`` environments of one task, stepped by one call into Rust with the GIL
    released; each environment writes its observations, reward, end flags and events into
    its row of arrays allocated once here, so a step makes no per-environment Python object.

    Autoreset is Gymnasium's next-step mode: an environment that terminated or truncated is
    reset by the following ``step`` (its action ignored, reward 0, the new episode's first
    observation). ``reset(seed=s)`` seeds environment ``j`` with ``s + j`` (a list gives one
    seed each), like Gymnasium's ``SyncVectorEnv``; environment ``j`` then runs exactly the
    episodes a single ``AvSimEnv`` reset with seed ``s + j`` runs.

    Args:
        task, obs_mode, config: as for ``AvSimEnv``.
        num_envs: how many environments.
        copy: return copies of the observation and result arrays (the default, as Gymnasium's
            vector environments do); ``False`` returns the internal arrays themselves, which
            the next ``step`` overwrites.

    ``info`` has ``events`` (uint8 event bits per environment; see ``avsim.GOAL`` …) and
    Gymnasium's mask ``_events``; ``reset`` adds ``initial_state``.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        task: str = "four-way",
        num_envs: int = 8,
        obs_mode: str = "policy",
        config: Mapping[str, Any] | None = None,
        copy: bool = True,
        render_mode: str | None = None,
    ) -> None:
        keys = _mode_keys(obs_mode)
        if render_mode is not None:
            raise ValueError("the vector environment does not render (render_mode=None)")
        self._sim = VecSim(task, int(num_envs), config_json(config))
        self.num_envs = self._sim.num_envs
        self.obs_mode = obs_mode
        self.copy = copy
        self.render_mode = None
        self.single_observation_space = observation_space(obs_mode)
        self.single_action_space = spaces.Discrete(3)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        n = self.num_envs
        self._policy = (
            np.zeros((n, POLICY_OBS_LEN), dtype=np.float32) if "policy" in keys else None
        )
        self._bev = (
            np.zeros((n, BEV_SIZE, BEV_SIZE, BEV_CHANNELS), dtype=np.uint8)
            if "bev" in keys
            else None
        )
        self._rewards = np.zeros(n, dtype=np.float64)
        self._terminated = np.zeros(n, dtype=np.bool_)
        self._truncated = np.zeros(n, dtype=np.bool_)
        self._events = np.zeros(n, dtype=np.uint8)
        self._initial = np.zeros(n, dtype=np.int64)
        self._all = np.ones(n, dtype=np.bool_)
        self._seeded = False

    @property
    def sim(self) -> VecSim:
        """The native batch (``avsim.VecSim``)."""
        return self._sim

    @property
    def step_limit(self) -> int:
        """Steps of a forward episode before ``truncated``."""
        return self._sim.step_limit

    def reset(
        self,
        *,
        seed: int | Sequence[int] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Resets every environment; ``options={"initial_state": i}`` (one int for all, or
        one per environment) picks the initial states, else each is drawn."""
        n = self.num_envs
        if seed is None:
            seeds = None
            if not self._seeded:
                base = int(self.np_random.integers(2**62))
                seeds = [base + j for j in range(n)]
        elif isinstance(seed, (int, np.integer)):
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
            seeds = [int(seed) + j for j in range(n)]
        else:
            seeds = [int(s) for s in seed]
            if len(seeds) != n:
                raise ValueError(
                    f"seed has {len(seeds)} entries, expected one per environment ({n})"
                )
            self._np_random, self._np_random_seed = seeding.np_random(seeds[0])
        initial = initial_state_option(options)
        if initial is not None:
            if np.ndim(initial) == 0:
                initial = [int(initial)] * n
            else:
                initial = [int(i) for i in initial]
        self._sim.reset(seeds, initial, self._initial, self._policy, self._bev)
        self._seeded = True
        return self._obs(), {
            "initial_state": self._initial.copy(),
            "_initial_state": self._all.copy(),
        }

    def step(
        self, actions: Any
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Steps every environment (int actions, one per environment)."""
        a = np.asarray(actions, dtype=np.int64)
        self._sim.step(
            a.reshape(-1),
            self._rewards,
            self._terminated,
            self._truncated,
            self._events,
            self._policy,
            self._bev,
        )
        if self.copy:
            return (
                self._obs(),
                self._rewards.copy(),
                self._terminated.copy(),
                self._truncated.copy(),
                {"events": self._events.copy(), "_events": self._all.copy()},
            )
        return (
            self._obs(),
            self._rewards,
            self._terminated,
            self._truncated,
            {"events": self._events, "_events": self._all},
        )

    def rule_based_actions(self) -> np.ndarray:
        """The rule-based agent's action for every environment (int64)."""
        out = np.empty(self.num_envs, dtype=np.int64)
        self._sim.rule_based_actions(out)
        return out

    def _obs(self) -> dict[str, np.ndarray]:
        obs: dict[str, np.ndarray] = {}
        if self._policy is not None:
            obs["policy"] = self._policy.copy() if self.copy else self._policy
        if self._bev is not None:
            obs["bev"] = self._bev.copy() if self.copy else self._bev
        return obs
