#!/usr/bin/env python3
"""robomimic 0.3.0 interop fixtures: files made / read by robomimic's own code (tests/fixtures/robomimic/).

Part A -- a true robomimic low-dim file from real robosuite data:
  copies tests/fixtures/robosuite_lift_demo.hdf5 (robosuite's 3 bundled human Lift demos, recorded with
  robosuite 1.4.0) to a temp dir and runs robomimic's own, unmodified scripts on the copy:
      python <robomimic>/scripts/conversion/convert_robosuite.py --dataset demo.hdf5
      python <robomimic>/scripts/dataset_states_to_obs.py --dataset demo.hdf5 --output_name low_dim.hdf5 \
          --done_mode 2 --compress
  1. First on an untouched copy (a probe): it fails in robosuite 1.4.1's reset_from_xml_string, because
     1.4.1's Panda model names a geom robot0_link7_collision that the 1.4.0 model_file does not have. The
     error is recorded in the report.
  2. Then on a copy whose model_file attributes got exactly one inserted line inside body robot0_link7:
        <geom name="robot0_link7_collision" type="mesh" contype="0" conaffinity="0" group="0" mesh="robot0_link7"/>
     (the mesh asset robot0_link7 is already declared, unused, in the 1.4.0 XML; contype=conaffinity=0 so
     it never collides, and the body has an explicit <inertial>, so the compiled physics is unchanged:
     checked here -- body mass/inertia bit-equal, 300-step rollout from states[0] bit-identical).
  Output: tests/fixtures/robomimic/lift_human_low_dim.hdf5 (byte-for-byte robomimic's output file).

Part B -- robomimic reads OUR file, tests/fixtures/robomimic/dgn_written_lift.hdf5 (written by the Rust
writer, envs/src/robomimic.rs), if present:
  1. robomimic.utils.dataset.SequenceDataset (obs keys robot0_eef_pos, robot0_eef_quat, robot0_gripper_qpos,
     object; seq_length 1; hdf5_cache_mode "all"; filter_by_attribute None and each mask): number of samples,
     and every sample's actions/rewards/dones/obs/next_obs against the file. Where robomimic fails, the
     exact exception is recorded, and the check is repeated with the keys the file does have
     ("object-state" for "object") so that the rest of the reading is still checked.
     Also robomimic's get_env_metadata_from_dataset / get_shape_metadata_from_dataset and its
     scripts/get_dataset_info.py.
  2. dataset_states_to_obs.py --done_mode 2 --compress on a copy: first untouched (probe; the error is
     recorded), then -- if robosuite cannot load our model_file -- on a copy whose model_file is
     "re-dressed": robosuite 1.4.1's own uncompiled Lift MJCF (env.model.get_xml()) with cube_g0 and
     cube_g0_vis given our model_file's cube_g0 size. Checked here: the physics-only projection of the
     re-dressed XML (tools/export_scenes.strip_visual) equals our model_file element by element, and a
     300-step rollout is bit-identical in both. Output:
     tests/fixtures/robomimic/dgn_written_lift_regenerated.hdf5 (byte-for-byte robomimic's output file).

Everything checked goes to tests/fixtures/robomimic/interop_report.json (no timestamps or temp paths) and
is printed. Refuses to run unless robomimic==0.3.0, robosuite==1.4.1, mujoco==2.3.2 (numpy 1.x).

Run (venv set up as in tools/README.md, section "robomimic interop"):
    /work/venv-robomimic/bin/python tools/robomimic_interop.py            # part A, then B if the file exists
    /work/venv-robomimic/bin/python tools/robomimic_interop.py --part A   # or --part B
"""
import argparse
import hashlib
import importlib.metadata as md
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import numpy as np

sys.dont_write_bytecode = True  # no tools/__pycache__

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIX = os.path.join(REPO, "tests", "fixtures")
OUT = os.path.join(FIX, "robomimic")
SRC_DEMO = os.path.join(FIX, "robosuite_lift_demo.hdf5")
A_OUT = os.path.join(OUT, "lift_human_low_dim.hdf5")
B_IN = os.path.join(OUT, "dgn_written_lift.hdf5")
B_OUT = os.path.join(OUT, "dgn_written_lift_regenerated.hdf5")
REPORT = os.path.join(OUT, "interop_report.json")

REQUIRED = {"robomimic": "0.3.0", "robosuite": "1.4.1", "mujoco": "2.3.2"}
RECORDED = ["robomimic", "robosuite", "mujoco", "numpy", "h5py", "torch", "torchvision", "free-mujoco-py",
            "Cython", "scipy", "numba", "matplotlib", "tqdm", "termcolor", "six"]
