#!/usr/bin/env python3
"""Record robosuite 1.4.1 parity fixtures: tests/fixtures/parity/<task>.hdf5.

Per task (lift, can, square, tool_hang; Panda, OSC_POSE, control_freq 20) four episodes:

  demo_0  reset_mode "noisy"     smooth random actions (OU-like low-pass noise, gripper toggles)
  demo_1  reset_mode "noisy"     P-controller steering the eef to the object (contacts), zero-rotation actions
  demo_2  reset_mode "reset_to"  steering, as demo_1
  demo_3  reset_mode "reset_to"  smooth random actions, rotation part exactly 0 on alternate 10-step blocks
                                 (incl. the first block), some out-of-range (|a|>1) and 0 gripper actions
  demo_4  reset_mode "reset_to"  "success_probe": zero actions from a constructed state0 whose objects
                                 cross the success boundary (Lift: cube dropped from 0.9 m, true->false;
                                 Can: dropped into bin 3, false->true; Square: nut dropped over peg1,
                                 false->true; ToolHang: frame assembled in the stand, tool hung on the hook,
                                 tool_on_frame false->true). 30 steps (ToolHang 40).

"noisy": plain ``env.reset()`` (robosuite's own randomised init: joint noise, object placement, Lift cube size).
"reset_to": robomimic / DataCollectionWrapper semantics: after a noisy ``env.reset()`` take
``xml = env.sim.model.get_xml()`` and ``state0 = env.sim.get_state().flatten()``, then
``env.reset_from_xml_string(env.edit_model_xml(xml))`` (deterministic reset: controller rebuilt at the
nominal init_qpos), ``env.sim.reset()``, ``env.sim.set_state_from_flattened(state0)``, ``env.sim.forward()``,
obs0 = ``env._get_observations(force_update=True)`` (robomimic ``get_observation``), then step.

Layout (robomimic-like; see tests/fixtures/README.md):
  data/ attrs: env_args (JSON: env_name, type=1, env_kwargs), robosuite_version, mujoco_version,
               numpy_version, total, generator, notes
  data/demo_<k>/ attrs: model_file (env.sim.model.get_xml() at episode start), reset_mode, num_samples (=T),
                        policy, seed, model_file_phys (physics-only variant of model_file for MuJoCo 2.2.2,
                        mesh paths relative to assets/, meshdir="../")
    states (T+1, 1+nq+nv)   [time, qpos, qvel] before each action AND after the last one (robomimic stores T)
    actions (T, 7)  rewards (T,)  dones (T,) int8  success (T,) int8 (env._check_success() after each step)
    obs/<key> (T+1, ...)     every key of robosuite's obs dict; row 0 = after reset, row t+1 = after step t
                             (dtype as robosuite returns it: some quats are float32); obs attr
                             keys_in_robosuite_order = JSON list (HDF5 lists keys alphabetically)
    ctrl (T, nu)             data.ctrl applied in the first substep of each env step
    ctrl_substeps (min(T,20), 25, nu) data.ctrl applied in each of the 25 substeps of the first 20 env steps
    controller_goal_pos (T, 3), controller_goal_ori (T, 3, 3)   OSC goal after each env step
    controller_initial_joint (7,)   robot.controller.initial_joint (nullspace target) for this episode
    cube_half_size (3,)      Lift only: cube_g0 geom size of this episode's model

Refuses to run unless robosuite==1.4.1 and mujoco==2.3.2. Deterministic (np.random / random seeded per
task; actions from their own RandomState). After writing, it re-runs every reset_to episode from
(model_file, states[0]) + actions and checks that states reproduce exactly.

Run:  /work/venv-rs/bin/python tools/record_parity_fixtures.py [--tasks lift,can] [--steps N]
"""
import argparse
import json
import os
import random
import sys

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(REPO, "tests", "fixtures", "parity")
ASSETS = os.path.join(REPO, "assets")
sys.dont_write_bytecode = True  # no tools/__pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import export_scenes as XS  # noqa: E402  (strip_visual, held_arm_rollout, c_check)

