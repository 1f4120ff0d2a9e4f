//! The training loop on a toy environment, without any simulator: logs, determinism, and exact
//! resumption after a real SIGKILL. Small nets (`hidden = 32`, batch 32) keep it quick.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use dgn_core::train::{train, Silent, EVAL_CSV_HEADER, TRAIN_CSV_HEADER};
use dgn_core::{Env, Step, TrainConfig, Trajectory};

/// Reach a random goal in the plane: state `[x, y, gx, gy]`, action = velocity / 0.1, success
/// within 0.1 of the goal, 30 steps.
struct Reach {
    pos: [f32; 2],
    goal: [f32; 2],
    t: usize,
}

impl Reach {
    fn new() -> Self {
        Reach { pos: [0.0; 2], goal: [0.0; 2], t: 0 }
    }
    fn obs(&self) -> Vec<f32> {
        vec![self.pos[0], self.pos[1], self.goal[0], self.goal[1]]
    }
    fn expert(obs: &[f32]) -> Vec<f32> {
        (0..2).map(|i| ((obs[2 + i] - obs[i]) / 0.1).clamp(-1.0, 1.0) * 0.9).collect()
    }
}

impl Env for Reach {
    fn obs_dim(&self) -> usize {
        4
    }
    fn action_dim(&self) -> usize {
        2
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        let u = |k: u64| (dgn_core::rng::mix64(seed ^ k) % 10_000) as f32 / 5_000.0 - 1.0;
        self.pos = [u(1) * 0.5, u(2) * 0.5];
        self.goal = [u(3) * 0.8, u(4) * 0.8];
        self.t = 0;
        self.obs()
    }
    fn step(&mut self, a: &[f32]) -> Step {
        for (p, a) in self.pos.iter_mut().zip(a) {
            *p = (*p + 0.1 * a.clamp(-1.0, 1.0)).clamp(-1.0, 1.0);
        }
        self.t += 1;
        let d =
            ((self.pos[0] - self.goal[0]).powi(2) + (self.pos[1] - self.goal[1]).powi(2)).sqrt();
        let success = d < 0.1;
        Step {
            obs: self.obs(),
            reward: success as u8 as f32,
            terminated: success,
            truncated: !success && self.t >= 30,
            success,
        }
    }
}

fn demos(n: u64) -> Vec<Trajectory> {
    let mut env = Reach::new();
    let mut out = Vec::new();
    for k in 0..n {
        let mut obs = env.reset(10_000 + k);
        let mut t = Trajectory::new(4, 2);
        loop {
            let a = Reach::expert(&obs);
            let s = env.step(&a);
            t.push(&obs, &a, s.reward);
            obs = s.obs;
            if s.terminated || s.truncated {
                t.success = s.success;
                break;
            }
        }
        assert!(t.success, "the toy expert succeeds");
        out.push(t);
    }
    out
}

fn config(algo: &str, steps: u64) -> TrainConfig {
    TrainConfig::from_toml(&format!(
        r#"
        task = "reach"
        algo = "{algo}"
        preset = "cpu"
        hidden = 32
        seed = 3
        steps = {steps}
        eval_every = 100
        eval_episodes = 6
        warmup_episodes = 3
        horizon = 30
        threads = 1
        checkpoint_every = 100
        exploration_std = 0.1
        [demos]
        num = 8
        [td3]
        batch_size = 32
        [dgn]
        update_every = 100
        "#
    ))
    .unwrap()
}

