//! The training loop on a toy environment, without any simulator: logs (CSVs and TensorBoard
//! events), determinism, and exact resumption after a real SIGKILL. Small nets (`hidden = 32`,
//! batch 32) keep it quick.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicU64, AtomicU8, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use dgn_core::advanced::replay::EpisodeReplay;
use dgn_core::advanced::tensorboard::{read_events, Event, SESSION_START};
use dgn_core::report::{
    EvalRow, Summary, EVAL_CSV_HEADER, TB_EVAL_COLUMNS, TB_TRAIN_COLUMNS, TRAIN_CSV_HEADER,
};
use dgn_core::{
    Compute, Env, EnvError, EnvFactory, Learner, Observer, Policy, Silent, Step, TrainConfig,
    TrainError, Trajectory,
};

/// [`dgn_core::train`], returning the summary alone.
fn train<F: EnvFactory>(
    cfg: &TrainConfig,
    factory: &F,
    demos: &[Trajectory],
    out: &Path,
    resume: bool,
    observer: &mut dyn Observer,
) -> Result<Summary, TrainError> {
    dgn_core::train(cfg, factory, demos, out, resume, observer).map(|t| t.summary)
}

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
    fn reset(&mut self, seed: u64) -> Result<Vec<f32>, EnvError> {
        let u = |k: u64| (dgn_core::advanced::rng::mix64(seed ^ k) % 10_000) as f32 / 5_000.0 - 1.0;
        self.pos = [u(1) * 0.5, u(2) * 0.5];
        self.goal = [u(3) * 0.8, u(4) * 0.8];
        self.t = 0;
        Ok(self.obs())
    }
    fn step(&mut self, a: &[f32]) -> Result<Step, EnvError> {
        for (p, a) in self.pos.iter_mut().zip(a) {
            *p = (*p + 0.1 * a.clamp(-1.0, 1.0)).clamp(-1.0, 1.0);
        }
        self.t += 1;
        let d =
            ((self.pos[0] - self.goal[0]).powi(2) + (self.pos[1] - self.goal[1]).powi(2)).sqrt();
        let success = d < 0.1;
        Ok(Step {
            obs: self.obs(),
            reward: success as u8 as f32,
            terminated: success,
            truncated: !success && self.t >= 30,
            success,
        })
    }
}

fn demos(n: u64) -> Vec<Trajectory> {
    let mut env = Reach::new();
    let mut out = Vec::new();
    for k in 0..n {
        let mut obs = env.reset(10_000 + k).unwrap();
        let mut t = Trajectory::new(4, 2);
        loop {
            let a = Reach::expert(&obs);
            let s = env.step(&a).unwrap();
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
    // IBRL's actor dropout and RFT/IBRL's main-replay-only batches, as their shipped configs.
    let (dropout, mix) = match algo {
        "ibrl" => (0.5, 1.0),
        "rft" => (0.0, 1.0),
        _ => (0.0, 0.5),
    };
    TrainConfig::from_toml(&format!(
        r#"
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
        actor_dropout = {dropout}
        [demos]
        num = 8
        [td3]
        batch_size = 32
        mix_rate = {mix}
        [dgn]
        update_every = 100
        [bc]
        epochs = 2
        epoch_len = 150
        batch_size = 32
        eval_episodes = 6
        [rft]
        pretrain_epochs = 2
        pretrain_epoch_len = 100
        [iql]
        offline_updates = 200
        batch_size = 32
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

/// The policy `train` returned equals the one `Policy::load` reads from its run directory, and
/// has the env's dims.
fn assert_policy_round_trips(trained: &Policy, dir: &Path) {
    let loaded = Policy::load(dir).unwrap();
    assert_eq!((loaded.obs_dim(), loaded.action_dim()), (4, 2));
    for s in [[0.0, 0.0, 0.5, -0.5], [0.3, -0.2, -0.6, 0.1]] {
        let a = loaded.act(&s);
        assert_eq!(a.len(), 2);
        assert!(a.iter().all(|x| (-1.0..=1.0).contains(x)), "{a:?}");
        assert_eq!(trained.act(&s), a);
    }
    assert!(loaded.try_act(&[0.0]).unwrap_err().contains("expected obs_dim = 4"));
}

/// Scalars by tag: `(step, value)` in order.
type Scalars = BTreeMap<String, Vec<(i64, f32)>>;

/// The events files of `dir` in the order TensorBoard reads them (by name).
fn event_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_str().unwrap().contains("tfevents"))
        .collect();
    files.sort();
    files
}

fn events(path: &Path) -> Vec<Event> {
    read_events(path).unwrap_or_else(|e| panic!("{e}"))
}

/// What TensorBoard shows for `dir`: every `SessionLog.START` but the run's first drops the
/// earlier events at or past its step (tensorboard 2.22's `_Purge`; `tools/read_tensorboard.py`
/// checks against the real thing).
fn tb_scalars(dir: &Path) -> Scalars {
    let (mut seen, mut started): (Vec<(String, i64, f32)>, bool) = (Vec::new(), false);
    for file in event_files(dir) {
        for e in events(&file) {
            if e.session_log == Some(SESSION_START) {
                if started {
                    seen.retain(|s| s.1 < e.step);
                }
                started = true;
            }
            seen.extend(e.scalars.into_iter().map(|(tag, v)| (tag, e.step, v)));
        }
    }
    let mut by_tag = Scalars::new();
    for (tag, step, v) in seen {
        by_tag.entry(tag).or_default().push((step, v));
    }
    by_tag
}

/// The scalars a run's CSVs call for: `<prefix>/<column>` for every non-empty field of the
/// TensorBoard columns, at the row's step, as f32.
fn csv_scalars(dir: &Path, files: &[(&str, &str)]) -> Scalars {
    let mut by_tag = Scalars::new();
    for (file, prefix) in files {
        let text = read(&dir.join(file));
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let cols: &[&str] = if *file == "train.csv" { &TB_TRAIN_COLUMNS } else { &TB_EVAL_COLUMNS };
        let at = |c: &str| header.iter().position(|h| *h == c).unwrap();
        for line in text.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let step: i64 = f[at("step")].parse().unwrap();
            for c in cols.iter().filter(|c| !f[at(c)].is_empty()) {
                let v: f32 = f[at(c)].parse().unwrap();
                by_tag.entry(format!("{prefix}/{c}")).or_default().push((step, v));
            }
        }
    }
    by_tag
}

/// A run written in one go has one events file: `file_version`, a START at 0, then exactly the
/// scalars of its CSVs (`files`: name and tag prefix).
fn assert_tensorboard_mirrors_csvs(dir: &Path, files: &[(&str, &str)]) {
    let paths = event_files(dir);
    assert_eq!(paths.len(), 1, "{paths:?}");
    let e = events(&paths[0]);
    assert_eq!(e[0].file_version.as_deref(), Some("brain.Event:2"));
    assert_eq!((e[1].session_log, e[1].step), (Some(SESSION_START), 0));
    assert_eq!(tb_scalars(dir), csv_scalars(dir, files), "{}", dir.display());
}

#[test]
fn a_dgn_run_writes_its_config_logs_and_checkpoint() {
    let dir = out_dir("logs");
    let cfg = config("dgn", 300);
    let trained = dgn_core::train(&cfg, &factory, &demos(8), &dir, false, &mut Silent).unwrap();
    let summary = trained.summary;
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
    assert_policy_round_trips(&trained.policy, &dir);
    // TensorBoard: eval/success_rate is eval.csv's column; one train/return per episode.
    assert_tensorboard_mirrors_csvs(&dir, &[("train.csv", "train"), ("eval.csv", "eval")]);
    let tb = tb_scalars(&dir);
    let success: Vec<(i64, f32)> = eval
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[1].parse().unwrap())
        })
        .collect();
    assert_eq!(tb["eval/success_rate"], success);
    assert_eq!(tb["train/return"].len() as u64, summary.episodes);
    assert_eq!(tb["train/dgn_nll"].len() as u64, summary.episodes, "a refit at step 0");
    // Columns this method leaves empty write nothing.
    assert!(!tb.contains_key("train/bc_share") && !tb.contains_key("train/v_loss"), "{tb:?}");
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

