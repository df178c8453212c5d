"""Type stubs of the native module ``avsim._avsim`` (the Rust ``sim`` crate via PyO3)."""

from typing import Optional, Sequence, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "ARRIVED",
    "BEV_CHANNELS",
    "BEV_SIZE",
    "CENTRE_LINE",
    "COLLISION",
    "DYNAMICS_VERSION",
    "EpisodeOver",
    "GOAL",
    "POLICY_OBS_LEN",
    "Sim",
    "TIMEOUT",
    "UNSAFE_DISTANCE",
    "VecSim",
    "drive",
    "mix_seed",
    "tasks",
]

POLICY_OBS_LEN: int
BEV_SIZE: int
BEV_CHANNELS: int
DYNAMICS_VERSION: int
GOAL: int
COLLISION: int
UNSAFE_DISTANCE: int
CENTRE_LINE: int
TIMEOUT: int
ARRIVED: int

class EpisodeOver(RuntimeError):
    """``step`` after the episode (or return drive) ended."""

def tasks() -> list[str]:
    """The five task names, in the paper's order."""

def mix_seed(parts: Sequence[int]) -> int:
    """Mixes u64 words into one seed (``mix_seed([base, k])`` is episode ``k``'s seed)."""

def drive(
    task: str,
    agent: str = "rule-based",
    episodes: int = 1,
    seed: int = 0,
    config: Optional[str] = None,
) -> dict[str, object]:
    """``sim drive``'s loop in Rust: outcome counts, ``steps`` and the trajectory ``digest``."""

@final
class Sim:
    """One environment of one task (the engine behind ``avsim.AvSimEnv``)."""

    def __new__(cls, task: str, config: Optional[str] = None) -> Sim:
        """``config``: a JSON object of ``EnvConfig`` kebab-case keys; raises ``ValueError``
        for an unknown task or key."""
    @property
    def task(self) -> str: ...
    @property
    def step_limit(self) -> int: ...
    @property
    def num_initial_states(self) -> int: ...
    @property
    def phase(self) -> str:
        """``forward``, ``to-goal`` or ``return``."""
    @property
    def initial_state(self) -> int: ...
    @property
    def steps_in_phase(self) -> int: ...
    @property
    def over(self) -> bool: ...
    @property
    def ego_speed(self) -> float: ...
    @property
    def ego_pose(self) -> tuple[float, float, float]: ...
    def reset(
        self, seed: Optional[int] = None, initial_state: Optional[int] = None
    ) -> tuple[int, int]:
        """Teleport; returns ``(initial_state, episode_seed)``."""
    def observe(
        self, policy: bool, bev: bool
    ) -> tuple[Optional[npt.NDArray[np.float32]], Optional[npt.NDArray[np.uint8]]]: ...
    def step(
        self, action: int | np.integer, policy: bool, bev: bool
    ) -> tuple[
        Optional[npt.NDArray[np.float32]],
        Optional[npt.NDArray[np.uint8]],
        float,
        int,
        bool,
        bool,
    ]:
        """``(policy, bev, reward, event_bits, terminated, truncated)``; raises
        ``EpisodeOver`` after the end, ``ValueError`` for an action outside 0..3."""
    def rule_based_action(self) -> int: ...
    def continue_to_goal(self) -> None: ...
    def begin_return(self, initial_state: int) -> None: ...
    def begin_episode(self, initial_state: int, seed: Optional[int] = None) -> int: ...
    def render(self, map_px: int = 480, bev_scale: int = 3) -> npt.NDArray[np.uint8]: ...
    def state_digest(self) -> int: ...

@final
class VecSim:
    """``num_envs`` environments stepped in one call, GIL released, into caller arrays."""

    def __new__(cls, task: str, num_envs: int, config: Optional[str] = None) -> VecSim: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def task(self) -> str: ...
    @property
    def step_limit(self) -> int: ...
    @property
    def num_initial_states(self) -> int: ...
    def reset(
        self,
        seeds: Optional[Sequence[int]],
        initial_states: Optional[Sequence[int]],
        initial_out: npt.NDArray[np.int64],
        policy: Optional[npt.NDArray[np.float32]] = None,
        bev: Optional[npt.NDArray[np.uint8]] = None,
    ) -> None: ...
    def step(
        self,
        actions: npt.NDArray[np.int64],
        rewards: npt.NDArray[np.float64],
        terminated: npt.NDArray[np.bool_],
        truncated: npt.NDArray[np.bool_],
        events: npt.NDArray[np.uint8],
        policy: Optional[npt.NDArray[np.float32]] = None,
        bev: Optional[npt.NDArray[np.uint8]] = None,
    ) -> None: ...
    def rule_based_actions(self, out: npt.NDArray[np.int64]) -> None: ...
    def state_digests(self) -> list[int]: ...
