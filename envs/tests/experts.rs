//! Scripted experts (`envs::experts`): success rates of the proficient (`ph`) experts on fresh
//! randomised resets, and the multi-operator (`mh`) experts' distinct behaviour.
//!
//! Measured in release on seeds 0..N (see the report in each test's comment), with episodes
//! started as `dgn demos` starts them (`experts::rollout`); the tests use
//! fewer seeds and thresholds that still reject an expert below its target rate.
//!
//! `cargo test --release -p envs --test experts -- --ignored --nocapture measure` prints rates
//! for `TASK=lift|can|square|tool_hang`, `N=<seeds>`, `STYLE=ph` (else all styles).

use envs::experts::{self, Episode, Expert, Operator, Style};
use envs::{EnvConfig, RobosuiteEnv, TaskKind};

fn env(task: TaskKind) -> RobosuiteEnv {
    RobosuiteEnv::new(EnvConfig::new(task)).unwrap()
}

fn run(task: TaskKind, style: Style, seeds: impl IntoIterator<Item = u64>) -> Vec<Episode> {
    let mut env = env(task);
    let mut ex = experts::expert(task, style);
    seeds.into_iter().map(|s| experts::rollout(&mut env, ex.as_mut(), s).unwrap()).collect()
}

fn successes(eps: &[Episode]) -> usize {
    eps.iter().filter(|e| e.success).count()
}

fn mean_len(eps: &[Episode]) -> f64 {
    let ok: Vec<_> = eps.iter().filter(|e| e.success).collect();
    ok.iter().map(|e| e.len as f64).sum::<f64>() / ok.len().max(1) as f64
}

fn report(task: TaskKind, style: Style, eps: &[Episode]) {
    println!(
        "{task} {style:?}: {}/{} success, mean length to success {:.1}",
        successes(eps),
        eps.len(),
        mean_len(eps)
    );
    for e in eps.iter().filter(|e| !e.success) {
        println!("  seed {} failed in phase {} (unstable {})", e.seed, e.last_phase, e.unstable);
    }
}

/// Lift ph: measured 50/50 (100 %) on seeds 0..50, mean 51.2 steps (robomimic ph ≈ 48).
/// 20 seeds, ≥ 19 required: a 95 % expert passes with probability 0.74, an 80 % one 0.07.
#[test]
fn lift_ph_meets_target() {
    let eps = run(TaskKind::Lift, Style::Ph, 0..20);
    report(TaskKind::Lift, Style::Ph, &eps);
    assert!(successes(&eps) >= 19, "lift ph: {}/20", successes(&eps));
    assert!(eps.iter().all(|e| !e.unstable));
}

/// Can ph: measured 50/50 on seeds 0..50, mean 130.5 steps (robomimic ph ≈ 116).
/// 20 seeds, ≥ 16 required (80 %).
#[test]
fn can_ph_meets_target() {
    let eps = run(TaskKind::Can, Style::Ph, 0..20);
    report(TaskKind::Can, Style::Ph, &eps);
    assert!(successes(&eps) >= 16, "can ph: {}/20", successes(&eps));
}

/// Square ph: measured 50/50 on seeds 0..50, mean 133.5 steps (robomimic ph ≈ 151).
/// 20 seeds, ≥ 12 required (60 %).
#[test]
fn square_ph_meets_target() {
    let eps = run(TaskKind::Square, Style::Ph, 0..20);
    report(TaskKind::Square, Style::Ph, &eps);
    assert!(successes(&eps) >= 12, "square ph: {}/20", successes(&eps));
}

/// The three mh operators each succeed, and differ in behaviour: mean episode length orders
/// Better < Okay < Worse (Lift measured 37 / 78 / 122 steps on 50 seeds, all 100 % success),
/// and their action statistics differ (wrist rotation used, gripper re-closings).
#[test]
fn lift_mh_operators_succeed_and_differ() {
    check_mh(TaskKind::Lift, 0..8, 6);
}

/// Can mh on 50 seeds: Better 50/50 (117 steps), Okay 47/50 (163), Worse 32/50 (170).
#[test]
fn can_mh_operators_succeed_and_differ() {
    check_mh(TaskKind::Can, 0..6, 2);
}

