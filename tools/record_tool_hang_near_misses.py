#!/usr/bin/env python3
"""Record contact-free ToolHang episodes with robosuite 1.4.1: tests/fixtures/parity/tool_hang_near.hdf5.

The robot touches nothing (no stand, frame, tool, table or robot geom), but its fingers pass within
millimetres of the tool and the frame: the episodes that separate "no contact" from "no pair near enough to be collided"
(issue 26 §2). Every episode is a robomimic-style ``reset_to`` episode (robosuite replays them from
(model_file, states[0]) + actions exactly; they are what ``PhysicsOrder::Robosuite`` must replay to
rounding), recorded in the layout of ``record_parity_fixtures.py`` (whose helpers this script uses):
states, actions, rewards, dones, success, every obs key, ctrl, ctrl_substeps, controller goal and
initial joint, model_file and model_file_phys. Two extra datasets per episode:

  min_dist        (T,) f8   the smallest robot-object geom distance over the states of env step t
                            (the 25 substep start states and the state after the step)
  min_dist_table  (T,) f8   the same for robot-table geom pairs
and attrs ``min_robot_object_dist`` (the episode's minimum), ``min_dist_pair`` (its two geoms, step,
substep) and ``clearance`` (the policy's target clearance).

Distances are upper bounds (the true geom distance is at most this): exact point-to-box / point-to-cylinder
distances of every robot mesh vertex and robot box corner to each object geom, and of object box corners to
robot boxes (``Probe``), on scratch data (``env.sim`` is never touched). MuJoCo's own ``contact.dist`` at an
inflated margin was tried first and dropped: its box-box distances are wrong at large margins.

No-contact guarantee: at every substep, after robosuite's own ``sim.forward()`` and before ``sim.step()``
(i.e. at ``_pre_action``), the script asserts that ``env.sim.data.contact[:ncon]`` holds no contact of a
robot geom (a body in the ``robot0_base`` tree: arm, gripper, mount) with a stand/frame/tool geom, nor with
anything else (table, another robot geom such as the other finger pad); the
state after the last step is checked the same way by a final ``sim.forward()``. (``min_dist > 0`` is
asserted too, but as an upper bound it proves nothing; robosuite's contact list is the guarantee.)

Policy ("skim"): a P-controller on the eef (grip site) through way-points over / beside the objects,
whose height is servoed on the measured robot-object distance towards ``clearance``; position actions,
rotation exactly 0 except where a segment asks for a small constant rotation. Deterministic (seeded).

Run:  /work/venvs/rs141/bin/python tools/record_tool_hang_near_misses.py
(robosuite==1.4.1 mujoco==2.3.2 numpy<2 h5py; see tools/README.md). Writes the file, then re-runs every
episode in robosuite (``record_parity_fixtures.verify``) and checks states, obs and ctrl reproduce exactly,
and merges that result into parity/verify.json under "tool_hang_near".
"""
import json
import os
import random
import sys

import numpy as np

sys.dont_write_bytecode = True  # no tools/__pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import record_parity_fixtures as RP  # noqa: E402

OUT = os.path.join(RP.OUT, "tool_hang_near.hdf5")
SEED = 2602
T = 80
# pairs whose bounding spheres are farther apart than this are not measured (distance reads inf)
RANGE = 0.03
HALF_CLOSE_STEPS = 2
CTRL_SUBSTEP_ROWS = 10
OBJECT_ROOTS = ("stand_root", "frame_root", "tool_root")
GEOMS = {}


def geom_sets(m):
    """Robot geoms (robot0_base tree) and object geoms (stand/frame/tool trees) that can collide."""
    robot_root = m.body_name2id("robot0_base")
    obj_roots = {m.body_name2id(n) for n in OBJECT_ROOTS}
    table = m.geom_name2id("table_collision")
    robot, obj = set(), set()
    for g in range(m.ngeom):
        if m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0:
            continue
        root = m.body_rootid[m.geom_bodyid[g]]
        if root == robot_root:
            robot.add(g)
        elif root in obj_roots:
            obj.add(g)
    return robot, obj, table