SEQ_KEYS = ["robot0_eef_pos", "robot0_eef_quat", "robot0_gripper_qpos", "object"]
DATASET_KEYS = ["actions", "rewards", "dones"]
LINK7_GEOM = '<geom name="robot0_link7_collision" type="mesh" contype="0" conaffinity="0" group="0" mesh="robot0_link7"/>'
ROLLOUT_STEPS = 300


# ----------------------------------------------------------------------------- setup


def check_versions():
    got = {}
    for p in RECORDED:
        try:
            got[p] = md.version(p)
        except md.PackageNotFoundError:
            got[p] = None
    bad = {p: (v, got[p]) for p, v in REQUIRED.items() if got[p] != v}
    if bad:
        sys.exit(f"refusing to run: need {REQUIRED}, got " + ", ".join(f"{p}={g}" for p, (_, g) in bad.items()))
    if not (got["numpy"] or "").startswith("1."):
        sys.exit(f"refusing to run: need numpy<2, got {got['numpy']}")
    got["python"] = sys.version.split()[0]
    return got


def robomimic_dir():
    import robomimic  # light: robomimic/__init__.py only holds dataset registries

    assert robomimic.__version__ == "0.3.0", robomimic.__version__
    return os.path.dirname(robomimic.__file__)


def run_rm_script(rel, args, cwd, log):
    """Run one of robomimic's scripts, unmodified, with this interpreter; full output to log."""
    path = os.path.join(robomimic_dir(), rel)
    cmd = [sys.executable, path] + list(args)
    p = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    with open(log, "w") as f:
        f.write(p.stdout)
    p.stdout = p.stdout.replace(cwd + os.sep, "")  # no temp paths in the report
    shown = ["python", "<robomimic>/" + rel] + [os.path.basename(a) if os.path.isabs(a) else a for a in args]
    return dict(command=" ".join(shown), returncode=p.returncode, error=last_error(p.stdout) if p.returncode else None,
                output=p.stdout)


def last_error(text):
    """The exception line of a Python traceback (shortened after 'Available')."""
    lines = [l for l in text.splitlines() if l.strip()]
    for l in reversed(lines):
        if re.match(r"^[A-Za-z_][\w.]*(Error|Exception)\b", l) or l.startswith("Exception"):
            i = l.find(" Available ")
            return l if i < 0 else l[:i] + " Available ... (list cut)"
    return lines[-1] if lines else ""


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for b in iter(lambda: f.read(1 << 20), b""):
            h.update(b)
    return h.hexdigest()


def demo_order(names):
    return sorted(names, key=lambda s: int(s[5:]))


# ----------------------------------------------------------------------------- layout


def attr_desc(obj, k):
    aid = obj.attrs.get_id(k)
    v = obj.attrs[k]
    d = dict(name=k, dtype=str(aid.dtype), shape=list(aid.shape))
    h5t = aid.get_type()
    import h5py

    if isinstance(h5t, h5py.h5t.TypeStringID):
        d["h5_string"] = dict(variable=bool(h5t.is_variable_str()),
                              cset="utf-8" if h5t.get_cset() == h5py.h5t.CSET_UTF8 else "ascii")
    if isinstance(v, bytes):
        v = v.decode("utf-8", "replace")
    if isinstance(v, str):
        d["len"] = len(v)
        if len(v) > 120:
            d["sha256"] = hashlib.sha256(v.encode()).hexdigest()
            d["head"] = v[:80]
        else:
            d["value"] = v
    elif isinstance(v, np.ndarray):
        d["value"] = v.tolist()
    else:
        d["value"] = v.item() if hasattr(v, "item") else v
    return d


def layout(path):
    """Every group / dataset (shape, dtype, filters) / attribute of an HDF5 file."""
    import h5py

    items = []
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            e = dict(path=name)
            if isinstance(obj, h5py.Dataset):
                e.update(kind="dataset", shape=list(obj.shape), dtype=str(obj.dtype),
                         compression=obj.compression, compression_opts=obj.compression_opts,
                         shuffle=bool(obj.shuffle), chunks=list(obj.chunks) if obj.chunks else None)
                if obj.dtype.kind == "S":
                    e["value"] = [x.decode() for x in obj[()]]
            else:
                e["kind"] = "group"
            if len(obj.attrs):
                e["attrs"] = [attr_desc(obj, k) for k in obj.attrs]
            items.append(e)

        root_attrs = [attr_desc(f, k) for k in f.attrs]
        f.visititems(visit)
    return dict(file=os.path.relpath(path, REPO), bytes=os.path.getsize(path), sha256=sha256(path),
                root_attrs=root_attrs, items=items)