PHYS_HEADER = (
    "<!-- Physics-only variant of this demo's model_file (env.sim.model.get_xml()), made by\n"
    "     tools/record_parity_fixtures.py: visual-only geoms, their meshes, file textures and unused materials\n"
    "     removed; gravcomp=\"0\"/actdim=\"0\" removed (MuJoCo 2.2.2 rejects them). Mesh files are relative to\n"
    "     assets/ (robosuite's models/assets/ tree); meshdir=\"../\" resolves them for a file in assets/<dir>/,\n"
    "     otherwise set meshdir to the absolute assets/ path. Bodies without <inertial> got an explicit one with\n"
    "     the inertia that model_file compiles to (its visual geoms take part, as inertiagrouprange is lost). -->\n"
)


def phys_variant(env, xml):
    import mujoco

    x = env.edit_model_xml(xml)
    m_full = mujoco.MjModel.from_xml_string(x)
    phys, report, meshes = XS.strip_visual(x, m_full, header=PHYS_HEADER, meshdir="../", drop_attrs_222=True,
                                           explicit_inertia=True)
    for rel, _ in meshes:
        assert os.path.exists(os.path.join(ASSETS, rel)), f"mesh {rel} not shipped in assets/"
    return phys, m_full

TASKS = {
    "lift": ("Lift", 80),
    "can": ("PickPlaceCan", 80),
    "square": ("NutAssemblySquare", 80),
    "tool_hang": ("ToolHang", 60),
}
TASK_SEED = {"lift": 101, "can": 202, "square": 303, "tool_hang": 404}
EPISODES = [
    ("noisy", "random"),
    ("noisy", "steer"),
    ("reset_to", "steer"),
    ("reset_to", "random_zero_rot"),
    ("reset_to", "success_probe"),
]
PROBE_STEPS = {"lift": 30, "can": 30, "square": 30, "tool_hang": 40}
ENV_KWARGS = dict(
    robots="Panda",
    has_renderer=False,
    has_offscreen_renderer=False,
    use_camera_obs=False,
    reward_shaping=False,
    control_freq=20,
)
CTRL_SUBSTEP_ROWS = 20  # ctrl_substeps only for the first 20 env steps (size)
GZ = dict(compression="gzip", compression_opts=9, shuffle=True)


def check_versions():
    import mujoco
    import robosuite

    if robosuite.__version__ != "1.4.1" or mujoco.__version__ != "2.3.2":
        sys.exit(f"refusing to run: need robosuite==1.4.1 and mujoco==2.3.2, got robosuite "
                 f"{robosuite.__version__}, mujoco {mujoco.__version__}")
    assert np.__version__.startswith("1."), f"need numpy<2, got {np.__version__}"


def controller_config():
    from robosuite import load_controller_config

    return load_controller_config(default_controller="OSC_POSE")


def make_env(task):
    import robosuite as suite

    return suite.make(task, controller_configs=controller_config(), **ENV_KWARGS)


# ----------------------------------------------------------------------------- policies


def target_pos(env, short):
    """Privileged grasp target in world coordinates."""
    d = env.sim.data
    if short == "lift":
        return np.array(d.body_xpos[env.cube_body_id])
    if short == "can":
        return np.array(d.body_xpos[env.obj_body_id["Can"]])
    if short == "square":
        sid = env.sim.model.site_name2id(env.nuts[0].important_sites["handle"])
        return np.array(d.site_xpos[sid])
    if short == "tool_hang":
        return np.array(d.body_xpos[env.obj_body_id["tool"]])
    raise KeyError(short)


