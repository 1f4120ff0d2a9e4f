#!/usr/bin/env python3
"""Copy robosuite 1.4.1's bundled Lift demonstrations and make physics-only models for them.

* tests/fixtures/robosuite_lift_demo.hdf5: byte copy of
  robosuite/models/assets/demonstrations/lift/demo.hdf5 (3 Panda OSC_POSE demos recorded with robosuite
  1.4.0; MIT licence, robosuite).
* tests/fixtures/robosuite_lift_demo_models/demo_<n>.xml: each demo's `model_file` attribute with its
  absolute mesh/texture paths (from the recording machine) remapped like robosuite's `edit_model_xml`, then
  made physics-only exactly as tools/export_scenes.py / record_parity_fixtures.py do (visual-only geoms,
  unused meshes, file textures removed; explicit <inertial> with the inertia model_file compiles to for
  bodies without one; mesh paths relative to assets/ with meshdir="../../../assets/", so the file loads
  from any cwd).
* tests/fixtures/robosuite_lift_demo_models/verify.json: per demo, sizes and a 1000-step held-arm rollout
  from states[0]: model_file (python mujoco 2.3.2) vs the physics-only XML (2.3.2, and Debian 2.2.2 via
  tools/c/check_scene.c).

Run: /work/venv-rs/bin/python tools/export_lift_demo.py
"""
import json
import os
import shutil
import sys
import tempfile

import numpy as np

sys.dont_write_bytecode = True  # no tools/__pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import export_scenes as XS  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIX = os.path.join(REPO, "tests", "fixtures")
OUTDIR = os.path.join(FIX, "robosuite_lift_demo_models")
ASSETS = os.path.join(REPO, "assets")

HEADER = (
    "<!-- Physics-only variant of model_file of {demo} in tests/fixtures/robosuite_lift_demo.hdf5 (robosuite\n"
    "     1.4.1's bundled Lift demo, recorded with robosuite 1.4.0; MIT licence, see assets/LICENSE-robosuite),\n"
    "     made by tools/export_lift_demo.py: visual-only geoms, their meshes and file textures removed, explicit\n"
    "     <inertial> (as model_file compiles) for bodies without one, meshes relative to assets/. -->\n"
)


def remap(xml):
    """robosuite's edit_model_xml: rewrite every mesh/texture path after its last 'robosuite' component onto
    the installed robosuite package."""
    import xml.etree.ElementTree as ET

    import robosuite

    base = os.path.split(robosuite.__file__)[0].split("/")
    root = ET.fromstring(xml)
    asset = root.find("asset")
    for el in asset.findall("mesh") + asset.findall("texture"):
        p = el.get("file")
        if p is None:
            continue
        parts = p.split("/")
        i = max(k for k, v in enumerate(parts) if v == "robosuite")
        el.set("file", "/".join(base + parts[i + 1:]))
    return ET.tostring(root, encoding="unicode")


def main():
    XS.check_versions()
    import h5py
    import mujoco
    import robosuite

    src = os.path.join(os.path.dirname(robosuite.__file__), "models", "assets", "demonstrations", "lift", "demo.hdf5")
    dst = os.path.join(FIX, "robosuite_lift_demo.hdf5")
    shutil.copyfile(src, dst)
    os.makedirs(OUTDIR, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="lift_demo_")
    verify = {}
    with h5py.File(dst, "r") as f:
        for name in sorted(f["data"].keys(), key=lambda s: int(s.split("_")[1])):
            g = f["data"][name]
            xml = remap(g.attrs["model_file"])
            m_full = mujoco.MjModel.from_xml_string(xml)
            phys, report, meshes = XS.strip_visual(xml, m_full, header=HEADER.format(demo=name),
                                                   meshdir="../../../assets/", drop_attrs_222=True,
                                                   explicit_inertia=True)
            for rel, _ in meshes:
                assert os.path.exists(os.path.join(ASSETS, rel)), rel
            path = os.path.join(OUTDIR, f"{name}.xml")
            with open(path, "w") as out:
                out.write(phys)
            old = os.getcwd()
            os.chdir("/")
            m = mujoco.MjModel.from_xml_path(path)
            os.chdir(old)
            for k in ("nq", "nv", "nu", "na", "nbody", "njnt", "nsite"):
                assert getattr(m, k) == getattr(m_full, k), k
            assert np.array_equal(XS.body_inertial(m), XS.body_inertial(m_full))
            state0 = g["states"][0]
            arm, act, grip = np.arange(7), np.arange(7), np.array([7, 8])
            q_full, ncon = XS.held_arm_rollout(m_full, state0, arm, act, grip)
            q_phys, _ = XS.held_arm_rollout(m, state0, arm, act, grip)
            v = dict(
                T=int(g["actions"].shape[0]), nq=int(m.nq), nv=int(m.nv), nu=int(m.nu), nbody=int(m.nbody),
                ngeom_full=int(m_full.ngeom), ngeom_phys=int(m.ngeom), nmesh_phys=int(m.nmesh),
                cube_half_size=m.geom_size[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "cube_g0")].tolist(),
                dropped_attrs_222=report["dropped_attrs_222"], explicit_inertials=report["explicit_inertials"],
                hold_dqpos_full_vs_phys_232=float(np.max(np.abs(q_full - q_phys))), hold_mean_ncon=ncon,
                hold_final_qpos_phys_232=q_phys.tolist(),
            )
            sp = os.path.join(tmp, "s.txt")
            np.savetxt(sp, state0, fmt="%.17g")
            c = XS.c_check(path, sp, os.path.join(tmp, "q.txt"), tmp)
            if c is not None:
                v["phys_222_sizes_equal"] = all(c[k] == getattr(m, k) for k in ("nq", "nv", "nu", "nbody", "ngeom"))
                v["body_inertial_phys_222_equal_full_232"] = bool(np.array_equal(c["body_inertial"],
                                                                                 XS.body_inertial(m_full)))
                v["hold_dqpos_phys_222_vs_232"] = float(np.max(np.abs(c["final_qpos"] - q_phys)))
            verify[name] = v
            print(name, {k: v[k] for k in v if k != "hold_final_qpos_phys_232"})
    with open(os.path.join(OUTDIR, "verify.json"), "w") as out:
        json.dump(verify, out, indent=1)
        out.write("\n")
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
