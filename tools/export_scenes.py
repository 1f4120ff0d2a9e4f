#!/usr/bin/env python3
"""Export physics-only MuJoCo scenes of four robosuite 1.4.1 tasks into assets/.

For each of Lift, PickPlaceCan, NutAssemblySquare and ToolHang (Panda, OSC_POSE,
control_freq 20) this script

  * builds the env with robosuite 1.4.1 and takes robosuite's *uncompiled* MJCF
    (``env.model.get_xml()``; exact, unlike the lossy ``env.sim.model.get_xml()``),
  * decides from the compiled model (python mujoco 2.3.2) which geoms are visual-only
    (contype == 0 and conaffinity == 0 and group == 1) and removes exactly those geoms
    from the XML (mapped back by compile order and checked by name),
  * removes meshes no longer referenced, every file texture, the ``texture`` attribute of
    materials that used one, materials and builtin textures no longer referenced,
  * rewrites mesh paths relative to robosuite's ``models/assets/`` tree
    (``<compiler meshdir="../">`` + ``file="robots/panda/meshes/link1.stl"``), copies the
    referenced collision meshes to ``assets/<rel>``, writes ``assets/scenes/<task>.xml``,
  * verifies: sizes of full vs physics-only model, a 1000-step held-arm rollout of both
    (max |dqpos|), loading the scene from another cwd, and (if gcc + Debian libmujoco are
    present) the sizes and the same rollout in MuJoCo 2.2.2 via tools/c/check_scene.c,
  * writes ``assets/scenes/manifest.json`` with everything a port needs (names, addresses,
    init poses, placement-sampler parameters, obs layout) and ``assets/scenes/verify.json``.

Run from anywhere:  /work/venv-rs/bin/python tools/export_scenes.py
(see tools/README.md). Deterministic: seeds numpy/random before building each env.
"""
import argparse
import copy
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ASSETS = os.path.join(REPO, "assets")
SCENES = os.path.join(ASSETS, "scenes")
C_CHECK = os.path.join(REPO, "tools", "c", "check_scene.c")

TASKS = [
    ("Lift", "lift"),
    ("PickPlaceCan", "can"),
    ("NutAssemblySquare", "square"),
    ("ToolHang", "tool_hang"),
]
SEED = 0
HOLD_STEPS = 1000
HOLD_KP = 100.0
HOLD_KD = 10.0


def check_versions():
    import mujoco
    import robosuite

    assert robosuite.__version__ == "1.4.1", f"need robosuite 1.4.1, got {robosuite.__version__}"
    assert mujoco.__version__ == "2.3.2", f"need mujoco 2.3.2, got {mujoco.__version__}"
    assert np.__version__.startswith("1."), f"need numpy<2, got {np.__version__}"


def make_env(task):
    import robosuite as suite
    from robosuite import load_controller_config

    return suite.make(
        task,
        robots="Panda",
        controller_configs=load_controller_config(default_controller="OSC_POSE"),
        has_renderer=False,
        has_offscreen_renderer=False,
        use_camera_obs=False,
        reward_shaping=False,
        control_freq=20,
    )


# ----------------------------------------------------------------------------- XML surgery


def geoms_in_compile_order(root):
    """(parent, geom) pairs in MuJoCo's geom id order: worldbody geoms, then bodies in DFS
    pre-order, each body's geoms in document order."""
    out = []

    def visit(body):
        for ch in list(body):
            if ch.tag == "geom":
                out.append((body, ch))
        for ch in list(body):
            if ch.tag == "body":
                visit(ch)

    visit(root.find("worldbody"))
    return out


def assets_rel(path):
    """'/.../robosuite/models/assets/robots/../x/y.stl' -> 'x/y.stl'."""
    p = os.path.normpath(path)
    key = os.sep + os.path.join("robosuite", "models", "assets") + os.sep
    i = p.rfind(key)
    assert i >= 0, f"mesh path not under robosuite/models/assets: {path}"
    return p[i + len(key):]


# attributes written by mujoco >= 2.3's mj_saveLastXML that MuJoCo 2.2.2 rejects; only their defaults occur
ATTRS_NOT_IN_222 = {"gravcomp": "0", "actdim": "0"}

