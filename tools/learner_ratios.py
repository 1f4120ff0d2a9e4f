#!/usr/bin/env python3
"""Ratios of one learner benchmark sitting (tools/learner_sitting.sh output, JSON lines).

Rows are (preset, threads); each measure is the mean over the sitting's rounds. burn's and
torch's lines carry the same measure names (critic_updates_per_s, rl_train_ms,
critic_gflop_per_s, ...), so a ratio is burn / torch for rates and torch / burn for times.
Usage: python3 tools/learner_ratios.py sitting.jsonl [--peak GFLOPS_PER_CORE]
"""
import argparse
import collections
import json
import statistics


def main():
    p = argparse.ArgumentParser()
    p.add_argument("sitting")
    p.add_argument("--peak", type=float, default=None,
                   help="FP32 peak of one core in GFLOP/s (dgn bench peak), for the efficiency column")
    a = p.parse_args()
    runs = collections.defaultdict(list)
    for line in open(a.sitting):
        line = line.strip()
        if not line.startswith("{"):
            continue
        r = json.loads(line)
        who = "torch" if r["framework"].startswith("torch") else f"burn-{r['learner']}"
        runs[(r["preset"], r["threads"], who)].append(r)
    mean = lambda rs, k: statistics.mean(r[k] for r in rs)
    print("| preset, threads | critic updates/s: fused / burn ref / torch | **fused ÷ torch** | "
          "rl_train ms: fused / burn ref / torch | **torch ÷ fused** | fused GEMM GFLOP/s"
          + (" | % of peak" if a.peak else "") + " |")
    print("|---|---|---|---|---|---|" + ("---|" if a.peak else ""))
    for preset, threads in sorted({(k[0], k[1]) for k in runs}, key=lambda x: (x[0] != "cpu", x[1])):
        f, b, t = (runs.get((preset, threads, w), []) for w in ("burn-fused", "burn-burn", "torch"))
        if not (f and t):
            continue
        cu = [mean(x, "critic_updates_per_s") if x else float("nan") for x in (f, b, t)]
        rl = [mean(x, "rl_train_ms") if x else float("nan") for x in (f, b, t)]
        gf = mean(f, "critic_gflop_per_s")
        row = (f"| {preset}, {threads} | {cu[0]:.1f} / {cu[1]:.1f} / {cu[2]:.1f} | **{cu[0] / cu[2]:.2f}×** | "
               f"{rl[0]:.0f} / {rl[1]:.0f} / {rl[2]:.0f} | **{rl[2] / rl[0]:.2f}×** | {gf:.0f}")
        if a.peak:
            row += f" | {100 * gf / (a.peak * threads):.0f} %"
        print(row + " |")


if __name__ == "__main__":
    main()
