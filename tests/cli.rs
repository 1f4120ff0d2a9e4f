//! The `dgn` binary end to end: real runs and clear, non-zero failures on bad input.

use std::process::Command;

fn dgn(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dgn")).args(args).output().expect("dgn runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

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