/// Square mh on 50 seeds: Better 50/50 (118 steps), Okay 43/50 (186), Worse 43/50 (223).
#[test]
fn square_mh_operators_succeed_and_differ() {
    check_mh(TaskKind::Square, 0..5, 2);
}

/// Total |rotation| commanded and number of close commands after an open one.
fn action_stats(eps: &[Episode]) -> (f64, f64) {
    let n = eps.len() as f64;
    let rot: f64 = eps
        .iter()
        .flat_map(|e| e.actions.iter())
        .map(|a| (a[3] * a[3] + a[4] * a[4] + a[5] * a[5]).sqrt())
        .sum();
    let closes: usize = eps
        .iter()
        .map(|e| e.actions.windows(2).filter(|w| w[0][6] < 0.0 && w[1][6] > 0.0).count())
        .sum();
    (rot / n, closes as f64 / n)
}

fn check_mh(task: TaskKind, seeds: std::ops::Range<u64>, min_success: usize) {
    let mut lens = Vec::new();
    let mut stats = Vec::new();
    for op in Operator::ALL {
        let style = Style::Mh(op);
        let eps = run(task, style, seeds.clone());
        report(task, style, &eps);
        assert!(successes(&eps) >= min_success, "{task} {op:?}: {}/{}", successes(&eps), eps.len());
        lens.push(mean_len(&eps));
        stats.push(action_stats(&eps));
    }
    println!("{task} mh mean lengths {lens:?}, (rotation, closes) per episode {stats:?}");
    assert!(
        lens[0] < lens[1] && lens[1] < lens[2],
        "{task}: lengths {lens:?} not Better < Okay < Worse"
    );
    for i in 0..3 {
        for j in i + 1..3 {
            assert!(stats[i] != stats[j], "{task}: operators {i} and {j} act alike");
        }
    }
}

/// ToolHang ph: measured 47/50 on seeds 0..50, mean 670 steps (robomimic ph ≈ 480; horizon
/// 900). 8 seeds, ≥ 6 required; one seed is replayed for determinism, and the actions are in range.
/// (ToolHang mh on 50 seeds, not tested for time: Better 50/50 (628 steps), Okay 28/50 (725),
/// Worse 16/50 (837).)
#[test]
fn tool_hang_ph_meets_target() {
    let eps = run(TaskKind::ToolHang, Style::Ph, 0..8);
    report(TaskKind::ToolHang, Style::Ph, &eps);
    assert!(successes(&eps) >= 6, "tool_hang ph: {}/8", successes(&eps));
    assert!(eps.iter().all(|e| !e.unstable));
    assert!(eps.iter().flat_map(|e| e.actions.iter().flatten()).all(|x| (-1.0..=1.0).contains(x)));
    let again = run(TaskKind::ToolHang, Style::Ph, [5]);
    assert_eq!(again[0].actions, eps[5].actions, "tool_hang ph not deterministic");
}

/// The same seed gives the same actions; the Ph expert's actions are in range.
#[test]
fn experts_are_deterministic_and_in_range() {
    for task in [TaskKind::Lift, TaskKind::Square] {
        for style in [Style::Ph, Style::Mh(Operator::Worse)] {
            let a = run(task, style, [3]);
            let b = run(task, style, [3]);
            assert_eq!(a[0].actions, b[0].actions, "{task} {style:?}");
            assert!(a[0].actions.iter().flatten().all(|x| (-1.0..=1.0).contains(x)));
        }
    }
}

/// Rates on more seeds, for the report (ignored: slow).
#[test]
#[ignore]
fn measure() {
    let task = TaskKind::parse(&std::env::var("TASK").unwrap_or("lift".into())).unwrap();
    let n: u64 = std::env::var("N").ok().and_then(|s| s.parse().ok()).unwrap_or(50);
    let mut styles = vec![Style::Ph];
    if std::env::var("STYLE").as_deref() != Ok("ph") {
        styles.extend(Operator::ALL.map(Style::Mh));
    }
    for style in styles {
        report(task, style, &run(task, style, 0..n));
    }
}

