//! Fidelity of the default physics order (`PhysicsOrder::Fast`: `mj_step1` → OSC → `mj_step2`,
//! the OSC by Cholesky solves) and of the sim layer's exact shortcuts (the fluid forces computed
//! outside `mj_passive`, MuJoCo's sensor stage off).
//!
//! - The shortcuts change no bit: whole episodes replay bit for bit against an env on the stock
//!   model, where MuJoCo computes the fluid and the sensors itself.
//! - Fast differs from robosuite's own order at rounding level (the parity traces in
//!   `parity.rs` bound it before each chaotic contact onset); over many episodes it must give the
//!   same task statistics.

use std::sync::Arc;

use envs::experts::{self, Style};
use envs::sim::Model;
use envs::{EnvConfig, PhysicsOrder, RobosuiteEnv, TaskKind};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// The task's scene as [`envs::load_scene`] builds it, but with MuJoCo computing the fluid and
/// the sensors itself.
fn stock_model(cfg: &EnvConfig) -> Arc<Model> {
    let model = envs::env::load_scene_unaided(cfg).unwrap();
    assert!(model.sensors_enabled() && !model.fluid_taken_over());
    Arc::new(model)
}

/// Bit patterns of everything an episode carries forward or reports: time, qpos, qvel, the
/// solver warm start, and every observation.
fn bits(env: &RobosuiteEnv, obs: &envs::Obs) -> Vec<u64> {
    let d = env.data();
    let mut v: Vec<u64> = env.state().iter().map(|x| x.to_bits()).collect();
    v.extend(d.qacc_warmstart().iter().map(|x| x.to_bits()));
    v.extend(d.ctrl().iter().map(|x| x.to_bits()));
    for (_, o) in obs.iter() {
        v.extend(o.iter().map(|x| x.to_bits()));
    }
    v
}

/// Envs on the stock model and on [`envs::load_scene`]'s (fluid taken over, sensors off), in both
/// physics orders and on every task, driven by the same actions (the ph expert's, decided on the
/// stock env, then uniform random ones for flailing contacts), stay bit-identical after every
/// step: state, warm start, controls and observations. The episodes include the grasps and lifts
/// (Lift's cube is lifted by step ~50, Can's can by ~60; Square's and ToolHang's first grasps come
/// at ~70 and ~100), i.e. contacts and contact-rich solver work on every task, and Lift's
/// per-episode cube re-sizing (a model edited after the takeover).
#[test]
fn fluid_and_sensor_takeover_is_bit_identical() {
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
            let mut stock = RobosuiteEnv::with_model(cfg.clone(), stock_model(&cfg)).unwrap();
            let mut ours = RobosuiteEnv::new(cfg.clone()).unwrap();
            assert!(ours.model().fluid_taken_over() && !ours.model().sensors_enabled());
            for seed in seeds.clone() {
                let (o1, o2) = (stock.reset(seed).unwrap(), ours.reset(seed).unwrap());
                assert_eq!(bits(&stock, &o1), bits(&ours, &o2), "{task} {physics:?} seed {seed}");
                let mut ex = experts::expert(task, Style::Ph);
                ex.reset(&stock, &mut experts::episode_rng(seed));
                let mut rng = StdRng::seed_from_u64(seed);
                for t in 0..steps + 20 {
                    let a: [f64; 7] = if t < steps {
                        ex.act(&stock)
                    } else {
                        std::array::from_fn(|_| rng.random_range(-1.0..1.0))
                    };
                    let (s1, s2) = (stock.step(&a).unwrap(), ours.step(&a).unwrap());
                    assert!(!s1.unstable);
                    assert_eq!(
                        bits(&stock, &s1.obs),
                        bits(&ours, &s2.obs),
                        "{task} {physics:?} seed {seed}: differs after step {t}"
                    );
                    assert_eq!((s1.reward, s1.success), (s2.reward, s2.success));
                }
                eprintln!(
                    "{task} {physics:?} seed {seed}: {} steps bit-identical, {} contacts at the end",
                    steps + 20,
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
    check_statistics(TaskKind::Lift, Style::Ph, 200);
}
