#!/usr/bin/env python3
"""PyTorch side of `learner-bench`: the same shapes, batches and optimiser steps, on CPU.

Not part of CI. Run it beside the Rust benchmark in one sitting, on one machine:

    python3 learner/scripts/torch_bench.py --json
    cargo run --release -p learner --bin learner-bench -- --json

Both print {"statistic": "median", "table1": {...}, "cpu": {...}} with the same keys for the
figures they share:
- sac_updates_per_s_t1 / _t2: one discrete-SAC gradient step (obs 128 -> hidden -> hidden -> 3
  for the actor and two critics, target critics, exact expectation over the 3 actions, Adam on
  all online parameters, Polyak tau 0.005), batch sampled from a 50 000-transition buffer;
  torch.set_num_threads(1) / (2).
- policy_infer_us_b1: actor forward + softmax on one observation (no grad).
- rnd_updates_per_s: one RND predictor step on BEV batches (84 x 84 x C; conv 32@8/4, conv
  64@4/4, conv 32@3/1, linear 512, linear 256; MSE to the frozen target's features; Adam),
  with the target's features cached per stored state as the Rust predictor does
  ("targets cached"), and rnd_updates_per_s_recomputed with the target run on every batch.
"""

import argparse
import json
import statistics
import time

import torch
import torch.nn as nn

SHAPES = {
    # as learner::bench::SHAPES (deploy/profile-paper.toml and deploy/profile-cpu.toml)
    "table1": {"hidden": 512, "batch": 256, "rnd_batch": 256, "rnd_threads": 2},
    "cpu": {"hidden": 128, "batch": 64, "rnd_batch": 64, "rnd_threads": 1},
}
OBS, ACTIONS, CAPACITY = 128, 3, 50_000
GAMMA, TAU, ALPHA, LR = 0.99, 0.005, 0.4, 1e-3


def mlp(hidden):
    return nn.Sequential(
        nn.Linear(OBS, hidden), nn.ReLU(),
        nn.Linear(hidden, hidden), nn.ReLU(),
        nn.Linear(hidden, ACTIONS),
    )


class Sac:
    def __init__(self, hidden, batch, gen):
        self.actor, self.q1, self.q2 = mlp(hidden), mlp(hidden), mlp(hidden)
        self.t1, self.t2 = mlp(hidden), mlp(hidden)
        self.t1.load_state_dict(self.q1.state_dict())
        self.t2.load_state_dict(self.q2.state_dict())
        for p in list(self.t1.parameters()) + list(self.t2.parameters()):
            p.requires_grad_(False)
        params = [*self.actor.parameters(), *self.q1.parameters(), *self.q2.parameters()]
        self.opt = torch.optim.Adam(params, lr=LR, eps=1e-8)
        self.batch = batch
        self.gen = gen
        self.obs = torch.rand(CAPACITY, OBS, generator=gen) * 2 - 1
        self.next = torch.rand(CAPACITY, OBS, generator=gen) * 2 - 1
        self.act = torch.randint(0, ACTIONS, (CAPACITY,), generator=gen)
        self.rew = torch.rand(CAPACITY, generator=gen) * 2 - 1
        self.done = (torch.rand(CAPACITY, generator=gen) < 0.01).float()

    def step(self):
        i = torch.randint(0, CAPACITY, (self.batch,), generator=self.gen)
        s, a, r, d, s2 = self.obs[i], self.act[i], self.rew[i], self.done[i], self.next[i]
        with torch.no_grad():
            logits2 = self.actor(s2)
            p2, logp2 = logits2.softmax(-1), logits2.log_softmax(-1)
            qmin2 = torch.min(self.t1(s2), self.t2(s2))
            y = r + GAMMA * (1 - d) * (p2 * (qmin2 - ALPHA * logp2)).sum(-1)
        q1, q2 = self.q1(s), self.q2(s)
        qa1 = q1.gather(1, a[:, None]).squeeze(1)
        qa2 = q2.gather(1, a[:, None]).squeeze(1)
        critic = 0.5 * ((qa1 - y) ** 2).mean() + 0.5 * ((qa2 - y) ** 2).mean()
        logits = self.actor(s)
        p, logp = logits.softmax(-1), logits.log_softmax(-1)
        qmin = torch.min(q1, q2).detach()
        actor = (p * (ALPHA * logp - qmin)).sum(-1).mean()
        self.opt.zero_grad(set_to_none=True)
        (critic + actor).backward()
        self.opt.step()
        with torch.no_grad():
            for net, tgt in ((self.q1, self.t1), (self.q2, self.t2)):
                for p_on, p_tg in zip(net.parameters(), tgt.parameters()):
                    p_tg.lerp_(p_on, TAU)


def rnd_net(channels):
    return nn.Sequential(
        nn.Conv2d(channels, 32, 8, 4), nn.ReLU(),
        nn.Conv2d(32, 64, 4, 4), nn.ReLU(),
        nn.Conv2d(64, 32, 3, 1), nn.ReLU(),
        nn.Flatten(),
        nn.Linear(288, 512), nn.ReLU(),
        nn.Linear(512, 256),
    )


def rates(fn, reps, per_rep):
    fn()
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for _ in range(per_rep):
            fn()
        out.append(per_rep / (time.perf_counter() - t0))
    return statistics.median(out)


def measure(shape, reps, updates, channels):
    gen = torch.Generator().manual_seed(42)
    out = {"shapes": shape}
    for threads in (1, 2):
        torch.set_num_threads(threads)
        sac = Sac(shape["hidden"], shape["batch"], gen)
        out[f"sac_updates_per_s_t{threads}"] = rates(sac.step, reps, updates)
    torch.set_num_threads(1)
    x = torch.rand(1, OBS, generator=gen) * 2 - 1
    with torch.no_grad():
        calls = 2000
        lat = []
        for _ in range(reps):
            t0 = time.perf_counter()
            for _ in range(calls):
                sac.actor(x).softmax(-1)
            lat.append((time.perf_counter() - t0) * 1e6 / calls)
    out["policy_infer_us_b1"] = statistics.median(lat)

    torch.set_num_threads(shape["rnd_threads"])
    target, predictor = rnd_net(channels), rnd_net(channels)
    for p in target.parameters():
        p.requires_grad_(False)
    opt = torch.optim.Adam(predictor.parameters(), lr=1e-4)
    states = (torch.rand(1024, channels, 84, 84, generator=gen) < 0.3).float()
    with torch.no_grad():
        cached = target(states)
    b = shape["rnd_batch"]

    def rnd_step(recompute):
        i = torch.randint(0, 1024, (b,), generator=gen)
        x = states[i]
        if recompute:
            with torch.no_grad():
                f = target(x)
        else:
            f = cached[i]
        loss = ((predictor(x) - f) ** 2).sum(-1).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()

    out["rnd_updates_per_s"] = rates(lambda: rnd_step(False), reps, 4)
    out["rnd_updates_per_s_recomputed"] = rates(lambda: rnd_step(True), reps, 4)
    out["rnd_bev_channels"] = channels
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--profile", choices=sorted(SHAPES))
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--updates", type=int, default=10)
    ap.add_argument("--bev-channels", type=int, default=4)
    a = ap.parse_args()
    report = {"statistic": "median", "torch": torch.__version__}
    for name, shape in SHAPES.items():
        if a.profile in (None, name):
            report[name] = measure(shape, a.reps, a.updates, a.bev_channels)
    if a.json:
        print(json.dumps(report))
    else:
        for name, r in report.items():
            print(name, r)


if __name__ == "__main__":
    main()
