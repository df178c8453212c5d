"""Steps per second from Python (not run in CI): a single environment from
`gymnasium.make` (its default wrappers on), with the policy vector and with the BEV too; the
vector environment of 8; and, when installed, highway-env's `intersection-v0` in the same
sitting. One thread; each figure is the median of `--repeats` timed runs, as steps per
wall-clock second and, for a machine shared with other work, steps per second of this
process's CPU time (`time.process_time`).

    pip install ./sim/python highway-env
    python sim/python/examples/bench.py --repeats 5 --json

A step here is one policy step: action in, observation, reward and info out. Episodes that
end are reset inside the timed loop, as in training. The action pattern is the `sim bench`
one (go, go, crawl, go, stop, go, go).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from typing import Callable

import gymnasium as gym
import numpy as np

import avsim

PATTERN = [0, 0, 1, 0, 2, 0, 0]


class Timer:
    """Wall-clock and process CPU time of a block."""

    def __enter__(self) -> "Timer":
        self.wall0, self.cpu0 = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc: object) -> None:
        self.wall = time.perf_counter() - self.wall0
        self.cpu = time.process_time() - self.cpu0

    def rates(self, steps: int) -> tuple[float, float]:
        return steps / self.wall, steps / max(self.cpu, 1e-9)


def time_single(env_id: str, steps: int, **kwargs: object) -> tuple[float, float]:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    for k in range(200):  # warm-up
        _, _, term, trunc, _ = env.step(PATTERN[k % 7])
        if term or trunc:
            env.reset()
    with Timer() as t:
        for k in range(steps):
            _, _, term, trunc, _ = env.step(PATTERN[k % 7])
            if term or trunc:
                env.reset()
    return t.rates(steps)


def time_vector(
    env_id: str, num_envs: int, batches: int, **kwargs: object
) -> tuple[float, float]:
    envs = gym.make_vec(env_id, num_envs=num_envs, **kwargs)
    envs.reset(seed=0)
    actions = [np.full(num_envs, a, dtype=np.int64) for a in PATTERN]
    for k in range(100):
        envs.step(actions[k % 7])
    with Timer() as t:
        for k in range(batches):
            envs.step(actions[k % 7])
    return t.rates(batches * num_envs)


def time_highway(steps: int) -> tuple[float, float]:
    import highway_env  # noqa: F401  (registers intersection-v0)

    env = gym.make("intersection-v0")
    env.reset(seed=0)
    n_actions = env.action_space.n
    with Timer() as t:
        for k in range(steps):
            _, _, term, trunc, _ = env.step(k % n_actions)
            if term or trunc:
                env.reset()
    return t.rates(steps)


def median_of(repeats: int, run: Callable[[], tuple[float, float]]) -> dict[str, object]:
    runs = [run() for _ in range(repeats)]
    wall = [r[0] for r in runs]
    cpu = [r[1] for r in runs]
    return {
        "median": round(statistics.median(wall), 1),
        "runs": [round(r, 1) for r in wall],
        "median_cpu": round(statistics.median(cpu), 1),
        "runs_cpu": [round(r, 1) for r in cpu],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="four-way", choices=list(avsim.ENV_IDS))
    ap.add_argument("--steps", type=int, default=100_000, help="single-env steps per run")
    ap.add_argument("--bev-steps", type=int, default=20_000)
    ap.add_argument("--batches", type=int, default=40_000, help="vector-env steps per run")
    ap.add_argument("--highway-steps", type=int, default=30)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-highway", action="store_true")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()
    env_id = avsim.ENV_IDS[args.task]
    r = args.repeats
    out: dict[str, object] = {
        "task": args.task,
        "python": platform.python_version(),
        "load_average_before": os.getloadavg()[0],
        "single_policy": median_of(r, lambda: time_single(env_id, args.steps)),
        "single_bev": median_of(r, lambda: time_single(env_id, args.bev_steps, obs_mode="both")),
        "vector8_policy": median_of(r, lambda: time_vector(env_id, 8, args.batches)),
        "vector8_bev": median_of(
            r, lambda: time_vector(env_id, 8, args.batches // 20, obs_mode="both")
        ),
    }
    if not args.no_highway:
        try:
            out["highway_intersection"] = median_of(r, lambda: time_highway(args.highway_steps))
            single = out["single_policy"]
            highway = out["highway_intersection"]
            out["ratio_single_policy_vs_highway"] = round(single["median"] / highway["median"])
            out["ratio_single_policy_vs_highway_cpu"] = round(
                single["median_cpu"] / highway["median_cpu"]
            )
        except ImportError:
            out["highway_intersection"] = "highway-env not installed"
    out["load_average_after"] = os.getloadavg()[0]
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k}: {v}")


if __name__ == "__main__":
    main()
