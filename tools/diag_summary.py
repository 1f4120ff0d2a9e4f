#!/usr/bin/env python3
"""Summarises the diag.csv of IQL and RFT runs (see dgn-core/src/diagnostics.rs) as Markdown.

    tools/diag_summary.py RUN_DIR [RUN_DIR ...]

IQL: for chosen offline updates and online updates, per action dimension, the median log σ on
the demo states, the share pinned at the lower clamp and the count of saturated means
(|μ| ≥ 1 − 1e-6), with the update's mean advantage and AWR weight. RFT: the dynamic ratio, the
BC term 0.1·ratio·MSE and the critic term of the actor loss, averaged over windows of updates.
Standard library only.
"""
import csv
import os
import sys
from collections import defaultdict

OFFLINE_AT = [0, 500, 1000, 5000, 10000, 25000]
ONLINE_AT = [0, 1, 2, 5, 10, 25, 50, 99, 250, 500, 1000, 2000, 5000, 10000, 15000]
RFT_WINDOWS = [(0, 10), (10, 100), (100, 1000), (1000, 5000), (5000, 15000)]


def load(run):
    rows = defaultdict(dict)  # (phase, update) -> {metric: value}
    steps = {}
    with open(os.path.join(run, "diag.csv")) as f:
        for r in csv.DictReader(f):
            key = (r["phase"], int(r["update"]))
            rows[key][r["metric"]] = float(r["value"])
            steps[key] = int(r["step"])
    return rows, steps


def dims(values):
    return sorted({int(k.rsplit("_", 1)[1]) for k in values if k.startswith("log_std_q50_")})


def iql_table(run, rows, steps):
    some = next(iter(rows.values()))
    ds = dims(some)
    head = ["phase", "update", "env step"]
    head += [f"log σ med d{d}" for d in ds] + ["pinned (mean over d)", "pinned gripper", "|μ|≥1−1e-6 (sum)"]
    head += ["adv mean", "AWR weight mean"]
    print(f"\n#### {run}\n")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for phase, at in (("offline", OFFLINE_AT), ("online", ONLINE_AT)):
        for u in at:
            v = rows.get((phase, u))
            if v is None or "log_std_q50_0" not in v:
                continue
            med = [f"{v[f'log_std_q50_{d}']:.2f}" for d in ds]
            pinned = sum(v[f"log_std_pinned_{d}"] for d in ds) / len(ds)
            grip = v[f"log_std_pinned_{ds[-1]}"]
            sat = sum(v[f"mu_saturated_{d}"] for d in ds)
            adv = f"{v['adv_mean']:.3g}" if "adv_mean" in v else ""
            w = f"{v['weight_mean']:.3g}" if "weight_mean" in v else ""
            cells = [phase, str(u), str(steps[(phase, u)])] + med
            cells += [f"{pinned:.3f}", f"{grip:.3f}", f"{sat:.0f}", adv, w]
            print("| " + " | ".join(cells) + " |")


def rft_table(run, rows):
    print(f"\n#### {run}\n")
    head = ["online updates", "ratio", "BC MSE", "BC term 0.1·ratio·MSE", "critic term", "actor loss"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for lo, hi in RFT_WINDOWS:
        sel = [v for (p, u), v in rows.items() if p == "online" and lo <= u < hi and "ratio" in v]
        if not sel:
            continue
        mean = lambda k: sum(v[k] for v in sel) / len(sel)
        cells = [f"{lo}–{hi - 1} ({len(sel)} logged)", f"{mean('ratio'):.3f}", f"{mean('bc_mse'):.4f}",
                 f"{mean('bc_term'):.4f}", f"{mean('q_term'):.3f}", f"{mean('actor_loss'):.3f}"]
        print("| " + " | ".join(cells) + " |")


def main(runs):
    if not runs:
        print(__doc__, file=sys.stderr)
        return 2
    for run in runs:
        if not os.path.isfile(os.path.join(run, "diag.csv")):
            print(f"{run}: no diag.csv (only IQL and RFT runs write one)", file=sys.stderr)
            return 1
        rows, steps = load(run)
        if any("ratio" in v for v in rows.values()):
            rft_table(run, rows)
        else:
            iql_table(run, rows, steps)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