class RandomPolicy:
    """Low-pass filtered uniform noise in the 6 arm dims, gripper toggling every 15-30 steps."""

    def __init__(self, rng, zero_rot_blocks=False, extras=False):
        self.rng = rng
        self.x = np.zeros(6)
        self.g = -1.0
        self.next_toggle = int(rng.randint(15, 31))
        self.zero_rot_blocks = zero_rot_blocks
        self.extras = extras

    def __call__(self, t, env, short):
        rng = self.rng
        self.x = 0.8 * self.x + 0.2 * rng.uniform(-2.5, 2.5, 6)
        a = np.clip(self.x, -1.0, 1.0)
        if t >= self.next_toggle:
            self.g = -self.g
            self.next_toggle = t + int(rng.randint(15, 31))
        g = self.g
        if self.zero_rot_blocks and (t // 10) % 2 == 0:
            a[3:6] = 0.0
        elif rng.rand() < 0.15:
            a[3:6] = 0.0
        if self.extras:
            if rng.rand() < 0.1:
                a[:3] = a[:3] * 2.0  # out of range: robosuite clips in scale_action
            if rng.rand() < 0.08:
                g = 0.0  # sign 0: gripper ramp holds
            elif rng.rand() < 0.1:
                g = 0.4 * g  # only the sign matters
        return np.concatenate([a, [g]])


class SteerPolicy:
    """P-controller eef -> object with noise: approach above, descend, close, lift."""

    def __init__(self, rng, horizon):
        self.rng = rng
        self.T = horizon

    def __call__(self, t, env, short):
        rng = self.rng
        eef = np.array(env.sim.data.site_xpos[env.robots[0].eef_site_id])
        tgt = target_pos(env, short)
        f = t / self.T
        if f < 0.35:
            goal, g = tgt + np.array([0, 0, 0.08]), -1.0
        elif f < 0.6:
            goal, g = tgt + np.array([0, 0, 0.0]), -1.0
        elif f < 0.72:
            goal, g = tgt, 1.0
        else:
            goal, g = tgt + np.array([0, 0, 0.15]), 1.0
        dpos = (goal - eef) / 0.05 * 0.8 + rng.normal(0, 0.1, 3)
        rot = np.zeros(3)
        if rng.rand() < 0.3:
            rot = rng.normal(0, 0.05, 3)
        a = np.concatenate([np.clip(dpos, -1, 1), rot, [g]])
        return a


def construct_probe(env, short):
    """Edit object qpos in env.sim (after a reset_to) into a configuration that crosses the success
    boundary under zero actions (robot untouched). Returns nothing; caller re-reads the state."""
    import mujoco

    sim, m, d = env.sim, env.sim.model, env.sim.data
    if short == "lift":
        # cube dropped from 0.9 m: success (z > 0.84) at t=0, false once it has landed
        d.set_joint_qpos("cube_joint0", np.array([0.0, 0.0, 0.9, 1.0, 0.0, 0.0, 0.0]))
    elif short == "can":
        # Can above bin 3 of bin2 (target_bin_placements[3]) at z 0.9 (not < 0.9 -> false), falls in -> true
        x, y, _ = env.target_bin_placements[3]
        d.set_joint_qpos("Can_joint0", np.array([x, y, 0.9, 1.0, 0.0, 0.0, 0.0]))
    elif short == "square":
        # SquareNut above peg1, rotated 5 deg about z, slides down the peg: z < 0.87 -> true
        px, py, _ = d.body_xpos[m.body_name2id("peg1")]
        a = np.deg2rad(5.0)
        d.set_joint_qpos("SquareNut_joint0", np.array([px, py, 0.97, np.cos(a / 2), 0.0, 0.0, np.sin(a / 2)]))
    elif short == "tool_hang":
        # stand upright at (0.02, 0.15); frame upright with its rod in the stand's cavity (mount_location
        # offset +0.045 in y) and its tip 9 mm above the base; tool's hole1 ring around the middle of the
        # hook bar, 5.8 mm below its axis, ring axis along the bar: frame_is_assembled true from t=0,
        # tool_on_frame false at t=0 (no contact yet) and true once the tool hangs on the hook.
        def site(n):
            return np.array(d.site_xpos[m.site_name2id(n)])

        d.set_joint_qpos("stand_joint0", np.array([0.02, 0.15, 0.881, 1.0, 0.0, 0.0, 0.0]))
        d.set_joint_qpos("frame_joint0", np.array([0.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0]))
        sim.forward()
        fb = np.array(d.body_xpos[m.body_name2id("frame_root")])
        rod = site("frame_mount_site") - fb  # rod axis offset in the (upright) frame body
        tip = site("frame_tip_site") - fb
        sm = site("stand_mount_site")
        base = np.array(d.geom_xpos[m.geom_name2id("stand_base")])
        fpos = np.array([sm[0] - rod[0], sm[1] + 0.045 - rod[1], base[2] + 0.009 - tip[2]])
        d.set_joint_qpos("frame_joint0", np.r_[fpos, 1.0, 0.0, 0.0, 0.0])
        sim.forward()
        hang, inter = site("frame_hang_site"), site("frame_intersection_site")
        tgt = hang + 0.5 * (inter - hang) - np.array([0.0, 0.0, 0.0058])
        tb = m.body_name2id("tool_root")
        R0 = np.array(d.body_xmat[tb]).reshape(3, 3)
        ph = R0.T @ (site("tool_hole1_center") - d.body_xpos[tb])  # hole centre in tool body frame
        u = ph / np.linalg.norm(ph)
        ez = np.array([0.0, 0.0, 1.0])
        B = np.c_[u, np.cross(ez, u), ez]
        hook = (inter - hang) / np.linalg.norm(inter - hang)
        z = np.array([0.0, 0.0, 1.0])
        W = np.c_[z, np.cross(hook, z), hook]  # body: hole dir -> up, ring axis -> hook (right-handed)
        assert np.linalg.det(W) > 0
        R = W @ B.T
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, R.flatten())
        d.set_joint_qpos("tool_joint0", np.r_[tgt - R @ ph, q])
    sim.forward()


