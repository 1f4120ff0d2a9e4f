//! robomimic-format HDF5 in and out: a round trip, real files, and every malformed-input error.

use std::path::PathBuf;

use envs::robomimic::{write_set, Array2, Demo, DemoFile, DemoSet};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dgn-robomimic-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn arr(rows: usize, cols: usize, f: impl Fn(usize, usize) -> f64) -> Array2 {
    Array2 { rows, cols, data: (0..rows * cols).map(|i| f(i / cols, i % cols)).collect() }
}

fn demo(name: &str, t: usize, seed: f64) -> Demo {
    Demo {
        name: name.into(),
        states: arr(t, 32, |r, c| seed + r as f64 * 0.01 + c as f64),
        actions: arr(t, 7, |r, c| ((r * 7 + c) as f64 * 0.37 + seed).sin()),
        rewards: (0..t).map(|r| (r + 1 == t) as u8 as f64).collect(),
        dones: (0..t).map(|r| (r + 1 == t) as u8 as f64).collect(),
        obs: vec![
            ("object".into(), arr(t, 10, |r, c| seed * r as f64 - c as f64)),
            ("robot0_eef_pos".into(), arr(t, 3, |r, _| r as f64)),
        ],
        next_obs: vec![
            ("object".into(), arr(t, 10, |r, c| seed * (r + 1) as f64 - c as f64)),
            ("robot0_eef_pos".into(), arr(t, 3, |r, _| (r + 1) as f64)),
        ],
        model_file: Some(format!("<mujoco model=\"{name}\"/>")),
    }
}

fn set() -> DemoSet {
    DemoSet {
        env_args: Some(r#"{"env_name": "Lift", "type": 1, "env_kwargs": {}}"#.into()),
        demos: vec![
            demo("demo_0", 5, 0.5),
            demo("demo_1", 3, 1.5),
            demo("demo_10", 4, 2.5),
            demo("demo_2", 2, 3.5),
        ],
        masks: vec![
            ("better".into(), vec!["demo_0".into(), "demo_10".into()]),
            ("worse".into(), vec!["demo_1".into(), "demo_2".into()]),
        ],
    }
}

#[test]
fn round_trip_plain_and_gzip() {
    for compress in [false, true] {
        let p = tmp(&format!("rt_{compress}.hdf5"));
        let s = set();
        write_set(&p, &s, compress).unwrap();
        let f = DemoFile::open(&p).unwrap();
        // Index order, not lexicographic: demo_2 before demo_10.
        assert_eq!(f.demos().unwrap(), ["demo_0", "demo_1", "demo_2", "demo_10"]);
        let back = f.read_set(None, None).unwrap();
        assert_eq!(back.env_args, s.env_args);
        assert_eq!(back.masks, s.masks);
        let by_name = |n: &str| s.demos.iter().find(|d| d.name == n).unwrap().clone();
        for d in &back.demos {
            assert_eq!(*d, by_name(&d.name), "{}", d.name);
        }
        // First N in index order, and named masks.
        let first2: Vec<String> =
            f.read_set(None, Some(2)).unwrap().demos.into_iter().map(|d| d.name).collect();
        assert_eq!(first2, ["demo_0", "demo_1"]);
        let worse: Vec<String> =
            f.read_set(Some("worse"), None).unwrap().demos.into_iter().map(|d| d.name).collect();
        assert_eq!(worse, ["demo_1", "demo_2"]);
        assert!(!p.with_extension("hdf5.tmp").exists(), "temp file left behind");
    }
}

#[test]
fn reads_the_bundled_robosuite_file_and_its_model_files() {
    let f = DemoFile::open(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/robosuite_lift_demo.hdf5"
    ))
    .unwrap();
    // robosuite's raw human demos hold actions up to ±3.75 (the controller clips them), so they
    // are refused as training data with the offending entry named.
    let err = f.read_demo("demo_1").unwrap_err().to_string();
    assert!(err.contains("data/demo_1/actions") && err.contains("outside [-1, 1]"), "{err}");
    assert!(f.attr_string("data/demo_1", "model_file").unwrap().starts_with("<mujoco"));
}

fn write_raw(p: &PathBuf, build: impl FnOnce(&hdf5::File)) {
    let f = hdf5::File::create(p).unwrap();
    build(&f);
}

fn ds(g: &hdf5::Group, name: &str, shape: &[usize], v: f64) {
    let n: usize = shape.iter().product();
    let d = g.new_dataset::<f64>().shape(shape.to_vec()).create(name).unwrap();
    d.write_raw(&vec![v; n]).unwrap();
}

