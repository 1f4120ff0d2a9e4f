//! Demo files end to end through the `dgn` binary: what `dgn demos` writes replays on itself
//! exactly, and malformed files fail `inspect`, `replay` and `train` clearly.

use std::path::{Path, PathBuf};
mod common;
use common::dgn;

fn tmp(name: &str) -> std::path::PathBuf {
    common::tmp("demo-files", name)
}

fn generate(task: &str, n: usize, physics: &str, out: &Path) {
    let n = n.to_string();
    let o = out.to_str().unwrap();
    let args = ["demos", "--task", task, "--n", &n, "--seed", "3", "--physics", physics, "-o", o];
    let (code, _, err) = dgn(&args);
    assert_eq!(code, 0, "{task} {physics}: {err}");
}

fn replay_json(file: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["replay", file.to_str().unwrap(), "--json"];
    args.extend_from_slice(extra);
    let (code, out, err) = dgn(&args);
    assert_eq!(code, 0, "{}: {err}", file.display());
    serde_json::from_str(out.trim()).expect("one JSON object")
}

/// Every demo `dgn demos` writes starts as robosuite's DataCollectionWrapper starts an episode,
/// so `dgn replay` (robomimic's `reset_to` from `states[0]` and `model_file`) reproduces it: in
/// each physics order, which the file records and replay picks up, for all four tasks. Measured:
/// 0 exactly everywhere; the bound is the issue's 1e-9.
#[test]
fn generated_demos_replay_on_themselves_exactly() {
    for task in ["lift", "can", "square", "tool_hang"] {
        // ToolHang's expert episodes are ~700 steps: one demo per order keeps this test short.
        let n = if task == "tool_hang" { 1 } else { 2 };
        for physics in ["fast", "robosuite"] {
            let file = tmp(&format!("{task}_{physics}.hdf5"));
            generate(task, n, physics, &file);
            let v = replay_json(&file, &[]);
            assert_eq!(v["physics"], physics, "{task}: replay uses the recorded order");
            let demos = v["demos"].as_array().unwrap();
            assert_eq!(demos.len(), n);
            for d in demos {
                let err = d["max_qpos_err"].as_f64().unwrap();
                println!("{task} {physics} {}: max |Δqpos| {err:e}", d["name"]);
                assert!(err <= 1e-9, "{task} {physics} {}: {err:e}", d["name"]);
                assert_eq!(d["recorded_success"], true);
                assert_eq!(d["replayed_success"], true);
                assert!(d["steps"].as_u64().unwrap() > 10);
            }
            // --physics overrides what the file records.
            let other = if physics == "fast" { "robosuite" } else { "fast" };
            if task == "lift" {
                let v = replay_json(&file, &["--physics", other]);
                assert_eq!(v["physics"], other);
            }
            let _ = std::fs::remove_file(&file);
        }
    }
}

/// A copy of `base` changed by `edit`.
fn mutated(base: &Path, name: &str, edit: impl FnOnce(&hdf5::File)) -> PathBuf {
    let p = tmp(name);
    std::fs::copy(base, &p).unwrap();
    let f = hdf5::File::open_rw(&p).unwrap();
    edit(&f);
    p
}

/// Replaces the 2-D dataset at `path` by `rows × cols` values from `fill(row, col)`.
fn replace(
    f: &hdf5::File,
    path: &str,
    rows: usize,
    cols: usize,
    fill: impl Fn(usize, usize) -> f64,
) {
    f.unlink(path).unwrap();
    let data: Vec<f64> = (0..rows * cols).map(|i| fill(i / cols, i % cols)).collect();
    let ds = f.new_dataset::<f64>().shape([rows, cols]).create(path).unwrap();
    ds.write_raw(&data).unwrap();
}

fn read(f: &hdf5::File, path: &str) -> (usize, usize, Vec<f64>) {
    let ds = f.dataset(path).unwrap();
    let shape = ds.shape();
    (shape[0], shape.get(1).copied().unwrap_or(1), ds.read_raw::<f64>().unwrap())
}

fn set_str_attr(f: &hdf5::File, obj: &str, name: &str, value: &str) {
    let g = f.group(obj).unwrap();
    g.delete_attr(name).unwrap();
    let v: hdf5::types::VarLenUnicode = value.parse().unwrap();
    g.new_attr::<hdf5::types::VarLenUnicode>().create(name).unwrap().write_scalar(&v).unwrap();
}