class Probe:
    """Upper bounds on the robot-object and robot-table geom distances of a state (pairs within RANGE).

    For a pair of convex geoms, the distance from any point of one to the other bounds their distance
    from above. Points: every vertex of a robot mesh geom (``mesh_vert``, the vertices MuJoCo's
    collision support reads) and the corners of a robot box geom, against each object box / cylinder
    (exact point-box and point-cylinder distances); and the corners of each object box against each robot
    box. Computed from ``qpos`` by ``mj_kinematics`` on scratch data (``env.sim`` is not touched)."""

    def __init__(self, env):
        import mujoco

        m = env.sim.model._model
        self.m, self.d = m, mujoco.MjData(m)
        self.robot, self.obj, self.table = geom_sets(env.sim.model)
        self.names = [env.sim.model.geom_id2name(g) for g in range(m.ngeom)]
        box, mesh, cyl = (int(mujoco.mjtGeom.mjGEOM_BOX), int(mujoco.mjtGeom.mjGEOM_MESH),
                          int(mujoco.mjtGeom.mjGEOM_CYLINDER))
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
        self.robot_pts = []  # (geom, local points)
        self.robot_boxes = []
        for g in sorted(self.robot):
            if m.geom_type[g] == mesh:
                i = m.geom_dataid[g]
                a, n = m.mesh_vertadr[i], m.mesh_vertnum[i]
                self.robot_pts.append((g, np.array(m.mesh_vert[a:a + n], dtype=float)))
            elif m.geom_type[g] == box:
                self.robot_pts.append((g, signs * m.geom_size[g]))
                self.robot_boxes.append(g)
        self.targets = []  # (geom, kind, size)
        for g in sorted(self.obj) + [self.table]:
            if m.geom_type[g] == box:
                self.targets.append((g, "box", np.array(m.geom_size[g])))
            elif m.geom_type[g] == cyl:
                self.targets.append((g, "cyl", np.array(m.geom_size[g])))
            else:
                raise AssertionError(f"object geom {self.names[g]} of type {m.geom_type[g]}")
        self.obj_corners = [(g, signs * m.geom_size[g]) for g, k, _ in self.targets if k == "box" and g != self.table]
        self.signs = signs

    def _world(self, g, local):
        d = self.d
        return d.geom_xpos[g] + local @ d.geom_xmat[g].reshape(3, 3).T

    def _to_local(self, g, pts):
        d = self.d
        return (pts - d.geom_xpos[g]) @ d.geom_xmat[g].reshape(3, 3)

    @staticmethod
    def _dist(kind, size, p):
        if kind == "box":
            return np.linalg.norm(np.maximum(np.abs(p) - size, 0.0), axis=1)
        r, h = size[0], size[1]
        radial = np.maximum(np.hypot(p[:, 0], p[:, 1]) - r, 0.0)
        axial = np.maximum(np.abs(p[:, 2]) - h, 0.0)
        return np.hypot(radial, axial)

    def __call__(self, data):
        import mujoco

        self.d.qpos[:] = data.qpos
        mujoco.mj_kinematics(self.m, self.d)
        xpos, rb = self.d.geom_xpos, self.m.geom_rbound
        best, best_table, pair = np.inf, np.inf, None
        world = {g: self._world(g, pts) for g, pts in self.robot_pts}
        for t, kind, size in self.targets:
            for g, w in world.items():
                # bounding spheres more than RANGE apart: not measured
                if t != self.table and np.linalg.norm(xpos[g] - xpos[t]) - rb[g] - rb[t] > RANGE:
                    continue
                dm = float(self._dist(kind, size, self._to_local(t, w)).min())
                if t == self.table:
                    best_table = min(best_table, dm)
                elif dm < best:
                    best, pair = dm, (self.names[g], self.names[t])
        for t, corners in self.obj_corners:
            w = None
            for g in self.robot_boxes:
                if np.linalg.norm(xpos[g] - xpos[t]) - rb[g] - rb[t] > RANGE:
                    continue
                w = self._world(t, corners) if w is None else w
                dm = float(self._dist("box", self.m.geom_size[g], self._to_local(g, w)).min())
                if dm < best:
                    best, pair = dm, (self.names[g], self.names[t])
        return best, best_table, pair


def assert_no_robot_object_contact(env, where):
    """robosuite's own contact list (after its sim.forward()) has no robot-object pair."""
    m, d = env.sim.model, env.sim.data
    robot, obj = GEOMS["robot"], GEOMS["obj"]
    for i in range(d.ncon):
        c = d.contact[i]
        a, b = c.geom1, c.geom2
        if (a in robot and b in obj) or (b in robot and a in obj):
            raise AssertionError(f"{where}: robot-object contact {m.geom_id2name(a)} / {m.geom_id2name(b)} "
                                 f"dist {c.dist:.3e}")
        # nor any other robot contact (finger pad on finger pad, the table): the episodes are contact-free
        # for the robot altogether
        if a in robot or b in robot:
            raise AssertionError(f"{where}: robot contact {m.geom_id2name(a)} / {m.geom_id2name(b)} "
                                 f"dist {c.dist:.3e}")