# ----------------------------------------------------------------------------- recording


def install_ctrl_hook(env):
    """Record data.ctrl after every _pre_action (i.e. the ctrl used by each substep)."""
    env._ctrl_log = []
    orig = env._pre_action

    def hooked(action, policy_step=False):
        orig(action, policy_step)
        env._ctrl_log.append(np.array(env.sim.data.ctrl))

    env._pre_action = hooked


def do_reset(env, mode, probe_task=None):
    obs = env.reset()
    if mode == "noisy":
        return obs, env.sim.model.get_xml()
    xml = env.sim.model.get_xml()
    state0 = np.array(env.sim.get_state().flatten())
    reset_to(env, xml, state0)
    if probe_task is not None:
        construct_probe(env, probe_task)
        state0 = np.array(env.sim.get_state().flatten())
        reset_to(env, xml, state0)
    return env._get_observations(force_update=True), xml


def reset_to(env, xml, state0):
    env.reset_from_xml_string(env.edit_model_xml(xml))
    env.sim.reset()
    env.sim.set_state_from_flattened(state0)
    env.sim.forward()


def run_episode(env, short, T, policy):
    """Step T times. Returns dict of arrays; obs0 already taken by caller."""
    states, actions, rewards, dones, success = [], [], [], [], []
    obs_rows = []
    ctrl1, ctrl_all, gpos, gori = [], [], [], []
    states.append(np.array(env.sim.get_state().flatten()))
    for t in range(T):
        a = np.asarray(policy(t, env, short), dtype=np.float64)
        env._ctrl_log = []
        obs, r, done, info = env.step(a)
        assert len(env._ctrl_log) == 25, len(env._ctrl_log)
        ctrl1.append(env._ctrl_log[0])
        ctrl_all.append(np.stack(env._ctrl_log))
        c = env.robots[0].controller
        gpos.append(np.array(c.goal_pos))
        gori.append(np.array(c.goal_ori))
        actions.append(a)
        rewards.append(r)
        dones.append(done)
        success.append(bool(env._check_success()))
        states.append(np.array(env.sim.get_state().flatten()))
        obs_rows.append({k: np.array(v) for k, v in obs.items()})
    return dict(
        states=np.array(states), actions=np.array(actions), rewards=np.array(rewards, dtype=np.float64),
        dones=np.array(dones, dtype=np.int8), success=np.array(success, dtype=np.int8),
        ctrl=np.array(ctrl1), ctrl_substeps=np.array(ctrl_all)[:CTRL_SUBSTEP_ROWS],
        controller_goal_pos=np.array(gpos), controller_goal_ori=np.array(gori),
    ), obs_rows


def stack_obs(obs0, rows):
    out = {}
    for k in obs0:
        out[k] = np.stack([np.asarray(obs0[k])] + [np.asarray(r[k]) for r in rows])
    return out