def print_layout(lay):
    print(f"  {lay['file']}: {lay['bytes']} bytes, sha256 {lay['sha256'][:16]}...")
    for e in lay["items"]:
        if e["kind"] == "dataset":
            extra = f" gzip{e['compression_opts']}" if e["compression"] == "gzip" else ""
            v = f" = {e['value']}" if "value" in e else ""
            print(f"    {e['path']:50s} {str(tuple(e['shape'])):12s} {e['dtype']}{extra}{v}")
        else:
            print(f"    {e['path']}/")
        for a in e.get("attrs", []):
            v = a.get("value", f"<{a.get('len')} chars, {a.get('head', '')[:40]!r}...>")
            print(f"        @{a['name']} ({a['dtype']}{', ' + str(a.get('h5_string')) if 'h5_string' in a else ''}): "
                  f"{str(v)[:100]}")


# ----------------------------------------------------------------------------- mujoco helpers


def remap(xml):
    """robosuite 1.4.1's own edit_model_xml (self is unused there)."""
    from robosuite.environments.base import MujocoEnv

    return MujocoEnv.edit_model_xml(None, xml)


def rollout(xml, state, steps=ROLLOUT_STEPS):
    """steps of mj_step from state = [time, qpos, qvel] with a fixed, mildly varying ctrl."""
    import mujoco

    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.time = state[0]
    d.qpos[:] = state[1:1 + m.nq]
    d.qvel[:] = state[1 + m.nq:1 + m.nq + m.nv]
    mujoco.mj_forward(m, d)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    out = []
    for t in range(steps):
        d.ctrl[:] = lo + (hi - lo) * (0.5 + 0.1 * np.sin(0.05 * t + np.arange(m.nu)))
        mujoco.mj_step(m, d)
        out.append(np.concatenate([d.qpos, d.qvel]))
    return m, np.array(out)


def same_physics(xml_a, xml_b, state):
    """Compiled body inertials equal and a ROLLOUT_STEPS-step rollout bit-identical."""
    ma, qa = rollout(xml_a, state)
    mb, qb = rollout(xml_b, state)
    r = dict(ngeom=[int(ma.ngeom), int(mb.ngeom)])
    for k in ("nq", "nv", "nu", "nbody", "njnt"):
        assert getattr(ma, k) == getattr(mb, k), k
    for k in ("body_mass", "body_inertia", "body_ipos", "body_iquat", "dof_armature", "dof_damping",
              "dof_frictionloss", "jnt_range", "actuator_gear", "actuator_ctrlrange"):
        r[f"max_abs_d_{k}"] = float(np.max(np.abs(getattr(ma, k) - getattr(mb, k))))
    r[f"rollout_{ROLLOUT_STEPS}_max_abs_d_qpos_qvel"] = float(np.max(np.abs(qa - qb)))
    r["identical"] = all(v == 0.0 for k, v in r.items() if k.startswith("max_abs") or k.startswith("rollout"))
    return r


# ----------------------------------------------------------------------------- file checks