def install_hooks(env, probe_ref):
    """After record_parity_fixtures' ctrl hook: contact assertion and distance probe at every substep."""
    RP.install_ctrl_hook(env)
    inner = env._pre_action

    def hooked(action, policy_step=False):
        inner(action, policy_step)
        assert_no_robot_object_contact(env, f"step {env._step_no} substep {len(env._ctrl_log) - 1}")
        p = probe_ref[0]
        if p is not None:
            dist, dt, pair = p(env.sim.data)
            env._dist_log.append((dist, dt, pair, len(env._ctrl_log) - 1))

    env._pre_action = hooked


# ----------------------------------------------------------------------------- policy


def site(env, name):
    m = env.sim.model
    return np.array(env.sim.data.site_xpos[m.site_name2id(name)])


def geom(env, name):
    m = env.sim.model
    return np.array(env.sim.data.geom_xpos[m.geom_name2id(name)])


class Skim:
    """Way-points in the horizontal plane, height servoed on the robot-object distance.

    ``segments``: list of (n_steps, xy_fn(env) -> target xy or None (hold xy), mode, gripper, rot):
    mode "up" climbs to the cruise height, "servo" holds the measured distance at ``clearance``,
    "side" descends to ``z_side`` (absolute) while the xy target keeps ``clearance`` laterally."""

    def __init__(self, rng, clearance, segments, probe, cruise=0.93):
        self.rng = rng
        self.clearance = clearance
        self.segments = segments
        self.probe = probe
        self.cruise = cruise
        self.bounds = np.cumsum([s[0] for s in segments])
        self.half_done = False

    def __call__(self, t, env, short):
        k = int(np.searchsorted(self.bounds, t, side="right"))
        k = min(k, len(self.segments) - 1)
        _, xy_fn, mode, g, rot = self.segments[k]
        eef = np.array(env.sim.data.site_xpos[env.robots[0].eef_site_id])
        dist, _, _ = self.probe(env.sim.data)
        xy = xy_fn(env) if xy_fn is not None else eef[:2]
        a = np.zeros(7)
        # slower sideways while close, so that the height servo keeps up
        lat = 0.35 if dist > 3 * self.clearance else 0.15
        a[:2] = np.clip((xy - eef[:2]) / 0.05 * 0.5, -lat, lat)
        if mode == "up":
            dz = self.cruise - eef[2]
        elif mode == "servo":
            # distance beyond the probe's margin reads inf: descend at a bounded rate
            err = min(dist, 0.05) - self.clearance
            dz = -0.6 * err
        else:  # "side": absolute height, lateral clearance from the xy way-point
            dz = mode[1] - eef[2]
            if dist < self.clearance:
                dz = max(dz, 0.3 * (self.clearance - dist))
        # descend slower as the measured distance shrinks
        lo = -0.3 if dist > 0.02 else (-0.15 if dist > 0.01 else -0.08)
        a[2] = np.clip(dz / 0.05, lo, 0.3)
        # never closer than half the clearance: back off upwards
        if dist < 0.7 * self.clearance:
            a[2] = max(a[2], 0.3)
        a[:3] += self.rng.normal(0, 0.01, 3)
        a[3:6] = rot
        if g == "half":
            # close for HALF_CLOSE_STEPS steps from the segment's start, then hold: the Panda gripper
            # moves its target by 0.01 per substep in the direction of the action's sign, 0 holds it
            # (models/grippers/panda_gripper.py:43-58, called every substep); from the reset's 0 two
            # steps reach 0.5: fingers part-closed, the pads never touch each other
            start = int(self.bounds[k] - self.segments[k][0])
            g = 1.0 if t - start < HALF_CLOSE_STEPS and not self.half_done else 0.0
            if t - start >= HALF_CLOSE_STEPS:
                self.half_done = True
        a[6] = g
        return a


def xy_of(name, kind="geom", offset=(0.0, 0.0)):
    off = np.array(offset)

    def f(env):
        p = geom(env, name) if kind == "geom" else site(env, name)
        return p[:2] + off

    return f


def along(name_a, name_b, frac, offset=(0.0, 0.0)):
    off = np.array(offset)

    def f(env):
        a, b = geom(env, name_a)[:2], geom(env, name_b)[:2]
        return a + frac * (b - a) + off

    return f


