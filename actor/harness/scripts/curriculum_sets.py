#!/usr/bin/env python3
"""What the informative curriculum chose, run by run.

    python3 actor/harness/scripts/curriculum_sets.py [--lambda1 1.0] [--lambda2 1.7]
        [--non-informative 0,2,4,6] FILE...

FILE is a `reproduce` run file or an `actor local` summary.json of a method with reset
buffers. From the curriculum points (`curves.curriculum`, every `curves.curriculum-every`
episodes: each initial state's calibrated e_i and the set drawn from) and the visits:
- the refreshes at which some e_i lay in [lambda1, lambda2], every non-empty e_i lay below
  the band, or none was in it with some above;
- the median size of the set drawn from, and the start visited most with its share of
  the episodes;
- the median e_i over states and refreshes in the first and the last fifth of the run;
- with --non-informative, the share of episodes started from those states (the ablation),
  and the final evaluation's success rate on the informative starts alone.
"""

import argparse
import json
import statistics


def load(path):
    with open(path) as f:
        d = json.load(f)
    return d.get("detail", d)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lambda1", type=float, default=1.0)
    ap.add_argument("--lambda2", type=float, default=1.7)
    ap.add_argument("--non-informative", default="")
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    non_inf = [int(x) for x in a.non_informative.split(",") if x]
    for path in a.files:
        d = load(path)
        points = d["curves"].get("curriculum", [])
        visits = d.get("visits") or d.get("counters", {}).get("visits")
        if not points:
            print(f"{path}: no curriculum points")
            continue
        inside = below = above = 0
        for p in points:
            es = [e for e in p["e"] if e is not None]
            if any(a.lambda1 <= e <= a.lambda2 for e in es) or len(es) < len(p["e"]):
                inside += 1
            elif all(e < a.lambda1 for e in es):
                below += 1
            else:
                above += 1
        sizes = [len(p["set"]) for p in points]
        fifth = max(1, len(points) // 5)

        def med_e(ps):
            es = [e for p in ps for e in p["e"] if e is not None]
            return statistics.median(es) if es else float("nan")

        top = max(range(len(visits)), key=lambda i: visits[i])
        total = sum(visits)
        line = (
            f"{path}: refreshes {len(points)}: band hit {inside}, all below {below},"
            f" none in it with some above {above}; median set {statistics.median(sizes):g};"
            f" most visited start {top} ({visits[top] / total:.0%} of {total});"
            f" median e_i first/last fifth {med_e(points[:fifth]):.2f} / {med_e(points[-fifth:]):.2f}"
        )
        if non_inf:
            share = sum(visits[i] for i in non_inf if i < len(visits)) / total
            line += f"; non-informative starts {share:.0%}"
            by = d.get("eval", {}).get("by_initial_state") or []
            inf = [b for i, b in enumerate(by) if i not in non_inf]
            if inf and sum(b[0] for b in inf):
                sr = sum(b[1] for b in inf) / sum(b[0] for b in inf)
                line += f"; evaluation SR on the informative starts {sr:.2f}"
        print(line)


if __name__ == "__main__":
    main()