def check_robomimic_output(src, out):
    """robomimic's dataset_states_to_obs output vs its input: states/actions copied, obs/next_obs chained."""
    import h5py

    res = dict(demos={})
    with h5py.File(src, "r") as fs, h5py.File(out, "r") as fo:
        assert demo_order(fs["data"].keys()) == demo_order(fo["data"].keys())
        for ep in demo_order(fo["data"].keys()):
            gs, go = fs["data"][ep], fo["data"][ep]
            T = go["actions"].shape[0]
            e = dict(num_samples=int(go.attrs["num_samples"]), T=T)
            e["states_equal_input"] = bool(np.array_equal(gs["states"][()], go["states"][()]))
            e["actions_equal_input"] = bool(np.array_equal(gs["actions"][()], go["actions"][()]))
            e["model_file_equal_input"] = gs.attrs["model_file"] == go.attrs["model_file"]
            keys = sorted(go["obs"].keys())
            e["obs_keys"] = {k: [list(go["obs"][k].shape[1:]), str(go["obs"][k].dtype)] for k in keys}
            e["next_obs_keys_same"] = sorted(go["next_obs"].keys()) == keys
            e["obs[t+1]==next_obs[t]"] = all(np.array_equal(go["obs"][k][1:], go["next_obs"][k][:-1]) for k in keys)
            r, dn = go["rewards"][()], go["dones"][()]
            e["rewards"] = dict(dtype=str(r.dtype), sum=float(r.sum()), first_1=int(np.argmax(r > 0)) if r.any() else None)
            e["dones"] = dict(dtype=str(dn.dtype), sum=int(dn.sum()), first_1=int(np.argmax(dn > 0)) if dn.any() else None,
                              last=int(dn[-1]))
            res["demos"][ep] = e
        res["mask"] = {k: [x.decode() for x in fo["mask"][k][()]] for k in fo["mask"]} if "mask" in fo else None
        res["mask_equal_input"] = ("mask" in fs) == ("mask" in fo) and (
            "mask" not in fs or all(np.array_equal(fs["mask"][k][()], fo["mask"][k][()]) for k in fs["mask"]))
        res["env_args"] = json.loads(fo["data"].attrs["env_args"])
        res["total"] = int(fo["data"].attrs["total"])
    return res


def seq_dataset_check(path, obs_keys, filter_key):
    """Load with robomimic's SequenceDataset and compare every sample with the file (h5py)."""
    import h5py
    import robomimic.utils.obs_utils as ObsUtils
    from robomimic.utils.dataset import SequenceDataset

    kw = dict(hdf5_path=path, obs_keys=tuple(obs_keys), dataset_keys=tuple(DATASET_KEYS), frame_stack=1,
              seq_length=1, pad_frame_stack=True, pad_seq_length=True, get_pad_mask=False, goal_mode=None,
              hdf5_cache_mode="all", hdf5_use_swmr=True, hdf5_normalize_obs=False,
              filter_by_attribute=filter_key, load_next_obs=True)
    res = dict(obs_keys=list(obs_keys), filter_by_attribute=filter_key,
               kwargs={k: v for k, v in kw.items() if k != "hdf5_path"})
    try:
        ObsUtils.initialize_obs_utils_with_obs_specs({"obs": {"low_dim": list(obs_keys), "rgb": []}})
        ds = SequenceDataset(**kw)
    except Exception as ex:  # noqa: BLE001 -- the exact error is the finding
        res["ok"] = False
        res["error"] = f"{type(ex).__name__}: {ex}"
        return res
    with h5py.File(path, "r") as f:
        if filter_key is None:
            demos = demo_order(f["data"].keys())
        else:
            demos = demo_order([x.decode() for x in f["mask"][filter_key][()]])
        expect = sum(int(f["data"][d].attrs["num_samples"]) for d in demos)
        res.update(demos=demos, len=len(ds), expected_len=expect, len_ok=len(ds) == expect)
        maxdiff = {}
        dtypes = {}
        i = 0
        n_cmp = 0
        for d in demos:
            g = f["data"][d]
            file_vals = {k: g[k][()] for k in DATASET_KEYS if k in g}
            for k in DATASET_KEYS:
                if k not in g:
                    file_vals[k] = np.zeros((int(g.attrs["num_samples"]), 1))
            obs = {k: g["obs"][k][()] for k in obs_keys}
            nobs = {k: g["next_obs"][k][()] for k in obs_keys}
            for t in range(int(g.attrs["num_samples"])):
                s = ds[i]
                for k in DATASET_KEYS:
                    a = np.asarray(s[k])
                    dtypes[k] = str(a.dtype)
                    ref = np.asarray(file_vals[k][t], dtype=np.float32).reshape(a.shape[1:])
                    maxdiff[k] = max(maxdiff.get(k, 0.0), float(np.max(np.abs(a[0] - ref))))
                for pre, src in (("obs", obs), ("next_obs", nobs)):
                    for k in obs_keys:
                        a = np.asarray(s[pre][k])
                        dtypes[f"{pre}/{k}"] = str(a.dtype)
                        assert a.shape == (1,) + src[k].shape[1:], (a.shape, src[k].shape)
                        maxdiff[f"{pre}/{k}"] = max(maxdiff.get(f"{pre}/{k}", 0.0),
                                                    float(np.max(np.abs(a[0] - src[k][t]))))
                n_cmp += 1
                i += 1
        res.update(samples_compared=n_cmp, sample_dtypes=dtypes, max_abs_diff=maxdiff,
                   all_equal=all(v == 0.0 for v in maxdiff.values()),
                   sample0_keys=sorted(ds[0].keys()) if len(ds) else None)
    res["ok"] = bool(res["len_ok"] and res["all_equal"])
    return res


