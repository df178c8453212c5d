#!/usr/bin/env python3
"""Where a `spawn-actors` run spends the machine: a breakdown per process (not part of CI).

Runs `spawn-actors` for a fixed wall-clock time, samples every child of `pids.json` once per
second from /proc (CPU seconds, resident memory), stops the run with SIGINT (the supervisor
stops every child and writes its summary) and prints one JSON object:

- per role (`learner`, `curriculum`, `actor-<i>`): CPU share over the measured window (1.0 =
  one core busy the whole time), peak and last resident set size (MB, VmHWM / VmRSS);
- from the supervisor's `metrics.jsonl` over the same window: environment steps per second,
  SAC updates per second, RND predictor updates per second, forward transitions received,
  manual resets, aborts, replay size.

The first `--warmup` seconds (process start, priming, replay warm-up) are left out of the
rates and CPU shares. Linux only (it reads /proc).

    python3 actor/runtime/scripts/breakdown.py --seconds 240 -- \\
        -n 2 --task four-way --method ours --config deploy/profile-paper.toml \\
        --episodes 100000 --seed 0 --out /tmp/breakdown-run
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import time

TICKS = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        # utime, stime are fields 14 and 15 of stat; after the ")" split they are 11 and 12
        return (int(fields[11]) + int(fields[12])) / TICKS
    except (OSError, IndexError, ValueError):
        return None


def memory_mb(pid):
    out = {}
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                key, _, value = line.partition(":")
                if key in ("VmRSS", "VmHWM"):
                    out[key] = int(value.split()[0]) / 1024
    except OSError:
        pass
    return out


def read_pids(out_dir):
    try:
        with open(os.path.join(out_dir, "pids.json")) as f:
            return {c["role"]: c["pid"] for c in json.load(f)}
    except (OSError, ValueError, KeyError, TypeError):
        return {}


def read_metrics(out_dir):
    lines = []
    try:
        with open(os.path.join(out_dir, "metrics.jsonl")) as f:
            for line in f:
                try:
                    lines.append(json.loads(line))
                except ValueError:
                    pass
    except OSError:
        pass
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=240.0, help="measured wall-clock")
    ap.add_argument("--warmup", type=float, default=60.0, help="seconds left out at the start")
    ap.add_argument("--bin", default="target/release/spawn-actors")
    ap.add_argument("args", nargs=argparse.REMAINDER, help="-- then spawn-actors' arguments")
    a = ap.parse_args()
    args = a.args[1:] if a.args[:1] == ["--"] else a.args
    if "--out" not in args:
        sys.exit("breakdown: pass --out DIR among spawn-actors' arguments")
    out_dir = args[args.index("--out") + 1]

    child = subprocess.Popen([a.bin, *args, "--json"], stdout=subprocess.PIPE)
    start = time.monotonic()
    first, last, peak = {}, {}, {}
    while time.monotonic() - start < a.warmup + a.seconds and child.poll() is None:
        time.sleep(1.0)
        now = time.monotonic() - start
        for role, pid in read_pids(out_dir).items():
            cpu = cpu_seconds(pid)
            if cpu is None:
                continue
            mem = memory_mb(pid)
            if now >= a.warmup and role not in first:
                first[role] = (now, cpu, pid)
            if role in first and first[role][2] == pid:
                last[role] = (now, cpu, mem)
            peak[role] = max(peak.get(role, 0.0), mem.get("VmHWM", 0.0))
    stopped_early = child.poll() is not None
    if not stopped_early:
        child.send_signal(signal.SIGINT)
    try:
        child.wait(timeout=120)
    except subprocess.TimeoutExpired:
        child.kill()

    procs = {}
    for role, (t0, c0, _) in first.items():
        t1, c1, mem = last[role]
        procs[role] = {
            "cpu_share": round((c1 - c0) / (t1 - t0), 3) if t1 > t0 else None,
            "rss_mb": round(mem.get("VmRSS", 0.0), 1),
            "peak_rss_mb": round(peak.get(role, 0.0), 1),
        }
    metrics = [m for m in read_metrics(out_dir) if m.get("t_s", 0.0) >= a.warmup]
    rates = {}
    if len(metrics) >= 2:
        m0, m1 = metrics[0], metrics[-1]
        dt = m1["t_s"] - m0["t_s"]
        for key in ("env_steps", "updates", "predictor_updates", "received"):
            rates[f"{key}_per_s"] = round((m1.get(key, 0) - m0.get(key, 0)) / dt, 2)
        for key in ("episodes", "manual_resets", "aborts", "replay_len"):
            rates[key] = m1.get(key, 0)
        rates["window_s"] = round(dt, 1)
    json.dump(
        {
            "command": ["spawn-actors", *args],
            "measured_s": a.seconds,
            "warmup_s": a.warmup,
            "run_ended_before_the_window": stopped_early,
            "processes": procs,
            "rates": rates,
        },
        sys.stdout,
        indent=1,
    )
    print()


if __name__ == "__main__":
    main()