SCENE_HEADER = (
    "<!-- Physics-only export of robosuite 1.4.1's uncompiled MJCF (env.model.get_xml()) by tools/export_scenes.py.\n"
    "     Visual-only geoms (contype=conaffinity=0, group=1), their meshes, file textures and unused materials removed.\n"
    "     Mesh files are relative to robosuite's models/assets/ tree, which assets/ mirrors (meshdir=\"../\").\n"
    "     robosuite (c) Stanford/UT-Austin et al., MIT licence: see assets/LICENSE-robosuite. -->\n"
)


def bodies_in_compile_order(root):
    """Body elements in MuJoCo body id order (DFS pre-order; id 0 = worldbody)."""
    out = [root.find("worldbody")]

    def visit(body):
        for ch in list(body):
            if ch.tag == "body":
                out.append(ch)
                visit(ch)

    visit(out[0])
    return out


def fmt(v):
    return " ".join(repr(float(x)) for x in v)


def _compiled_iquat(q):
    import mujoco

    xml = ('<mujoco><worldbody><body><inertial pos="0 0 0" quat="%s" mass="1" diaginertia="1 1 1"/>'
           '<joint type="free"/></body></worldbody></mujoco>' % fmt(q))
    return mujoco.MjModel.from_xml_string(xml).body_iquat[1].copy()


def quat_preimage(target):
    """A quaternion whose compiled (re-normalised) value equals target bit for bit (MuJoCo re-normalises
    explicit <inertial quat>, which can move the last bit): target itself, else target scaled by a
    deterministic pseudo-random factor in [0.5, 2) (first hit of up to 5000 tries)."""
    target = np.asarray(target, dtype=np.float64)
    if np.array_equal(_compiled_iquat(target), target):
        return target
    rng = np.random.RandomState(0)
    for s in rng.uniform(0.5, 2.0, 5000):
        q = target * s
        if np.array_equal(_compiled_iquat(q), target):
            return q
    raise RuntimeError(f"no quaternion preimage found for {target!r}")