def file_utils_check(path, obs_keys):
    import robomimic.utils.file_utils as FileUtils
    import robomimic.utils.obs_utils as ObsUtils

    res = {}
    try:
        em = FileUtils.get_env_metadata_from_dataset(dataset_path=path)
        res["env_meta"] = dict(env_name=em.get("env_name"), type=em.get("type"), env_version=em.get("env_version"),
                               env_kwargs_keys=sorted(em.get("env_kwargs", {})))
    except Exception as ex:  # noqa: BLE001
        res["env_meta_error"] = f"{type(ex).__name__}: {ex}"
    try:
        ObsUtils.initialize_obs_utils_with_obs_specs({"obs": {"low_dim": list(obs_keys), "rgb": []}})
        sm = FileUtils.get_shape_metadata_from_dataset(dataset_path=path, all_obs_keys=list(obs_keys))
        res["shape_meta"] = {k: (list(v) if isinstance(v, (list, tuple)) else
                                 {kk: list(vv) for kk, vv in v.items()} if isinstance(v, dict) else v)
                             for k, v in sm.items()}
    except Exception as ex:  # noqa: BLE001
        res["shape_meta_error"] = f"{type(ex).__name__}: {ex}"
    return res


def dataset_info(path, tmp, tag):
    r = run_rm_script("scripts/get_dataset_info.py", ["--dataset", path, "--verbose"], cwd=tmp,
                      log=os.path.join(tmp, f"get_dataset_info_{tag}.log"))
    out = r.pop("output")
    keep = [l for l in out.splitlines() if l.startswith(("total ", "traj length", "action ", "filter key"))]
    r["summary"] = keep
    return r


def seq_checks(path, keys_fallback=None):
    """SequenceDataset with SEQ_KEYS, filter None and every mask; on failure also with keys_fallback."""
    import h5py

    with h5py.File(path, "r") as f:
        masks = sorted(f["mask"].keys()) if "mask" in f else []
    out = []
    for keys in [SEQ_KEYS] + ([keys_fallback] if keys_fallback else []):
        for fk in [None] + masks:
            r = seq_dataset_check(path, keys, fk)
            print(f"  SequenceDataset keys={keys} filter={fk}: " +
                  (f"len {r['len']} (expected {r['expected_len']}), {r['samples_compared']} samples, all equal: "
                   f"{r['all_equal']}" if "len" in r else f"FAILED: {r['error']}"))
            out.append(r)
        if all(r["ok"] for r in out):
            break
    return out


# ----------------------------------------------------------------------------- part A


def patch_link7(xml):
    """Insert the one geom robosuite 1.4.1's Panda names but the 1.4.0 model lacks (see module doc)."""
    i = xml.index('<body name="robot0_link7"')
    j = xml.index('<body name="robot0_right_hand"', i)
    assert "robot0_link7_collision" not in xml
    seg = xml[i:j]
    k = seg.rindex("\n")  # line start of the robot0_right_hand body
    last_geom = seg.rindex("<geom ")
    indent = seg[seg.rindex("\n", 0, last_geom) + 1:last_geom]
    out = xml[:i + k + 1] + indent + LINK7_GEOM + "\n" + xml[i + k + 1:]
    ET.fromstring(out)
    return out


