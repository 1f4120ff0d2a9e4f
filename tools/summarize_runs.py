#!/usr/bin/env python3
"""Markdown summary of `dgn train` run directories (docs/RESULTS.md): the eval curve side by side,
the first step at which each run reached a success threshold, and training-episode counts.

    python tools/summarize_runs.py runs/lift_dgn_s1 runs/lift_rlpd_s1 [--threshold 0.8]
"""
import argparse
import csv
import os


def read(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("runs", nargs="+")
    p.add_argument("--threshold", type=float, default=0.8)
    a = p.parse_args()
    evals = {r: read(os.path.join(r, "eval.csv")) for r in a.runs}
    trains = {r: read(os.path.join(r, "train.csv")) for r in a.runs}
    names = [os.path.basename(r.rstrip("/")) for r in a.runs]
    steps = sorted({int(e["step"]) for r in a.runs for e in evals[r]})
    print("| env step | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for s in steps:
        cells = []
        for r in a.runs:
            row = next((e for e in evals[r] if int(e["step"]) == s), None)
            cells.append(f"{100 * float(row['success_rate']):.0f} %" if row else "")
        print(f"| {s} | " + " | ".join(cells) + " |")
    print()
    print(f"| run | last step | train episodes | train successes | first train success at | "
          f"first eval ≥ {a.threshold:.0%} at | wall then (s) | wall (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for r, n in zip(a.runs, names):
        t = trains[r]
        succ = [row for row in t if row["success"] == "1"]
        reach = next((e["step"] for e in evals[r] if float(e["success_rate"]) >= a.threshold), "not reached")
        last = t[-1] if t else {}
        # The wall clock of the last training episode that ended before that evaluation.
        before = [row for row in t if reach != "not reached" and int(row["step"]) <= int(reach)]
        wall_then = before[-1]["wall_s"] if before else "—"
        print(f"| {n} | {last.get('step', 0)} | {len(t)} | {len(succ)} | "
              f"{succ[0]['step'] if succ else '—'} | {reach} | {wall_then} | {last.get('wall_s', '')} |")


if __name__ == "__main__":
    main()