ZR = np.zeros(3)
EPISODES = [
    # (name, clearance, segments)
    ("skim_tool_open", 0.002, [
        (12, xy_of("tool_grip_g0"), "up", -1.0, ZR),
        (22, xy_of("tool_grip_g0"), "servo", -1.0, ZR),
        (30, along("tool_grip_g0", "tool_hole1_hc_2", 0.9), "servo", -1.0, ZR),
        (16, None, "up", -1.0, ZR),
    ]),
    ("skim_tool_half_closed", 0.0008, [
        (12, along("tool_grip_g0", "tool_hole2_hc_2", 0.5), "up", "half", ZR),
        (24, along("tool_grip_g0", "tool_hole2_hc_2", 0.5), "servo", 0.0, ZR),
        (28, along("tool_grip_g0", "tool_hole1_hc_2", 0.6), "servo", 0.0, ZR),
        (16, None, "up", -1.0, ZR),
    ]),
    ("skim_frame", 0.0015, [
        (12, xy_of("frame_grip_frame"), "up", -1.0, ZR),
        (22, xy_of("frame_grip_frame"), "servo", -1.0, np.array([0.0, 0.0, 0.04])),
        (30, along("frame_grip_frame", "frame_hook_frame", 1.0), "servo", -1.0, ZR),
        (16, None, "up", -1.0, np.array([0.03, 0.0, 0.0])),
    ]),
    ("skim_frame_tip_to_tool", 0.006, [
        (12, xy_of("frame_tip_cylinder"), "up", "half", ZR),
        (20, xy_of("frame_tip_cylinder"), "servo", 0.0, ZR),
        (28, along("frame_tip_cylinder", "tool_hole1_hc_6", 1.0), "servo", 0.0, ZR),
        (20, xy_of("tool_hole1_hc_2"), "up", -1.0, ZR),
    ]),
    ("skim_tool_hole2_to_grip", 0.0015, [
        (14, xy_of("tool_hole2_hc_2"), "up", -1.0, np.array([0.0, 0.0, 0.05])),
        (22, xy_of("tool_hole2_hc_2"), "servo", -1.0, ZR),
        (28, xy_of("tool_grip_g0"), "servo", -1.0, ZR),
        (16, None, "up", -1.0, ZR),
    ]),
]


# ----------------------------------------------------------------------------- recording