def part_a(tmp, rep):
    import h5py

    print("== Part A: robomimic low-dim file from robosuite's bundled Lift demos")
    A = dict(source=os.path.relpath(SRC_DEMO, REPO), source_sha256=sha256(SRC_DEMO))
    # 1. probe: robomimic's scripts on an untouched copy
    pdir = os.path.join(tmp, "a_probe")
    os.makedirs(pdir)
    p = os.path.join(pdir, "demo.hdf5")
    shutil.copyfile(SRC_DEMO, p)
    conv = run_rm_script("scripts/conversion/convert_robosuite.py", ["--dataset", p], pdir, os.path.join(pdir, "conv.log"))
    conv.pop("output")
    assert conv["returncode"] == 0, conv
    s2o = run_rm_script("scripts/dataset_states_to_obs.py",
                        ["--dataset", p, "--output_name", "low_dim.hdf5", "--done_mode", "2", "--compress"],
                        pdir, os.path.join(pdir, "s2o.log"))
    s2o.pop("output")
    A["probe_unpatched"] = dict(convert_robosuite=conv, dataset_states_to_obs=s2o)
    print(f"  unpatched: convert_robosuite rc {conv['returncode']}; dataset_states_to_obs rc {s2o['returncode']}: "
          f"{s2o['error']}")

    # 2. the one-geom patch, physics check, robomimic's scripts
    wdir = os.path.join(tmp, "a")
    os.makedirs(wdir)
    w = os.path.join(wdir, "demo.hdf5")
    shutil.copyfile(SRC_DEMO, w)
    A["patch"] = dict(inserted_into_body="robot0_link7", line=LINK7_GEOM, demos={})
    with h5py.File(w, "a") as f:
        for ep in demo_order(f["data"].keys()):
            g = f["data"][ep]
            old = g.attrs["model_file"]
            new = patch_link7(old)
            del g.attrs["model_file"]
            g.attrs["model_file"] = new  # same type as before: variable-length UTF-8 string
            phys = same_physics(remap(old), remap(new), g["states"][0])
            A["patch"]["demos"][ep] = dict(model_file_len=[len(old), len(new)], physics=phys)
            assert phys["identical"] and phys["ngeom"][1] == phys["ngeom"][0] + 1, phys
            print(f"  {ep}: patched model_file ({len(old)} -> {len(new)} chars); physics identical: {phys['identical']}")
    conv = run_rm_script("scripts/conversion/convert_robosuite.py", ["--dataset", w], wdir, os.path.join(wdir, "conv.log"))
    conv_out = conv.pop("output")
    assert conv["returncode"] == 0, conv_out[-3000:]
    conv["split_lines"] = [l for l in conv_out.splitlines() if "validation demonstrations" in l or "number of" in l]
    s2o = run_rm_script("scripts/dataset_states_to_obs.py",
                        ["--dataset", w, "--output_name", "low_dim.hdf5", "--done_mode", "2", "--compress"],
                        wdir, os.path.join(wdir, "s2o.log"))
    s2o_out = s2o.pop("output")
    assert s2o["returncode"] == 0, s2o_out[-3000:]
    s2o["lines"] = [l for l in s2o_out.splitlines() if l.startswith(("ep ", "Wrote "))]
    A["commands"] = [conv, s2o]
    print(f"  {conv['command']}: rc 0; {s2o['command']}: rc 0")
    os.makedirs(OUT, exist_ok=True)
    shutil.copyfile(os.path.join(wdir, "low_dim.hdf5"), A_OUT)
    A["input_after_convert"] = layout(w)
    A["input_after_convert"]["file"] = "(temp copy of robosuite_lift_demo.hdf5 after convert_robosuite.py)"
    A["checks"] = check_robomimic_output(w, A_OUT)
    A["layout"] = layout(A_OUT)
    print_layout(A["layout"])
    A["sequence_dataset"] = seq_checks(A_OUT)
    A["file_utils"] = file_utils_check(A_OUT, SEQ_KEYS)
    A["get_dataset_info"] = dataset_info(A_OUT, tmp, "A")
    print(f"  get_dataset_info.py rc {A['get_dataset_info']['returncode']}: {A['get_dataset_info']['error']}")
    rep["part_A"] = A


# ----------------------------------------------------------------------------- part B


def cube_size(xml):
    for g in ET.fromstring(xml).iter("geom"):
        if g.get("name") == "cube_g0":
            return g.get("size")
    raise ValueError("no geom cube_g0")


def flat_elements(xml):
    """(tag, sorted attrs) of every element, mesh/texture paths cut to their part after 'assets/', meshdir
    dropped: compares XML as MuJoCo reads it, ignoring layout, comments and path prefixes."""
    out = []
    for e in ET.fromstring(xml).iter():
        a = dict(e.attrib)
        if "file" in a:
            a["file"] = a["file"].split("assets/")[-1]
        a.pop("meshdir", None)
        out.append((e.tag, tuple(sorted(a.items()))))
    return out