fn err_of(p: &PathBuf) -> String {
    match DemoFile::open(p).and_then(|f| f.read_set(None, None)) {
        Ok(_) => panic!("{} should not load", p.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn malformed_files_name_the_file_and_the_path() {
    let p = tmp("nodata.hdf5");
    write_raw(&p, |f| {
        f.create_group("other").unwrap();
    });
    let e = err_of(&p);
    assert!(e.contains("nodata.hdf5") && e.contains(": data: missing group"), "{e}");

    let p = tmp("noactions.hdf5");
    write_raw(&p, |f| {
        let g = f.create_group("data/demo_0").unwrap();
        ds(&g, "states", &[3, 32], 0.0);
    });
    let e = err_of(&p);
    assert!(e.contains("data/demo_0/actions: missing dataset"), "{e}");

    let p = tmp("shape.hdf5");
    write_raw(&p, |f| {
        let g = f.create_group("data/demo_0").unwrap();
        ds(&g, "states", &[3, 32], 0.0);
        ds(&g, "actions", &[3, 6], 0.0);
    });
    let e = err_of(&p);
    assert!(e.contains("data/demo_0/actions: expected shape (T, 7), found (3, 6)"), "{e}");

    let p = tmp("rows.hdf5");
    write_raw(&p, |f| {
        let g = f.create_group("data/demo_0").unwrap();
        ds(&g, "states", &[4, 32], 0.0);
        ds(&g, "actions", &[3, 7], 0.0);
    });
    let e = err_of(&p);
    assert!(e.contains("data/demo_0/states: has 4 rows but actions has 3"), "{e}");

    let p = tmp("range.hdf5");
    write_raw(&p, |f| {
        let g = f.create_group("data/demo_0").unwrap();
        ds(&g, "states", &[3, 32], 0.0);
        ds(&g, "actions", &[3, 7], 1.5);
    });
    let e = err_of(&p);
    assert!(e.contains("data/demo_0/actions: action [0, 0] = 1.5 is outside [-1, 1]"), "{e}");

    let p = tmp("index.hdf5");
    write_raw(&p, |f| {
        for n in ["demo_1", "demo_01"] {
            let g = f.create_group(&format!("data/{n}")).unwrap();
            ds(&g, "states", &[3, 32], 0.0);
            ds(&g, "actions", &[3, 7], 0.0);
        }
    });
    let e = err_of(&p);
    assert!(e.contains("demo index 1 is not monotone"), "{e}");

    let p = tmp("badname.hdf5");
    write_raw(&p, |f| {
        f.create_group("data/demo_x").unwrap();
    });
    let e = err_of(&p);
    assert!(e.contains("data/demo_x: demo group name is not demo_<integer>"), "{e}");
}

#[test]
fn masks_and_limits_are_checked() {
    let p = tmp("masks.hdf5");
    let mut s = set();
    s.masks.push(("ghost".into(), vec!["demo_99".into()]));
    write_set(&p, &s, false).unwrap();
    let e = err_of(&p);
    assert!(e.contains("mask/ghost: lists demo_99, which is not in data/"), "{e}");
    let p = tmp("masks2.hdf5");
    write_set(&p, &set(), false).unwrap();
    let f = DemoFile::open(&p).unwrap();
    let e = f.read_set(Some("okay"), None).unwrap_err().to_string();
    assert!(e.contains("mask/okay: no such filter") && e.contains("better"), "{e}");
    let e = f.read_set(None, Some(9)).unwrap_err().to_string();
    assert!(e.contains("asked for 9 demos but the selection has 4"), "{e}");
}

#[test]
fn truncated_and_foreign_files_are_errors() {
    let p = tmp("full.hdf5");
    write_set(&p, &set(), true).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    let t = tmp("truncated.hdf5");
    std::fs::write(&t, &bytes[..bytes.len() / 2]).unwrap();
    let e = err_of(&t);
    assert!(e.contains("truncated.hdf5"), "{e}");
    let n = tmp("text.hdf5");
    std::fs::write(&n, "hello").unwrap();
    let e = err_of(&n);
    assert!(e.contains("text.hdf5: /: not a readable HDF5 file"), "{e}");
    let e = err_of(&tmp("missing.hdf5"));
    assert!(e.contains("missing.hdf5: /: no such file"), "{e}");
}