/// One malformed input per row: what it is, how the file (or argument) is made, the commands
/// run on it, and the substring each command's error must contain. Every command must exit 1
/// (never panic) and name the file.
#[test]
fn malformed_inputs_fail_clearly_in_every_command() {
    let base = tmp("base.hdf5");
    generate("lift", 2, "fast", &base);
    // The base file is fine for everything.
    let (code, out, err) = dgn(&["inspect", base.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("usable    for training and replay"), "{out}");

    type Edit = Box<dyn FnOnce(&hdf5::File)>;
    let nan_at = |path: &'static str, r0: usize, c0: usize| -> Edit {
        Box::new(move |f: &hdf5::File| {
            let (rows, cols, v) = read(f, path);
            replace(f, path, rows, cols, |r, c| {
                if (r, c) == (r0, c0) {
                    f64::NAN
                } else {
                    v[r * cols + c]
                }
            });
        })
    };
    let cases: Vec<(&str, Edit, &[&str], &str)> = vec![
        (
            "NaN action",
            nan_at("data/demo_0/actions", 3, 2),
            &["inspect", "replay", "train"],
            "data/demo_0/actions: row 3, column 2 is NaN",
        ),
        (
            "NaN state",
            nan_at("data/demo_0/states", 5, 11),
            &["inspect", "replay", "train"],
            "data/demo_0/states: row 5, column 11 is NaN",
        ),
        (
            "too few states",
            Box::new(|f: &hdf5::File| {
                let (rows, cols, v) = read(f, "data/demo_0/states");
                replace(f, "data/demo_0/states", rows - 3, cols, |r, c| v[r * cols + c]);
            }),
            &["inspect", "replay", "train"],
            "data/demo_0/states: has",
        ),
        (
            "states too wide",
            Box::new(|f: &hdf5::File| {
                let (rows, _, _) = read(f, "data/demo_0/states");
                replace(f, "data/demo_0/states", rows, 40, |_, _| 0.0);
            }),
            &["inspect", "replay", "train"],
            "has 40 columns, but a lift state [time, qpos, qvel] has 32",
        ),
        (
            "zero-length demo",
            Box::new(|f: &hdf5::File| {
                replace(f, "data/demo_0/actions", 0, 7, |_, _| 0.0);
            }),
            &["inspect", "replay", "train"],
            "data/demo_0/actions: is empty: a zero-length demo",
        ),
        (
            "env_args not JSON",
            Box::new(|f: &hdf5::File| set_str_attr(f, "data", "env_args", "{not json")),
            &["inspect", "replay", "train"],
            "data@env_args: is not JSON",
        ),
        (
            "unsupported env",
            Box::new(|f: &hdf5::File| {
                set_str_attr(f, "data", "env_args", r#"{"env_name": "Stack", "type": 1}"#)
            }),
            &["inspect", "replay", "train"],
            "data@env_args: names unsupported env \"Stack\"",
        ),
        (
            "bad physics key",
            Box::new(|f: &hdf5::File| {
                let args = r#"{"env_name": "Lift", "type": 1, "dgn_rs": {"physics": "turbo"}}"#;
                set_str_attr(f, "data", "env_args", args)
            }),
            &["inspect", "replay"],
            "expected \"fast\" or \"robosuite\"",
        ),
        (
            "model_file not XML",
            Box::new(|f: &hdf5::File| {
                set_str_attr(f, "data/demo_1", "model_file", "<mujoco><worldbody>")
            }),
            &["inspect", "replay"],
            "data/demo_1@model_file: does not parse as a MuJoCo model",
        ),
    ];
    for (what, edit, commands, want) in cases {
        let file = mutated(&base, &format!("{}.hdf5", what.replace(' ', "_")), edit);
        let path = file.to_str().unwrap();
        let run_dir = tmp(&format!("run_{}", what.replace(' ', "_")));
        for cmd in commands {
            let args: Vec<&str> = match *cmd {
                "train" => vec![
                    "train",
                    "--task",
                    "lift",
                    "--demos",
                    path,
                    "--num-demos",
                    "2",
                    "--steps",
                    "1",
                    "--eval-episodes",
                    "1",
                    "--out",
                    run_dir.to_str().unwrap(),
                    "--quiet",
                ],
                c => vec![c, path],
            };
            let (code, out, err) = dgn(&args);
            let all = format!("{out}{err}");
            assert_eq!(code, 1, "{what}: dgn {cmd} must fail:\n{all}");
            assert!(!all.contains("panicked"), "{what}: dgn {cmd} panicked:\n{all}");
            assert!(all.contains(want), "{what}: dgn {cmd} must say {want:?}:\n{all}");
            assert!(err.contains(path), "{what}: dgn {cmd} must name the file:\n{err}");
            if *cmd == "inspect" {
                assert!(out.contains("problems:"), "{what}: {out}");
            }
        }
        let _ = std::fs::remove_dir_all(&run_dir);
    }

    // inspect --json: the same problems, machine-readable.
    let nan = mutated(&base, "nan_json.hdf5", nan_at("data/demo_1/actions", 0, 6));
    let (code, out, _) = dgn(&["inspect", nan.to_str().unwrap(), "--json"]);
    assert_eq!(code, 1);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["usable_for_training"], false);
    assert_eq!(v["usable_for_replay"], false);
    let p = &v["problems"][0];
    assert_eq!(p["at"], "data/demo_1/actions");
    assert_eq!(p["blocks"], "both");
    assert!(p["message"].as_str().unwrap().contains("row 0, column 6"), "{p}");

    // A problem that blocks only replay: `--for train` accepts the file.
    let no_xml =
        mutated(&base, "no_xml.hdf5", |f| set_str_attr(f, "data/demo_0", "model_file", "<mujoco"));
    let (code, _, _) = dgn(&["inspect", no_xml.to_str().unwrap(), "--for", "train"]);
    assert_eq!(code, 0);
    let (code, _, _) = dgn(&["inspect", no_xml.to_str().unwrap(), "--for", "replay"]);
    assert_eq!(code, 1);
    let (code, _, _) = dgn(&["inspect", no_xml.to_str().unwrap(), "--for", "training"]);
    assert_eq!(code, 0, "`training` is `train`");
    let (code, _, err) = dgn(&["inspect", no_xml.to_str().unwrap(), "--for", "trian"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("'trian'") && err.contains("train, replay, any"), "{err}");
}

/// Inputs that are not demo files at all, and configs missing required keys.
#[test]
fn non_files_and_incomplete_configs_fail_clearly() {
    let dir = std::env::temp_dir();
    let d = dir.to_str().unwrap();
    for cmd in ["inspect", "replay"] {
        let (code, _, err) = dgn(&[cmd, d]);
        assert_eq!(code, 1, "{cmd}: {err}");
        assert!(err.contains("is a directory, not an HDF5 demo file"), "{cmd}: {err}");
    }
    for missing in ["seed", "preset"] {
        let shipped = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/configs/lift_dgn_cpu.toml"
        ))
        .unwrap();
        let text: String = shipped
            .lines()
            .filter(|l| !l.starts_with(&format!("{missing} =")))
            .map(|l| format!("{l}\n"))
            .collect();
        assert_ne!(text, shipped, "the shipped config has a top-level `{missing}`");
        let cfg = tmp(&format!("no_{missing}.toml"));
        std::fs::write(&cfg, text).unwrap();
        let (code, _, err) = dgn(&["train", "--config", cfg.to_str().unwrap(), "--quiet"]);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(&format!("missing field `{missing}`")), "{err}");
        assert!(err.contains("configs/lift_dgn_cpu.toml"), "points at an example: {err}");
        assert!(err.contains("`seed`") && err.contains("`preset`"), "lists required keys: {err}");
    }
}

