#!/usr/bin/env python3
"""Benchmark robosuite 1.4.1 env.step() and raw mujoco.mj_step on the same model.

Per task (default Lift and NutAssemblySquare; --tasks all adds PickPlaceCan and ToolHang):
  * env.step: per repetition env.reset() (not timed), 10 warm-up steps, then --steps (400) timed steps
    with uniform random actions in [-1,1]^7; --reps (3) repetitions -> env steps/s median [min, max].
  * raw mj_step: on env.sim.model._model / env.sim.data._data from the state after env.reset(),
    ctrl = gravity/bias compensation at that state (arm ~held) and gripper mid-range, 100 warm-up
    steps then --raw-steps (2000) timed mujoco.mj_step calls (plain python loop, includes the
    ~1-3 us binding overhead), --reps repetitions -> us/step median [min, max], mean contacts.
  * ratio = (env step time / 25 substeps) / raw mj_step time.

Usage: /work/venv-rs/bin/python tools/bench_robosuite.py [--tasks lift,square|all] [--json] [--seed 0]
The machine is shared/noisy: treat numbers as indicative and compare only runs on the same host.
"""
import argparse
import json
import os
import platform
import statistics
import sys
import time

import numpy as np

NAMES = {"lift": "Lift", "can": "PickPlaceCan", "square": "NutAssemblySquare", "tool_hang": "ToolHang"}


def make_env(task):
    import robosuite as suite
    from robosuite import load_controller_config

    return suite.make(
        task, robots="Panda", controller_configs=load_controller_config(default_controller="OSC_POSE"),
        has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False, reward_shaping=False,
        control_freq=20,
    )


def bench_env(env, steps, reps, rng):
    rates = []
    low, high = env.action_spec
    for _ in range(reps):
        env.reset()
        for _ in range(10):
            env.step(rng.uniform(low, high))
        acts = rng.uniform(low, high, size=(steps, len(low)))
        t0 = time.perf_counter()
        for a in acts:
            env.step(a)
        dt = time.perf_counter() - t0
        rates.append(steps / dt)
    return rates


def bench_raw(env, steps, reps):
    import mujoco

    env.reset()
    m = env.sim.model._model
    d = env.sim.data._data
    mujoco.mj_forward(m, d)
    qpos, qvel, t = d.qpos.copy(), d.qvel.copy(), d.time
    ctrl = np.zeros(m.nu)
    ctrl[:7] = d.qfrc_bias[:7]
    ctrl[7:9] = [0.02, -0.02]
    us = []
    ncon = []
    for _ in range(reps):
        d.qpos[:], d.qvel[:], d.time = qpos, qvel, t
        d.qacc_warmstart[:] = 0
        d.ctrl[:] = ctrl
        mujoco.mj_forward(m, d)
        for _ in range(100):
            mujoco.mj_step(m, d)
        n = 0
        t0 = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(m, d)
        dt = time.perf_counter() - t0
        for _ in range(50):
            mujoco.mj_step(m, d)
            n += d.ncon
        us.append(dt / steps * 1e6)
        ncon.append(n / 50)
    return us, float(np.mean(ncon))


def summary(xs):
    return dict(median=statistics.median(xs), min=min(xs), max=max(xs), all=xs)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", default="lift,square", help="comma list of lift,can,square,tool_hang or 'all'")
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--raw-steps", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    args = ap.parse_args()
    import mujoco
    import robosuite

    tasks = list(NAMES) if args.tasks == "all" else args.tasks.split(",")
    out = dict(
        robosuite=robosuite.__version__, mujoco=mujoco.__version__, numpy=np.__version__,
        python=sys.version.split()[0], host=platform.node(), cpus=os.cpu_count(),
        protocol=dict(steps=args.steps, reps=args.reps, warmup=10, raw_steps=args.raw_steps, seed=args.seed),
        tasks={},
    )
    np.random.seed(args.seed)
    for short in tasks:
        env = make_env(NAMES[short])
        rng = np.random.RandomState(args.seed)
        rates = bench_env(env, args.steps, args.reps, rng)
        us, ncon = bench_raw(env, args.raw_steps, args.reps)
        env_ms = 1000.0 / statistics.median(rates)
        res = dict(
            env_steps_per_s=summary(rates),
            env_ms_per_step=env_ms,
            env_us_per_substep=env_ms * 1000.0 / 25,
            raw_mj_step_us=summary(us),
            raw_mean_ncon=ncon,
            ratio_substep_over_mj_step=(env_ms * 1000.0 / 25) / statistics.median(us),
        )
        out["tasks"][short] = res
        env.close()
        if not args.json:
            r, u = res["env_steps_per_s"], res["raw_mj_step_us"]
            print(f"{NAMES[short]:18s} env.step {r['median']:7.1f} steps/s [{r['min']:.1f}-{r['max']:.1f}] "
                  f"({env_ms:.2f} ms/step, {res['env_us_per_substep']:.0f} us/substep) | raw mj_step "
                  f"{u['median']:6.1f} us [{u['min']:.1f}-{u['max']:.1f}] ncon {ncon:.1f} | ratio "
                  f"{res['ratio_substep_over_mj_step']:.1f}x", flush=True)
    if args.json:
        print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
