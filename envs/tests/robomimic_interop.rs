//! Files produced by robomimic 0.3.0 itself (tools/robomimic_interop.py), read without Python.

use std::path::PathBuf;

use envs::robomimic::DemoFile;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/robomimic").join(name)
}

/// robosuite's bundled human Lift demos, converted by robomimic's convert_robosuite.py and
/// dataset_states_to_obs.py: a true robomimic low-dim file.
#[test]
fn reads_robomimics_low_dim_file_of_real_human_demos() {
    let f = DemoFile::open(fixture("lift_human_low_dim.hdf5")).unwrap();
    assert_eq!(f.demos().unwrap(), ["demo_1", "demo_2", "demo_3"]);
    // Its masks include an empty `valid` list (numpy |S1 of shape (0,)).
    let masks = f.masks().unwrap();
    assert_eq!(
        masks,
        [
            ("train".to_string(), vec!["demo_1".into(), "demo_2".into(), "demo_3".into()]),
            ("valid".to_string(), vec![])
        ]
    );
    // Unclipped teleoperation actions are refused as they are, and read when clipped.
    let err = f.read_set(None, None).unwrap_err().to_string();
    assert!(err.contains("outside [-1, 1]"), "{err}");
    let set = f.read_set_with(Some("train"), Some(2), true).unwrap();
    assert_eq!(set.demos.len(), 2);
    assert!(set.env_args.as_deref().unwrap().contains("\"env_name\": \"Lift\""));
    let d = &set.demos[0];
    assert_eq!((d.len(), d.states.cols), (482, 32));
    assert!(d.actions.data.iter().all(|a| (-1.0..=1.0).contains(a)));
    let object = d.obs("object").unwrap();
    assert_eq!((object.rows, object.cols), (482, 10));
    assert_eq!(d.obs("robot0_eef_vel_lin").unwrap().cols, 3);
    assert!(d.model_file.as_deref().unwrap().contains("robot0_link7"));
    // done_mode 2: the last step is done.
    assert_eq!(*d.dones.last().unwrap(), 1.0);
}

/// Our recorder's observations equal those robomimic regenerates from our states with robosuite
/// 1.4.1: every key, every row (the last next_obs row robomimic makes by stepping a freshly
/// reloaded env, so it is not comparable). Measured: 0 except eef_vel_* at 1.1e-16 (a different
/// summation order of J·q̇).
#[test]
fn robomimic_regenerates_our_observations() {
    let ours =
        DemoFile::open(fixture("dgn_written_lift.hdf5")).unwrap().read_set(None, None).unwrap();
    let theirs = DemoFile::open(fixture("dgn_written_lift_regenerated.hdf5"))
        .unwrap()
        .read_set(None, None)
        .unwrap();
    assert_eq!(ours.demos.len(), 3);
    for (a, b) in ours.demos.iter().zip(&theirs.demos) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.states, b.states);
        assert_eq!(a.actions, b.actions);
        assert_eq!(a.rewards, b.rewards);
        assert_eq!(a.dones, b.dones);
        let keys: Vec<&str> = b.obs.iter().map(|(k, _)| k.as_str()).collect();
        let mut our_keys: Vec<&str> = a.obs.iter().map(|(k, _)| k.as_str()).collect();
        our_keys.sort();
        assert_eq!(our_keys, keys, "robomimic's key set");
        for (k, theirs) in &b.obs {
            let mine = a.obs(k).unwrap();
            let e =
                mine.data.iter().zip(&theirs.data).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(e <= 2e-16, "{} obs/{k}: {e:e}", a.name);
        }
        for (k, theirs) in &b.next_obs {
            let mine = &a.next_obs.iter().find(|(n, _)| n == k).unwrap().1;
            let rows = theirs.rows - 1;
            let e = (0..rows)
                .flat_map(|r| {
                    mine.row(r)
                        .iter()
                        .zip(theirs.row(r))
                        .map(|(x, y)| (x - y).abs())
                        .collect::<Vec<_>>()
                })
                .fold(0.0, f64::max);
            assert!(e <= 2e-16, "{} next_obs/{k}: {e:e}", a.name);
        }
    }
}
