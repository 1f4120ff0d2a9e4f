//! Parity against real robosuite 1.4.1 (+ mujoco 2.3.2), without Python: the fixtures under
//! `tests/fixtures/` were recorded by robosuite itself (`tools/record_parity_fixtures.py`) or
//! ship in its wheel (`robosuite_lift_demo.hdf5`, three human Lift demos recorded with 1.4.0).
//!
//! Bounds are the measured errors with headroom of about 2×, stated per test. Where a random
//! episode goes through a chaotic contact event, the error is bounded separately and explained.

mod common;
use common::step_bits;

use std::path::PathBuf;

use envs::robomimic::DemoFile;
use envs::{EnvConfig, Obs, PhysicsOrder, ReplayStart, RobosuiteEnv, TaskKind};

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

/// An env for replaying fixtures: no horizon or success cut-off, in the given physics order.
fn fixture_env(task: TaskKind, physics: PhysicsOrder) -> RobosuiteEnv {
    let cfg =
        EnvConfig { horizon: 10_000, terminate_on_success: false, physics, ..EnvConfig::new(task) };
    RobosuiteEnv::new(cfg).unwrap()
}

/// One recorded episode, with `env` reset to its first state under the semantics it was recorded
/// with (robosuite's noisy `env.reset()` or robomimic's `reset_to`).
struct Started {
    group: String,
    mode: String,
    states: envs::robomimic::Array2,
    actions: envs::robomimic::Array2,
    obs0: Obs,
    /// Every obs key, and its recorded rows.
    keys: Vec<String>,
    recorded: Vec<envs::robomimic::Array2>,
}

fn start_episode(f: &DemoFile, env: &mut RobosuiteEnv, demo: &str) -> Started {
    let g = format!("data/{demo}");
    let states = f.array(&format!("{g}/states")).unwrap();
    let actions = f.array(&format!("{g}/actions")).unwrap();
    let xml = f.attr_string(&g, "model_file").unwrap();
    let mode = f.attr_string(&g, "reset_mode").unwrap();
    let cj = f.array(&format!("{g}/controller_initial_joint")).unwrap();
    let pose: [f64; 7] = std::array::from_fn(|i| cj.data[i]);
    let start = if mode == "noisy" { ReplayStart::noisy(pose) } else { ReplayStart::robomimic() };
    let obs0 = env.reset_to_with(states.row(0), Some((&xml, &g)), start).unwrap();
    let keys: Vec<String> = obs0.keys().map(String::from).collect();
    let recorded = keys.iter().map(|k| f.array(&format!("{g}/obs/{k}")).unwrap()).collect();
    Started { group: g, mode, states, actions, obs0, keys, recorded }
}