/// Step-by-step trace of one episode (`TASK`, `SEED`, `STYLE=ph|better|okay|worse`).
#[test]
#[ignore]
fn trace() {
    let task = TaskKind::parse(&std::env::var("TASK").unwrap_or("lift".into())).unwrap();
    let seed: u64 = std::env::var("SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    let style = match std::env::var("STYLE").as_deref() {
        Ok("better") => Style::Mh(Operator::Better),
        Ok("okay") => Style::Mh(Operator::Okay),
        Ok("worse") => Style::Mh(Operator::Worse),
        _ => Style::Ph,
    };
    let mut env = env(task);
    let mut ex: Box<dyn Expert> = experts::expert(task, style);
    envs::record::start_recorded_episode(&mut env, seed).unwrap();
    ex.reset(&env, &mut experts::episode_rng(seed));
    for t in 0..env.config().horizon {
        let a = ex.act(&env);
        let (p, _) = experts::grip_pose(&env);
        let acts: Vec<String> = a.iter().map(|x| format!("{x:+.2}")).collect();
        println!(
            "{t:3} {:8} eef [{:.3} {:.3} {:.3}] gap {:.3} a [{}]",
            ex.phase(),
            p[0],
            p[1],
            p[2],
            experts::finger_gap(&env),
            acts.join(" ")
        );
        if task == TaskKind::ToolHang && std::env::var("VERBOSE").is_ok() {
            let (m, d) = (env.model().clone(), env.data());
            let tip = d.site_xpos(m.site_id("frame_tip_site").unwrap());
            let st = d.body_xpos(m.body_id("stand_root").unwrap());
            let f = d.body_xmat(m.body_id("frame_root").unwrap());
            let hole = d.site_xpos(m.site_id("tool_hole1_center").unwrap());
            let hang = d.site_xpos(m.site_id("frame_hang_site").unwrap());
            println!(
                "     tip-tube [{:+.4} {:+.4}] tip z {:.3} post {:?} hole-hang {:?} q {:?}",
                tip[0] - st[0],
                tip[1] - st[1] - 0.045,
                tip[2],
                experts::col(&f, 2).map(|x| (x * 1000.0).round() / 1000.0),
                [hole[0] - hang[0], hole[1] - hang[1], hole[2] - hang[2]]
                    .map(|x| (x * 1000.0).round() / 1000.0),
                d.qpos()[..7].iter().map(|x| (x * 100.0).round() / 100.0).collect::<Vec<_>>()
            );
        }
        let out = env.step(&a).unwrap();
        if out.done {
            println!("done success {} unstable {}", out.success, out.unstable);
            break;
        }
    }
}

/// ToolHang sub-goal: how often the expert gets the frame assembled (`frame_is_assembled`), and
/// whether it stays assembled to the end (ignored: slow; `N` seeds, `STYLE=ph` or all).
#[test]
#[ignore]
fn measure_tool_hang_frame() {
    let n: u64 = std::env::var("N").ok().and_then(|s| s.parse().ok()).unwrap_or(10);
    let mut styles = vec![Style::Ph];
    if std::env::var("STYLE").as_deref() != Ok("ph") {
        styles.extend(Operator::ALL.map(Style::Mh));
    }
    let mut env = env(TaskKind::ToolHang);
    for style in styles {
        let mut ex = experts::expert(TaskKind::ToolHang, style);
        let (mut ever, mut end, mut first) = (0, 0, Vec::new());
        for seed in 0..n {
            envs::record::start_recorded_episode(&mut env, seed).unwrap();
            ex.reset(&env, &mut experts::episode_rng(seed));
            let mut got = None;
            let last = loop {
                let a = ex.act(&env);
                let out = env.step(&a).unwrap();
                let last = out.obs.get("frame_is_assembled").unwrap()[0] > 0.5;
                if last && got.is_none() {
                    got = Some(env.t());
                }
                if out.done {
                    break last;
                }
            };
            println!(
                "  seed {seed}: assembled at {got:?}, at the end {last}, last phase {}",
                ex.phase()
            );
            ever += got.is_some() as usize;
            end += last as usize;
            first.extend(got);
        }
        let mean = first.iter().sum::<usize>() as f64 / first.len().max(1) as f64;
        println!("tool_hang {style:?}: frame assembled {ever}/{n} (mean step {mean:.0}), still at the end {end}/{n}");
    }
}
