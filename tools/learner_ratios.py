#!/usr/bin/env python3
"""Ratios of one learner benchmark sitting (tools/learner_sitting.sh output, JSON lines).

Rows are (preset, threads). Rates and times are the mean over the sitting's rounds; each ratio is
taken within a round (the k-th fused line against the k-th torch line of that row, run back to
back) and given as the mean with the per-round range. burn's and torch's lines carry the same
measure names (critic_updates_per_s, rl_train_ms, critic_gflop_per_s, ...), so a ratio is
burn / torch for rates and torch / burn for times.
The efficiency column divides the fused learner's GEMM GFLOP/s by the FP32 peak that
`dgn bench peak --json` measured in the same sitting (its line in the file; 1-thread peak for
1-thread rows, the all-thread peak for the others).
Usage: python3 tools/learner_ratios.py sitting.jsonl
"""
import argparse
import collections
import json
import statistics


def main():
    p = argparse.ArgumentParser()
    p.add_argument("sitting")
    a = p.parse_args()
    runs = collections.defaultdict(list)
    peaks = []
    for line in open(a.sitting):
        line = line.strip()
        if not line.startswith("{"):
            continue
        r = json.loads(line)
        if "isa" in r:
            peaks.append(r)
            continue
        who = "torch" if r["framework"].startswith("torch") else f"burn-{r['learner']}"
        runs[(r["preset"], r["threads"], who)].append(r)
    mean = lambda rs, k: statistics.mean(r[k] for r in rs)
    if peaks:
        pk = peaks[-1]
        print(f"FP32 peak ({pk['isa']} FMA loop): {pk['fma_gflop_per_s_1']:.0f} GFLOP/s on 1 thread, "
              f"{pk['fma_gflop_per_s_all']:.0f} on {pk['threads']}; 1024³ gemm {pk['gemm_1024_gflop_per_s_1']:.0f} on 1\n")
    print("| preset, threads | critic updates/s: fused / burn ref / torch | **fused ÷ torch** | "
          "rl_train ms: fused / burn ref / torch | **torch ÷ fused** | fused GEMM GFLOP/s"
          + (" | % of FP32 peak" if peaks else "") + " |")
    print("|---|---|---|---|---|---|" + ("---|" if peaks else ""))
    for preset, threads in sorted({(k[0], k[1]) for k in runs}, key=lambda x: (x[0] != "cpu", x[1])):
        f, b, t = (runs.get((preset, threads, w), []) for w in ("burn-fused", "burn-burn", "torch"))
        if not (f and t):
            continue
        cu = [mean(x, "critic_updates_per_s") if x else float("nan") for x in (f, b, t)]
        rl = [mean(x, "rl_train_ms") if x else float("nan") for x in (f, b, t)]
        gf = mean(f, "critic_gflop_per_s")

        def ratio(key, rate):
            rs = [(x[key] / y[key]) if rate else (y[key] / x[key]) for x, y in zip(f, t)]
            lo, hi = min(rs), max(rs)
            span = f" ({lo:.2f}–{hi:.2f})" if len(rs) > 1 else ""
            return f"**{statistics.mean(rs):.2f}×**{span}"

        row = (f"| {preset}, {threads} | {cu[0]:.1f} / {cu[1]:.1f} / {cu[2]:.1f} | {ratio('critic_updates_per_s', True)} | "
               f"{rl[0]:.0f} / {rl[1]:.0f} / {rl[2]:.0f} | {ratio('rl_train_ms', False)} | {gf:.0f}")
        if peaks:
            peak = pk["fma_gflop_per_s_1"] if threads == 1 else pk["fma_gflop_per_s_all"]
            row += f" | {100 * gf / peak:.0f} %"
        print(row + " |")


if __name__ == "__main__":
    main()