/// Replays every episode of a parity fixture open-loop from its first state, with the reset
/// semantics it was recorded under, comparing states, every obs key, rewards and success.
pub fn replay_fixture(task: TaskKind, file: &str, physics: PhysicsOrder) -> Vec<Replay> {
    let f = DemoFile::open(fixture(file)).unwrap();
    let mut env = fixture_env(task, physics);
    let mut out = Vec::new();
    for d in f.demos().unwrap() {
        let Started { group: g, mode, states, actions, obs0, keys, recorded } =
            start_episode(&f, &mut env, &d);
        let rewards = f.array(&format!("{g}/rewards")).unwrap();
        let success = f.array(&format!("{g}/success")).unwrap();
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
    let mut env = fixture_env(TaskKind::Lift, PhysicsOrder::Fast);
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
    let runs = replay_fixture(TaskKind::Lift, "parity/lift.hdf5", PhysicsOrder::Fast);
    assert_eq!(runs.len(), 5);
    for r in &runs {
        // From the same state, the first observation matches to float32 rounding of robosuite's
        // eef quaternion path (measured 1.1e-7).
        assert!(r.obs0_err < 5e-7, "{r:?}");
        assert!(r.labels_equal, "{r:?}");
        if r.name == "demo_0" {
            // A random episode whose arm goes through a contact transition at step 25: the
            // remaining ≈1e-7 solver-order differences are amplified to 4e-4 there, 8.8e-4 by the
            // end (measured; 6.4e-4 with the Cholesky OSC of issue 15). Bounded separately; the first 24 steps stay below 1e-5 (5.3e-6).
            assert!(r.max_state_err < 2e-3, "{r:?}");
            let before = r.state_err[..24].iter().copied().fold(0.0, f64::max);
            assert!(before < 1e-5, "first 24 steps: {before:.3e}");
        } else {
            // Measured: 5.8e-6 (noisy, steered into the cube), ≤ 6.9e-7 (reset_to).
            assert!(r.max_state_err < 1.2e-5, "{r:?}");
            // Measured ≤ 2.1e-7 on every key.
            assert!(r.max_obs_err < 5e-7, "{r:?}");
        }
    }
}

/// State indices (into `[time, qpos, qvel]`) of a group of joints: qpos `q` and qvel `v` ranges.
fn state_indices(nq: usize, q: std::ops::Range<usize>, v: std::ops::Range<usize>) -> Vec<usize> {
    q.map(|i| 1 + i).chain(v.map(|i| 1 + nq + i)).collect()
}

/// The same open-loop replay as [`replay_fixture`], reporting the state error per step and per
/// group of state indices (e.g. robot + task object vs. objects robosuite parks out of the scene),
/// and per step the obs error. Returns per episode `(name, errs[t][group], obs_err[t])`.
pub fn replay_state_groups(
    task: TaskKind,
    file: &str,
    groups: &[Vec<usize>],
    physics: PhysicsOrder,
) -> Vec<(String, Vec<Vec<f64>>, Vec<f64>)> {
    let f = DemoFile::open(fixture(file)).unwrap();
    let mut env = fixture_env(task, physics);
    let mut out = Vec::new();
    for d in f.demos().unwrap() {
        let Started { states, actions, keys, recorded, .. } = start_episode(&f, &mut env, &d);
        let (mut errs, mut obs_errs) = (Vec::new(), Vec::new());
        for t in 0..actions.rows {
            let o = env.step(actions.row(t)).unwrap().obs;
            let (s, r) = (env.state(), states.row(t + 1));
            errs.push(
                groups
                    .iter()
                    .map(|ix| ix.iter().map(|&i| (s[i] - r[i]).abs()).fold(0.0, f64::max))
                    .collect(),
            );
            obs_errs.push(
                keys.iter()
                    .zip(&recorded)
                    .map(|(k, rec)| max_abs(o.get(k).unwrap(), rec.row(t + 1)))
                    .fold(0.0, f64::max),
            );
        }
        out.push((d, errs, obs_errs));
    }
    out
}

fn max_of(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

/// Bounds for one recorded episode of a task (measured values are stated where each table is
/// built). `onset`: the env step (1-based) of the contact event through which the replay
/// diverges chaotically, if any; before it the "task" state (robot + the objects in play) and the
/// obs are bounded by `state` / `obs`; without an onset, over the whole episode.
///
/// After an onset nothing is bounded but the reward and success labels: these checks run the
/// default `PhysicsOrder::Fast`, which may differ from robosuite's numpy at rounding level (its
/// OSC uses Cholesky solves where robosuite uses SVD pseudo-inverses, issue 15), and a chaotic
/// contact amplifies any such difference to whatever size the contact dictates: the post-onset
/// maxima measure the chaos, not the fidelity. They are printed and recorded in the tables;
/// robosuite's own order is checked to rounding past the onsets in
/// `*_robosuite_order_replays_to_rounding`, and Fast's statistics over many episodes in
/// `fast_statistics.rs`.
struct Bounds {
    demo: &'static str,
    onset: Option<usize>,
    state: f64,
    obs: f64,
}

/// `Bounds` for an episode without a chaotic event: bounded over the whole episode.
const fn smooth(demo: &'static str, state: f64, obs: f64) -> Bounds {
    Bounds { demo, onset: None, state, obs }
}

/// `Bounds` for an episode that diverges chaotically at env step `onset`: bounded before it.
const fn chaotic(demo: &'static str, onset: usize, state: f64, obs: f64) -> Bounds {
    Bounds { demo, onset: Some(onset), state, obs }
}

/// Replays `file` twice (the shared [`replay_fixture`] and the grouped [`replay_state_groups`])
/// and checks obs0, labels and the per-episode bounds. `groups[0]` is the task state; a second
/// group, if any, holds objects robosuite parks out of the scene, checked by `parked`.
fn check_task(
    physics: PhysicsOrder,
    task: TaskKind,
    file: &str,
    obs0_bound: f64,
    groups: &[Vec<usize>],
    bounds: &[Bounds],
    parked: impl Fn(&str, &[f64]),
) {
    let runs = replay_fixture(task, file, physics);
    let grouped = replay_state_groups(task, file, groups, physics);
    assert_eq!(runs.len(), bounds.len());
    for ((r, (name, errs, obs_errs)), b) in runs.iter().zip(&grouped).zip(bounds) {
        assert_eq!((&r.name, name.as_str()), (&b.demo.to_string(), b.demo));
        assert!(r.obs0_err < obs0_bound, "{r:?}");
        assert!(r.labels_equal, "{r:?}");
        let task_err: Vec<f64> = errs.iter().map(|e| e[0]).collect();
        let k = b.onset.map_or(task_err.len(), |k| k - 1);
        let (pre_s, pre_o) = (max_of(&task_err[..k]), max_of(&obs_errs[..k]));
        eprintln!(
            "{task} {name}: task state {:.2e} (before step {:?}: {pre_s:.2e}), obs {:.2e} \
             (before: {pre_o:.2e})",
            max_of(&task_err),
            b.onset,
            r.max_obs_err
        );
        assert!(pre_s < b.state, "{name}: task state before {:?}: {pre_s:.3e}", b.onset);
        assert!(pre_o < b.obs, "{name}: obs before {:?}: {pre_o:.3e}", b.onset);
        if groups.len() > 1 {
            let p: Vec<f64> = errs.iter().map(|e| e[1]).collect();
            parked(name, &p);
        }
    }
}

#[test]
fn can_parity_traces() {
    // state = [time, qpos 37, qvel 33]: robot qpos 0..9, Milk/Bread/Cereal 9..30 (qvel 9..27),
    // Can 30..37 (qvel 27..33).
    let mut task = state_indices(37, 0..9, 0..9);
    task.extend(state_indices(37, 30..37, 27..33));
    let parked = state_indices(37, 9..30, 9..27);
    // Measured (task state before onset / whole episode; obs before onset / whole episode), with
    // the OSC by numpy's SVD pseudo-inverses, then [since issue 15: Cholesky solves]:
    //   demo_0 noisy, random:    2.0e-6 / 2.0e-5;  2.0e-6 / 2.0e-5 (robot0_gripper_qvel)
    //                            [2.2e-6 / 1.9e-5; 2.2e-6 / 1.9e-5]
    //   demo_1 noisy, steer:     1.0e-6 / 7.7e-2;  2.1e-7 / 4.9e-3 (robot0_joint_vel)
    //                            [1.0e-6 / 7.7e-2; 2.1e-7 / 2.2e-3]
    //   demo_2 reset_to, steer:  9.1e-8 / 3.3e-3;  1.8e-7 / 6.0e-4 (robot0_joint_vel)
    //                            [9.1e-8 / 1.9e-2; 1.8e-7 / 4.7e-4]
    //   demo_3 reset_to, random: 7.8e-6;           2.2e-5 (robot0_gripper_qvel)
    //                            [5.6e-6;          1.0e-5]
    //   demo_4 reset_to, probe (can dropped into bin 3, success from step 1): 6.9e-9; 6.0e-8
    // obs0 ≤ 1.5e-7 (the float32 Can_to_robot0_eef_quat; robosuite's float32 eigh in mat2quat).
    // demo_1/demo_2: the hand touches the can at step 37 and the fingers close on it at 53; the
    // contacts amplify the ≤ 1e-6 differences before them into 1e-3..1e-1 by the end. demo_0: the
    // robot touches nothing, but at step 23 the parked Cereal catches up with the parked Bread in
    // mid-air (below) and, through the shared constraint solve, the robot error jumps to 1.4e-5
    // for a few steps. (Post-onset maxima are not bounded: see `Bounds`. demo_2's moved from
    // 3.3e-3 / 6.0e-4 to 1.98e-2 / 1.30e-3 when the OSC switched to robosuite's bit-exact numba
    // quat2mat, which tightened every pre-contact error.)
    let bounds = [
        chaotic("demo_0", 23, 4e-6, 4e-6),
        chaotic("demo_1", 37, 2e-6, 5e-7),
        chaotic("demo_2", 37, 2e-7, 4e-7),
        smooth("demo_3", 1.6e-5, 4.5e-5),
        smooth("demo_4", 1.4e-8, 1.2e-7),
    ];
    // single_object_mode=2 parks Milk, Bread and Cereal at the *same* pose (10, 10, 10): in the
    // first substep their interpenetrating meshes push each other apart (Milk up, Bread down at
    // 13 m/s: the recorded states show it); Cereal catches up with Bread in mid-air at step 23,
    // both hit the floor at 25, Milk (thrown up to 17 m) at ~65. The explosion is extremely
    // stiff. From a reset_to state it replays to rounding up to step 22 (measured ≤ 8e-16); in the
    // noisy episodes (which robosuite simulated on its exact model, replayed here on model_file's
    // ~6-digit text) the ~1e-8 robot differences of the first steps reach it through the shared
    // constraint solve (measured 2.9e-5 up to step 22). From step 23 on they diverge chaotically:
    // measured 1.7 (noisy), 8.6e-3, 1.5e-3, 3.6e-5 (reset_to). They are far outside the
    // workspace and in no observation.
    check_task(
        PhysicsOrder::Fast,
        TaskKind::Can,
        "parity/can.hdf5",
        3e-7,
        &[task, parked],
        &bounds,
        |demo, p| {
            let (pre, all) = (max_of(&p[..22]), max_of(p));
            let (pre_bound, all_bound) = match demo {
                "demo_0" | "demo_1" => (6e-5, 3.5),
                "demo_2" => (1e-13, 1.7e-2),
                "demo_3" => (1e-13, 3e-3),
                _ => (1e-13, 7.2e-5),
            };
            assert!(
                pre < pre_bound && all < all_bound,
                "{demo}: parked objects {pre:.3e} / {all:.3e}"
            );
        },
    );
}

#[test]
fn square_parity_traces() {
    // state = [time, qpos 23, qvel 21]: robot 0..9, SquareNut 9..16 (qvel 9..15), RoundNut
    // 16..23 (qvel 15..21).
    let mut task = state_indices(23, 0..9, 0..9);
    task.extend(state_indices(23, 9..16, 9..15));
    let parked = state_indices(23, 16..23, 15..21);
    // Measured (task state before onset / whole episode; obs before onset / whole episode), with
    // the OSC by numpy's SVD pseudo-inverses, then [since issue 15: Cholesky solves; demo_0's
    // 3.7e-5 is also what the SVD version gave at that point, the 2.0e-5 older]:
    //   demo_0 noisy, random:    2.0e-5;           2.0e-5 (robot0_joint_vel)
    //                            [3.7e-5;          3.7e-5]
    //   demo_1 noisy, steer:     3.1e-7 / 1.2e-1;  3.1e-7 / 4.7e-3 (robot0_gripper_qvel)
    //                            [3.2e-7 / 1.5e-1; 3.2e-7 / 1.5e-2]
    //   demo_2 reset_to, steer:  1.2e-8 / 2.2e-4;  1.8e-7 / 1.5e-5 (SquareNut_to_robot0_eef_quat)
    //                            [3.2e-14 / 2.2e-4; 1.8e-7 / 1.5e-5]
    //   demo_3 reset_to, random: 2.8e-6;           2.8e-6 (robot0_joint_vel)
    //                            [1.7e-9;          3.6e-7]
    //   demo_4 reset_to, probe (nut dropped over peg1, success from step 3): 4.1e-15; 6.0e-8
    //                            [3.9e-15;         6.0e-8]
    // obs0 ≤ 1.2e-7. demo_1/demo_2: a finger touches the nut at step 35 and the contact amplifies
    // the differences (the nut's state reaches 0.12 in demo_1).
    let bounds = [
        smooth("demo_0", 4e-5, 4e-5),
        // (Post-onset maxima, not bounded: see `Bounds`. demo_1's moved from 0.12 to 0.548 with
        // the bit-exact quat2mat, as for Can.)
        chaotic("demo_1", 35, 6e-7, 6e-7),
        chaotic("demo_2", 35, 2.5e-8, 4e-7),
        smooth("demo_3", 6e-6, 6e-6),
        smooth("demo_4", 1e-13, 1.2e-7),
    ];
    // The RoundNut, parked at (10, 10, 10), falls freely (replayed to rounding: measured 0) until
    // it hits the floor at step 48; from then on it diverges (measured 2.3e-5, 1.0e-4, 9.6e-5,
    // 2.0e-5; demo_4 is too short to reach the floor).
    check_task(
        PhysicsOrder::Fast,
        TaskKind::Square,
        "parity/square.hdf5",
        3e-7,
        &[task, parked],
        &bounds,
        |demo, p| {
            let (pre, all) = (max_of(&p[..p.len().min(47)]), max_of(p));
            let all_bound = match demo {
                "demo_0" => 5e-5,
                "demo_1" | "demo_2" => 2e-4,
                // Re-measured 3.9e-4 (was 2.0e-5) after the bit-exact quat2mat change: the floor
                // impact amplifies whatever difference arrives, in either direction.
                "demo_3" => 8e-4,
                _ => 1e-13,
            };
            assert!(pre < 1e-13 && all < all_bound, "{demo}: RoundNut {pre:.3e} / {all:.3e}");
        },
    );
}

#[test]
fn tool_hang_parity_traces() {
    // state = [time, qpos 30, qvel 27]: robot, stand, frame, tool.
    let task = state_indices(30, 0..30, 0..27);
    // Measured (task state before onset / whole episode; obs before onset / whole episode), with
    // the OSC by numpy's SVD pseudo-inverses, then [since issue 15: Cholesky solves]:
    //   demo_0 noisy, random:    9.2e-6;           9.2e-6 (robot0_joint_vel)
    //                            [8.1e-6;          8.1e-6]
    //   demo_1 noisy, steer:     2.2e-7 / 4.8e-1;  2.4e-7 / 8.3e-3 (robot0_gripper_qvel)
    //                            [2.2e-7 / 2.4e-1; 2.4e-7 / 4.7e-3]
    //   demo_2 reset_to, steer:  1.9e-8 / 4.0e-4;  3.0e-7 / 7.6e-6 (tool_quat)
    //                            [8.0e-15 / 1.04;  3.0e-7 / 2.5e-2]
    //   demo_3 reset_to, random: 2.6e-7;           3.3e-7 (frame_to_robot0_eef_quat)
    //                            [1.1e-12;         3.0e-7]
    //   demo_4 reset_to, probe (frame in the stand, tool hung on the hook; frame_is_assembled,
    //          tool_on_frame and success all replayed): 1.4e-6; 2.7e-7 [1.5e-6; 2.7e-7]
    // obs0 ≤ 1.8e-7: the six float32 quaternions come from robosuite's float32 eigh (mat2quat),
    // reproduced to its rounding. demo_1/demo_2: the fingers touch the wrench's grip at step
    // 27/28, then push it over the table (hole rings hit the table at 36); through these contacts
    // the wrench's state diverges to 0.48 (demo_1).
    let bounds = [
        smooth("demo_0", 2e-5, 2e-5),
        chaotic("demo_1", 27, 5e-7, 5e-7),
        // (Post-onset maxima, not bounded: see `Bounds`. They moved to 1.04 / 2.46e-2, from
        // 4.0e-4 / 7.6e-6, with the bit-exact quat2mat: the wrench now tips the other way after
        // the push; before the onset the error fell to 8.2e-15, from 1.9e-8. In robosuite's own
        // physics order the same episode stays at 1.4e-13 until step 37
        // (`tool_hang_robosuite_order_replays_to_rounding`).)
        chaotic("demo_2", 28, 4e-8, 6e-7),
        smooth("demo_3", 5e-7, 7e-7),
        smooth("demo_4", 3e-6, 6e-7),
    ];
    check_task(
        PhysicsOrder::Fast,
        TaskKind::ToolHang,
        "parity/tool_hang.hdf5",
        4e-7,
        &[task],
        &bounds,
        |_, _| {},
    );
}

#[test]
fn new_tasks_observation_keys_follow_robosuite() {
    for (t, file) in [
        (TaskKind::Can, "parity/can.hdf5"),
        (TaskKind::Square, "parity/square.hdf5"),
        (TaskKind::ToolHang, "parity/tool_hang.hdf5"),
    ] {
        let f = DemoFile::open(fixture(file)).unwrap();
        let recorded: Vec<String> = serde_json::from_str(
            &f.attr_string("data/demo_0/obs", "keys_in_robosuite_order").unwrap(),
        )
        .unwrap();
        let env = RobosuiteEnv::new(EnvConfig::new(t)).unwrap();
        let ours: Vec<String> = env.observe().keys().map(String::from).collect();
        assert_eq!(ours, recorded, "{t}");
    }
}

/// In robosuite's own physics order (forward, controller forward, mj_step per substep) the
/// robomimic-style `reset_to` episodes replay robosuite to float rounding: the solver warm-start
/// history then matches too (in the default fast order they agree to ~1e-7 instead). Measured
/// (robot + objects in play, max over the steps given): Lift 6.3e-12 / 8.0e-13 / 2.1e-15 over
/// whole episodes; Can 8.1e-14 until the first grasp (step 36), 4.5e-14 until the parked objects
/// collide (step 22; they reach the robot through the shared constraint solve), 9.2e-14;
/// Square 2.1e-11 / 3.1e-13 / 4.0e-15 over whole episodes; ToolHang 1.4e-13 until the first
/// grasp, 7.5e-13 / 2.0e-14 over whole episodes.
fn robosuite_order_replays_to_rounding(
    task: TaskKind,
    idx: Vec<usize>,
    cases: &[(&str, usize, f64)],
) {
    let file = format!("parity/{}.hdf5", task.name());
    let runs = replay_state_groups(task, &file, &[idx], PhysicsOrder::Robosuite);
    for &(demo, until, bound) in cases {
        let (_, errs, _) = runs.iter().find(|r| r.0 == demo).unwrap();
        let e = max_of(&errs[..until.min(errs.len())].iter().map(|e| e[0]).collect::<Vec<_>>());
        eprintln!("{task} {demo} robosuite order: {e:.3e} over {until} steps");
        assert!(e < bound, "{task} {demo}: {e:.3e} over {until} steps");
    }
}

#[test]
fn lift_robosuite_order_replays_to_rounding() {
    robosuite_order_replays_to_rounding(
        TaskKind::Lift,
        state_indices(16, 0..16, 0..15),
        &[("demo_2", 80, 1.3e-11), ("demo_3", 80, 1.6e-12), ("demo_4", 30, 1e-13)],
    );
}

#[test]
fn can_robosuite_order_replays_to_rounding() {
    // Robot and Can; the parked Milk/Bread/Cereal are bounded in can_parity_traces.
    let mut idx = state_indices(37, 0..9, 0..9);
    idx.extend(state_indices(37, 30..37, 27..33));
    robosuite_order_replays_to_rounding(
        TaskKind::Can,
        idx,
        &[("demo_2", 36, 2e-13), ("demo_3", 22, 1e-13), ("demo_4", 30, 2e-13)],
    );
}

#[test]
fn square_robosuite_order_replays_to_rounding() {
    // Robot and SquareNut; the parked RoundNut is bounded in square_parity_traces.
    let mut idx = state_indices(23, 0..9, 0..9);
    idx.extend(state_indices(23, 9..16, 9..15));
    robosuite_order_replays_to_rounding(
        TaskKind::Square,
        idx,
        &[("demo_2", 80, 4.2e-11), ("demo_3", 80, 6.2e-13), ("demo_4", 30, 1e-13)],
    );
}

#[test]
fn tool_hang_robosuite_order_replays_to_rounding() {
    robosuite_order_replays_to_rounding(
        TaskKind::ToolHang,
        state_indices(30, 0..30, 0..27),
        &[("demo_2", 36, 3e-13), ("demo_3", 60, 1.5e-12), ("demo_4", 40, 1e-13)],
    );
}

/// One episode's replay of a contact-free fixture: the robot's state error (arm and finger qpos
/// and qvel) and every `robot0_*` observation's error per env step, the whole state's error, and
/// the smallest robot–object distance the recorder measured.
#[derive(Debug)]
struct RobotReplay {
    demo: String,
    policy: String,
    robot_state: Vec<f64>,
    all_state: f64,
    robot_obs: Vec<f64>,
    worst_key: String,
    min_dist: f64,
}

/// Replays every episode of `file` in `physics` order, tracking the robot (state indices
/// `robot`) and every `robot0_*` observation key.
fn replay_robot(
    task: TaskKind,
    file: &str,
    robot: &[usize],
    physics: PhysicsOrder,
) -> Vec<RobotReplay> {
    let f = DemoFile::open(fixture(file)).unwrap();
    let mut env = fixture_env(task, physics);
    let mut out = Vec::new();
    for d in f.demos().unwrap() {
        let Started { group, states, actions, keys, recorded, .. } =
            start_episode(&f, &mut env, &d);
        let policy = f.attr_string(&group, "policy").unwrap();
        let min_dist = f.array(&format!("{group}/min_dist")).unwrap().data;
        let min_dist = min_dist.into_iter().fold(f64::MAX, f64::min);
        let (mut robot_state, mut robot_obs, mut all_state) = (Vec::new(), Vec::new(), 0.0f64);
        let mut worst = (0.0f64, String::new());
        for t in 0..actions.rows {
            let o = env.step(actions.row(t)).unwrap().obs;
            let (s, r) = (env.state(), states.row(t + 1));
            robot_state.push(robot.iter().map(|&i| (s[i] - r[i]).abs()).fold(0.0, f64::max));
            all_state = all_state.max(max_abs(&s[1..], &r[1..]));
            let mut e_t = 0.0f64;
            for (k, rec) in keys.iter().zip(&recorded).filter(|(k, _)| k.starts_with("robot0_")) {
                let e = max_abs(o.get(k).unwrap(), rec.row(t + 1));
                e_t = e_t.max(e);
                if e > worst.0 {
                    worst = (e, k.clone());
                }
            }
            robot_obs.push(e_t);
        }
        out.push(RobotReplay {
            demo: d,
            policy,
            robot_state,
            all_state,
            robot_obs,
            worst_key: worst.1,
            min_dist,
        });
    }
    out
}

/// Contact-free ToolHang episodes recorded by robosuite 1.4.1 whose gripper passes within
/// millimetres of the tool and the frame without touching them
/// (`parity/tool_hang_near.hdf5`, tools/record_tool_hang_near_misses.py: no contact of any robot
/// geom, with an object, the table or another robot geom, in robosuite's `sim.data.contact` at
/// any substep). In robosuite's physics
/// order they must replay to rounding over whole episodes: the robot's state and every `robot0_*`
/// observation within 1e-9 (issue 26 §2). Measured (80 steps each; robot state / robot0_* obs,
/// worst key robot0_joint_vel in every episode): skim_tool_open 5.8e-15 / 5.7e-15,
/// skim_tool_half_closed 6.8e-15 / 6.4e-15, skim_frame 5.9e-15 / 5.5e-15, skim_frame_tip_to_tool
/// 7.4e-15 / 7.3e-15, skim_tool_hole2_to_grip 6.9e-15 / 6.5e-15; the whole state (robot, stand,
/// frame, tool) as the robot's. They are also bit-identical to MuJoCo run alone
/// (`tool_hang_robosuite_order_is_stock_mujoco_bit_for_bit`).
///
/// Not in this set, because it is not contact-free: an episode whose empty gripper closes fully
/// while skimming the tool, so that the finger pads touch each other (a robot self-contact,
/// box–box), replays to 2e-15 until the pads first touch and then jumps to 4.5e-6 within that
/// step (1.0e-5 state, 1.9e-5 robot0_gripper_qvel over 80 steps). robosuite's 2.3.2 has the same
/// pad contact there (dist −1.37e-6); the replay is unchanged with the sim layer's shortcuts off
/// and the contact-filter callback unset, i.e. the difference is MuJoCo 2.2.2's vs 2.3.2's
/// handling of that contact, not this crate.
#[test]
fn tool_hang_near_misses_replay_in_robosuite_order() {
    let robot = state_indices(30, 0..9, 0..9);
    let runs = replay_robot(
        TaskKind::ToolHang,
        "parity/tool_hang_near.hdf5",
        &robot,
        PhysicsOrder::Robosuite,
    );
    for r in &runs {
        let (s, o) = (max_of(&r.robot_state), max_of(&r.robot_obs));
        let first = r.robot_state.iter().position(|&e| e > 1e-12);
        eprintln!(
            "{} {}: robot state {s:.3e} (first step > 1e-12: {first:?}), robot0_* obs {o:.3e} \
             ({}), whole state {:.3e}; closest pass {:.2} mm",
            r.demo,
            r.policy,
            r.worst_key,
            r.all_state,
            r.min_dist * 1e3
        );
    }
    assert_eq!(runs.len(), 5);
    // Close passes (the recorder's upper bounds on the robot–object distance, measured 2.46 /
    // 1.09 / 4.17 / 0.78 / 1.93 mm): every episode within 5 mm, one within 1 mm.
    assert!(runs.iter().all(|r| r.min_dist > 0.0 && r.min_dist < 5e-3));
    assert!(runs.iter().any(|r| r.min_dist < 1e-3));
    for r in &runs {
        let (s, o) = (max_of(&r.robot_state), max_of(&r.robot_obs));
        assert!(s < 1e-9, "{} {}: robot state {s:.3e}", r.demo, r.policy);
        assert!(o < 1e-9, "{} {}: {} {o:.3e}", r.demo, r.policy, r.worst_key);
        assert!(r.all_state < 1e-13, "{} {}: state {:.3e}", r.demo, r.policy, r.all_state);
    }
}

/// robosuite's physics order is stock MuJoCo, bit for bit, on every recorded ToolHang episode
/// (issue 26 §2): each episode replays in `PhysicsOrder::Robosuite` on the env's own model of its
/// `model_file` (fluid forces outside `mj_passive`, sensor stage off, separated box–mesh and
/// mesh–mesh pairs skipped by the contact filter: `compile_scene`) and on the same XML compiled
/// by MuJoCo alone (its own fluid model and sensors, the model not opted in to the filter's
/// shortcut), with identical state, warm start, controls, contact count and observations after
/// every step. The episodes: the grasps and pushes of `tool_hang.hdf5` (robot–object contacts
/// from step 27) and the near misses of `tool_hang_near.hdf5` (fingers within ~1 mm of the tool
/// and the frame). MuJoCo's built-in contact filter itself is compared with the sim
/// layer's transcription, which both models here go through, in `fast_statistics.rs`
/// (`exact_shortcuts_are_bit_identical` unsets the process-wide callback; this binary's tests run
/// in parallel, so it is left alone here). Measured: bit-identical throughout.
#[test]
fn tool_hang_robosuite_order_is_stock_mujoco_bit_for_bit() {
    use envs::sim::xml::{rewrite, Action};
    let assets = envs::assets_dir();
    for file in ["parity/tool_hang.hdf5", "parity/tool_hang_near.hdf5"] {
        let f = DemoFile::open(fixture(file)).unwrap();
        let mut ours = fixture_env(TaskKind::ToolHang, PhysicsOrder::Robosuite);
        let cfg = ours.config().clone();
        for d in f.demos().unwrap() {
            let Started { group: g, mode, states, actions, obs0, .. } =
                start_episode(&f, &mut ours, &d);
            let m = ours.model();
            assert!(m.fluid_taken_over() && !m.sensors_enabled() && m.skips_separated_mesh_pairs());
            // The XML reset_to_with compiles (assets remapped, the env's capacity), by MuJoCo alone.
            let xml = f.attr_string(&g, "model_file").unwrap();
            let adapted = envs::foreign::adapt(&xml, &assets, &g).unwrap();
            let adapted = rewrite(&adapted, &g, |el| {
                if el.name == "size" {
                    el.set("nconmax", cfg.nconmax.to_string());
                    el.set("njmax", cfg.njmax.to_string());
                }
                Ok(Action::Keep)
            })
            .unwrap();
            let stock = envs::sim::Model::from_xml_str(&adapted, &assets, &g).unwrap();
            assert!(!stock.fluid_taken_over() && stock.sensors_enabled());
            assert!(!stock.skips_separated_mesh_pairs());
            let mut theirs =
                RobosuiteEnv::with_model(cfg.clone(), std::sync::Arc::new(stock)).unwrap();
            let cj = f.array(&format!("{g}/controller_initial_joint")).unwrap();
            let pose: [f64; 7] = std::array::from_fn(|i| cj.data[i]);
            let start =
                if mode == "noisy" { ReplayStart::noisy(pose) } else { ReplayStart::robomimic() };
            let o = theirs.reset_to_with(states.row(0), None, start).unwrap();
            assert_eq!(step_bits(&ours, &obs0), step_bits(&theirs, &o), "{file} {d}: reset");
            for t in 0..actions.rows {
                let a = ours.step(actions.row(t)).unwrap();
                let b = theirs.step(actions.row(t)).unwrap();
                assert_eq!(
                    step_bits(&ours, &a.obs),
                    step_bits(&theirs, &b.obs),
                    "{file} {d}: robosuite order differs from stock MuJoCo after step {t}"
                );
            }
            eprintln!("{file} {d}: {} steps bit-identical to stock MuJoCo", actions.rows);
        }
    }
}