def redress(env_args, ours_by_demo):
    """robosuite 1.4.1's uncompiled Lift MJCF with each demo's cube_g0 size (see module doc)."""
    import mujoco
    import robosuite

    sys.path.insert(0, os.path.join(REPO, "tools"))
    import export_scenes as XS  # strip_visual: the physics-only transformation of the committed scenes

    kw = dict(env_args["env_kwargs"])
    kw.update(has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False)
    env = robosuite.make(env_args["env_name"], **kw)
    base = env.model.get_xml()
    env.close()
    out, info = {}, {}
    for ep, ours in ours_by_demo.items():
        size = cube_size(ours)
        root = ET.fromstring(base)
        n = 0
        for g in root.iter("geom"):
            if g.get("name") in ("cube_g0", "cube_g0_vis"):
                g.set("size", size)
                n += 1
        assert n == 2, n
        xml = ET.tostring(root, encoding="unicode")
        m_full = mujoco.MjModel.from_xml_string(xml)
        phys, _, _ = XS.strip_visual(xml, m_full, header="")
        a, b = flat_elements(phys), flat_elements(ours)
        diffs = [(x, y) for x, y in zip(a, b) if x != y]
        eq = len(a) == len(b) and not diffs
        out[ep] = xml
        info[ep] = dict(cube_g0_size=size, physics_only_projection_equals_ours=eq, n_elements=[len(a), len(b)],
                        first_diffs=[str(d) for d in diffs[:3]], model_file_len=[len(ours), len(xml)])
        assert eq, info[ep]
    return out, info


def compare_regenerated(ours, regen):
    import h5py

    res = {}
    with h5py.File(ours, "r") as fa, h5py.File(regen, "r") as fb:
        for ep in demo_order(fa["data"].keys()):
            ga, gb = fa["data"][ep], fb["data"][ep]
            e = dict(states_equal=bool(np.array_equal(ga["states"][()], gb["states"][()])),
                     actions_equal=bool(np.array_equal(ga["actions"][()], gb["actions"][()])))
            ka, kb = set(ga["obs"].keys()), set(gb["obs"].keys())
            e["obs_keys_only_ours"] = sorted(ka - kb)
            e["obs_keys_only_robomimic"] = sorted(kb - ka)
            pairs = [(k, k) for k in sorted(ka & kb)]
            if "object-state" in ka and "object" in kb:
                pairs.append(("object-state", "object"))
            for pre in ("obs", "next_obs"):
                d = {}
                for k_ours, k_rm in pairs:
                    if k_ours in ga.get(pre, {}) and k_rm in gb[pre]:
                        x, y = ga[pre][k_ours][()], gb[pre][k_rm][()]
                        dt = np.abs(x - y).max(axis=tuple(range(1, x.ndim))) if x.ndim > 1 else np.abs(x - y)
                        d[k_rm if k_ours == k_rm else f"{k_ours}~{k_rm}"] = dict(
                            max_abs=float(dt.max()), max_abs_rows_before_last=float(dt[:-1].max()) if len(dt) > 1 else 0.0,
                            max_abs_last_row=float(dt[-1]), dtypes=[str(x.dtype), str(y.dtype)])
                e[f"{pre}_max_abs_diff"] = d
            for k in ("rewards", "dones"):
                x, y = ga[k][()], gb[k][()]
                e[k] = dict(ours_sum=float(x.sum()), robomimic_sum=float(y.sum()), equal=bool(np.array_equal(x, y)),
                            dtypes=[str(x.dtype), str(y.dtype)])
            res[ep] = e
    return res


