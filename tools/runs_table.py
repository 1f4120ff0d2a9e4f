#!/usr/bin/env python3
"""Markdown table of a sweep's runs, one row per (curve, seed), success % at every evaluation
(docs/RESULTS.md's per-seed tables). Finished runs come from the published copy (DONE); with
--live, runs still in flight are read from the live sweep directory and marked `running`.

    python3 tools/runs_table.py docs/sweeps/fig3_cpu [--live /work/sweeps/fig3_cpu]
"""
import argparse
import csv
import json
import os


def evals(path):
    with open(path) as f:
        return {int(r["step"]): round(100 * float(r["success_rate"])) for r in csv.DictReader(f)}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("sweep")
    p.add_argument("--live")
    a = p.parse_args()
    m = json.load(open(os.path.join(a.sweep, "manifest.json")))
    rows, steps = [], set()
    labels = []
    for r in m["runs"]:
        if r["label"] not in labels:
            labels.append(r["label"])
    for r in sorted(m["runs"], key=lambda r: (r.get("panel", r["task"]), labels.index(r["label"]), r["seed"])):
        done = os.path.normpath(os.path.join(a.sweep, r["dir"]))
        live = os.path.normpath(os.path.join(a.live, r["dir"])) if a.live else None
        if os.path.isfile(os.path.join(done, "DONE")):
            state, vals = "done", evals(os.path.join(done, "eval.csv"))
        elif live and os.path.isfile(os.path.join(live, "eval.csv")):
            vals = evals(os.path.join(live, "eval.csv"))
            state = f"running (evaluated to {max(vals) / 1000:g}k)" if vals else "running"
        else:
            continue
        steps |= set(vals)
        panel = r.get("panel", r["task"])
        curve = r["label"] if panel == r["task"] else f"{r['label']} [{panel}]"
        rows.append((curve, r["seed"], state, vals))
    steps = sorted(steps)
    head = " | ".join(f"{s / 1000:g}k" for s in steps)
    print(f"| curve | seed | state | {head} |")
    print("|---|---|---|" + "---|" * len(steps))
    for curve, seed, state, vals in rows:
        cells = " | ".join(str(vals[s]) if s in vals else "" for s in steps)
        print(f"| {curve} | {seed} | {state} | {cells} |")


main()
