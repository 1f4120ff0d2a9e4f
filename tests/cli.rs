//! The `dgn` binary end to end: real runs and clear, non-zero failures on bad input.

mod common;
use common::dgn;

const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/envs/tests/data/mesh_scene.xml");

#[test]
fn model_prints_sizes_and_times_steps() {
    let (code, out, err) = dgn(&["model", SCENE, "--steps", "100"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("nq 8 nv 7 nu 1"), "{out}");
    assert!(out.contains("joints     box_free hinge"), "{out}");
    assert!(out.contains("100 steps in"), "{out}");
}

#[test]
fn model_on_a_missing_file_fails_clearly() {
    let (code, _, err) = dgn(&["model", "/no/such/model.xml"]);
    assert_eq!(code, 1);
    assert!(err.starts_with("error: cannot read MuJoCo model /no/such/model.xml"), "{err}");
}

#[test]
fn model_on_malformed_xml_fails_clearly() {
    let dir = std::env::temp_dir().join(format!("dgn-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.xml");
    std::fs::write(&bad, "<mujoco><worldbody><body></worldbody></mujoco>").unwrap();
    let (code, _, err) = dgn(&["model", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("MuJoCo could not load model") && err.contains("bad.xml"), "{err}");
}

#[test]
fn bad_arguments_fail_with_usage() {
    let (code, _, err) = dgn(&["model", SCENE, "--steps", "many"]);
    assert_eq!(code, 2);
    assert!(err.contains("invalid value 'many'"), "{err}");
}

const LIFT_DEMO: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/robosuite_lift_demo.hdf5");

fn tmp(name: &str) -> std::path::PathBuf {
    common::tmp("cli", name)
}

#[test]
fn replay_json_reproduces_the_bundled_human_demos() {
    let (code, out, err) = dgn(&["replay", LIFT_DEMO, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    assert_eq!(v["file"], LIFT_DEMO);
    let demos = v["demos"].as_array().unwrap();
    assert_eq!(demos.len(), 3);
    for d in demos {
        assert!(d["max_qpos_err"].as_f64().unwrap() <= 1e-4, "{d}");
        assert_eq!(d["recorded_success"], true);
        assert_eq!(d["replayed_success"], true);
        assert!(d["steps"].as_u64().unwrap() > 300);
        assert!(d["max_obs_err"].is_object());
    }
    assert_eq!(demos[0]["name"], "demo_1");
    assert!(v["max_qpos_err"].as_f64().unwrap() <= 1e-4);
}

#[test]
fn replay_of_a_non_hdf5_file_fails_clearly() {
    let p = tmp("not.hdf5");
    std::fs::write(&p, b"this is not HDF5").unwrap();
    let (code, _, err) = dgn(&["replay", p.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("not.hdf5") && err.contains("not a readable HDF5 file"), "{err}");
}

#[test]
fn replay_of_a_truncated_file_fails_clearly() {
    let bytes = std::fs::read(LIFT_DEMO).unwrap();
    let p = tmp("truncated.hdf5");
    std::fs::write(&p, &bytes[..bytes.len() / 3]).unwrap();
    let (code, _, err) = dgn(&["replay", p.to_str().unwrap(), "--task", "lift"]);
    assert_eq!(code, 1);
    assert!(err.starts_with("error: ") && err.contains("truncated.hdf5"), "{err}");
}

#[test]
fn replay_names_the_missing_dataset() {
    let p = tmp("nostates.hdf5");
    {
        let f = hdf5::File::create(&p).unwrap();
        let g = f.create_group("data/demo_0").unwrap();
        g.new_dataset::<f64>().shape([3, 7]).create("actions").unwrap();
    }
    let (code, _, err) = dgn(&["replay", p.to_str().unwrap(), "--task", "lift"]);
    assert_eq!(code, 1);
    assert!(err.contains("nostates.hdf5") && err.contains("data/demo_0/states"), "{err}");
    // And without --task, the file cannot say which task it is.
    let (code, _, err) = dgn(&["replay", p.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("cannot tell the task"), "{err}");
}

#[test]
fn replay_rejects_an_unknown_task() {
    let (code, _, err) = dgn(&["replay", LIFT_DEMO, "--task", "stack"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown task \"stack\""), "{err}");
}

#[test]
fn bench_env_reports_ratios() {
    let (code, out, err) =
        dgn(&["bench", "env", "--task", "lift", "--steps", "20", "--reps", "1", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let m = &v["median"];
    assert_eq!(m["task"], "lift");
    assert!(m["env_steps_per_s"].as_f64().unwrap() > 0.0);
    // The ratio is what its fields say it is (a timing bound belongs in the benchmark's figures,
    // not here: under load a 20-step sample measured 0.30 against a former `> 0.5`).
    let f = |k: &str| m[k].as_f64().unwrap();
    let ratio = f("overhead_ratio");
    assert!(ratio.is_finite() && ratio > 0.0, "{ratio}");
    let expect = f("env_step_us") / (25.0 * f("mj_step_us"));
    assert!((ratio - expect).abs() <= 1e-12 * expect, "{ratio} vs {expect}");
}

#[test]
fn inspect_summarises_a_demo_file() {
    let f = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/robomimic/dgn_written_lift.hdf5");
    let (code, out, err) = dgn(&["inspect", f]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("task      lift"), "{out}");
    assert!(out.contains("demos     3 (150 samples"), "{out}");
    assert!(out.contains("success   3/3"), "{out}");
    assert!(out.contains("mask      train: 2 demos"), "{out}");
    assert!(out.contains("obs       object                           (51, 10)"), "{out}");
    assert!(out.contains("usable    for training and replay"), "{out}");
    // robosuite's raw demos (unclipped actions, no obs) replay but cannot be trained on.
    let (code, out, _) = dgn(&["inspect", LIFT_DEMO]);
    assert_eq!(code, 1);
    assert!(out.contains("usable    for replay only"), "{out}");
    assert!(out.contains("is 3.75, outside [-1, 1]") && out.contains("[blocks training]"), "{out}");
    assert!(out.contains("data/demo_1/obs: is missing"), "{out}");
    let (code, _, err) = dgn(&["inspect", LIFT_DEMO, "--for", "replay"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = dgn(&["inspect", "/no/such.hdf5"]);
    assert_eq!(code, 1);
    assert!(err.contains("/no/such.hdf5: /: no such file"), "{err}");
}

#[test]
fn demos_are_deterministic_and_readable() {
    let (a, b) = (tmp("demos_a.hdf5"), tmp("demos_b.hdf5"));
    for p in [&a, &b] {
        let (code, out, err) = dgn(&[
            "demos",
            "--task",
            "lift",
            "--n",
            "3",
            "--seed",
            "7",
            "-o",
            p.to_str().unwrap(),
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(v["demos"], 3);
        assert!(v["attempts"].as_u64().unwrap() >= 3);
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "same seed, same bytes");
    let (code, out, _) = dgn(&["inspect", a.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(
        out.contains("demos     3")
            && out.contains("success   3/3")
            && out.contains("mask      train: 2 demos"),
        "{out}"
    );
    let c = tmp("demos_c.hdf5");
    dgn(&[
        "demos",
        "--task",
        "lift",
        "--n",
        "3",
        "--seed",
        "8",
        "-o",
        c.to_str().unwrap(),
        "--json",
    ]);
    assert_ne!(std::fs::read(&a).unwrap(), std::fs::read(&c).unwrap(), "another seed, other demos");
}

#[test]
fn mh_demos_carry_operator_masks() {
    let p = tmp("demos_mh.hdf5");
    let (code, _, err) = dgn(&[
        "demos",
        "--task",
        "lift",
        "--n",
        "6",
        "--style",
        "mh",
        "-o",
        p.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let (_, out, _) = dgn(&["inspect", p.to_str().unwrap()]);
    for m in
        ["better: 2 demos", "okay: 2 demos", "worse: 2 demos", "train: 5 demos", "valid: 1 demos"]
    {
        assert!(out.contains(m), "{m}: {out}");
    }
}

#[test]
fn demos_reject_bad_arguments() {
    let p = tmp("never.hdf5");
    let (code, _, err) = dgn(&["demos", "--task", "lift", "--n", "0", "-o", p.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("--n must be at least 1"), "{err}");
    let (code, _, err) =
        dgn(&["demos", "--task", "lift", "--n", "2", "--style", "pro", "-o", p.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown style \"pro\""), "{err}");
    assert!(!p.exists());
}

/// `dgn bench train` runs a real (tiny) Lift training and accounts for its loop part by part:
/// every part measured, their sum within the wall time, the ratio from the parts.
#[test]
fn bench_train_breaks_a_real_run_into_its_parts() {
    let demos =
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/robomimic/dgn_written_lift.hdf5");
    let path = format!("demos.path={demos:?}");
    let mut args = vec!["bench", "train", "--steps", "60", "--json", "--set", &path];
    for kv in [
        "demos.num=2",
        "hidden=32",
        "td3.batch_size=32",
        "horizon=30",
        "warmup_episodes=1",
        "eval_every=30",
        "eval_episodes=1",
        "dgn.update_every=30",
    ] {
        args.extend(["--set", kv]);
    }
    let (code, out, err) = dgn(&args);
    assert_eq!(code, 0, "{err}");
    let b: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (b["task"].as_str(), b["algo"].as_str(), b["steps"].as_u64()),
        (Some("lift"), Some("dgn"), Some(60))
    );
    assert!(!b["cpu"].as_str().unwrap().is_empty());
    let parts = b["parts"].as_array().unwrap();
    let names: Vec<&str> = parts.iter().map(|p| p["name"].as_str().unwrap()).collect();
    let want = ["learner", "env", "acting", "evaluation", "dgn", "replay", "logging", "checkpoint"];
    assert_eq!(names, want);
    let ms = |p: &serde_json::Value| p["ms_per_step"].as_f64().unwrap();
    for p in parts.iter().filter(|p| p["name"] != "replay") {
        assert!(ms(p) > 0.0, "{p}");
    }
    let sum: f64 = parts.iter().map(ms).sum();
    let wall = b["wall_ms_per_step"].as_f64().unwrap();
    assert!(sum <= wall + 1e-9, "{sum} > {wall}");
    let (learner, env) = (ms(&parts[0]), ms(&parts[1]));
    let ratio = b["overhead_ratio"].as_f64().unwrap();
    assert!((ratio - wall / (learner + env)).abs() < 1e-6 * ratio && ratio >= 1.0, "{ratio}");
    // Bad input: a clear error, not a panic.
    let (code, _, err) = dgn(&["bench", "train", "--steps", "0"]);
    assert_eq!(code, 1);
    assert!(err.contains("--steps must be positive"), "{err}");
    let (code, _, err) = dgn(&["bench", "train", "--set", "nope"]);
    assert_eq!(code, 1);
    assert!(err.contains("expected KEY=VALUE"), "{err}");
}