/// `stop_at_success` ends the run at the first evaluation that reaches it, and the run up to
/// there is the uninterrupted run's prefix: the same eval.csv rows and train.csv episodes, then
/// DONE and the policy, as at the budget's end.
#[test]
fn a_run_stops_at_its_first_evaluation_at_the_success_threshold() {
    let full_dir = out_dir("at-success-full");
    // IBRL on a BC policy that solves part of the task, so the success rate climbs.
    let mut cfg = config("ibrl", 1000);
    cfg.demos.num = 30;
    cfg.eval_episodes = 20;
    cfg.bc.epochs = 4;
    cfg.bc.epoch_len = 500;
    let full = train(&cfg, &factory, &demos(30), &full_dir, false, &mut Silent).unwrap();
    // The first evaluation after step 0 that beats every earlier one sets the threshold.
    let rates: Vec<f64> = full.evals.iter().map(|e| e.success_rate).collect();
    let i = (1..rates.len())
        .find(|&i| rates[..i].iter().all(|&r| r < rates[i]))
        .unwrap_or_else(|| panic!("no evaluation beats the ones before it: {rates:?}"));
    let hit = &full.evals[i];
    let dir = out_dir("at-success-early");
    let early = TrainConfig { stop_at_success: Some(hit.success_rate), ..cfg.clone() };
    let s = train(&early, &factory, &demos(30), &dir, false, &mut Silent).unwrap();
    assert_eq!(s.evals, full.evals[..=i].to_vec());
    assert_eq!(s.steps, hit.step);
    let eval: Vec<String> = read(&full_dir.join("eval.csv")).lines().map(String::from).collect();
    assert_eq!(read(&dir.join("eval.csv")), eval[..=i + 1].join("\n") + "\n");
    let (rows, full_rows) = (train_rows(&dir), train_rows(&full_dir));
    assert!(rows.len() > 1 && rows.len() < full_rows.len());
    assert_eq!(rows, full_rows[..rows.len()]);
    assert!(dir.join("DONE").is_file() && dir.join("policy").exists());
    assert!(read(&dir.join("config.toml")).contains("stop_at_success"));
    assert!(!read(&full_dir.join("config.toml")).contains("stop_at_success"));
    // Out of (0, 1] is refused by name.
    let bad = TrainConfig { stop_at_success: Some(1.5), ..cfg };
    let err = train(&bad, &factory, &demos(30), &out_dir("at-success-bad"), false, &mut Silent);
    assert!(matches!(&err, Err(TrainError::Config(m)) if m.contains("stop_at_success")), "{err:?}");
    for d in [full_dir, dir] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Runs `cfg` on [`Reach`], or with `flaky` on [`Flaky`] envs with injected failures.
fn train_toy(
    cfg: &TrainConfig,
    flaky: bool,
    dir: &Path,
    resume: bool,
) -> Result<Summary, TrainError> {
    if flaky {
        train(cfg, &Faults::new(true).factory(), &demos(8), dir, resume, &mut Silent)
    } else {
        train(cfg, &factory, &demos(8), dir, resume, &mut Silent)
    }
}

/// The child half of the resume test: trains until killed.
#[test]
#[ignore]
fn resume_child() {
    let Some(dir) = std::env::var_os("DGN_TOY_CHILD_DIR") else { return };
    let algo = std::env::var("DGN_TOY_ALGO").unwrap();
    let flaky = std::env::var_os("DGN_TOY_FLAKY").is_some();
    let cfg = match std::env::var_os("DGN_TOY_LONG_OFFLINE") {
        Some(_) => long_offline_iql(),
        None => config(&algo, 600),
    };
    train_toy(&cfg, flaky, Path::new(&dir), false).unwrap();
}

/// IQL with 3000 offline updates, evaluated (and so resumable) every 1000.
fn long_offline_iql() -> TrainConfig {
    let mut c = config("iql", 300);
    c.iql.offline_updates = 3000;
    c.iql.offline_eval_every = 1000;
    c
}

/// An IQL run SIGKILLed mid-pretraining, after its point at 1000 offline updates and the
/// diag.csv row at 1500, resumes from the point and ends as the uninterrupted run: the same
/// pretrain.csv, diag.csv, eval.csv and train.csv, and no point left once it checkpoints.
#[test]
fn iql_killed_during_pretraining_resumes_from_its_point() {
    let full = out_dir("full-iql-offline");
    train_toy(&long_offline_iql(), false, &full, false).unwrap();
    assert!(!full.join("pretrain_point").exists());

    let killed = out_dir("killed-iql-offline");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--ignored", "--exact", "resume_child", "--nocapture"])
        .env("DGN_TOY_CHILD_DIR", &killed)
        .env("DGN_TOY_ALGO", "iql")
        .env("DGN_TOY_LONG_OFFLINE", "1")
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        let point = std::fs::read_to_string(killed.join("pretrain_point/point.json"));
        let diag = std::fs::read_to_string(killed.join("diag.csv")).unwrap_or_default();
        if point.is_ok_and(|p| p.contains("\"done\":1000")) && diag.contains("offline,1500,") {
            break;
        }
        assert!(child.try_wait().unwrap().is_none(), "child finished before it was killed");
        assert!(t0.elapsed() < Duration::from_secs(300), "child made no pretraining point");
        std::thread::sleep(Duration::from_millis(1));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    assert!(!killed.join("checkpoints").exists(), "killed after pretraining");
    /// The notes and the pretraining progress a run reports.
    #[derive(Default)]
    struct Seen(Vec<String>, Vec<usize>);
    impl Observer for Seen {
        fn note(&mut self, msg: &str) {
            self.0.push(msg.to_string());
        }
        fn pretrain(&mut self, _phase: &str, done: usize, _total: usize) {
            self.1.push(done);
        }
    }
    let mut seen = Seen::default();
    let summary =
        train(&long_offline_iql(), &factory, &demos(8), &killed, true, &mut seen).unwrap();
    assert_eq!(summary.steps, 300);
    // It went on from the point: its first progress report is past 1000 updates.
    assert!(seen.0.iter().any(|n| n.contains("after 1000 updates")), "{:?}", seen.0);
    assert_eq!(seen.1.first(), Some(&1500), "{:?}", seen.1);
    for f in ["pretrain.csv", "diag.csv", "eval.csv"] {
        assert_eq!(read(&killed.join(f)), read(&full.join(f)), "{f}");
    }
    assert_eq!(train_rows(&killed), train_rows(&full));
    assert_eq!(tb_scalars(&killed), tb_scalars(&full));
    assert!(!killed.join("pretrain_point").exists());
    for d in [full, killed] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

fn killed_and_resumed_matches_uninterrupted(algo: &str, flaky: bool) {
    let name = if flaky { format!("{algo}-flaky") } else { algo.to_string() };
    let full = out_dir(&format!("full-{name}"));
    train_toy(&config(algo, 600), flaky, &full, false).unwrap();

    let killed = out_dir(&format!("killed-{name}"));
    let mut child = Command::new(std::env::current_exe().unwrap());
    child
        .args(["--ignored", "--exact", "resume_child", "--nocapture"])
        .env("DGN_TOY_CHILD_DIR", &killed)
        .env("DGN_TOY_ALGO", algo);
    if flaky {
        child.env("DGN_TOY_FLAKY", "1");
    }
    let mut child = child.spawn().unwrap();
    // SIGKILL once the checkpoint after step ≥ 300 exists and the run has logged an episode
    // past it (mid-run, between checkpoints). Progress, not a fixed sleep, decides: on an idle
    // machine the toy run covers its last 300 steps in well under 150 ms.
    let t0 = Instant::now();
    let rows =
        || std::fs::read_to_string(killed.join("train.csv")).unwrap_or_default().lines().count();
    let mut at_checkpoint = None;
    loop {
        let latest = std::fs::read_to_string(killed.join("checkpoints/LATEST")).unwrap_or_default();
        let step: u64 = latest.trim().trim_start_matches("step-").parse().unwrap_or(0);
        match at_checkpoint {
            None if step >= 300 => at_checkpoint = Some(rows()),
            Some(n) if rows() > n => break,
            _ => {}
        }
        assert!(child.try_wait().unwrap().is_none(), "child finished before it was killed");
        assert!(t0.elapsed() < Duration::from_secs(300), "child made no checkpoint");
        std::thread::sleep(Duration::from_millis(1));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let before = read(&killed.join("eval.csv"));
    assert!(before.lines().count() < 8, "killed before the end:\n{before}");
    let latest = read(&killed.join("checkpoints/LATEST"));
    let resume_step: i64 = latest.trim().trim_start_matches("step-").parse().unwrap();

    if flaky {
        // Failures of both kinds came before the checkpoint the run resumes from.
        let rows = csv_rows(&full.join("train.csv"));
        let at = rows.iter().rfind(|r| r["step"].parse::<i64>().unwrap() <= resume_step).unwrap();
        assert!(at["failed_resets"].parse::<u64>().unwrap() > 0, "{at:?}");
        assert!(at["unstable_episodes"].parse::<u64>().unwrap() > 0, "{at:?}");
    }
    let summary = train_toy(&config(algo, 600), flaky, &killed, true).unwrap();
    assert_eq!(summary.steps, 600);
    assert_eq!(read(&killed.join("eval.csv")), read(&full.join("eval.csv")));
    assert_eq!(train_rows(&killed), train_rows(&full));
    // RFT's and IQL's diagnostics: the killed attempt's rows past the checkpoint are not kept
    // twice.
    if full.join("diag.csv").is_file() {
        assert_eq!(read(&killed.join("diag.csv")), read(&full.join("diag.csv")));
    }
    // A second events file, starting over at the checkpoint: after TensorBoard's purge the
    // scalars are the uninterrupted run's.
    let files = event_files(&killed);
    assert_eq!(files.len(), 2, "{files:?}");
    let second = events(&files[1]);
    assert_eq!(second[0].file_version.as_deref(), Some("brain.Event:2"));
    assert_eq!((second[1].session_log, second[1].step), (Some(SESSION_START), resume_step));
    assert_eq!(tb_scalars(&killed), tb_scalars(&full));
    for d in [full, killed] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn dgn_killed_with_sigkill_resumes_exactly() {
    killed_and_resumed_matches_uninterrupted("dgn", false);
}

#[test]
fn rlpd_killed_with_sigkill_resumes_exactly() {
    killed_and_resumed_matches_uninterrupted("rlpd", false);
}

#[test]
fn ibrl_killed_with_sigkill_resumes_exactly() {
    killed_and_resumed_matches_uninterrupted("ibrl", false);
}

#[test]
fn rft_killed_with_sigkill_resumes_exactly() {
    killed_and_resumed_matches_uninterrupted("rft", false);
}

#[test]
fn iql_killed_with_sigkill_resumes_exactly() {
    killed_and_resumed_matches_uninterrupted("iql", false);
}

/// The failure counters and the streak are checkpointed, and retried reset seeds come from the
/// failed ones: a run with env failures before its kill point still resumes bit-for-bit.
#[test]
fn dgn_with_env_failures_killed_with_sigkill_resumes_exactly() {
    killed_and_resumed_matches_uninterrupted("dgn", true);
}

/// Every method runs the loop and logs what makes it that method: IBRL the share of BC
/// actions (and its BC phase in `bc/`), RFT its pretraining evaluations and BC ratio, IQL its
/// value loss and policy samples.
#[test]
fn every_method_runs_and_logs_its_own_columns() {
    let col = |name: &str| TRAIN_CSV_HEADER.split(',').position(|c| c == name).unwrap();
    for algo in ["rlpd", "dgn", "ibrl", "rft", "iql"] {
        let dir = out_dir(&format!("each-{algo}"));
        let trained =
            dgn_core::train(&config(algo, 200), &factory, &demos(8), &dir, false, &mut Silent)
                .unwrap_or_else(|e| panic!("{algo}: {e}"));
        let summary = trained.summary;
        assert_eq!(summary.evals.iter().map(|e| e.step).collect::<Vec<_>>(), [0, 100, 200]);
        assert_policy_round_trips(&trained.policy, &dir);
        let rows: Vec<Vec<String>> = read(&dir.join("train.csv"))
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        assert!(!rows.is_empty(), "{algo}");
        let last = rows.last().unwrap();
        let num = |name: &str| last[col(name)].parse::<f64>().ok();
        let noise = &last[col("noise")];
        match algo {
            "rlpd" | "rft" => assert_eq!(noise, "gaussian"),
            "dgn" => assert!(noise == "dgn" || noise == "dgn_off", "{noise}"),
            "ibrl" => assert_eq!(noise, "ibrl"),
            _ => assert_eq!(noise, "policy"),
        }
        let share = num("bc_share");
        assert_eq!(share.is_some(), algo == "ibrl", "{algo}: bc_share");
        assert!(share.is_none_or(|s| (0.0..=1.0).contains(&s)));
        let ratio = num("rft_ratio");
        assert_eq!(ratio.is_some(), algo == "rft", "{algo}: rft_ratio");
        assert!(ratio.is_none_or(|r| (0.0..=1.0).contains(&r)));
        assert_eq!(num("v_loss").is_some_and(f64::is_finite), algo == "iql", "{algo}: v_loss");
        for name in ["critic_loss", "actor_loss", "q_mean"] {
            assert!(num(name).is_some_and(f64::is_finite), "{algo}: {name} in {last:?}");
        }
        assert_eq!(dir.join("bc/DONE").is_file(), algo == "ibrl", "{algo}");
        if algo == "ibrl" {
            assert_eq!(read(&dir.join("bc/eval.csv")).lines().count(), 3, "2 BC epochs");
            assert!(dir.join("bc/bc_best.bpk").is_file() && dir.join("bc/bc_last.bpk").is_file());
            assert_tensorboard_mirrors_csvs(&dir.join("bc"), &[("eval.csv", "bc")]);
        }
        let mut logs = vec![("train.csv", "train"), ("eval.csv", "eval")];
        if algo == "rft" {
            logs.push(("pretrain.csv", "pretrain"));
        }
        assert_tensorboard_mirrors_csvs(&dir, &logs);
        let tb = tb_scalars(&dir);
        for (column, present) in
            [("bc_share", algo == "ibrl"), ("rft_ratio", algo == "rft"), ("v_loss", algo == "iql")]
        {
            assert_eq!(tb.contains_key(&format!("train/{column}")), present, "{algo}: {column}");
        }
        assert_eq!(tb.contains_key("pretrain/success_rate"), algo == "rft", "{algo}");
        let pretrain = dir.join("pretrain.csv");
        assert_eq!(pretrain.is_file(), algo == "rft", "{algo}");
        if algo == "rft" {
            let p = read(&pretrain);
            assert_eq!(
                p.lines().map(|l| l.split(',').next().unwrap()).collect::<Vec<_>>(),
                ["step", "100", "200"]
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// `algo = "bc"` trains, evaluates each epoch, and keeps the best and the last policy; the same
/// seed gives the same evaluations.
#[test]
fn bc_runs_evaluate_each_epoch_and_keep_best_and_last() {
    let (a, b) = (out_dir("bc-a"), out_dir("bc-b"));
    let cfg = config("bc", 100);
    let trained = dgn_core::train(&cfg, &factory, &demos(8), &a, false, &mut Silent).unwrap();
    let s = trained.summary;
    assert_eq!(s.evals.iter().map(|e| e.step).collect::<Vec<_>>(), [150, 300]);
    for f in ["eval.csv", "bc_best.bpk", "bc_last.bpk", "DONE", "config.toml"] {
        assert!(a.join(f).is_file(), "{f}");
    }
    assert_policy_round_trips(&trained.policy, &a);
    assert_tensorboard_mirrors_csvs(&a, &[("eval.csv", "bc")]);
    let steps: Vec<i64> = tb_scalars(&a)["bc/success_rate"].iter().map(|s| s.0).collect();
    assert_eq!(steps, [150, 300], "BC's steps count gradient steps");
    train(&cfg, &factory, &demos(8), &b, false, &mut Silent).unwrap();
    assert_eq!(read(&a.join("eval.csv")), read(&b.join("eval.csv")));
    let err = train(
        &TrainConfig { bc: dgn_core::BcConfig { num_demos: 9, ..cfg.bc.clone() }, ..cfg },
        &factory,
        &demos(8),
        &b,
        false,
        &mut Silent,
    )
    .unwrap_err();
    assert!(err.to_string().contains("bc.num_demos = 9 but only 8 demos"), "{err}");
    for d in [a, b] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// `ibrl.greedy_eval` writes the greedy choice's evaluations beside the soft ones, one row per
/// round, and a stopped run resumes with both files exact.
#[test]
fn ibrl_greedy_evaluations_are_logged_and_resume() {
    let (full, cut) = (out_dir("greedy-full"), out_dir("greedy-cut"));
    let mut cfg = config("ibrl", 300);
    cfg.ibrl.greedy_eval = true;
    train(&cfg, &factory, &demos(8), &full, false, &mut Silent).unwrap();
    let greedy = read(&full.join("eval_greedy.csv"));
    let steps: Vec<&str> = greedy.lines().map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(steps, ["step", "0", "100", "200", "300"]);
    // Stop at 200 steps, then resume to 300: the same two files.
    let short = TrainConfig { steps: 200, ..cfg.clone() };
    train(&short, &factory, &demos(8), &cut, false, &mut Silent).unwrap();
    train(&cfg, &factory, &demos(8), &cut, true, &mut Silent).unwrap();
    assert_eq!(read(&cut.join("eval_greedy.csv")), greedy);
    assert_eq!(read(&cut.join("eval.csv")), read(&full.join("eval.csv")));
    let logs = [("train.csv", "train"), ("eval.csv", "eval"), ("eval_greedy.csv", "eval_greedy")];
    assert_tensorboard_mirrors_csvs(&full, &logs);
    // The resumed run redoes the evaluation at its checkpoint's step (200, if an episode ended
    // there): TensorBoard shows it once.
    assert_eq!(tb_scalars(&cut), tb_scalars(&full));
    for d in [full, cut] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// RFT's pretraining evaluations count gradient steps (100, 200), so a resume from a checkpoint
/// before step 200 hides one behind its START; it writes it again from `pretrain.csv`.
#[test]
fn rft_resumed_before_its_pretraining_steps_keeps_them_in_tensorboard() {
    let (full, cut) = (out_dir("rft-tb-full"), out_dir("rft-tb-cut"));
    let cfg = config("rft", 300);
    train(&cfg, &factory, &demos(8), &full, false, &mut Silent).unwrap();
    train(
        &TrainConfig { steps: 150, ..cfg.clone() },
        &factory,
        &demos(8),
        &cut,
        false,
        &mut Silent,
    )
    .unwrap();
    let latest = read(&cut.join("checkpoints/LATEST"));
    let step: u64 = latest.trim().trim_start_matches("step-").parse().unwrap();
    assert!((100..200).contains(&step), "a checkpoint between the pretraining steps: {step}");
    train(&cfg, &factory, &demos(8), &cut, true, &mut Silent).unwrap();
    assert_eq!(read(&cut.join("eval.csv")), read(&full.join("eval.csv")));
    let tb = tb_scalars(&cut);
    let steps: Vec<i64> = tb["pretrain/success_rate"].iter().map(|s| s.0).collect();
    assert_eq!(steps, [100, 200]);
    assert_eq!(tb, tb_scalars(&full));
    for d in [full, cut] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// An IBRL run can take its BC policy from a finished BC run; one that is not finished is
/// refused by name.
#[test]
fn ibrl_takes_a_finished_bc_run() {
    let (bc, rl) = (out_dir("ibrl-bc"), out_dir("ibrl-rl"));
    train(&config("bc", 100), &factory, &demos(8), &bc, false, &mut Silent).unwrap();
    let mut cfg = config("ibrl", 100);
    cfg.ibrl.bc_run = bc.display().to_string();
    train(&cfg, &factory, &demos(8), &rl, false, &mut Silent).unwrap();
    assert!(!rl.join("bc").exists(), "no BC phase of its own");
    std::fs::remove_file(bc.join("DONE")).unwrap();
    let err = train(&cfg, &factory, &demos(8), &rl, false, &mut Silent).unwrap_err();
    assert!(err.to_string().contains("is not a finished `dgn train --algo bc` run"), "{err}");
    for d in [bc, rl] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Fig. 4's DGN on IBRL's architecture (`actor_dropout = 0.5`): the actor trains on burn with
/// dropout masks from the run's streams, so the same seed still gives the same run, and the run
/// differs from dropout 0.
#[test]
fn dgn_with_actor_dropout_is_deterministic() {
    let (a, b, c) = (out_dir("drop-a"), out_dir("drop-b"), out_dir("drop-c"));
    let cfg = TrainConfig { actor_dropout: 0.5, ..config("dgn", 200) };
    train(&cfg, &factory, &demos(8), &a, false, &mut Silent).unwrap();
    train(&cfg, &factory, &demos(8), &b, false, &mut Silent).unwrap();
    train(&config("dgn", 200), &factory, &demos(8), &c, false, &mut Silent).unwrap();
    assert_eq!(read(&a.join("eval.csv")), read(&b.join("eval.csv")));
    assert_eq!(train_rows(&a), train_rows(&b));
    assert_ne!(train_rows(&a), train_rows(&c));
    for d in [a, b, c] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// A run directory from before checkpoint format 2 (no `format` in `state.json`) is refused
/// with its version instead of being misread.
#[test]
fn checkpoints_of_another_format_are_refused_by_version() {
    let dir = out_dir("format");
    train(&config("rlpd", 300), &factory, &demos(8), &dir, false, &mut Silent).unwrap();
    let latest = read(&dir.join("checkpoints/LATEST"));
    let state = dir.join("checkpoints").join(latest.trim()).join("state.json");
    let json: serde_json::Value = serde_json::from_str(&read(&state)).unwrap();
    assert_eq!(json["format"], 3);
    let mut old = json.clone();
    old.as_object_mut().unwrap().remove("format");
    std::fs::write(&state, old.to_string()).unwrap();
    std::fs::remove_file(state.with_file_name("manifest.json")).unwrap(); // that layout had none
    let err =
        train(&config("rlpd", 200), &factory, &demos(8), &dir, true, &mut Silent).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("checkpoint format version 1") && msg.contains("reads versions 2 and 3"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The device is chosen per start of a run and never recorded: a run of burn's learner (the
/// one a GPU trains with) resumes given a device value of its own, here the CPU's (a GPU
/// takes the same path: its checkpoints are device-independent burn records). A GPU asked of a
/// build without the `cuda` feature fails before the run writes anything.
#[test]
fn the_device_is_chosen_per_start_and_never_recorded() {
    let dir = out_dir("device");
    let mut cfg = config("dgn", 200).device(Compute::Cpu);
    cfg.td3.learner = Learner::Burn;
    train(&cfg, &factory, &demos(8), &dir, false, &mut Silent).unwrap();
    let toml = read(&dir.join("config.toml"));
    assert!(!toml.contains("device") && toml.contains("learner = \"burn\""), "{toml}");
    let longer = cfg.clone().steps(300);
    let s = train(&longer, &factory, &demos(8), &dir, true, &mut Silent).unwrap();
    assert_eq!(s.steps, 300);
    std::fs::remove_dir_all(&dir).unwrap();
    #[cfg(not(feature = "cuda"))]
    {
        let gpu = out_dir("device-gpu");
        let err =
            train(&cfg.device(Compute::Cuda(0)), &factory, &demos(8), &gpu, false, &mut Silent)
                .unwrap_err();
        assert!(matches!(err, TrainError::Device(_)), "{err}");
        assert!(err.to_string().contains("`cuda` feature"), "{err}");
        assert!(!gpu.join("config.toml").exists());
    }
}

#[test]
fn demos_without_a_reward_are_rejected_by_name() {
    let mut d = demos(2);
    d[1].rewards.iter_mut().for_each(|r| *r = 0.0);
    let dir = out_dir("bad-demo");
    let err = train(&config("dgn", 100), &factory, &d, &dir, false, &mut Silent).unwrap_err();
    assert!(err.to_string().contains("demo 1 has no step with reward ≥ 1"), "{err}");
    assert!(err.to_string().contains("demos.cut = \"whole\""), "{err}");
    // Kept whole, demos need no success reward (dense or negative rewards work the same).
    d.iter_mut().for_each(|t| t.rewards.iter_mut().for_each(|r| *r -= 0.5));
    let whole = config("dgn", 100).demo_cut(dgn_core::DemoCut::Whole);
    train(&whole, &factory, &d, &dir, false, &mut Silent).unwrap();
    let wrong = vec![Trajectory::new(3, 2)];
    let err = train(&config("dgn", 100), &factory, &wrong, &dir, false, &mut Silent).unwrap_err();
    assert!(err.to_string().contains("differ from the env's (4, 2)"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each baseline learns the toy task from 30 demos, evaluated on 50 episodes (one s.e. ≤ 0.07).
/// Measured (seed 3): an untrained actor 0.00; BC 0.70 after 4 × 500 updates; IBRL 0.58–0.64
/// over its first 1000 steps; RFT's pretrained actor 0.86; IQL 0.80 after 2000 offline updates
/// and 0.98 after 500 online steps. The bounds sit ~3 s.e. below.
#[test]
fn each_baseline_learns_the_toy_task() {
    let cfg = |algo: &str, steps: u64| {
        let mut c = config(algo, steps);
        c.demos.num = 30;
        c.eval_every = 500;
        c.eval_episodes = 50;
        c.bc.epochs = 4;
        c.bc.epoch_len = 500;
        c.bc.eval_episodes = 50;
        c.rft.pretrain_epochs = 4;
        c.rft.pretrain_epoch_len = 500;
        c.iql.offline_updates = 2000;
        c
    };
    let run = |algo: &str, steps: u64| {
        let dir = out_dir(&format!("learn-{algo}"));
        let s = train(&cfg(algo, steps), &factory, &demos(30), &dir, false, &mut Silent).unwrap();
        let pretrain = std::fs::read_to_string(dir.join("pretrain.csv")).unwrap_or_default();
        std::fs::remove_dir_all(&dir).unwrap();
        let rates: Vec<f64> = s.evals.iter().map(|e| e.success_rate).collect();
        (rates, pretrain)
    };
    let (untrained, _) = run("rlpd", 1);
    assert!(untrained[0] <= 0.1, "an untrained actor: {untrained:?}");
    let (bc, _) = run("bc", 1);
    assert!(*bc.last().unwrap() >= 0.5, "BC: {bc:?}");
    let (ibrl, _) = run("ibrl", 1000);
    let mean = ibrl.iter().sum::<f64>() / ibrl.len() as f64;
    assert!(mean >= 0.4, "IBRL: {ibrl:?}");
    let (_, pretrain) = run("rft", 1);
    let last = pretrain.lines().last().unwrap();
    let rate: f64 = last.split(',').nth(1).unwrap().parse().unwrap();
    assert!(rate >= 0.6, "RFT's pretrained actor: {pretrain}");
    let (iql, _) = run("iql", 500);
    assert!(iql[0] >= 0.6 && iql[1] >= 0.6, "IQL offline, then online: {iql:?}");
}

// ---- env failures -------------------------------------------------------------------------------

/// The rows of a CSV by column name.
fn csv_rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = read(path);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| header.iter().map(|h| h.to_string()).zip(l.split(',').map(String::from)).collect())
        .collect()
}

/// What the [`Flaky`] envs of one role (the training env, or the evaluation envs) did.
#[derive(Default)]
struct Tally {
    failed_resets: AtomicU64,
    failed_steps: AtomicU64,
    ok_steps: AtomicU64,
}

impl Tally {
    fn get(c: &AtomicU64) -> u64 {
        c.load(Ordering::SeqCst)
    }
}

const WORKING: u8 = 0;
const RESETS_FAIL: u8 = 1;
const STEPS_FAIL: u8 = 2;

/// [`Reach`] with failures. `inject`: the reset seed decides, so a run is deterministic: a fifth
/// of the seeds fail to reset, and a quarter of the episodes fail at a step in 0..20 (0: the
/// very first). `broken` ([`RESETS_FAIL`], [`STEPS_FAIL`]) makes every reset or step fail.
struct Flaky {
    reach: Reach,
    inject: bool,
    fail_at: Option<usize>,
    broken: Arc<AtomicU8>,
    tally: Arc<Tally>,
}

impl Env for Flaky {
    fn obs_dim(&self) -> usize {
        4
    }
    fn action_dim(&self) -> usize {
        2
    }
    fn reset(&mut self, seed: u64) -> Result<Vec<f32>, EnvError> {
        let mix = |salt: u64| dgn_core::advanced::rng::mix64(seed ^ salt);
        if self.broken.load(Ordering::SeqCst) == RESETS_FAIL || (self.inject && mix(0xF1) % 5 == 0)
        {
            self.tally.failed_resets.fetch_add(1, Ordering::SeqCst);
            return Err(EnvError::reset(format!("broken: no start state for seed {seed}")));
        }
        self.fail_at = (self.inject && mix(0xF2) % 4 == 0).then(|| (mix(0xF3) % 20) as usize);
        self.reach.reset(seed)
    }
    fn step(&mut self, a: &[f32]) -> Result<Step, EnvError> {
        let t = self.reach.t;
        if self.broken.load(Ordering::SeqCst) == STEPS_FAIL || self.fail_at == Some(t) {
            self.tally.failed_steps.fetch_add(1, Ordering::SeqCst);
            return Err(EnvError::unstable(format!("broken: diverged at step {t}")));
        }
        self.tally.ok_steps.fetch_add(1, Ordering::SeqCst);
        self.reach.step(a)
    }
}

/// Makes [`Flaky`] envs: the first made (a run's training env) reports to `train` and breaks
/// with `broken_train`, the rest to `eval` with `broken_eval`.
struct Faults {
    inject: bool,
    made: AtomicUsize,
    broken_train: Arc<AtomicU8>,
    broken_eval: Arc<AtomicU8>,
    train: Arc<Tally>,
    eval: Arc<Tally>,
}

impl Faults {
    fn new(inject: bool) -> Faults {
        Faults {
            inject,
            made: AtomicUsize::new(0),
            broken_train: Arc::default(),
            broken_eval: Arc::default(),
            train: Arc::default(),
            eval: Arc::default(),
        }
    }

    fn factory(&self) -> impl Fn() -> Result<Flaky, String> + Sync + '_ {
        move || {
            let first = self.made.fetch_add(1, Ordering::SeqCst) == 0;
            let (broken, tally) = if first {
                (&self.broken_train, &self.train)
            } else {
                (&self.broken_eval, &self.eval)
            };
            Ok(Flaky {
                reach: Reach::new(),
                inject: self.inject,
                fail_at: None,
                broken: broken.clone(),
                tally: tally.clone(),
            })
        }
    }
}

/// Injected failed resets and steps (in warm-up, training and evaluation) are counted exactly
/// in the CSVs; a failed step leaves no transition in the replay, while every successful step
/// does; and the evaluations, env errors included, do not depend on the thread count.
#[test]
fn injected_env_failures_are_counted_and_their_transitions_dropped() {
    let run = |threads: usize| {
        let dir = out_dir(&format!("flaky-{threads}"));
        let faults = Faults::new(true);
        // A checkpoint at every episode end, so the last one holds the whole replay.
        let cfg = TrainConfig { threads, checkpoint_every: 1, ..config("dgn", 600) };
        train(&cfg, &faults.factory(), &demos(8), &dir, false, &mut Silent).unwrap();
        (dir, faults)
    };
    let (dir, faults) = run(1);
    let rows = csv_rows(&dir.join("train.csv"));
    let count = |r: &BTreeMap<String, String>, c: &str| r[c].parse::<u64>().unwrap();
    let last = rows.last().unwrap();
    let t = &faults.train;
    assert!(Tally::get(&t.failed_resets) > 2 && Tally::get(&t.failed_steps) > 2, "injected");
    assert_eq!(count(last, "failed_resets"), Tally::get(&t.failed_resets));
    assert_eq!(count(last, "unstable_episodes"), Tally::get(&t.failed_steps));
    // Cumulative; an unstable episode's own row counts it, and its length counts the failed step.
    let mut prev = (0, 0);
    for r in &rows {
        let now = (count(r, "unstable_episodes"), count(r, "failed_resets"));
        assert!(now.0 >= prev.0 && now.1 >= prev.1, "{r:?}");
        assert!(count(r, "length") >= 1);
        prev = now;
    }
    let lengths: u64 = rows.iter().map(|r| count(r, "length")).sum();
    assert_eq!(lengths, count(last, "step"), "episode lengths add up to the env steps");
    // The replay: the demos and every successful warm-up and training step, nothing else. The
    // run's last steps, after its last logged episode, are in no episode yet.
    let latest = read(&dir.join("checkpoints/LATEST"));
    assert_eq!(latest.trim(), format!("step-{:09}", count(last, "step")));
    let f = std::fs::File::open(dir.join("checkpoints").join(latest.trim()).join("replay.bin"));
    let replay = EpisodeReplay::read_from(config("dgn", 600).replay, &mut f.unwrap()).unwrap();
    let demo_steps: usize =
        demos(8).iter().map(|d| d.rewards.iter().position(|r| *r >= 1.0).unwrap() + 1).sum();
    let unfinished = 600 - count(last, "step");
    assert_eq!(
        replay.transitions() as u64,
        demo_steps as u64 + Tally::get(&t.ok_steps) - unfinished
    );
    assert!(replay.iter().all(|e| !e.is_empty()), "an episode that failed at once adds nothing");
    // Evaluations: each round counts its env errors; a failed episode is a failure.
    let evals = csv_rows(&dir.join("eval.csv"));
    let errors: u64 = evals.iter().map(|r| count(r, "env_errors")).sum();
    let e = &faults.eval;
    assert!(Tally::get(&e.failed_steps) > 0 && Tally::get(&e.failed_resets) > 0, "injected");
    assert_eq!(errors, Tally::get(&e.failed_resets) + Tally::get(&e.failed_steps));
    assert_tensorboard_mirrors_csvs(&dir, &[("train.csv", "train"), ("eval.csv", "eval")]);
    let tb = tb_scalars(&dir);
    assert_eq!(tb["train/failed_resets"].last().unwrap().1, count(last, "failed_resets") as f32);

    let (three, faults3) = run(3);
    assert_eq!(read(&three.join("eval.csv")), read(&dir.join("eval.csv")));
    assert_eq!(train_rows(&three), train_rows(&dir));
    assert_eq!(Tally::get(&faults3.eval.failed_steps), Tally::get(&e.failed_steps));
    for d in [dir, three] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Breaks the training env (`mode`) at the first checkpoint at or after step `from`.
struct BreakAt {
    from: u64,
    mode: u8,
    flag: Arc<AtomicU8>,
    at: Option<u64>,
}

impl Observer for BreakAt {
    fn checkpoint(&mut self, step: u64, _dir: &Path) {
        if step >= self.from && self.at.is_none() {
            self.flag.store(self.mode, Ordering::SeqCst);
            self.at = Some(step);
        }
    }
}

/// An env that fails every reset (or every step) from some point on stops the run after
/// exactly `max_consecutive_env_failures` failures, naming the bound and the env's error. The
/// run keeps its last checkpoint and writes no `DONE`; resumed with a working env it finishes
/// exactly as a run that never failed.
#[test]
fn a_broken_env_stops_the_run_at_its_last_checkpoint() {
    let cfg = TrainConfig { max_consecutive_env_failures: 4, ..config("rlpd", 600) };
    let full = out_dir("broken-full");
    train(&cfg, &factory, &demos(8), &full, false, &mut Silent).unwrap();
    for (mode, name, says) in [
        (RESETS_FAIL, "resets", "reset failed: broken: no start state"),
        (STEPS_FAIL, "steps", "unstable simulation: broken: diverged at step 0"),
    ] {
        let dir = out_dir(&format!("broken-{name}"));
        let faults = Faults::new(false);
        let mut obs = BreakAt { from: 200, mode, flag: faults.broken_train.clone(), at: None };
        let err = train(&cfg, &faults.factory(), &demos(8), &dir, false, &mut obs).unwrap_err();
        let at = obs.at.expect("a checkpoint at step ≥ 200");
        let msg = err.to_string();
        assert!(
            msg.contains(
                "the environment failed 4 times in a row, reaching \
                 max_consecutive_env_failures = 4"
            ) && msg.contains(says)
                && msg.contains("resuming continues from the last checkpoint"),
            "{name}: {msg}"
        );
        let TrainError::EnvFailures { count, during, .. } = &err else { panic!("{err:?}") };
        assert_eq!(*count, 4);
        let (tally, rows) = (&faults.train, csv_rows(&dir.join("train.csv")));
        let stopped_at = rows.iter().position(|r| r["step"].parse::<u64>().unwrap() == at).unwrap();
        let past: Vec<_> = rows[stopped_at + 1..].iter().map(|r| &r["unstable_episodes"]).collect();
        if mode == RESETS_FAIL {
            assert_eq!(Tally::get(&tally.failed_resets), 4, "exactly the bound");
            assert!(during.starts_with("the reset of training episode"), "{during}");
            assert!(past.is_empty(), "{past:?}");
        } else {
            assert_eq!(Tally::get(&tally.failed_steps), 4, "exactly the bound");
            assert!(during.starts_with("training episode"), "{during}");
            assert_eq!(past, ["1", "2", "3", "4"], "the failed episodes are logged");
        }
        assert_eq!(read(&dir.join("checkpoints/LATEST")).trim(), format!("step-{at:09}"));
        assert!(!dir.join("DONE").exists());
        // Resumed with the env working again: the uninterrupted run.
        faults.broken_train.store(WORKING, Ordering::SeqCst);
        let summary = train(&cfg, &faults.factory(), &demos(8), &dir, true, &mut Silent).unwrap();
        assert_eq!(summary.steps, 600);
        assert!(dir.join("DONE").is_file());
        assert_eq!(read(&dir.join("eval.csv")), read(&full.join("eval.csv")));
        assert_eq!(train_rows(&dir), train_rows(&full));
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::remove_dir_all(&full).unwrap();
}

/// Evaluation episodes apply the same bound, in episode order: evaluation envs that fail every
/// step stop the run at the 4th failed episode of the first round.
#[test]
fn broken_evaluation_envs_stop_the_run() {
    let dir = out_dir("broken-eval");
    let faults = Faults::new(false);
    faults.broken_eval.store(STEPS_FAIL, Ordering::SeqCst);
    let cfg = TrainConfig { max_consecutive_env_failures: 4, threads: 2, ..config("dgn", 300) };
    let err = train(&cfg, &faults.factory(), &demos(8), &dir, false, &mut Silent).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("evaluation episode 3 at step 0: unstable simulation"), "{msg}");
    assert!(!dir.join("DONE").exists() && !dir.join("checkpoints/LATEST").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A run directory from before the env-failure counts (its CSVs without the new columns, its
/// `state.json` without `env_failures`) resumes: the kept rows get empty new fields, and
/// everything else is the uninterrupted run's.
#[test]
fn a_run_from_before_env_failure_counts_resumes() {
    let (full, old) = (out_dir("v2-full"), out_dir("v2-old"));
    let cfg = config("rlpd", 300);
    train(&cfg, &factory, &demos(8), &full, false, &mut Silent).unwrap();
    train(
        &TrainConfig { steps: 200, ..cfg.clone() },
        &factory,
        &demos(8),
        &old,
        false,
        &mut Silent,
    )
    .unwrap();
    // Rewrite it as the previous layout: drop the new columns and counters.
    let drop_cols = |file: &str, cols: &[&str]| {
        let text = read(&old.join(file));
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let keep: Vec<usize> = (0..header.len()).filter(|i| !cols.contains(&header[*i])).collect();
        let out: Vec<String> = text
            .lines()
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                keep.iter().map(|i| f[*i]).collect::<Vec<_>>().join(",")
            })
            .collect();
        std::fs::write(old.join(file), out.join("\n") + "\n").unwrap();
    };
    drop_cols("train.csv", &["unstable_episodes", "failed_resets"]);
    drop_cols("eval.csv", &["env_errors"]);
    let latest = read(&old.join("checkpoints/LATEST"));
    let state = old.join("checkpoints").join(latest.trim()).join("state.json");
    let mut json: serde_json::Value = serde_json::from_str(&read(&state)).unwrap();
    json.as_object_mut().unwrap().remove("env_failures").expect("the new counters");
    std::fs::write(&state, json.to_string()).unwrap();
    std::fs::remove_file(state.with_file_name("manifest.json")).unwrap(); // that layout had none
    let kept = json["train_rows"].as_u64().unwrap() as usize;

    train(&cfg, &factory, &demos(8), &old, true, &mut Silent).unwrap();
    assert_eq!(read(&old.join("train.csv")).lines().next().unwrap(), TRAIN_CSV_HEADER);
    assert_eq!(read(&old.join("eval.csv")).lines().next().unwrap(), EVAL_CSV_HEADER);
    let (a, b) = (csv_rows(&old.join("train.csv")), csv_rows(&full.join("train.csv")));
    assert_eq!(a.len(), b.len());
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        let new_cols = ["unstable_episodes", "failed_resets"];
        for c in new_cols {
            assert_eq!(x[c], if k < kept { "" } else { "0" }, "row {k}");
        }
        let rest = |r: &BTreeMap<String, String>| {
            let mut r = r.clone();
            r.retain(|c, _| !new_cols.contains(&c.as_str()) && c != "wall_s");
            r
        };
        assert_eq!(rest(x), rest(y), "row {k}");
    }
    let (a, b) = (csv_rows(&old.join("eval.csv")), csv_rows(&full.join("eval.csv")));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        let rest = |r: &BTreeMap<String, String>| {
            let mut r = r.clone();
            r.remove("env_errors");
            r
        };
        assert_eq!(rest(x), rest(y));
        assert!(x["env_errors"].is_empty() || x["env_errors"] == "0", "{x:?}");
    }
    for d in [full, old] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Replays each evaluation's episodes from what [`Observer::eval_policy`] hands over.
#[derive(Default)]
struct Replayer {
    /// Per evaluation: the row, and (successes, summed length, summed return) replayed.
    seen: Vec<(EvalRow, (usize, usize, f64))>,
    last_row: Option<EvalRow>,
}

impl Observer for Replayer {
    fn eval(&mut self, row: &EvalRow) {
        self.last_row = Some(row.clone());
    }
    fn eval_policy(&mut self, step: u64, policy: &Policy, seeds: &[u64]) {
        let row = self.last_row.take().expect("eval before eval_policy");
        assert_eq!((row.step, seeds.len()), (step, row.episodes));
        let mut env = Reach::new();
        let (mut wins, mut length, mut ret) = (0, 0, 0.0);
        for &seed in seeds {
            let mut obs = env.reset(seed).unwrap();
            for _ in 0..30 {
                let s = env.step(&policy.act(&obs)).unwrap();
                length += 1;
                ret += s.reward as f64;
                obs = s.obs;
                if s.terminated || s.truncated {
                    wins += s.success as usize;
                    break;
                }
            }
        }
        self.seen.push((row, (wins, length, ret)));
    }
}

/// The policy and seeds an observer receives replay each evaluation exactly: its success rate,
/// mean length and mean return. RFT, whose BC-pretrained actor already reaches some goals, so
/// that episodes end at different lengths; its evaluation acts with the deterministic `μ(s)`, as
/// `Policy` does.
#[test]
fn eval_policy_hands_over_what_replays_each_evaluation() {
    let dir = out_dir("eval-policy");
    let mut obs = Replayer::default();
    train(&config("rft", 400), &factory, &demos(8), &dir, false, &mut obs).unwrap();
    assert_eq!(obs.seen.len(), 5);
    let mut lengths = std::collections::BTreeSet::new();
    for (row, (wins, length, ret)) in &obs.seen {
        let n = row.episodes as f64;
        assert_eq!(*wins as f64 / n, row.success_rate, "step {}", row.step);
        assert_eq!(*length as f64 / n, row.mean_length, "step {}", row.step);
        assert_eq!(ret / n, row.mean_return, "step {}", row.step);
        lengths.insert(*length);
    }
    // Not a trivial match: the evaluations differ from one another.
    assert!(lengths.len() > 1, "{lengths:?}");
    assert!(obs.seen.iter().any(|(_, (wins, _, _))| *wins > 0), "no evaluation succeeded");
    std::fs::remove_dir_all(dir).unwrap();
}

/// Collects the run's notes.
#[derive(Default)]
struct Notes(Vec<String>);

impl Observer for Notes {
    fn note(&mut self, msg: &str) {
        self.0.push(msg.to_string());
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dest = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dest);
        } else {
            std::fs::copy(e.path(), dest).unwrap();
        }
    }
}

/// The `step-<S>` directories under `dir/checkpoints`, oldest first.
fn checkpoint_dirs(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir.join("checkpoints"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with("step-"))
        .collect();
    names.sort();
    names
}

fn flip_middle_byte(file: &Path) {
    let mut bytes = std::fs::read(file).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x10;
    std::fs::write(file, bytes).unwrap();
}

/// Every way a checkpoint gets damaged after it was written (a flipped byte in any of its
/// files, a truncated or missing file, a `LATEST` naming a step that is not there, a stale
/// temporary directory beside it) is named in the run's notes before anything is loaded, and
/// the run resumes from the checkpoint before it (the newest two are kept) and ends exactly as
/// the undamaged run did.
#[test]
fn a_damaged_checkpoint_is_named_and_the_run_resumes_exactly_from_the_one_before() {
    let cfg = config("dgn", 600);
    let full = out_dir("damage-full");
    train(&cfg, &factory, &demos(8), &full, false, &mut Silent).unwrap();
    let kept = checkpoint_dirs(&full);
    assert_eq!(kept.len(), 2, "the newest two are kept: {kept:?}");
    let (older, newest) = (&kept[0], &kept[1]);
    assert_eq!(read(&full.join("checkpoints/LATEST")).trim(), newest);
    let manifest: serde_json::Value =
        serde_json::from_str(&read(&full.join("checkpoints").join(newest).join("manifest.json")))
            .unwrap();
    let files: Vec<String> = manifest["files"].as_object().unwrap().keys().cloned().collect();
    for f in ["nets.bpk", "cov.bpk", "cov_optim.bpk", "replay.bin", "state.json"] {
        assert!(files.iter().any(|g| g == f), "{f} in the manifest: {files:?}");
    }

    type Damage = Box<dyn Fn(&Path)>;
    let mut cases: Vec<(String, Damage, String)> = Vec::new();
    for f in files.iter().chain(["manifest.json".to_string()].iter()) {
        let f2 = f.clone();
        let expect = match f.as_str() {
            "manifest.json" => "manifest.json: ".to_string(),
            _ => format!("{f}: CRC-32"),
        };
        cases.push((
            format!("flip-{f}"),
            Box::new(move |d| flip_middle_byte(&d.join(&f2))),
            expect,
        ));
    }
    cases.push((
        "truncated".into(),
        Box::new(|d| {
            let f = d.join("replay.bin");
            let n = std::fs::metadata(&f).unwrap().len();
            std::fs::OpenOptions::new().write(true).open(&f).unwrap().set_len(n / 3).unwrap();
        }),
        "replay.bin: ".into(),
    ));
    cases.push((
        "missing".into(),
        Box::new(|d| std::fs::remove_file(d.join("nets.bpk")).unwrap()),
        "nets.bpk: missing (manifest.json lists it)".into(),
    ));
    for (name, damage, expect) in &cases {
        let dir = out_dir(&format!("damage-{name}"));
        copy_dir(&full, &dir);
        damage(&dir.join("checkpoints").join(newest));
        // A write a kill interrupted, beside the damage: never read, and cleaned up.
        let stale = dir.join("checkpoints").join(".step-000000999.tmp");
        std::fs::create_dir_all(&stale).unwrap();
        std::fs::write(stale.join("nets.bpk"), "partial").unwrap();
        let mut notes = Notes::default();
        let summary = train(&cfg, &factory, &demos(8), &dir, true, &mut notes).unwrap();
        let said = notes.0.join("\n");
        assert!(
            said.contains(&format!("checkpoint {newest} is damaged: {expect}")),
            "{name}: {said}"
        );
        assert!(said.contains(&format!("resuming from {older}")), "{name}: {said}");
        assert_eq!(summary.steps, 600);
        assert_eq!(read(&dir.join("eval.csv")), read(&full.join("eval.csv")), "{name}");
        assert_eq!(train_rows(&dir), train_rows(&full), "{name}");
        assert_eq!(checkpoint_dirs(&dir), kept, "{name}: the newest rewritten, intact");
        assert!(!stale.exists(), "{name}: the stale temporary directory is removed");
        // The rewritten checkpoint is intact: a second resume starts from it without a word.
        let mut again = Notes::default();
        train(&cfg, &factory, &demos(8), &dir, true, &mut again).unwrap();
        assert!(again.0.iter().all(|n| !n.contains("damaged")), "{name}: {:?}", again.0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    // LATEST naming a step that is not there: said, and the newest intact one is used.
    let dir = out_dir("damage-latest");
    copy_dir(&full, &dir);
    std::fs::write(dir.join("checkpoints/LATEST"), "step-000009999").unwrap();
    let mut notes = Notes::default();
    train(&cfg, &factory, &demos(8), &dir, true, &mut notes).unwrap();
    let said = notes.0.join("\n");
    assert!(said.contains("LATEST names step-000009999, which is not there"), "{said}");
    assert!(said.contains(&format!("resuming from {newest}")), "{said}");
    assert_eq!(read(&dir.join("eval.csv")), read(&full.join("eval.csv")));
    std::fs::remove_dir_all(&dir).unwrap();

    // Both damaged: refused, naming each, with nothing trained.
    let dir = out_dir("damage-both");
    copy_dir(&full, &dir);
    flip_middle_byte(&dir.join("checkpoints").join(older).join("nets.bpk"));
    flip_middle_byte(&dir.join("checkpoints").join(newest).join("replay.bin"));
    let msg = train(&cfg, &factory, &demos(8), &dir, true, &mut Silent).unwrap_err().to_string();
    assert!(msg.contains("no intact checkpoint to resume from"), "{msg}");
    assert!(msg.contains(&format!("checkpoint {newest} is damaged: replay.bin: CRC-32")), "{msg}");
    assert!(msg.contains(&format!("checkpoint {older} is damaged: nets.bpk: CRC-32")), "{msg}");
    std::fs::remove_dir_all(&dir).unwrap();

    // The policy directory: a flipped byte is refused by name, and the copy it came from loads.
    let policy = out_dir("damage-policy");
    copy_dir(&full.join("policy"), &policy);
    assert!(Policy::load(&policy).is_ok());
    flip_middle_byte(&policy.join("actor.bpk"));
    let Err(e) = Policy::load(&policy) else { panic!("a corrupt actor is refused") };
    let msg = e.to_string();
    assert!(msg.contains("actor.bpk: CRC-32") && msg.contains("corrupt"), "{msg}");
    for d in [policy, full] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Unmounts its tmpfs when dropped, whatever the test did.
struct Tmpfs(PathBuf);

impl Tmpfs {
    /// A `size` tmpfs at a fresh mount point, or `None` where this process may not mount.
    fn mount(size: &str) -> Option<Tmpfs> {
        let at = std::env::temp_dir().join(format!("dgn-core-tmpfs-{}", std::process::id()));
        std::fs::create_dir_all(&at).unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&at)
            .status()
            .is_ok_and(|s| s.success());
        ok.then_some(Tmpfs(at))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir(&self.0);
    }
}

/// Fills the file system with one file after the first checkpoint at or past `from`.
struct FillDisk {
    from: u64,
    filler: PathBuf,
    at: Option<u64>,
}

impl Observer for FillDisk {
    fn checkpoint(&mut self, step: u64, _dir: &Path) {
        use std::io::Write;
        if step < self.from || self.at.is_some() {
            return;
        }
        self.at = Some(step);
        let mut f = std::fs::File::create(&self.filler).unwrap();
        let block = vec![0u8; 1 << 16];
        while f.write_all(&block).is_ok() {}
    }
}

/// A full disk fails the write that does not fit with the system's own words, `LATEST` keeps
/// naming the last good checkpoint, and once space is freed the resume is exact. On a small
/// tmpfs of its own, which needs root (CI runs as root); elsewhere it says it was skipped.
#[test]
fn a_full_disk_keeps_the_last_good_checkpoint_and_the_resume_is_exact() {
    let Some(fs) = Tmpfs::mount("32m") else {
        eprintln!("skipped: could not mount a tmpfs (needs root)");
        return;
    };
    let cfg = config("dgn", 600);
    let full = out_dir("disk-full-reference");
    train(&cfg, &factory, &demos(8), &full, false, &mut Silent).unwrap();
    let dir = fs.0.join("run");
    let mut fill = FillDisk { from: 300, filler: fs.0.join("filler"), at: None };
    let err = train(&cfg, &factory, &demos(8), &dir, false, &mut fill).unwrap_err().to_string();
    assert!(err.contains("No space left on device"), "{err}");
    let at = fill.at.expect("the disk was filled");
    assert_eq!(read(&dir.join("checkpoints/LATEST")).trim(), format!("step-{at:09}"));
    std::fs::remove_file(&fill.filler).unwrap();
    let mut notes = Notes::default();
    train(&cfg, &factory, &demos(8), &dir, true, &mut notes).unwrap();
    assert!(notes.0.iter().all(|n| !n.contains("damaged")), "{:?}", notes.0);
    assert_eq!(read(&dir.join("eval.csv")), read(&full.join("eval.csv")));
    assert_eq!(train_rows(&dir), train_rows(&full));
    std::fs::remove_dir_all(&full).unwrap();
}

/// Every part of the RL loop is timed, the parts add up to no more than the loop's wall time,
/// and the loop's steps are counted (`dgn bench train` reports these).
#[test]
fn the_loop_times_its_parts_within_its_wall_time() {
    let dir = out_dir("timings");
    let t = dgn_core::train(&config("dgn", 300), &factory, &demos(8), &dir, false, &mut Silent)
        .unwrap()
        .timings;
    assert_eq!(t.steps, 300);
    for (name, d) in t.parts() {
        assert!(d > Duration::ZERO, "{name}: {t:?}");
    }
    let sum: Duration = t.parts().iter().map(|p| p.1).sum();
    assert!(sum <= t.wall, "{t:?}");
    assert_eq!(t.unaccounted(), t.wall - sum);
    assert!(t.overhead_ratio() >= 1.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Stops when asked, at the first episode's end at or past `at` (0: at once, in warm-up).
struct StopAt {
    at: u64,
    step: u64,
    asked: usize,
}

impl Observer for StopAt {
    fn episode(&mut self, row: &dgn_core::report::EpisodeRow) {
        self.step = row.step;
    }
    fn should_stop(&mut self) -> bool {
        self.asked += 1;
        self.step >= self.at
    }
}

/// `Observer::should_stop` stops a run cleanly: in the RL loop at an episode's end, after a
/// checkpoint there, so a resume ends exactly as the uninterrupted run; in warm-up with nothing
/// checkpointed, so a resume starts over, to the same end.
#[test]
fn a_run_asked_to_stop_checkpoints_and_resumes_exactly() {
    let cfg = config("dgn", 600);
    let full = out_dir("stop-full");
    train(&cfg, &factory, &demos(8), &full, false, &mut Silent).unwrap();
    for at in [250, 0] {
        let dir = out_dir(&format!("stop-{at}"));
        let mut stop = StopAt { at, step: 0, asked: 0 };
        let err = train(&cfg, &factory, &demos(8), &dir, false, &mut stop).unwrap_err();
        let TrainError::Stopped { step, checkpointed } = err else { panic!("{err}") };
        assert!(stop.asked > 0);
        if at > 0 {
            assert!(checkpointed && step >= at && step < 600, "{step}");
            assert_eq!(read(&dir.join("checkpoints/LATEST")).trim(), format!("step-{step:09}"));
            assert!(err_text(step, true).contains("the checkpoint there resumes the run"));
        } else {
            assert!(!checkpointed && !dir.join("checkpoints/LATEST").exists());
        }
        assert!(!dir.join("DONE").exists());
        let summary = train(&cfg, &factory, &demos(8), &dir, true, &mut Silent).unwrap();
        assert_eq!(summary.steps, 600);
        assert_eq!(read(&dir.join("eval.csv")), read(&full.join("eval.csv")), "stop at {at}");
        assert_eq!(train_rows(&dir), train_rows(&full), "stop at {at}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::remove_dir_all(&full).unwrap();
}

fn err_text(step: u64, checkpointed: bool) -> String {
    TrainError::Stopped { step, checkpointed }.to_string()
}

/// The gemm kernels this process multiplies with (see [`dgn_core::gemm_kernels`]).
fn gemm_kernels() -> &'static str {
    dgn_core::gemm_kernels()
}

/// What a finished toy run wrote that must not change: every log without its wall-clock column,
/// and the saved policy's actions on fixed states, as f32 bits (the `.bpk` files themselves
/// differ run to run: burn records a random id per parameter).
fn run_record(dir: &Path) -> String {
    let mut out = String::new();
    for name in ["eval.csv", "train.csv", "pretrain.csv", "diag.csv", "bc/eval.csv"] {
        let path = dir.join(name);
        if !path.is_file() {
            continue;
        }
        out += &format!("== {name}\n");
        for line in read(&path).lines() {
            let line = if name == "train.csv" { line.rsplit_once(',').unwrap().0 } else { line };
            out += line;
            out.push('\n');
        }
    }
    out += "== policy actions (f32 bits)\n";
    let policy = Policy::load(dir).unwrap();
    for s in [[0.0, 0.0, 0.5, -0.5], [0.3, -0.2, -0.6, 0.1], [-0.9, 0.8, 0.7, -0.7]] {
        let bits: Vec<String> =
            policy.act(&s).iter().map(|a| format!("{:08x}", a.to_bits())).collect();
        out += &format!("{s:?} -> {}\n", bits.join(" "));
    }
    out
}

/// Every method's toy run reproduces, bit for bit, the run recorded before issue 25's
/// refactors, so moving code between files cannot change what a method does.
///
/// The records are per gemm kernel class (`tests/fixtures/golden/<kernels>/<algo>.txt`).
/// `DGN_RECORD_GOLDEN=1` writes them; a class with none recorded is reported and not compared
/// (the same-seed test still checks determinism there).
#[test]
fn every_method_reproduces_its_recorded_run() {
    let golden =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/golden").join(gemm_kernels());
    let record = std::env::var_os("DGN_RECORD_GOLDEN").is_some();
    if !record && !golden.is_dir() {
        eprintln!("no toy runs recorded for gemm kernels {}: not compared", gemm_kernels());
        return;
    }
    for algo in ["rlpd", "dgn", "ibrl", "rft", "iql", "bc"] {
        let dir = out_dir(&format!("golden-{algo}"));
        dgn_core::train(&config(algo, 200), &factory, &demos(8), &dir, false, &mut Silent)
            .unwrap_or_else(|e| panic!("{algo}: {e}"));
        let got = run_record(&dir);
        let path = golden.join(format!("{algo}.txt"));
        if record {
            std::fs::create_dir_all(&golden).unwrap();
            std::fs::write(&path, &got).unwrap();
        } else {
            let want = read(&path);
            for (i, (g, w)) in got.lines().zip(want.lines()).enumerate() {
                assert_eq!(g, w, "{algo}: line {} of {} differs", i + 1, path.display());
            }
            assert_eq!(got.lines().count(), want.lines().count(), "{algo}: {}", path.display());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// A DGN run checkpointed by the format-2 layout (before issue 25 moved DGN's refit count, latest
/// refit and shut-off window out of `state.json` into its own `dgn.json`) resumes, and finishes
/// as the uninterrupted run recorded by `every_method_reproduces_its_recorded_run` did. The
/// fixture is that 200-step run's directory as the pre-refactor code left it (`d405a3b`), its
/// checkpoint at step 120, without its `DONE` and policy.
#[test]
fn a_format_2_dgn_checkpoint_resumes_to_the_recorded_run() {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/format2_dgn_run");
    let dir = out_dir("format2");
    copy_dir(&fixture, &dir);
    let state = read(&dir.join("checkpoints/step-000000120/state.json"));
    assert!(state.contains("\"format\": 2") && state.contains("\"refits\": 2"), "{state}");
    let summary = train(&config("dgn", 200), &factory, &demos(8), &dir, true, &mut Silent).unwrap();
    assert_eq!(summary.evals.iter().map(|e| e.step).collect::<Vec<_>>(), [0, 100, 200]);
    let recorded = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/golden")
        .join(gemm_kernels())
        .join("dgn.txt");
    if recorded.is_file() {
        assert_eq!(run_record(&dir), read(&recorded));
    } else {
        eprintln!("no toy runs recorded for gemm kernels {}: not compared", gemm_kernels());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
