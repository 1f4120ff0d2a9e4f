//! Recording demos: the episode is cut after success, stored robomimic-style, written and read
//! back, and its model_file reloads to the same physics.

use std::sync::Arc;

use envs::record::{record_episode, RecordConfig};
use envs::robomimic::{write_set, DemoFile, DemoSet};
use envs::sim::Data;
use envs::{EnvConfig, RobosuiteEnv, TaskKind};

/// A minimal privileged Lift controller: above the cube, down, close, up.
fn lift_policy() -> impl FnMut(&RobosuiteEnv) -> [f64; 7] {
    let mut phase = 0;
    let mut closed_for = 0;
    move |env: &RobosuiteEnv| {
        let d = env.data();
        let cube = d.body_xpos(env.model().body_id("cube_main").unwrap());
        let eef = env.robot().eef(d).pos;
        let p = |target: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|i| ((target[i] - eef[i]) * 10.0).clamp(-1.0, 1.0))
        };
        let (v, g) = match phase {
            0 => {
                let v = p([cube[0], cube[1], cube[2] + 0.06]);
                if v.iter().all(|x| x.abs() < 0.05) {
                    phase = 1;
                }
                (v, -1.0)
            }
            1 => {
                let v = p([cube[0], cube[1], cube[2] - 0.005]);
                if (eef[2] - cube[2]).abs() < 0.01 {
                    phase = 2;
                }
                (v, -1.0)
            }
            2 => {
                closed_for += 1;
                if closed_for > 6 {
                    phase = 3;
                }
                ([0.0; 3], 1.0)
            }
            _ => (p([cube[0], cube[1], 1.0]), 1.0),
        };
        [v[0], v[1], v[2], 0.0, 0.0, 0.0, g]
    }
}

#[test]
fn recorded_demo_is_cut_after_success_and_round_trips() {
    let mut env = RobosuiteEnv::new(EnvConfig::new(TaskKind::Lift)).unwrap();
    let cfg = RecordConfig { steps_after_success: 3, max_steps: 200 };
    let demo = record_episode(&mut env, 11, "demo_0", cfg, &mut lift_policy())
        .unwrap()
        .expect("lifts the cube");
    let t = demo.len();
    assert!(t > 10 && t < 150, "{t}");
    // Success first happens 3 steps before the end; dones mark success and the end.
    assert_eq!(demo.rewards.iter().rev().take(4).filter(|&&r| r == 1.0).count(), 4);
    assert_eq!(*demo.dones.last().unwrap(), 1.0);
    assert_eq!(demo.states.rows, t);
    assert_eq!(demo.states.cols, 32);
    let eef = demo.obs("robot0_eef_pos").unwrap();
    assert_eq!((eef.rows, eef.cols), (t, 3));
    // next_obs[t] == obs[t + 1].
    let next = &demo.next_obs.iter().find(|(k, _)| k == "object").unwrap().1;
    let now = demo.obs("object").unwrap();
    assert_eq!(next.row(0), now.row(1));
    // The episode is exactly what robomimic's reset_to(states[0], model_file) and the recorded
    // actions reproduce (the start of robosuite's DataCollectionWrapper), and recording the obs
    // changed nothing in it.
    let mut plain = RobosuiteEnv::new(EnvConfig::new(TaskKind::Lift)).unwrap();
    let xml = demo.model_file.as_deref().unwrap();
    plain.reset_to(demo.states.row(0), Some((xml, "demo_0@model_file"))).unwrap();
    for r in 0..t {
        if r > 0 {
            assert_eq!(plain.state(), demo.states.row(r), "state before action {r}");
        }
        plain.step(demo.actions.row(r)).unwrap();
    }
    assert_eq!(plain.state(), env.state());

    let path = std::env::temp_dir().join(format!("dgn-record-{}.hdf5", std::process::id()));
    let set = DemoSet { env_args: None, demos: vec![demo.clone()], masks: vec![] };
    write_set(&path, &set, true).unwrap();
    let back = DemoFile::open(&path).unwrap().read_set(None, None).unwrap();
    assert_eq!(back.demos[0].actions, demo.actions);
    // HDF5 lists keys alphabetically; the values are identical.
    let mut ours = demo.obs.clone();
    ours.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(back.demos[0].obs == ours, "obs differ after the round trip");
}

#[test]
fn failed_episodes_are_not_recorded() {
    let mut env = RobosuiteEnv::new(EnvConfig::new(TaskKind::Lift)).unwrap();
    let cfg = RecordConfig { steps_after_success: 3, max_steps: 10 };
    let r = record_episode(&mut env, 1, "demo_0", cfg, &mut |_| [0.0; 7]).unwrap();
    assert!(r.is_none());
}

#[test]
fn model_file_reloads_to_the_episode_physics() {
    let mut env = RobosuiteEnv::new(EnvConfig::new(TaskKind::Lift)).unwrap();
    env.reset(4).unwrap();
    let xml = env.model_file().unwrap();
    assert!(xml.contains("/robosuite/models/assets/robots/panda/meshes/link1.stl"));
    let mut other = RobosuiteEnv::new(EnvConfig::new(TaskKind::Lift)).unwrap();
    other.reset_to(&env.state(), Some((&xml, "model_file"))).unwrap();
    let (a, b) = (env.model().clone(), other.model().clone());
    // robosuite's full scene has the visual geoms too (so geom ids differ); the physics does not.
    assert_eq!(
        a.geom_size(a.geom_id("cube_g0").unwrap()),
        b.geom_size(b.geom_id("cube_g0").unwrap())
    );
    let cube = a.body_id("cube_main").unwrap();
    assert_eq!(cube, b.body_id("cube_main").unwrap());
    assert!((a.body_mass(cube) - b.body_mass(cube)).abs() < 1e-15);
    let run = |m: Arc<envs::sim::Model>| {
        let mut d = Data::new(m).unwrap();
        d.set_state(&env.state()).unwrap();
        for _ in 0..200 {
            d.step().unwrap();
        }
        d.state()
    };
    let (x, y) = (run(a), run(b));
    let err = x.iter().zip(&y).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    assert!(err < 1e-12, "{err:.3e}");
}

/// Regenerates `tests/fixtures/robomimic/dgn_written_lift.hdf5`, a small file written by our
/// writer for `tools/robomimic_interop.py` to read with robomimic itself:
/// `cargo test --release -p envs --test record -- --ignored regenerate`.
#[test]
#[ignore]
fn regenerate_dgn_written_lift_fixture() {
    let cfg = EnvConfig::new(TaskKind::Lift);
    let mut env = RobosuiteEnv::new(cfg.clone()).unwrap();
    let rc = RecordConfig { steps_after_success: 5, max_steps: 200 };
    let mut demos = Vec::new();
    let mut seed = 100;
    while demos.len() < 3 {
        let name = format!("demo_{}", demos.len());
        if let Some(d) = record_episode(&mut env, seed, &name, rc, &mut lift_policy()).unwrap() {
            demos.push(d);
        }
        seed += 1;
    }
    let set = DemoSet {
        env_args: Some(cfg.robomimic_env_args()),
        demos,
        masks: vec![
            ("train".into(), vec!["demo_0".into(), "demo_1".into()]),
            ("valid".into(), vec!["demo_2".into()]),
        ],
    };
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/robomimic");
    std::fs::create_dir_all(&dir).unwrap();
    write_set(dir.join("dgn_written_lift.hdf5"), &set, true).unwrap();
}