def strip_visual(xml, m_full, header=SCENE_HEADER, meshdir="../", drop_attrs_222=False,
                 explicit_inertia=False):
    """Return (physics-only xml string, report dict, list of mesh (rel, abs) pairs).

    xml must compile to m_full (python mujoco) with valid absolute mesh paths under robosuite/models/assets.
    drop_attrs_222: also delete ATTRS_NOT_IN_222 (asserting their value is the default), for XML saved by
    mujoco 2.3.x (robomimic model_file) so that it loads in MuJoCo 2.2.2.
    explicit_inertia: give every body without an <inertial> element an explicit one with m_full's compiled
    ipos/iquat/mass/inertia (repr precision). Needed for compiled XML (model_file), which lacks
    inertiagrouprange="0 0": there visual geoms take part in the inertia computation, which changes static
    bodies' masses and, for multi-geom bodies, the principal-axes frame (iquat / order of diaginertia)."""
    import mujoco

    root = ET.fromstring(xml)
    n_explicit = 0
    if explicit_inertia:
        bodies = bodies_in_compile_order(root)
        assert len(bodies) == m_full.nbody, (len(bodies), m_full.nbody)
        for bid, b in enumerate(bodies):
            if bid == 0:
                continue
            assert b.get("name") == mujoco.mj_id2name(m_full, mujoco.mjtObj.mjOBJ_BODY, bid), bid
            if b.find("inertial") is None:
                el = ET.Element("inertial", {
                    "pos": fmt(m_full.body_ipos[bid]), "quat": fmt(quat_preimage(m_full.body_iquat[bid])),
                    "mass": repr(float(m_full.body_mass[bid])), "diaginertia": fmt(m_full.body_inertia[bid]),
                })
                b.insert(0, el)
                n_explicit += 1
    dropped_attrs = {}
    if drop_attrs_222:
        for el in root.iter():
            for a, default in ATTRS_NOT_IN_222.items():
                if a in el.attrib:
                    assert el.attrib[a] == default, (el.tag, a, el.attrib[a])
                    del el.attrib[a]
                    dropped_attrs[a] = dropped_attrs.get(a, 0) + 1
    pairs = geoms_in_compile_order(root)
    assert len(pairs) == m_full.ngeom, (len(pairs), m_full.ngeom)
    dropped = []
    for gid, (parent, g) in enumerate(pairs):
        cname = mujoco.mj_id2name(m_full, mujoco.mjtObj.mjOBJ_GEOM, gid)
        xname = g.get("name")
        assert (cname or None) == (xname or None), f"geom order mismatch at {gid}: {cname} vs {xname}"
        vis_only = (
            m_full.geom_contype[gid] == 0 and m_full.geom_conaffinity[gid] == 0 and m_full.geom_group[gid] == 1
        )
        if vis_only:
            parent.remove(g)
            dropped.append(xname or f"#{gid}")

    asset = root.find("asset")
    # meshes still referenced by remaining geoms
    used_mesh = {g.get("mesh") for _, g in geoms_in_compile_order(root) if g.get("mesh")}
    meshes = []
    dropped_mesh = []
    for el in list(asset):
        if el.tag == "mesh":
            if el.get("name") not in used_mesh:
                asset.remove(el)
                dropped_mesh.append(el.get("name"))
            else:
                absf = el.get("file")
                rel = assets_rel(absf)
                el.set("file", rel)
                meshes.append((rel, os.path.normpath(absf)))
    # textures with files
    file_tex = set()
    dropped_tex = []
    for el in list(asset):
        if el.tag == "texture" and el.get("file"):
            file_tex.add(el.get("name"))
            asset.remove(el)
            dropped_tex.append(el.get("name") or el.get("file"))
    for el in asset.iter("material"):
        if el.get("texture") in file_tex:
            del el.attrib["texture"]
            for a in ("texrepeat", "texuniform"):
                el.attrib.pop(a, None)
    # materials referenced by anything left in the tree (geoms, sites, tendons, skins)
    used_mat = {e.get("material") for e in root.iter() if e.tag != "material" and e.get("material")}
    dropped_mat = []
    for el in list(asset):
        if el.tag == "material" and el.get("name") not in used_mat:
            asset.remove(el)
            dropped_mat.append(el.get("name"))
    used_tex = {e.get("texture") for e in asset.iter("material") if e.get("texture")}
    for el in list(asset):
        if el.tag == "texture" and el.get("name") not in used_tex:
            asset.remove(el)
            dropped_tex.append(el.get("name") or el.get("type"))

    comp = root.find("compiler")
    comp.set("meshdir", meshdir)
    comp.attrib.pop("texturedir", None)
    ET.indent(root, space="  ")
    out = ET.tostring(root, encoding="unicode") + "\n"
    report = dict(
        dropped_attrs_222=dropped_attrs,
        explicit_inertials=n_explicit,
        dropped_geoms=len(dropped),
        dropped_meshes=len(dropped_mesh),
        dropped_textures=dropped_tex,
        dropped_materials=len(dropped_mat),
        kept_meshes=[r for r, _ in meshes],
    )
    return header + out, report, meshes


# ----------------------------------------------------------------------------- verification


def sizes(m):
    return dict(
        nq=int(m.nq), nv=int(m.nv), nu=int(m.nu), na=int(m.na), nbody=int(m.nbody), njnt=int(m.njnt),
        ngeom=int(m.ngeom), nsite=int(m.nsite), nmesh=int(m.nmesh), nmat=int(m.nmat), ntex=int(m.ntex),
        neq=int(m.neq), ntendon=int(m.ntendon), nsensor=int(m.nsensor), nmocap=int(m.nmocap),
    )


def held_arm_rollout(m, state, arm_dof, arm_act, grip_act, steps=HOLD_STEPS):
    """PD + qfrc_bias hold of the arm at its initial pose; gripper ctrl at mid-range
    (0.02, -0.02) as after a robosuite reset. Uses mj_step1 / ctrl / mj_step2."""
    import mujoco

    d = mujoco.MjData(m)
    d.time = state[0]
    d.qpos[:] = state[1:1 + m.nq]
    d.qvel[:] = state[1 + m.nq:1 + m.nq + m.nv]
    mujoco.mj_forward(m, d)
    q0 = d.qpos[arm_dof].copy()  # arm joints are hinges: qposadr == dofadr here
    ncon = 0
    for _ in range(steps):
        mujoco.mj_step1(m, d)
        tau = d.qfrc_bias[arm_dof] + HOLD_KP * (q0 - d.qpos[arm_dof]) - HOLD_KD * d.qvel[arm_dof]
        d.ctrl[arm_act] = tau
        d.ctrl[grip_act] = [0.02, -0.02]
        mujoco.mj_step2(m, d)
        ncon += d.ncon
    return d.qpos.copy(), ncon / steps


