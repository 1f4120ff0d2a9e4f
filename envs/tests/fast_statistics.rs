//! Fidelity of the default physics order (`PhysicsOrder::Fast`: `mj_step1` → OSC → `mj_step2`,
//! the OSC by Cholesky solves) and of the sim layer's exact shortcuts (the fluid forces computed
//! outside `mj_passive`, MuJoCo's sensor stage off, separated mesh pairs skipped by the
//! contact filter).
//!
//! - The shortcuts change no bit: whole episodes replay bit for bit against an env on the stock
//!   model run by MuJoCo alone (its own fluid model, sensors and built-in contact filter).
//! - Fast differs from robosuite's own order at rounding level (the parity traces in
//!   `parity.rs` bound it before each chaotic contact onset); over many episodes it must give the
//!   same task statistics.

mod common;
use common::step_bits;

use std::sync::{Arc, Mutex};

use envs::experts::{self, Style};
use envs::sim::Model;
use envs::{EnvConfig, PhysicsOrder, RobosuiteEnv, TaskKind};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// The tests of this file run one at a time: the bit-identity test switches MuJoCo's
/// process-wide contact-filter callback off for its reference runs.
static SERIAL: Mutex<()> = Mutex::new(());

/// The task's scene as [`envs::load_scene`] builds it, but with MuJoCo computing the fluid and
/// the sensors itself, and no contact-filter shortcut.
fn stock_model(cfg: &EnvConfig) -> Arc<Model> {
    let model = envs::env::load_scene_unaided(cfg).unwrap();
    assert!(
        model.sensors_enabled() && !model.fluid_taken_over() && !model.skips_separated_mesh_pairs()
    );
    Arc::new(model)
}

/// One episode of `steps` ph-expert actions then 20 uniform random ones (flailing contacts),
/// recording actions, per-step bits (reset first) and labels.
type Trace = (Vec<[f64; 7]>, Vec<Vec<u64>>, Vec<(f64, bool)>);

fn expert_trace(env: &mut RobosuiteEnv, seed: u64, steps: usize) -> Trace {
    let o = env.reset(seed).unwrap();
    let (mut acts, mut bs, mut labels) = (Vec::new(), vec![step_bits(env, &o)], Vec::new());
    let mut ex = experts::expert(env.config().task, Style::Ph);
    ex.reset(env, &mut experts::episode_rng(seed));
    let mut rng = StdRng::seed_from_u64(seed);
    for t in 0..steps + 20 {
        let a: [f64; 7] = if t < steps {
            ex.act(env)
        } else {
            std::array::from_fn(|_| rng.random_range(-1.0..1.0))
        };
        let s = env.step(&a).unwrap();
        assert!(!s.unstable);
        acts.push(a);
        bs.push(step_bits(env, &s.obs));
        labels.push((s.reward, s.success));
    }
    (acts, bs, labels)
}

/// Envs on [`envs::load_scene`]'s model (fluid taken over, sensors off, separated mesh pairs
/// skipped) replay, in both physics orders and on every task, the episodes MuJoCo computes alone
/// (the stock model, MuJoCo's built-in contact filter: the process-wide callback unset for these
/// reference runs) bit for bit after every step: state, warm start, controls, contact count and
/// observations. The episodes (the ph expert's actions, decided on the reference run, then 20
/// random ones) include the grasps and lifts (Lift's cube is lifted by step ~50, Can's can by
/// ~60; Square's and ToolHang's first grasps come at ~70 and ~100), i.e. contacts and
/// contact-rich solver work on every task, and Lift's per-episode cube re-sizing (a model edited
/// after the shortcuts were set up).
#[test]
fn exact_shortcuts_are_bit_identical() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for (task, steps, seeds) in [
        (TaskKind::Lift, 70, 0..3),
        (TaskKind::Can, 90, 0..1),
        (TaskKind::Square, 90, 0..1),
        (TaskKind::ToolHang, 110, 0..1),
    ] {
        for physics in [PhysicsOrder::Fast, PhysicsOrder::Robosuite] {
            let cfg = EnvConfig {
                physics,
                horizon: 10_000,
                terminate_on_success: false,
                ..EnvConfig::new(task)
            };
            let mut ours = RobosuiteEnv::new(cfg.clone()).unwrap();
            assert!(ours.model().fluid_taken_over() && !ours.model().sensors_enabled());
            assert!(ours.model().skips_separated_mesh_pairs());
            let mut stock = RobosuiteEnv::with_model(cfg.clone(), stock_model(&cfg)).unwrap();
            for seed in seeds.clone() {
                // SAFETY: no other test of this binary runs meanwhile (SERIAL), and the envs
                // above were loaded, so the sim layer's one-time setup will not reinstall it.
                let filter = unsafe { mujoco_sys::mjcb_contactfilter };
                assert!(filter.is_some(), "the sim layer installs its contact filter");
                unsafe { mujoco_sys::mjcb_contactfilter = None };
                let (acts, reference, labels) = expert_trace(&mut stock, seed, steps);
                unsafe { mujoco_sys::mjcb_contactfilter = filter };
                let o = ours.reset(seed).unwrap();
                assert_eq!(
                    step_bits(&ours, &o),
                    reference[0],
                    "{task} {physics:?} seed {seed} reset"
                );
                for (t, a) in acts.iter().enumerate() {
                    let s = ours.step(a).unwrap();
                    assert_eq!(
                        step_bits(&ours, &s.obs),
                        reference[t + 1],
                        "{task} {physics:?} seed {seed}: differs after step {t}"
                    );
                    assert_eq!((s.reward, s.success), labels[t]);
                }
                eprintln!(
                    "{task} {physics:?} seed {seed}: {} steps bit-identical, {} contacts at the end",
                    acts.len(),
                    ours.data().ncon()
                );
            }
        }
    }
}

