"""Stable-Baselines3 (DQN or PPO) learning a task from the policy vector (not run in CI).

Prints one JSON object: the greedy policy's success rate, collision rate, time-out rate and
average return over `--eval-episodes` evaluation episodes (initial states in turn, seeds
apart from training's), before and after training, next to random actions and the
rule-based driving agent on the same episodes.

    pip install ./sim/python stable-baselines3
    python sim/python/examples/train_sb3.py --algo ppo --task four-way --steps 300000 --seed 0
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Callable

import gymnasium as gym
import numpy as np

import avsim

Act = Callable[[np.ndarray, gym.Env], int]


def make(task: str) -> gym.Env:
    """The task with its policy vector flattened to a Box (for SB3's MlpPolicy)."""
    return gym.wrappers.FlattenObservation(gym.make(avsim.ENV_IDS[task]))


def evaluate(task: str, act: Act, episodes: int, seed: int) -> dict[str, float]:
    env = make(task)
    n_init = env.unwrapped.num_initial_states
    successes = collisions = timeouts = steps = 0
    total = 0.0
    for ep in range(episodes):
        obs, _ = env.reset(
            seed=seed if ep == 0 else None, options={"initial_state": ep % n_init}
        )
        while True:
            obs, reward, terminated, truncated, info = env.step(act(obs, env))
            total += reward
            steps += 1
            if terminated or truncated:
                successes += info["is_success"]
                collisions += info["collision"]
                timeouts += truncated
                break
    return {
        "success_rate": successes / episodes,
        "collision_rate": collisions / episodes,
        "timeout_rate": timeouts / episodes,
        "avg_return": round(total / episodes, 3),
        "avg_steps": steps / episodes,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--algo", default="ppo", choices=["ppo", "dqn"])
    ap.add_argument("--task", default="four-way", choices=list(avsim.ENV_IDS))
    ap.add_argument("--steps", type=int, default=300_000)
    ap.add_argument("--eval-episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    import torch
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.env_util import make_vec_env

    torch.set_num_threads(1)
    if args.algo == "ppo":
        # 8 environments (SB3's DummyVecEnv), episodes seeded seed .. seed + 7.
        venv = make_vec_env(lambda: make(args.task), n_envs=8, seed=args.seed)
        model = PPO(
            "MlpPolicy",
            venv,
            n_steps=256,
            batch_size=256,
            n_epochs=10,
            learning_rate=3e-4,
            gamma=0.99,
            gae_lambda=0.95,
            ent_coef=0.01,
            policy_kwargs={"net_arch": [128, 128]},
            seed=args.seed,
            device="cpu",
            verbose=0,
        )
    else:
        env = make(args.task)
        env.reset(seed=args.seed)
        model = DQN(
            "MlpPolicy",
            env,
            learning_rate=5e-4,
            buffer_size=100_000,
            learning_starts=2_000,
            batch_size=64,
            gamma=0.99,
            train_freq=4,
            target_update_interval=2_000,
            exploration_fraction=0.3,
            exploration_final_eps=0.05,
            policy_kwargs={"net_arch": [128, 128]},
            seed=args.seed,
            device="cpu",
            verbose=0,
        )
    eval_seed = 1_000_000 + args.seed
    rng = np.random.default_rng(args.seed)

    def greedy(obs: np.ndarray, _env: gym.Env) -> int:
        return int(model.predict(obs, deterministic=True)[0])

    report: dict[str, object] = {
        "algo": args.algo,
        "task": args.task,
        "steps": args.steps,
        "seed": args.seed,
        "eval_episodes": args.eval_episodes,
        "random": evaluate(
            args.task, lambda o, e: int(rng.integers(3)), args.eval_episodes, eval_seed
        ),
        "rule_based": evaluate(
            args.task, lambda o, e: e.unwrapped.rule_based_action(), args.eval_episodes, eval_seed
        ),
        "before": evaluate(args.task, greedy, args.eval_episodes, eval_seed),
    }
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    report["train_seconds"] = round(time.perf_counter() - t0, 1)
    report["after"] = evaluate(args.task, greedy, args.eval_episodes, eval_seed)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