def part_b(tmp, rep):
    import h5py

    print("== Part B: robomimic reads tests/fixtures/robomimic/dgn_written_lift.hdf5")
    if not os.path.exists(B_IN):
        print("  SKIPPED: file not present")
        rep["part_B"] = dict(skipped="tests/fixtures/robomimic/dgn_written_lift.hdf5 not present")
        return
    B = dict(input=layout(B_IN))
    print_layout(B["input"])
    with h5py.File(B_IN, "r") as f:
        obs_keys = sorted(f["data"][demo_order(f["data"].keys())[0]]["obs"].keys())
    fallback = [k if k in obs_keys or k != "object" else "object-state" for k in SEQ_KEYS]
    B["sequence_dataset"] = seq_checks(B_IN, fallback if fallback != SEQ_KEYS else None)
    B["file_utils"] = file_utils_check(B_IN, SEQ_KEYS)
    if "shape_meta_error" in B["file_utils"] and fallback != SEQ_KEYS:
        B["file_utils_fallback_keys"] = file_utils_check(B_IN, fallback)
    B["get_dataset_info"] = dataset_info(B_IN, tmp, "B")
    print(f"  get_dataset_info.py rc {B['get_dataset_info']['returncode']}: {B['get_dataset_info']['error']}")

    # dataset_states_to_obs: probe on an untouched copy
    pdir = os.path.join(tmp, "b_probe")
    os.makedirs(pdir)
    p = os.path.join(pdir, "dgn_written_lift.hdf5")
    shutil.copyfile(B_IN, p)
    s2o = run_rm_script("scripts/dataset_states_to_obs.py",
                        ["--dataset", p, "--output_name", "regenerated.hdf5", "--done_mode", "2", "--compress"],
                        pdir, os.path.join(pdir, "s2o.log"))
    s2o.pop("output")
    B["probe_untouched"] = s2o
    print(f"  dataset_states_to_obs on the untouched copy: rc {s2o['returncode']}: {s2o['error']}")
    wdir = os.path.join(tmp, "b")
    os.makedirs(wdir)
    w = os.path.join(wdir, "dgn_written_lift.hdf5")
    shutil.copyfile(B_IN, w)
    if s2o["returncode"] != 0:
        with h5py.File(w, "a") as f:
            env_args = json.loads(f["data"].attrs["env_args"])
            ours = {ep: f["data"][ep].attrs["model_file"] for ep in demo_order(f["data"].keys())}
            new, info = redress(env_args, ours)
            for ep, xml in new.items():
                phys = same_physics(remap(ours[ep]), remap(xml), f["data"][ep]["states"][0])
                info[ep]["physics"] = phys
                assert phys["identical"], phys
                del f["data"][ep].attrs["model_file"]
                f["data"][ep].attrs["model_file"] = xml
                print(f"  {ep}: model_file re-dressed ({info[ep]['model_file_len'][0]} -> "
                      f"{info[ep]['model_file_len'][1]} chars), projection equal: "
                      f"{info[ep]['physics_only_projection_equals_ours']}, physics identical: {phys['identical']}")
        B["redress"] = dict(how="robosuite.make(env_args) -> env.model.get_xml(); cube_g0/cube_g0_vis size := ours",
                            demos=info)
    s2o = run_rm_script("scripts/dataset_states_to_obs.py",
                        ["--dataset", w, "--output_name", "regenerated.hdf5", "--done_mode", "2", "--compress"],
                        wdir, os.path.join(wdir, "s2o.log"))
    out = s2o.pop("output")
    assert s2o["returncode"] == 0, out[-3000:]
    s2o["lines"] = [l for l in out.splitlines() if l.startswith(("ep ", "Wrote "))]
    B["dataset_states_to_obs"] = s2o
    shutil.copyfile(os.path.join(wdir, "regenerated.hdf5"), B_OUT)
    B["regenerated_checks"] = check_robomimic_output(w, B_OUT)
    B["regenerated_layout"] = layout(B_OUT)
    print_layout(B["regenerated_layout"])
    B["ours_vs_regenerated"] = compare_regenerated(B_IN, B_OUT)
    for ep, e in B["ours_vs_regenerated"].items():
        worst = {k: v["max_abs_rows_before_last"] for k, v in e["obs_max_abs_diff"].items()}
        print(f"  {ep}: obs keys only ours {e['obs_keys_only_ours']}, only robomimic {e['obs_keys_only_robomimic']}; "
              f"max |obs diff| (rows before last) {max(worst.values()):.3g}; rewards equal {e['rewards']['equal']}, "
              f"dones equal {e['dones']['equal']}")
    rep["part_B"] = B


# ----------------------------------------------------------------------------- main


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--part", choices=["A", "B", "all"], default="all")
    ap.add_argument("--keep-tmp", action="store_true", help="keep the temp dir (robomimic's logs)")
    args = ap.parse_args()
    versions = check_versions()
    # Import torch before robosuite, as robomimic's own modules do: in this venv `import robosuite; import torch`
    # (that order) aborts at interpreter exit with "free(): invalid pointer"; `import torch; import robosuite` is fine.
    import torch  # noqa: F401
    tmp = tempfile.mkdtemp(prefix="robomimic_interop_")
    rep = {}
    if os.path.exists(REPORT):
        with open(REPORT) as f:
            rep = json.load(f)
    rep.update(generator="tools/robomimic_interop.py", versions=versions)
    if args.part in ("A", "all"):
        part_a(tmp, rep)
    if args.part in ("B", "all"):
        part_b(tmp, rep)
    os.makedirs(OUT, exist_ok=True)
    with open(REPORT, "w") as f:
        json.dump(rep, f, indent=1, sort_keys=False, default=str)
        f.write("\n")
    print(f"report: {os.path.relpath(REPORT, REPO)}; temp dir {tmp}" + ("" if args.keep_tmp else " (removed)"))
    if not args.keep_tmp:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
