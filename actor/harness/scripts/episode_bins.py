#!/usr/bin/env python3
"""Training episodes of run files in bins: what the forward policy did, bin by bin.

    python3 actor/harness/scripts/episode_bins.py [--bin 50] [--brief] FILE...

FILE is a `reproduce` run file (results/runs/*.json) or an `actor local` summary.json. Per
bin of training episodes: aborts, forward-phase goals, manual resets (and how many of them
came after an abort, on the rule-based agent's drive), time-outs (the forward phase ran out
of steps: the car stood or crawled), the median forward steps and the median step of the
aborts, and the late aborts (a manual reset within 20 rule-based steps of the hand-over)
with, where the run checked its hand-overs, how many of them were doomed (no driver tried
could reach the goal from the hand-over state: the abort came too late); then the periodic evaluations' success rates, the final one, and the forward-phase
collisions with their median step. `--brief`: one line per run instead (SR, manual resets,
forward-phase collisions and those after an abort, aborts and forward-phase goals in the
first and last 100 episodes, time-outs in episodes 200-399, the lowest periodic evaluation
after the first, RND predictor updates).
"""

import argparse
import json
import statistics


LATE_ABORT_STEPS = 20  # proto::LATE_ABORT_STEPS


def load(path):
    with open(path) as f:
        d = json.load(f)
    detail = d.get("detail", d)
    return detail


def median(xs):
    return int(statistics.median(xs)) if xs else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", type=int, default=50)
    ap.add_argument("--brief", action="store_true")
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    for path in a.files:
        d = load(path)
        eps = d["curves"]["episodes"]
        if a.brief:
            brief(path, d, eps)
            continue
        print(f"{path}: {d.get('task')} {d.get('method')} seed {d.get('seed')}")
        print(
            "  episodes  aborts goals resets (after-abort) timeouts  med-fwd  med-abort-step"
            "  late (doomed)"
        )
        for b in range(0, len(eps), a.bin):
            ch = eps[b : b + a.bin]
            aborts = [e["fwd"] for e in ch if e["abort"]]
            goals = sum(e["goal"] for e in ch)
            resets = sum(e["mr"] for e in ch)
            after = sum(e["mr"] and e["abort"] for e in ch)
            timeouts = sum(1 for e in ch if not (e["abort"] or e["goal"] or e["mr"]))
            fwd = median([e["fwd"] for e in ch])
            late = [e for e in ch if e["abort"] and e["mr"] and e["rst"] <= LATE_ABORT_STEPS]
            checked = [e for e in late if "escapable" in e]
            doomed = sum(not e["escapable"] for e in checked)
            print(
                f"  {b:4d}-{b + len(ch) - 1:<4d} {len(aborts):6d} {goals:5d} {resets:6d}"
                f" {after:13d} {timeouts:8d} {fwd:8d}  {median(aborts) if aborts else '-':>8}"
                f"  {len(late):6d} ({doomed if checked else '-'})"
            )
        evals = [round(e["success_rate"], 2) for e in d["curves"]["evals"]]
        print(f"  evaluation SR every {d['curves']['evals'][0]['episode']} episodes: {evals}")
        print(f"  final SR {d['success_rate']:.2f}, manual resets {d['manual_resets']}")
        crashes = [e["fwd"] for e in eps if e["mr"] and not e["abort"]]
        print(
            f"  forward-phase collisions {len(crashes)}, median step {median(crashes)};"
            f" after an abort {sum(e['mr'] and e['abort'] for e in eps)}"
        )
        checked = [e for e in eps if "escapable" in e]
        if checked:
            doomed = [e for e in checked if not e["escapable"]]
            after = sum(e["mr"] for e in doomed)
            print(
                f"  hand-overs checked {len(checked)}: doomed {len(doomed)}"
                f" ({after} of them ended in a manual reset);"
                f" manual resets after an escapable hand-over"
                f" {sum(e['mr'] for e in checked if e['escapable'])}"
            )


def brief(path, d, eps):
    first, last = eps[:100], eps[-100:]
    fwd_crash = sum(e["mr"] and not e["abort"] and not e["goal"] and e["rst"] == 0 for e in eps)
    after = sum(e["mr"] and e["abort"] for e in eps)
    mid = eps[200:400]
    timeouts = sum(1 for e in mid if not (e["abort"] or e["goal"] or e["mr"]))
    evals = [e["success_rate"] for e in d["curves"]["evals"][1:]]
    print(
        f"{path}: SR {d['success_rate']:.2f} MR {d['manual_resets']}"
        f" (forward collisions {fwd_crash}, after an abort {after});"
        f" aborts {sum(e['abort'] for e in first)} -> {sum(e['abort'] for e in last)},"
        f" goals {sum(e['goal'] for e in first)} -> {sum(e['goal'] for e in last)}"
        f" (first -> last 100); time-outs 200-399 {timeouts};"
        f" lowest evaluation {min(evals) if evals else float('nan'):.2f};"
        f" predictor updates {d.get('rnd_updates', '-')}"
    )


if __name__ == "__main__":
    main()