/// Issue 26: a recorded observation that cannot be compared at every step is named, in the
/// table and in `--json`, never dropped silently: `obs/object` cut to 3 rows of a longer demo,
/// and a key our env does not produce.
#[test]
fn replay_names_every_observation_it_could_not_compare() {
    let base = tmp("nc_base.hdf5");
    generate("lift", 2, "fast", &base);
    let file = mutated(&base, "nc.hdf5", |f| {
        let (rows, cols, v) = read(f, "data/demo_0/obs/object");
        assert!(rows > 3);
        replace(f, "data/demo_0/obs/object", 3, cols, |r, c| v[r * cols + c]);
        let extra = f.new_dataset::<f64>().shape([rows, 2]).create("data/demo_0/obs/made_up_key");
        extra.unwrap().write_raw(&vec![0.0; rows * 2]).unwrap();
    });
    let v = replay_json(&file, &[]);
    let d0 = &v["demos"][0];
    let why = d0["not_compared"]["object"].as_str().unwrap();
    assert!(why.starts_with("3 rows for the demo's ") && why.contains("first 3 only"), "{why}");
    let why = d0["not_compared"]["made_up_key"].as_str().unwrap();
    assert!(why.contains("not an observation"), "{why}");
    // The rows it has are still compared; the other demo is untouched.
    assert!(d0["max_obs_err"]["object"].as_f64().unwrap().is_finite(), "{d0}");
    assert_eq!(v["demos"][1]["not_compared"], serde_json::json!({}));
    let (code, out, err) = dgn(&["replay", file.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("obs object") && out.contains("not compared at every step: 3 rows"),
        "{out}"
    );
    assert!(out.contains("obs made_up_key"), "{out}");
}
