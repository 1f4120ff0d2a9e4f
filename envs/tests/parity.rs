//! Parity against real robosuite 1.4.1 (+ mujoco 2.3.2), without Python: the fixtures under
//! `tests/fixtures/` were recorded by robosuite itself (`tools/record_parity_fixtures.py`) or
//! ship in its wheel (`robosuite_lift_demo.hdf5`, three human Lift demos recorded with 1.4.0).
//!
//! Bounds are the measured errors with headroom of about 2×, stated per test. Where a random
//! episode goes through a chaotic contact event, the error is bounded separately and explained.

use std::path::PathBuf;

use envs::robomimic::DemoFile;
use envs::{EnvConfig, Obs, RobosuiteEnv, TaskKind};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures").join(name)
}

fn max_abs(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Per-episode replay result.
#[derive(Debug)]
pub struct Replay {
    pub name: String,
    pub mode: String,
    pub steps: usize,
    pub max_state_err: f64,
    /// max |Δ(qpos, qvel)| after each step.
    pub state_err: Vec<f64>,
    pub max_obs_err: f64,
    pub worst_obs_key: String,
    pub obs0_err: f64,
    pub labels_equal: bool,
}

/// Replays every episode of a parity fixture open-loop from its first state, with the reset
/// semantics it was recorded under, comparing states, every obs key, rewards and success.
pub fn replay_fixture(task: TaskKind, file: &str) -> Vec<Replay> {
    let f = DemoFile::open(fixture(file)).unwrap();
    let mut env = RobosuiteEnv::new(EnvConfig {
        horizon: 10_000,
        terminate_on_success: false,
        ..EnvConfig::new(task)
    })
    .unwrap();
    let mut out = Vec::new();
    for d in f.demos().unwrap() {
        let g = format!("data/{d}");
        let states = f.array(&format!("{g}/states")).unwrap();
        let actions = f.array(&format!("{g}/actions")).unwrap();
        let rewards = f.array(&format!("{g}/rewards")).unwrap();
        let success = f.array(&format!("{g}/success")).unwrap();
        let xml = f.attr_string(&g, "model_file").unwrap();
        let mode = f.attr_string(&g, "reset_mode").unwrap();
        let cj = f.array(&format!("{g}/controller_initial_joint")).unwrap();
        let pose: [f64; 7] = std::array::from_fn(|i| cj.data[i]);
        // env.reset() forces one observable update, robomimic's reset_to two (see ObsClock).
        let forced = if mode == "noisy" { 1 } else { 2 };
        let obs0 = env.reset_to_with(states.row(0), Some((&xml, &g)), pose, forced).unwrap();
        let keys: Vec<String> = obs0.keys().map(String::from).collect();
        let recorded: Vec<_> =
            keys.iter().map(|k| f.array(&format!("{g}/obs/{k}")).unwrap()).collect();
        let obs_err = |o: &Obs, t: usize| -> (f64, String) {
            let mut worst = (0.0, String::new());
            for (k, r) in keys.iter().zip(&recorded) {
                let e = max_abs(o.get(k).unwrap(), r.row(t));
                if e > worst.0 {
                    worst = (e, k.clone());
                }
            }
            worst
        };
        let obs0_err = obs_err(&obs0, 0).0;
        let (mut max_state_err, mut max_obs, mut labels_equal) =
            (0.0f64, (0.0f64, String::new()), true);
        let mut state_err = Vec::new();
        for t in 0..actions.rows {
            let s = env.step(actions.row(t)).unwrap();
            state_err.push(max_abs(&env.state()[1..], &states.row(t + 1)[1..]));
            max_state_err = max_state_err.max(state_err[t]);
            let e = obs_err(&s.obs, t + 1);
            if e.0 > max_obs.0 {
                max_obs = e;
            }
            labels_equal &= s.reward == rewards.data[t] && s.success == (success.data[t] != 0.0);
        }
        out.push(Replay {
            name: d,
            mode,
            steps: actions.rows,
            max_state_err,
            state_err,
            max_obs_err: max_obs.0,
            worst_obs_key: max_obs.1,
            obs0_err,
            labels_equal,
        });
    }
    for r in &out {
        eprintln!(
            "{task} {} {}: {} steps, state {:.2e}, obs {:.2e} ({}), obs0 {:.2e}, labels equal {}",
            r.name,
            r.mode,
            r.steps,
            r.max_state_err,
            r.max_obs_err,
            r.worst_obs_key,
            r.obs0_err,
            r.labels_equal
        );
    }
    out
}

#[test]
fn bundled_human_lift_demos_replay_open_loop_within_1e4() {
    // Measured: demo_1 1.3e-5, demo_2 6.2e-5, demo_3 4.5e-5 over 481/509/391 steps.
    let f = DemoFile::open(fixture("robosuite_lift_demo.hdf5")).unwrap();
    let mut env = RobosuiteEnv::new(EnvConfig {
        horizon: 10_000,
        terminate_on_success: false,
        ..EnvConfig::new(TaskKind::Lift)
    })
    .unwrap();
    let demos = f.demos().unwrap();
    assert_eq!(demos, ["demo_1", "demo_2", "demo_3"]);
    for d in demos {
        let g = format!("data/{d}");
        let states = f.array(&format!("{g}/states")).unwrap();
        let actions = f.array(&format!("{g}/actions")).unwrap();
        let xml = f.attr_string(&g, "model_file").unwrap();
        env.reset_to(states.row(0), Some((&xml, &g))).unwrap();
        let nq = env.model().nq();
        let mut max_err = 0.0f64;
        // states[t] is the state before actions[t]; the last action has no recorded successor.
        for t in 0..actions.rows - 1 {
            env.step(actions.row(t)).unwrap();
            max_err = max_err.max(max_abs(&env.state()[1..1 + nq], &states.row(t + 1)[1..1 + nq]));
        }
        assert!(max_err <= 1e-4, "{d}: max |Δqpos| {max_err:.3e}");
        // The cube ends lifted, as recorded: z of the cube joint in the last state > table + 4 cm.
        let cube_z_recorded = states.row(states.rows - 1)[1 + 9 + 2];
        assert!(cube_z_recorded > 0.84, "{d}: recorded cube z {cube_z_recorded}");
        assert!(env.success(), "{d}: replayed cube not lifted");
        eprintln!("{d}: {} steps, max |Δqpos| {max_err:.3e}", actions.rows - 1);
    }
}

#[test]
fn lift_parity_traces() {
    let runs = replay_fixture(TaskKind::Lift, "parity/lift.hdf5");
    assert_eq!(runs.len(), 5);
    for r in &runs {
        // From the same state, the first observation matches to float32 rounding of robosuite's
        // eef quaternion path (measured 1.1e-7).
        assert!(r.obs0_err < 5e-7, "{r:?}");
        assert!(r.labels_equal, "{r:?}");
        if r.name == "demo_0" {
            // A random episode whose arm hits a contact transition at step 24: robosuite's
            // float32 goal-orientation rounding (≈1e-7) is amplified to 2e-4 there, 3.6e-2 by the
            // end (measured). Bounded separately; the first 24 steps stay below 1e-5.
            assert!(r.max_state_err < 0.1, "{r:?}");
            let before = r.state_err[..24].iter().copied().fold(0.0, f64::max);
            assert!(before < 1e-5, "first 24 steps: {before:.3e}");
        } else {
            // Measured: 5.9e-6 (noisy, steered into the cube), ≤ 6.9e-7 (reset_to).
            assert!(r.max_state_err < 1.2e-5, "{r:?}");
            // Measured ≤ 3.6e-7 on every key.
            assert!(r.max_obs_err < 1e-6, "{r:?}");
        }
    }
}