fn factory() -> Result<Reach, String> {
    Ok(Reach::new())
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dgn-core-toy-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// train.csv without the wall-clock column.
fn train_rows(dir: &Path) -> Vec<String> {
    read(&dir.join("train.csv"))
        .lines()
        .map(|l| l.rsplit_once(',').map(|(a, _)| a.to_string()).unwrap_or_default())
        .collect()
}

#[test]
fn a_dgn_run_writes_its_config_logs_and_checkpoint() {
    let dir = out_dir("logs");
    let cfg = config("dgn", 300);
    let summary = train(&cfg, &factory, &demos(8), &dir, false, &mut Silent).unwrap();
    assert_eq!(summary.steps, 300);
    let steps: Vec<u64> = summary.evals.iter().map(|e| e.step).collect();
    assert_eq!(steps, vec![0, 100, 200, 300]);
    let eval = read(&dir.join("eval.csv"));
    assert!(eval.starts_with("step,success_rate,mean_return,episodes"), "{eval}");
    assert_eq!(eval.lines().next().unwrap(), EVAL_CSV_HEADER);
    assert_eq!(eval.lines().count(), 5);
    let train_csv = read(&dir.join("train.csv"));
    assert_eq!(train_csv.lines().next().unwrap(), TRAIN_CSV_HEADER);
    assert_eq!(train_csv.lines().count() as u64, summary.episodes + 1);
    // After the first refit every row carries the DGN NLL and Σ's diagonal; losses are finite.
    for line in train_csv.lines().skip(2) {
        let f: Vec<&str> = line.split(',').collect();
        assert!(f[5] == "dgn" || f[5] == "dgn_off", "{line}");
        for col in [7, 8, 9, 10, 11] {
            let v: f64 = f[col].parse().unwrap_or_else(|_| panic!("column {col} of {line}"));
            assert!(v.is_finite(), "{line}");
        }
        assert!(f[11].parse::<f64>().unwrap() > 0.0, "Σ diagonal must be positive: {line}");
    }
    let resolved = TrainConfig::from_toml(&read(&dir.join("config.toml"))).unwrap();
    assert_eq!(resolved, cfg);
    let latest = read(&dir.join("checkpoints/LATEST"));
    assert!(dir.join("checkpoints").join(latest.trim()).join("state.json").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_same_seed_gives_the_same_eval_csv() {
    let (a, b) = (out_dir("det-a"), out_dir("det-b"));
    let cfg = config("dgn", 300);
    train(&cfg, &factory, &demos(8), &a, false, &mut Silent).unwrap();
    train(&cfg, &factory, &demos(8), &b, false, &mut Silent).unwrap();
    assert_eq!(read(&a.join("eval.csv")), read(&b.join("eval.csv")));
    assert_eq!(train_rows(&a), train_rows(&b));
    // A different seed gives a different run.
    let c = out_dir("det-c");
    let other = TrainConfig { seed: 4, ..cfg };
    train(&other, &factory, &demos(8), &c, false, &mut Silent).unwrap();
    assert_ne!(train_rows(&a), train_rows(&c));
    for d in [a, b, c] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// The child half of the resume test: trains until killed.
#[test]
#[ignore]
fn resume_child() {
    let Some(dir) = std::env::var_os("DGN_TOY_CHILD_DIR") else { return };
    let algo = std::env::var("DGN_TOY_ALGO").unwrap();
    train(&config(&algo, 600), &factory, &demos(8), Path::new(&dir), false, &mut Silent).unwrap();
}

fn killed_and_resumed_matches_uninterrupted(algo: &str) {
    let full = out_dir(&format!("full-{algo}"));
    train(&config(algo, 600), &factory, &demos(8), &full, false, &mut Silent).unwrap();

    let killed = out_dir(&format!("killed-{algo}"));
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--ignored", "--exact", "resume_child", "--nocapture"])
        .env("DGN_TOY_CHILD_DIR", &killed)
        .env("DGN_TOY_ALGO", algo)
        .spawn()
        .unwrap();
    // SIGKILL once the checkpoint after step ≥ 300 exists (mid-run, between checkpoints).
    let t0 = Instant::now();
    loop {
        let latest = std::fs::read_to_string(killed.join("checkpoints/LATEST")).unwrap_or_default();
        let step: u64 = latest.trim().trim_start_matches("step-").parse().unwrap_or(0);
        if step >= 300 {
            std::thread::sleep(Duration::from_millis(150));
            break;
        }
        assert!(child.try_wait().unwrap().is_none(), "child finished before it was killed");
        assert!(t0.elapsed() < Duration::from_secs(300), "child made no checkpoint");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let before = read(&killed.join("eval.csv"));
    assert!(before.lines().count() < 8, "killed before the end:\n{before}");

    let summary =
        train(&config(algo, 600), &factory, &demos(8), &killed, true, &mut Silent).unwrap();
    assert_eq!(summary.steps, 600);
    assert_eq!(read(&killed.join("eval.csv")), read(&full.join("eval.csv")));
    assert_eq!(train_rows(&killed), train_rows(&full));
    for d in [full, killed] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn dgn_killed_with_sigkill_resumes_exactly() {
    killed_and_resumed_matches_uninterrupted("dgn");
}

#[test]
fn rlpd_killed_with_sigkill_resumes_exactly() {
    killed_and_resumed_matches_uninterrupted("rlpd");
}

#[test]
fn demos_without_a_reward_are_rejected_by_name() {
    let mut d = demos(2);
    d[1].rewards.iter_mut().for_each(|r| *r = 0.0);
    let dir = out_dir("bad-demo");
    let err = train(&config("dgn", 100), &factory, &d, &dir, false, &mut Silent).unwrap_err();
    assert!(err.to_string().contains("demo 1 has no step with reward 1"), "{err}");
    let wrong = vec![Trajectory::new(3, 2)];
    let err = train(&config("dgn", 100), &factory, &wrong, &dir, false, &mut Silent).unwrap_err();
    assert!(err.to_string().contains("differ from the env's (4, 2)"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
