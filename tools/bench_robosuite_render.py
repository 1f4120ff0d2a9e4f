#!/usr/bin/env python3
"""robosuite 1.4.1's offscreen frame time, the twin of `dgn bench render`.

Lift, Panda + OSC_POSE, MUJOCO_GL=egl (the same EGL surfaceless + Mesa llvmpipe stack as dgn-rs):
one episode of --frames random-action env.step()s, each followed by
env.sim.render(width, height, camera_name) (render + read-back). Prints mean ms per frame and per
env step, as JSON with --json. robosuite draws its *visual* meshes and textures, which dgn-rs does
not ship (it draws the collision geometry), so the scenes differ in triangles and texturing.

Usage: /work/venv-rs/bin/python tools/bench_robosuite_render.py [--size 320x240] [--camera frontview]
"""
import argparse
import json
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--size", default="320x240")
    p.add_argument("--camera", default="frontview")
    p.add_argument("--frames", type=int, default=200)
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    w, h = (int(x) for x in a.size.split("x"))
    import robosuite as suite
    from robosuite import load_controller_config

    env = suite.make(
        "Lift", robots="Panda", controller_configs=load_controller_config(default_controller="OSC_POSE"),
        has_renderer=False, has_offscreen_renderer=True, use_camera_obs=False, reward_shaping=False,
        control_freq=20, horizon=10**6,
    )
    env.reset()
    rng = np.random.default_rng(0)
    low, high = env.action_spec
    t_step = t_render = 0.0
    for i in range(a.frames + 5):
        act = rng.uniform(low, high)
        t0 = time.perf_counter()
        env.step(act)
        t1 = time.perf_counter()
        env.sim.render(width=w, height=h, camera_name=a.camera)
        t2 = time.perf_counter()
        if i >= 5:
            t_step += t1 - t0
            t_render += t2 - t1
    n = a.frames
    out = {
        "width": w, "height": h, "camera": a.camera, "frames": n,
        "offsamples": int(env.sim.model.vis.quality.offsamples),
        "render_ms": 1e3 * t_render / n, "env_step_ms": 1e3 * t_step / n,
    }
    print(json.dumps(out) if a.json else
          f"robosuite Lift {a.camera} {w}x{h} ({out['offsamples']} samples): {out['render_ms']:.2f} ms/frame "
          f"vs {out['env_step_ms']:.2f} ms/env step")


if __name__ == "__main__":
    main()