def c_check(scene_path, state_path, out_path, workdir):
    """Compile tools/c/check_scene.c against Debian's libmujoco and run it. Returns dict or None."""
    exe = os.path.join(workdir, "check_scene")
    if not os.path.exists(exe):
        r = subprocess.run(["gcc", "-O2", "-o", exe, C_CHECK, "-lmujoco", "-lm"], capture_output=True, text=True)
        if r.returncode != 0:
            print("  [c] gcc failed:", r.stderr.strip()[:500])
            return None
    r = subprocess.run(
        [exe, scene_path, state_path, str(HOLD_STEPS), str(HOLD_KP), str(HOLD_KD), out_path],
        capture_output=True, text=True, cwd="/",
    )
    if r.returncode != 0:
        print("  [c] check failed:", r.stdout[-500:], r.stderr[-500:])
        return None
    res = json.loads(r.stdout)
    vals = np.loadtxt(out_path)
    res["final_qpos"] = vals[:res["nq"]]
    res["body_inertial"] = vals[res["nq"]:].reshape(res["nbody"], 11)  # mass, inertia3, ipos3, iquat4
    return res


def body_inertial(m):
    return np.concatenate([m.body_mass[:, None], m.body_inertia, m.body_ipos, m.body_iquat], axis=1)


# ----------------------------------------------------------------------------- manifest


def name_of(m, objtype, i):
    import mujoco

    return mujoco.mj_id2name(m, objtype, i)


def jsonable(x):
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [jsonable(v) for v in x.tolist()]
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def sampler_desc(s):
    from robosuite.utils.placement_samplers import SequentialCompositeSampler

    if isinstance(s, SequentialCompositeSampler):
        return dict(
            type="SequentialCompositeSampler", name=s.name,
            samplers=[sampler_desc(v) for v in s.samplers.values()],
            sample_args=[v for v in s.sample_args.values()],
        )
    return dict(
        type=type(s).__name__, name=s.name, objects=[o.name for o in s.mujoco_objects],
        x_range=list(map(float, s.x_range)), y_range=list(map(float, s.y_range)),
        rotation=(None if s.rotation is None else (list(map(float, s.rotation)) if np.ndim(s.rotation) else float(s.rotation))),
        rotation_axis=s.rotation_axis,
        ensure_object_boundary_in_range=bool(s.ensure_object_boundary_in_range),
        ensure_valid_placement=bool(s.ensure_valid_placement),
        reference_pos=list(map(float, s.reference_pos)), z_offset=float(s.z_offset),
    )


def object_desc(env, m, o):
    import mujoco

    j = o.joints[0] if o.joints else None
    d = dict(
        name=o.name, cls=type(o).__name__, root_body=o.root_body,
        body_id=int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, o.root_body)),
        joint=j,
        bottom_offset=o.bottom_offset, top_offset=o.top_offset, horizontal_radius=float(o.horizontal_radius),
        contact_geoms=list(o.contact_geoms),
        sites=list(o.sites) if hasattr(o, "sites") else None,
        important_sites=dict(o.important_sites),
        important_geoms=dict(o.important_geoms) if hasattr(o, "important_geoms") else None,
    )
    if j is not None:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        d["qpos_adr"] = int(m.jnt_qposadr[jid])
        d["qvel_adr"] = int(m.jnt_dofadr[jid])
        d["qpos0"] = m.qpos0[m.jnt_qposadr[jid]:m.jnt_qposadr[jid] + 7]
    if hasattr(o, "init_quat"):
        d["init_quat_xyzw"] = np.asarray(o.init_quat, dtype=np.float64)
        d["init_quat_dtype"] = str(np.asarray(o.init_quat).dtype)
    bid = d["body_id"]
    d["body_mass"] = float(m.body_mass[bid])
    d["body_inertia"] = m.body_inertia[bid]
    return d


def env_obs_layout(env):
    obs = env._get_observations(force_update=True)
    layout = []
    for k, v in obs.items():
        a = np.asarray(v)
        layout.append(dict(key=k, shape=list(a.shape), dtype=str(a.dtype)))
    # composition of the concatenated modalities, in order
    comp = {}
    for name, ob in env._observables.items():
        if ob.is_enabled() and ob.is_active():
            comp.setdefault(ob.modality + "-state", []).append(name)
    return layout, comp


