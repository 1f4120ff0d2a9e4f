#!/usr/bin/env python3
"""Lift env steps/s from one Python process: robosuite 1.4.1's env.step() vs dgn_rs.make("Lift")
vs dgn_rs.make_vec("Lift", n) (issue 27), and the per-step cost of crossing into Rust.

Protocol (tools/bench_robosuite.py's, both sides): per repetition a reset (not timed), 10
warm-up steps, then --steps (400) timed steps of uniform random actions in [-1, 1]^7 in one
episode (dgn_rs envs get a horizon above that), --reps (3) repetitions, median [min, max]. The
vector env counts env steps (n per call). The crossing cost is a dgn_rs step's wall time minus
the time Rust spent in `RobosuiteEnv::step` (`_core.Env.sim_seconds`): array conversion and
checks, the buffer copies, the GIL release and the dict of views.

Rounds interleave the three sides (--rounds, default 3) so that load changes hit all of them.

Usage: python tools/bench_python.py [--steps 400] [--reps 3] [--rounds 3] [--n 2] [--json]
(a venv with robosuite==1.4.1 mujoco==2.3.2 "numpy<2" and the dgn_rs wheel).
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np


def cpu_model():
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        return next(l.split(":", 1)[1].strip() for l in out.splitlines() if l.startswith("Model name"))
    except (OSError, StopIteration):
        return platform.processor()


def robosuite_env():
    import robosuite as suite
    from robosuite import load_controller_config

    return suite.make(
        "Lift", robots="Panda", controller_configs=load_controller_config(default_controller="OSC_POSE"),
        has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False, reward_shaping=False,
        control_freq=20,
    )


def bench_robosuite(env, steps, reps, rng):
    rates = []
    for _ in range(reps):
        env.reset()
        for _ in range(10):
            env.step(rng.uniform(-1, 1, 7))
        acts = rng.uniform(-1, 1, (steps, 7))
        t0 = time.perf_counter()
        for a in acts:
            env.step(a)
        rates.append(steps / (time.perf_counter() - t0))
    return rates


def bench_dgn(env, steps, reps, rng):
    rates, cross_us = [], []
    for r in range(reps):
        env.reset(seed=r)
        for _ in range(10):
            env.step(rng.uniform(-1, 1, 7))
        acts = rng.uniform(-1, 1, (steps, 7)).astype(np.float32)
        sim0 = env.unwrapped._core.sim_seconds
        t0 = time.perf_counter()
        for a in acts:
            env.step(a)
        dt = time.perf_counter() - t0
        sim = env.unwrapped._core.sim_seconds - sim0
        rates.append(steps / dt)
        cross_us.append((dt - sim) / steps * 1e6)
    return rates, cross_us


def bench_vec(venv, steps, reps, rng):
    rates = []
    n = venv.num_envs
    for r in range(reps):
        venv.reset(seed=100 * r)
        for _ in range(10):
            venv.step(rng.uniform(-1, 1, (n, 7)))
        acts = rng.uniform(-1, 1, (steps, n, 7)).astype(np.float32)
        t0 = time.perf_counter()
        for a in acts:
            venv.step(a)
        rates.append(n * steps / (time.perf_counter() - t0))
    return rates


def summary(xs):
    return dict(median=statistics.median(xs), min=min(xs), max=max(xs), all=xs)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--n", type=int, default=2, help="envs of the vector env")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    import mujoco
    import robosuite

    import dgn_rs

    rng = np.random.default_rng(args.seed)
    rs = robosuite_env()
    horizon = args.steps + 20
    single = dgn_rs.make("Lift", horizon=horizon)
    venv = dgn_rs.make_vec("Lift", args.n, horizon=horizon)
    rounds = []
    for k in range(args.rounds):
        r = bench_robosuite(rs, args.steps, args.reps, rng)
        d, cross = bench_dgn(single, args.steps, args.reps, rng)
        v = bench_vec(venv, args.steps, args.reps, rng)
        row = dict(
            robosuite=summary(r), dgn_rs=summary(d), vec=summary(v), crossing_us=summary(cross),
            ratio_single=statistics.median(d) / statistics.median(r),
            ratio_vec=statistics.median(v) / statistics.median(r),
            load=os.getloadavg()[0],
        )
        rounds.append(row)
        if not args.json:
            print(f"round {k + 1}: robosuite {row['robosuite']['median']:7.1f} steps/s | dgn_rs.make "
                  f"{row['dgn_rs']['median']:7.1f} ({row['ratio_single']:.1f}x) | make_vec(n={args.n}) "
                  f"{row['vec']['median']:7.1f} ({row['ratio_vec']:.1f}x) | crossing "
                  f"{row['crossing_us']['median']:.1f} us/step | load {row['load']:.2f}", flush=True)
    out = dict(
        cpu=cpu_model(), cores=os.cpu_count(), python=sys.version.split()[0],
        robosuite=robosuite.__version__, mujoco=mujoco.__version__, numpy=np.__version__,
        dgn_rs_commit=dgn_rs._core.BUILD_COMMIT, n=args.n,
        protocol=dict(steps=args.steps, reps=args.reps, warmup=10, rounds=args.rounds),
        rounds=rounds,
        median_ratio_single=statistics.median(r["ratio_single"] for r in rounds),
        median_ratio_vec=statistics.median(r["ratio_vec"] for r in rounds),
        median_crossing_us=statistics.median(r["crossing_us"]["median"] for r in rounds),
    )
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        print(f"{out['cpu']} ({out['cores']} cores): median ratio make {out['median_ratio_single']:.1f}x, "
              f"make_vec(n={args.n}) {out['median_ratio_vec']:.1f}x, crossing {out['median_crossing_us']:.1f} us/step")


if __name__ == "__main__":
    main()