def record_task(short, steps_override=None):
    import h5py
    import mujoco
    import robosuite

    task, T = TASKS[short]
    if steps_override:
        T = steps_override
    seed = TASK_SEED[short]
    np.random.seed(seed)
    random.seed(seed)
    env = make_env(task)
    install_ctrl_hook(env)
    os.makedirs(OUT, exist_ok=True)
    path = os.path.join(OUT, f"{short}.hdf5")
    episodes = []
    for k, (mode, kind) in enumerate(EPISODES):
        rng = np.random.RandomState(seed * 100 + k)
        obs0, xml = do_reset(env, mode, short if kind == "success_probe" else None)
        obs0 = {kk: np.array(v) for kk, v in obs0.items()}
        init_joint = np.array(env.robots[0].controller.initial_joint)
        if kind == "random":
            pol = RandomPolicy(rng)
        elif kind == "random_zero_rot":
            pol = RandomPolicy(rng, zero_rot_blocks=True, extras=True)
        elif kind == "success_probe":
            pol = lambda t, env, short: np.zeros(7)  # noqa: E731
        else:
            pol = SteerPolicy(rng, T)
        Tk = PROBE_STEPS[short] if kind == "success_probe" else T
        data, rows = run_episode(env, short, Tk, pol)
        ep = dict(mode=mode, kind=kind, xml=xml, data=data, obs=stack_obs(obs0, rows), init_joint=init_joint)
        if short == "lift":
            gid = env.sim.model.geom_name2id("cube_g0")
            ep["cube_half_size"] = np.array(env.sim.model.geom_size[gid])
        episodes.append(ep)
        print(f"  demo_{k} {mode:8s} {kind:15s} T={Tk} success={''.join(map(str, data['success']))} "
              f"max_ncon_end={env.sim.data.ncon}")

    env_args = dict(
        env_name=task,
        type=1,
        env_kwargs=dict(ENV_KWARGS, robots=["Panda"], controller_configs=controller_config(),
                        horizon=int(env.horizon), ignore_done=bool(env.ignore_done), hard_reset=bool(env.hard_reset),
                        use_object_obs=True, initialization_noise="default"),
    )
    with h5py.File(path, "w", track_order=False) as f:
        g = f.create_group("data")
        g.attrs["env_args"] = json.dumps(env_args)
        g.attrs["robosuite_version"] = robosuite.__version__
        g.attrs["mujoco_version"] = mujoco.__version__
        g.attrs["numpy_version"] = np.__version__
        g.attrs["generator"] = "tools/record_parity_fixtures.py"
        g.attrs["total"] = int(sum(len(e["data"]["actions"]) for e in episodes))
        g.attrs["notes"] = (
            "states/obs have T+1 rows (incl. final state after the last action); robomimic stores T. "
            "states = [time, qpos, qvel]. obs row 0 = after reset (reset_to: force-updated obs after set_state)."
        )
        for k, ep in enumerate(episodes):
            dg = g.create_group(f"demo_{k}")
            dg.attrs["model_file"] = ep["xml"]
            dg.attrs["model_file_phys"] = phys_variant(env, ep["xml"])[0]
            dg.attrs["reset_mode"] = ep["mode"]
            dg.attrs["policy"] = ep["kind"]
            dg.attrs["num_samples"] = int(len(ep["data"]["actions"]))
            dg.attrs["seed"] = int(seed)
            for name, arr in ep["data"].items():
                dg.create_dataset(name, data=arr, track_times=False, **GZ)
            og = dg.create_group("obs")
            og.attrs["keys_in_robosuite_order"] = json.dumps(list(ep["obs"].keys()))
            for name, arr in ep["obs"].items():
                og.create_dataset(name, data=arr, track_times=False, **GZ)
            dg.create_dataset("controller_initial_joint", data=ep["init_joint"], track_times=False)
            if "cube_half_size" in ep:
                dg.create_dataset("cube_half_size", data=ep["cube_half_size"], track_times=False)
    env.close()
    return path


# ----------------------------------------------------------------------------- self-check


def check_phys(env, dg, state0, tmp):
    """model_file (python 2.3.2) vs model_file_phys (python 2.3.2 and Debian 2.2.2): sizes + held-arm rollout."""
    import mujoco

    m_full = mujoco.MjModel.from_xml_string(env.edit_model_xml(dg.attrs["model_file"]))
    p = os.path.join(tmp, "phys.xml")
    with open(p, "w") as f:
        f.write(dg.attrs["model_file_phys"].replace('meshdir="../"', f'meshdir="{ASSETS}/"'))
    m_phys = mujoco.MjModel.from_xml_path(p)
    for k in ("nq", "nv", "nu", "na", "nbody", "njnt", "nsite"):
        assert getattr(m_full, k) == getattr(m_phys, k), k
    for fld in ("body_mass", "body_inertia", "body_ipos", "body_iquat"):
        assert np.array_equal(getattr(m_full, fld), getattr(m_phys, fld)), fld
    arm, act, grip = np.arange(7), np.arange(7), np.array([7, 8])
    q_full, _ = XS.held_arm_rollout(m_full, state0, arm, act, grip)
    q_phys, _ = XS.held_arm_rollout(m_phys, state0, arm, act, grip)
    out = dict(phys_ngeom=int(m_phys.ngeom), full_ngeom=int(m_full.ngeom),
               hold_dqpos_full_vs_phys_232=float(np.max(np.abs(q_full - q_phys))))
    sp = os.path.join(tmp, "state0.txt")
    np.savetxt(sp, state0, fmt="%.17g")
    c = XS.c_check(p, sp, os.path.join(tmp, "cq.txt"), tmp)
    if c is not None:
        out["phys_222_sizes_equal"] = all(c[k] == getattr(m_phys, k) for k in ("nq", "nv", "nu", "nbody", "ngeom"))
        out["hold_dqpos_phys_222_vs_232"] = float(np.max(np.abs(c["final_qpos"] - q_phys)))
        out["body_inertial_phys_222_equal_full_232"] = bool(np.array_equal(c["body_inertial"], XS.body_inertial(m_full)))
        assert out["body_inertial_phys_222_equal_full_232"]
    return out