def manifest_entry(task, short, env, m, m_full, state0, scene_rel, report):
    import mujoco
    import robosuite.macros as macros

    r = env.robots[0]
    J = mujoco.mjtObj.mjOBJ_JOINT
    joints = []
    for i in range(m.njnt):
        joints.append(dict(
            name=name_of(m, J, i), type=["free", "ball", "slide", "hinge"][m.jnt_type[i]],
            qpos_adr=int(m.jnt_qposadr[i]), dof_adr=int(m.jnt_dofadr[i]),
            body=name_of(m, mujoco.mjtObj.mjOBJ_BODY, m.jnt_bodyid[i]),
            limited=bool(m.jnt_limited[i]), range=m.jnt_range[i], damping=float(m.dof_damping[m.jnt_dofadr[i]]),
            armature=float(m.dof_armature[m.jnt_dofadr[i]]),
        ))
    acts = []
    for i in range(m.nu):
        acts.append(dict(
            name=name_of(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i),
            joint=name_of(m, J, m.actuator_trnid[i, 0]),
            ctrlrange=m.actuator_ctrlrange[i], ctrllimited=bool(m.actuator_ctrllimited[i]),
            forcerange=m.actuator_forcerange[i], forcelimited=bool(m.actuator_forcelimited[i]),
            gear=float(m.actuator_gear[i, 0]), gainprm=m.actuator_gainprm[i, :3],
            biastype=int(m.actuator_biastype[i]), biasprm=m.actuator_biasprm[i, :3],
        ))
    base_bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, r.robot_model.root_body)
    d = mujoco.MjData(m)
    d.qpos[:] = state0[1:1 + m.nq]
    mujoco.mj_forward(m, d)
    layout, comp = env_obs_layout(env)
    eef_site = r.gripper.important_sites["grip_site"]
    e = dict(
        env_name=task,
        scene=scene_rel,
        sizes=sizes(m),
        sizes_full_scene=sizes(m_full),
        state_len=int(1 + m.nq + m.nv),
        state_layout="[time, qpos(nq), qvel(nv)] (robosuite MjSim.get_state().flatten())",
        timestep=float(m.opt.timestep),
        control_freq=20,
        substeps_per_env_step=int(round((1.0 / 20) / macros.SIMULATION_TIMESTEP)),
        horizon=int(env.horizon),
        ignore_done=bool(env.ignore_done),
        hard_reset=bool(env.hard_reset),
        reward_scale=env.reward_scale,
        reward_shaping=bool(env.reward_shaping),
        joints=joints,
        actuators=acts,
        bodies=[name_of(m, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(m.nbody)],
        sites=[name_of(m, mujoco.mjtObj.mjOBJ_SITE, i) for i in range(m.nsite)],
        robot=dict(
            name="Panda",
            naming_prefix=r.robot_model.naming_prefix,
            arm_joints=list(r.robot_model.joints),
            arm_qpos_adr=list(map(int, r._ref_joint_pos_indexes)),
            arm_qvel_adr=list(map(int, r._ref_joint_vel_indexes)),
            arm_actuators=list(r.robot_model.actuators),
            gripper_joints=list(r.gripper.joints),
            gripper_qpos_adr=list(map(int, r._ref_gripper_joint_pos_indexes)),
            gripper_qvel_adr=list(map(int, r._ref_gripper_joint_vel_indexes)),
            gripper_actuators=list(r.gripper.actuators),
            init_qpos=np.asarray(r.robot_model.init_qpos),
            init_qpos_expr="[0, pi/16, 0, -pi/2 - pi/3, 0, pi - 0.2, pi/4]",
            initialization_noise=r.initialization_noise,
            gripper_init_qpos=np.asarray(r.gripper.init_qpos),
            gripper_speed=float(r.gripper.speed),
            gripper_dof=int(r.gripper.dof),
            torque_limits=dict(low=r.torque_limits[0], high=r.torque_limits[1]),
            base_body=r.robot_model.root_body,
            base_pos=d.xpos[base_bid].copy(),
            base_quat_wxyz=d.xquat[base_bid].copy(),
            base_xpos_offset=r.robot_model.base_xpos_offset["table"](0.8) if task != "PickPlaceCan"
            else r.robot_model.base_xpos_offset["bins"],
            eef_site=eef_site,
            eef_body=r.robot_model.eef_name,
            eef_quat_obs_note="robot0_eef_quat = body robot0_right_hand xquat (xyzw), NOT the grip site frame",
            gripper_important_sites=dict(r.gripper.important_sites),
            gripper_important_geoms=dict(r.gripper.important_geoms),
            controller_config={k: v for k, v in r.controller_config.items()
                               if k in ("type", "input_max", "input_min", "output_max", "output_min", "kp",
                                        "damping_ratio", "impedance_mode", "kp_limits", "damping_ratio_limits",
                                        "position_limits", "orientation_limits", "uncouple_pos_ori",
                                        "control_delta", "interpolation", "ramp_ratio")},
            nullspace_joint_kp=10.0,
        ),
        objects=[object_desc(env, m, o) for o in env.model.mujoco_objects],
        placement_initializer=sampler_desc(env.placement_initializer),
        obs_keys=layout,
        obs_modalities=comp,
        export_report=report,
    )
    if task == "Lift":
        cube = env.cube
        gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, cube.contact_geoms[0])
        e["task"] = dict(
            table_full_size=env.table_full_size, table_friction=env.table_friction,
            table_offset=env.table_offset,
            cube_body=cube.root_body, cube_geom=cube.contact_geoms[0],
            cube_half_size_in_scene=m.geom_size[gid].copy(),
            cube_size_min=[0.020, 0.020, 0.020], cube_size_max=[0.022, 0.022, 0.022],
            cube_size_note="BoxObject -> mjcf_utils.get_size: half-size = [np.random.uniform(size_min[i], size_max[i]) "
                           "for i in 0..3] (3 independent draws, per axis) at every _load_model (= every hard reset, "
                           "i.e. every env.reset() with hard_reset=True, before robot noise and placement); the scene "
                           "holds the size drawn after np.random.seed(0) at suite.make",
            success="cube body_xpos z > table_offset z (0.8) + 0.04",
            reward="sparse: 2.25 if success, then * reward_scale / 2.25 -> 1.0",
        )
    elif task == "PickPlaceCan":
        e["task"] = dict(
            bin1_pos=env.bin1_pos, bin2_pos=env.bin2_pos, bin_size=env.bin_size,
            table_full_size=env.table_full_size, table_friction=env.table_friction,
            single_object_mode=env.single_object_mode, object_id=int(env.object_id),
            obj_to_use=env.obj_to_use, obj_names=list(env.obj_names),
            target_bin_placements=env.target_bin_placements,
            cleared_objects_qpos=[10, 10, 10, 1, 0, 0, 0],
            visual_objects=[o.name for o in env.visual_objects],
            success="for the Can (index 3): not not_in_bin(pos, 3) and 1 - tanh(10*|grip_site - can_pos|) < 0.6; "
                    "bin 3 x in (bin2_x, bin2_x + bin_size_x/2), y in (bin2_y, bin2_y + bin_size_y/2), "
                    "z in (bin2_z, bin2_z + 0.1) (strict inequalities)",
        )
    elif task == "NutAssemblySquare":
        pegs = {}
        for p in ("peg1", "peg2"):
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, p)
            pegs[p] = dict(body_pos=m.body_pos[bid].copy(), xpos=d.xpos[bid].copy())
        e["task"] = dict(
            table_full_size=env.table_full_size, table_friction=env.table_friction, table_offset=env.table_offset,
            single_object_mode=env.single_object_mode, nut_id=int(env.nut_id), obj_to_use=env.obj_to_use,
            pegs=pegs, cleared_objects_qpos=[10, 10, 10, 1, 0, 0, 0],
            success="for SquareNut (peg1): |x-peg1_x| < 0.03 and |y-peg1_y| < 0.03 and z < table_offset_z + 0.05, "
                    "and 1 - tanh(10*|grip_site - nut_pos|) < 0.6 (peg positions = body_xpos)",
        )
    elif task == "ToolHang":
        S = mujoco.mjtObj.mjOBJ_SITE
        G = mujoco.mjtObj.mjOBJ_GEOM
        e["task"] = dict(
            table_full_size=env.table_full_size, table_friction=env.table_friction, table_offset=env.table_offset,
            stand_args=env.stand_args, frame_args=env.frame_args, tool_args=env.tool_args,
            # ids in env.obj_*_id refer to robosuite's full model: map them to names there
            important_sites={k: name_of(env.sim.model._model, S, v) for k, v in env.obj_site_id.items()},
            important_geoms={k: name_of(env.sim.model._model, G, v) for k, v in env.obj_geom_id.items()},
            obs_queries=dict(base=("geom", "stand_base"), frame=("site", "frame_intersection_site"),
                             tool=("body", "tool_root")),
            frame_hook_geom="frame_horizontal_frame",
            success="_check_frame_assembled() and _check_tool_on_frame(); see robosuite tool_hang.py",
            thresholds=dict(base_vertical_angle=float(np.pi / 18.0), insertion_tolerance=0.05,
                            tool_hole_dist=float(env.tool_args["inner_radius_1"] - env.frame_args["frame_thickness"] / 2.0),
                            insertion_fraction=[0.05, 1.0], opposite_hole_geoms=[0, env.tool_args["ngeoms"] // 2]),
        )
    return jsonable(e)


# ----------------------------------------------------------------------------- main


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--no-c", action="store_true", help="skip the Debian MuJoCo 2.2.2 check")
    args = ap.parse_args()
    check_versions()
    import mujoco
    import robosuite

    os.makedirs(SCENES, exist_ok=True)
    manifest = dict(
        generator="tools/export_scenes.py",
        versions=dict(robosuite=robosuite.__version__, mujoco=mujoco.__version__, numpy=np.__version__,
                      python=sys.version.split()[0]),
        seed=SEED,
        notes=[
            "All quaternions in MuJoCo fields (qpos, body_quat, xquat) are wxyz; fields ending _xyzw are xyzw.",
            "Scenes are physics-only: visual-only geoms removed; qpos/qvel/actuator/joint layout identical to robosuite.",
        ],
        tasks={},
    )
    verify = {}
    all_meshes = {}
    tmp = tempfile.mkdtemp(prefix="export_scenes_")
    for task, short in TASKS:
        print(f"== {task}")
        np.random.seed(SEED)
        random.seed(SEED)
        env = make_env(task)
        xml = env.model.get_xml()
        # state consistent with this XML: the constructor's own (noisy) _reset_internal
        state0 = np.asarray(env.sim.get_state().flatten(), dtype=np.float64)
        m_env = env.sim.model._model
        m_full = mujoco.MjModel.from_xml_string(xml)
        assert sizes(m_full) == sizes(m_env), (sizes(m_full), sizes(m_env))
        phys_xml, report, meshes = strip_visual(xml, m_full)
        for rel, src in meshes:
            all_meshes[rel] = src
            dst = os.path.join(ASSETS, rel)
            os.makedirs(os.path.dirname(dst), exist_ok=True)
            shutil.copyfile(src, dst)
        scene = os.path.join(SCENES, f"{short}.xml")
        with open(scene, "w") as f:
            f.write(phys_xml)
        # load from a different cwd via path (relative mesh resolution)
        old = os.getcwd()
        os.chdir("/")
        m = mujoco.MjModel.from_xml_path(scene)
        os.chdir(old)
        s_full, s_phys = sizes(m_full), sizes(m)
        for k in ("nq", "nv", "nu", "na", "nbody", "njnt", "nsite", "neq", "ntendon", "nsensor", "nmocap"):
            assert s_full[k] == s_phys[k], (k, s_full[k], s_phys[k])
        # masses / inertias of all bodies must be unchanged
        dmass = float(np.max(np.abs(m.body_mass - m_full.body_mass)))
        dinert = float(max(np.max(np.abs(m.body_inertia - m_full.body_inertia)),
                           np.max(np.abs(m.body_ipos - m_full.body_ipos)),
                           np.max(np.abs(m.body_iquat - m_full.body_iquat))))
        r = env.robots[0]
        arm_dof = np.array(r._ref_joint_vel_indexes)
        arm_act = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in r.robot_model.actuators])
        grip_act = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in r.gripper.actuators])
        assert list(arm_act) == list(range(7)) and list(grip_act) == [7, 8]
        assert list(arm_dof) == list(range(7))
        q_full, ncon_full = held_arm_rollout(m_full, state0, arm_dof, arm_act, grip_act)
        q_phys, ncon_phys = held_arm_rollout(m, state0, arm_dof, arm_act, grip_act)
        dq = float(np.max(np.abs(q_full - q_phys)))
        dq_arm = float(np.max(np.abs(q_full[:9] - q_phys[:9])))
        v = dict(
            sizes_full_232=s_full, sizes_phys_232=s_phys,
            max_abs_dbody_mass=dmass, max_abs_dbody_inertia=dinert,
            hold_steps=HOLD_STEPS, hold_kp=HOLD_KP, hold_kd=HOLD_KD,
            hold_max_abs_dqpos_full_vs_phys_232=dq, hold_max_abs_dqpos_robot_full_vs_phys_232=dq_arm,
            hold_mean_ncon_full=ncon_full, hold_mean_ncon_phys=ncon_phys,
            hold_final_qpos_phys_232=q_phys,
            hold_max_abs_qpos_change=float(np.max(np.abs(q_phys - state0[1:1 + m.nq]))),
            scene_bytes=os.path.getsize(scene),
        )
        print(f"  sizes full {s_full['ngeom']} geoms / phys {s_phys['ngeom']} geoms, nq {m.nq} nv {m.nv} nu {m.nu}"
              f" nbody {m.nbody}; dmass {dmass:.3g}; hold max|dqpos| full vs phys (2.3.2) = {dq:.3g}")
        if not args.no_c:
            sp = os.path.join(tmp, f"{short}_state0.txt")
            np.savetxt(sp, state0, fmt="%.17g")
            fullp = os.path.join(tmp, f"{short}_full.xml")
            with open(fullp, "w") as f:
                f.write(xml)
            c_phys = c_check(scene, sp, os.path.join(tmp, f"{short}_c_phys.txt"), tmp)
            c_full = c_check(fullp, sp, os.path.join(tmp, f"{short}_c_full.txt"), tmp)
            if c_phys is not None:
                keys = ("nq", "nv", "nu", "na", "nbody", "njnt", "ngeom", "nsite", "nmesh")
                v["sizes_phys_222"] = {k: c_phys[k] for k in keys}
                v["mujoco_c_version"] = c_phys["version"]
                v["sizes_phys_222_equal_232"] = all(c_phys[k] == s_phys[k] for k in keys)
                v["hold_max_abs_dqpos_phys_222_vs_232"] = float(np.max(np.abs(c_phys["final_qpos"] - q_phys)))
                v["body_inertial_phys_222_equal_232"] = bool(np.array_equal(c_phys["body_inertial"], body_inertial(m)))
                print(f"  2.2.2 phys sizes equal: {v['sizes_phys_222_equal_232']}; hold 2.2.2 vs 2.3.2 (phys) max|dq| ="
                      f" {v['hold_max_abs_dqpos_phys_222_vs_232']:.3g}")
            if c_full is not None:
                v["sizes_full_222_equal_232"] = all(c_full[k] == s_full[k] for k in ("nq", "nv", "nu", "nbody", "ngeom"))
                v["hold_max_abs_dqpos_full_222_vs_232"] = float(np.max(np.abs(c_full["final_qpos"] - q_full)))
                v["hold_max_abs_dqpos_full_222_vs_phys_222"] = (
                    float(np.max(np.abs(c_full["final_qpos"] - c_phys["final_qpos"]))) if c_phys is not None else None)
                print(f"  2.2.2 full vs 2.3.2 full max|dq| = {v['hold_max_abs_dqpos_full_222_vs_232']:.3g}")
        verify[short] = v
        manifest["tasks"][short] = manifest_entry(task, short, env, m, m_full, state0, f"scenes/{short}.xml", report)
        manifest["tasks"][short]["export_state0"] = jsonable(state0)
        env.close()
    manifest["meshes"] = {rel: os.path.getsize(os.path.join(ASSETS, rel)) for rel in sorted(all_meshes)}
    with open(os.path.join(SCENES, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
        f.write("\n")
    with open(os.path.join(SCENES, "verify.json"), "w") as f:
        json.dump(jsonable(verify), f, indent=1)
        f.write("\n")
    # licence
    import robosuite as rs
    dist = os.path.join(os.path.dirname(os.path.dirname(rs.__file__)), f"robosuite-{rs.__version__}.dist-info", "LICENSE")
    shutil.copyfile(dist, os.path.join(ASSETS, "LICENSE-robosuite"))
    shutil.rmtree(tmp, ignore_errors=True)
    total = 0
    for dp, _, fs in os.walk(ASSETS):
        for fn in fs:
            total += os.path.getsize(os.path.join(dp, fn))
    print(f"assets/ total {total} bytes")


if __name__ == "__main__":
    main()