def record():
    import h5py
    import mujoco
    import robosuite

    np.random.seed(SEED)
    random.seed(SEED)
    env = RP.make_env("ToolHang")
    probe_ref = [None]
    install_hooks(env, probe_ref)
    env._dist_log, env._step_no = [], -1
    episodes = []
    only = os.environ.get("NEAR_ONLY")
    for k, (name, clearance, segments) in enumerate(EPISODES):
        if only and name not in only.split(","):
            continue
        rng = np.random.RandomState(SEED * 100 + k)
        probe_ref[0] = None
        obs0, xml = RP.do_reset(env, "reset_to")
        GEOMS["robot"], GEOMS["obj"], _ = geom_sets(env.sim.model)
        assert_no_robot_object_contact(env, "reset")
        probe = Probe(env)
        probe_ref[0] = probe
        obs0 = {kk: np.array(v) for kk, v in obs0.items()}
        init_joint = np.array(env.robots[0].controller.initial_joint)
        pol = Skim(rng, clearance, segments, probe)
        n = sum(s[0] for s in segments)
        assert n == T, (name, n)
        mins, mins_table, worst = [], [], (np.inf, None, None, None)

        def policy(t, env_, short):
            # distances of the states of the previous step: its substep starts + the state after it
            if t > 0:
                close_step(t - 1, env_)
            env_._step_no = t
            env_._dist_log = []
            return pol(t, env_, short)

        def close_step(t, env_):
            nonlocal worst
            dist, dt, pair = probe(env_.sim.data)
            log = env_._dist_log + [(dist, dt, pair, 25)]
            assert len(log) == 26
            dm = min(x[0] for x in log)
            mins.append(dm)
            mins_table.append(min(x[1] for x in log))
            for x in log:
                if x[0] < worst[0]:
                    worst = (x[0], x[2], t, x[3])

        data, rows = RP.run_episode(env, "tool_hang", T, policy)
        close_step(T - 1, env)
        env.sim.forward()  # contacts of the final state (the episode's data is already taken)
        assert_no_robot_object_contact(env, "final state")
        mins, mins_table = np.array(mins), np.array(mins_table)
        assert mins.shape == (T,) and np.all(mins > 0.0), (name, mins.min(), worst)
        assert not np.any(data["success"])
        ep = dict(name=name, xml=xml, data=data, obs=RP.stack_obs(obs0, rows), init_joint=init_joint,
                  min_dist=mins, min_dist_table=mins_table, worst=worst, clearance=clearance)
        episodes.append(ep)
        n_close = int(np.sum(mins < 0.003))
        print(f"  demo_{k} {name:24s} T={T} min robot-object dist {worst[0] * 1e3:.3f} mm "
              f"({worst[1][0]} / {worst[1][1]}, step {worst[2]} substep {worst[3]}); steps < 3 mm: {n_close}; "
              f"min robot-table {mins_table.min() * 1e3:.1f} mm")
    env_args = dict(
        env_name="ToolHang",
        type=1,
        env_kwargs=dict(RP.ENV_KWARGS, robots=["Panda"], controller_configs=RP.controller_config(),
                        horizon=int(env.horizon), ignore_done=bool(env.ignore_done), hard_reset=bool(env.hard_reset),
                        use_object_obs=True, initialization_noise="default"),
    )
    with h5py.File(OUT, "w", track_order=False) as f:
        g = f.create_group("data")
        g.attrs["env_args"] = json.dumps(env_args)
        g.attrs["robosuite_version"] = robosuite.__version__
        g.attrs["mujoco_version"] = mujoco.__version__
        g.attrs["numpy_version"] = np.__version__
        g.attrs["generator"] = "tools/record_tool_hang_near_misses.py"
        g.attrs["total"] = int(sum(len(e["data"]["actions"]) for e in episodes))
        g.attrs["notes"] = (
            "Contact-free ToolHang episodes (no robot-object contact in robosuite's sim.data.contact at any "
            "substep) passing within millimetres of the objects; layout of tools/record_parity_fixtures.py. "
            "min_dist: per env step, the smallest robot-object geom distance (MuJoCo 2.3.2 contact.dist at "
            "margin 0.03 on a scratch model)."
        )
        phys = RP.phys_variant(env, episodes[0]["xml"])[0]
        for k, ep in enumerate(episodes):
            dg = g.create_group(f"demo_{k}")
            dg.attrs["model_file"] = ep["xml"]
            # ToolHang's model does not change between resets (no per-episode model randomisation).
            assert ep["xml"] == episodes[0]["xml"]
            if k == 0:
                # identical for every episode: stored once (size); verify() reads demo_0's
                dg.attrs["model_file_phys"] = phys
            dg.attrs["reset_mode"] = "reset_to"
            dg.attrs["policy"] = ep["name"]
            dg.attrs["num_samples"] = int(len(ep["data"]["actions"]))
            dg.attrs["seed"] = int(SEED)
            dg.attrs["clearance"] = float(ep["clearance"])
            dg.attrs["min_robot_object_dist"] = float(ep["worst"][0])
            dg.attrs["min_dist_pair"] = json.dumps(
                dict(geoms=list(ep["worst"][1]), step=int(ep["worst"][2]), substep=int(ep["worst"][3])))
            for nm, arr in ep["data"].items():
                if nm == "ctrl_substeps":
                    arr = arr[:CTRL_SUBSTEP_ROWS]  # size: the first 10 env steps only
                dg.create_dataset(nm, data=arr, track_times=False, **RP.GZ)
            dg.create_dataset("min_dist", data=ep["min_dist"], track_times=False, **RP.GZ)
            dg.create_dataset("min_dist_table", data=ep["min_dist_table"], track_times=False, **RP.GZ)
            og = dg.create_group("obs")
            og.attrs["keys_in_robosuite_order"] = json.dumps(list(ep["obs"].keys()))
            for nm, arr in ep["obs"].items():
                og.create_dataset(nm, data=arr, track_times=False, **RP.GZ)
            dg.create_dataset("controller_initial_joint", data=ep["init_joint"], track_times=False)
    env.close()
    return OUT


def check_phys(env, dg, state0, tmp):
    """record_parity_fixtures.check_phys on an episode, with demo_0's model_file_phys (stored once)."""

    class Group:
        attrs = dict(dg.attrs)

    Group.attrs.setdefault("model_file_phys", dg.file["data/demo_0"].attrs["model_file_phys"])
    return CHECK_PHYS(env, Group, state0, tmp)


CHECK_PHYS = RP.check_phys


def main():
    RP.check_phys = check_phys
    RP.check_versions()
    print("== tool_hang near misses")
    path = record()
    res = RP.verify("tool_hang", path)
    print(f"  wrote {os.path.relpath(path, RP.REPO)} ({os.path.getsize(path)} bytes)")
    vp = os.path.join(RP.OUT, "verify.json")
    with open(vp) as f:
        old = json.load(f)
    old["tool_hang_near"] = res
    with open(vp, "w") as f:
        json.dump(old, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