def verify(short, path):
    """Replay each demo from (model_file, states[0]) with reset_to semantics and compare."""
    import h5py

    import tempfile

    tmp = tempfile.mkdtemp(prefix="parity_phys_")
    task, _ = TASKS[short]
    np.random.seed(12345)
    env = make_env(task)
    install_ctrl_hook(env)
    res = {}
    with h5py.File(path, "r") as f:
        for name in sorted(f["data"].keys()):
            dg = f["data"][name]
            xml = dg.attrs["model_file"]
            states = dg["states"][:]
            actions = dg["actions"][:]
            env.reset()
            reset_to(env, xml, states[0])
            obs0 = env._get_observations(force_update=True)
            replay = [np.array(env.sim.get_state().flatten())]
            obs_err = max(float(np.max(np.abs(np.asarray(obs0[k]) - dg["obs"][k][0]))) for k in obs0)
            ctrl_err = 0.0
            for t, a in enumerate(actions):
                env._ctrl_log = []
                obs, _, _, _ = env.step(a)
                replay.append(np.array(env.sim.get_state().flatten()))
                if t < dg["ctrl_substeps"].shape[0]:
                    ctrl_err = max(ctrl_err, float(np.max(np.abs(np.stack(env._ctrl_log) - dg["ctrl_substeps"][t]))))
                ctrl_err = max(ctrl_err, float(np.max(np.abs(env._ctrl_log[0] - dg["ctrl"][t]))))
                obs_err = max(obs_err, max(float(np.max(np.abs(np.asarray(obs[k]) - dg["obs"][k][t + 1])))
                                           for k in obs))
            err = float(np.max(np.abs(np.array(replay) - states)))
            nq = env.sim.model.nq
            qerr = float(np.max(np.abs(np.array(replay)[:, 1:1 + nq] - states[:, 1:1 + nq])))
            res[name] = dict(mode=dg.attrs["reset_mode"], state_err=err, qpos_err=qerr, obs_err=obs_err,
                             ctrl_err=ctrl_err)
            res[name].update(check_phys(env, dg, states[0], tmp))
            print(f"  verify {short}/{name} ({dg.attrs['reset_mode']}): max|dstate| {err:.3g} "
                  f"max|dqpos| {qerr:.3g} max|dobs| {obs_err:.3g} max|dctrl| {ctrl_err:.3g}; phys variant: "
                  f"{ {k: v for k, v in res[name].items() if k.startswith(('hold', 'phys_222'))} }")
            if dg.attrs["reset_mode"] == "reset_to":
                assert err == 0.0 and obs_err == 0.0 and ctrl_err == 0.0, f"{short}/{name} not reproduced exactly"
    env.close()
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", default="lift,can,square,tool_hang")
    ap.add_argument("--steps", type=int, default=None, help="override episode length (testing only)")
    ap.add_argument("--no-verify", action="store_true")
    args = ap.parse_args()
    check_versions()
    summary = {}
    for short in args.tasks.split(","):
        print(f"== {short}")
        path = record_task(short, args.steps)
        if not args.no_verify:
            summary[short] = verify(short, path)
        print(f"  wrote {os.path.relpath(path, REPO)} ({os.path.getsize(path)} bytes)")
    if summary:
        vp = os.path.join(OUT, "verify.json")
        if os.path.exists(vp):
            with open(vp) as f:
                old = json.load(f)
            old.update(summary)
            summary = old
        with open(vp, "w") as f:
            json.dump(summary, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
