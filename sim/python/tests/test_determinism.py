"""Same seed, same trajectory: Python through Gymnasium against the Rust `sim drive` loop of
the same build (a digest both sides compute independently)."""

from __future__ import annotations

import json
import subprocess

import gymnasium as gym
import pytest

import avsim
from conftest import sim_binary

EPISODES = 3
SEED = 17


def python_digest(task: str, episodes: int, seed: int) -> tuple[int, int]:
    """`sim drive --agent rule-based` re-driven through gymnasium.make: episode k from
    initial state k % n, the k-th reset of the seed stream."""
    env = gym.make(avsim.ENV_IDS[task])
    n = env.unwrapped.num_initial_states
    digest = avsim.TrajectoryDigest()
    steps = 0
    for k in range(episodes):
        env.reset(seed=seed if k == 0 else None, options={"initial_state": k % n})
        while True:
            action = env.unwrapped.rule_based_action()
            obs, reward, terminated, truncated, info = env.step(action)
            digest.push(action, reward, info["events"], terminated, truncated, obs["policy"])
            steps += 1
            if terminated or truncated:
                break
    return digest.value, steps


def test_python_digest_is_fnv1a() -> None:
    d = avsim.TrajectoryDigest()
    assert d.value == 0xCBF29CE484222325
    d.update(b"a")
    assert d.value == 0xAF63DC4C8601EC8C


def test_gymnasium_trajectory_matches_rust_drive_loop(task: str) -> None:
    digest, steps = python_digest(task, EPISODES, SEED)
    rust = avsim.drive(task, "rule-based", EPISODES, SEED)
    assert rust["steps"] == steps
    assert rust["digest"] == digest


def test_gymnasium_trajectory_matches_sim_drive_command() -> None:
    binary = sim_binary()
    if binary is None:
        pytest.skip("no built `sim` command (cargo build -p sim, or set AVSIM_SIM_BIN)")
    for task in ("four-way", "roundabout"):
        out = subprocess.run(
            [str(binary), "drive", "--task", task, "--agent", "rule-based",
             "--episodes", str(EPISODES), "--seed", str(SEED), "--json"],
            check=True, capture_output=True, text=True, timeout=300,
        )
        report = json.loads(out.stdout)
        digest, steps = python_digest(task, EPISODES, SEED)
        assert report["avg_steps"] * EPISODES == pytest.approx(steps)
        assert int(report["digest"], 16) == digest, task


def test_another_seed_gives_another_trajectory() -> None:
    a, _ = python_digest("four-way", 1, SEED)
    b, _ = python_digest("four-way", 1, SEED)
    c, _ = python_digest("four-way", 1, SEED + 1)
    assert a == b and a != c


def test_seeded_reset_then_unseeded_resets_repeat() -> None:
    env = gym.make("avsim/ThreeWay-v0")
    first = [env.reset(seed=5)[1]] + [env.reset()[1] for _ in range(4)]
    again = [env.reset(seed=5)[1]] + [env.reset()[1] for _ in range(4)]
    assert first == again
    seeds = [info["episode_seed"] for info in first]
    assert seeds == [avsim.mix_seed([5, k]) for k in range(5)]
    assert len({info["initial_state"] for info in first}) > 1