/// Outcomes of the ph expert on seeds `0..n` in one physics order.
fn outcomes(task: TaskKind, style: Style, physics: PhysicsOrder, n: u64) -> Vec<(bool, usize)> {
    let mut env = RobosuiteEnv::new(EnvConfig { physics, ..EnvConfig::new(task) }).unwrap();
    let mut ex = experts::expert(task, style);
    (0..n)
        .map(|seed| {
            let e = experts::rollout(&mut env, ex.as_mut(), seed).unwrap();
            assert!(!e.unstable, "{task} {physics:?} seed {seed} unstable");
            (e.success, e.len)
        })
        .collect()
}

/// Two-proportion z statistic (pooled); 0 when both samples are all successes or all failures.
fn two_proportion_z(k1: usize, k2: usize, n: usize) -> f64 {
    let (p1, p2) = (k1 as f64 / n as f64, k2 as f64 / n as f64);
    let p = (k1 + k2) as f64 / (2 * n) as f64;
    let var = p * (1.0 - p) * 2.0 / n as f64;
    if var == 0.0 {
        0.0
    } else {
        (p1 - p2) / var.sqrt()
    }
}

/// Mean and standard error of the mean.
fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// Success rates and episode lengths of `style` on seeds `0..n`, Fast vs Robosuite order, as two
/// independent samples (the orders see the same seeds, but the comparison does not rely on the
/// pairing): two-proportion z of the success rates `|z| < 3`, and mean episode lengths within
/// 3 standard errors of their difference, `|L̄_F − L̄_R| < 3 √(s_F²/n + s_R²/n)` (with equality
/// required where both spreads are zero). Reward is not tested separately: it is sparse and the
/// episodes end at the first success, so an episode's return is its success. Returns the
/// measured (successes, mean length) per order.
fn check_statistics(task: TaskKind, style: Style, n: u64) -> [(usize, f64); 2] {
    let fast = outcomes(task, style, PhysicsOrder::Fast, n);
    let robo = outcomes(task, style, PhysicsOrder::Robosuite, n);
    let succ = |o: &[(bool, usize)]| o.iter().filter(|e| e.0).count();
    let lens = |o: &[(bool, usize)]| o.iter().map(|e| e.1 as f64).collect::<Vec<_>>();
    let (kf, kr) = (succ(&fast), succ(&robo));
    let z = two_proportion_z(kf, kr, n as usize);
    let ((lf, sef), (lr, ser)) = (mean_se(&lens(&fast)), mean_se(&lens(&robo)));
    let se = (sef * sef + ser * ser).sqrt();
    let same = fast.iter().zip(&robo).filter(|(a, b)| a == b).count();
    eprintln!(
        "{task} {style:?}, {n} seeds: success Fast {kf} / Robosuite {kr} (z = {z:.2}); mean length \
         Fast {lf:.2} ± {sef:.2} / Robosuite {lr:.2} ± {ser:.2} (|Δ| = {:.2} = {:.2} SE); {same} \
         seeds with the same outcome and length",
        (lf - lr).abs(),
        if se > 0.0 { (lf - lr).abs() / se } else { 0.0 }
    );
    assert!(z.abs() < 3.0, "{task} {style:?}: success {kf} vs {kr} of {n}, z = {z:.2}");
    if se > 0.0 {
        assert!(
            (lf - lr).abs() < 3.0 * se,
            "{task} {style:?}: lengths {lf:.2} vs {lr:.2}, SE {se:.3}"
        );
    } else {
        assert_eq!(lf, lr, "{task} {style:?}: lengths");
    }
    [(kf, lf), (kr, lr)]
}

/// Lift, the scripted ph expert (`envs::experts`, as `experts.rs` rolls it out: default env,
/// horizon 200, episodes end at the first success), seeds 0..200 under each order.
#[test]
fn lift_fast_order_matches_robosuite_statistics() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    check_statistics(TaskKind::Lift, Style::Ph, 200);
}

/// The same check on the other tasks, fewer seeds (ignored: minutes each in release; run with
/// `cargo test --release -p envs --test fast_statistics -- --ignored --nocapture`).
#[test]
#[ignore]
fn can_fast_order_matches_robosuite_statistics() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    check_statistics(TaskKind::Can, Style::Ph, 60);
}

#[test]
#[ignore]
fn square_fast_order_matches_robosuite_statistics() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    check_statistics(TaskKind::Square, Style::Ph, 60);
}

#[test]
#[ignore]
fn tool_hang_fast_order_matches_robosuite_statistics() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    check_statistics(TaskKind::ToolHang, Style::Ph, 20);
}
