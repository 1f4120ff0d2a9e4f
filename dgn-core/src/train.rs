//! The training loop (`train_rl.py:328-526` of the official code), top to bottom:
//!
//! 1. Demos go into the main replay and a frozen demo buffer, cut at their first reward; DGN
//!    keeps the full demos for its fit.
//! 2. Warm-up: `warmup_episodes` uniform-random episodes into the replay, not counted as steps.
//! 3. For each env step: evaluate every `eval_every` steps; refit DGN every 1000 steps from
//!    step 0; act `clamp(μ(s) + ε)`; store finished episodes; every 2 steps one `rl_train`.
//! 4. Checkpoints at episode ends, written atomically; `resume` continues bit-for-bit.
//!
//! All randomness is counter-based ([`crate::rng`]), so a resumed run needs only the counters.

use std::fs::{self, File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Device;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::config::{Algo, TrainConfig};
use crate::dgn::{CovNet, DataGuidedNoise, RefitStats, ShutOff};
use crate::env::Env;
use crate::exploration::{noise, perturb, NoiseUsed};
use crate::nets::NetsConfig;
use crate::replay::{Batch, EpisodeReplay};
use crate::rng::{stream_rng, stream_seed, with_burn_rng, Stream};
use crate::td3::{Td3Agent, UpdateStats};
use crate::trajectory::Trajectory;

/// Evaluation reset seeds are `EVAL_SEED_BASE + round · episodes + i`, the same for every run
/// seed (as `seed = (step // log_per_step) · num_eval_episode + i`, `train_rl.py:494-496`).
pub const EVAL_SEED_BASE: u64 = 1 << 40;

/// Makes environments: one for training, and one per evaluation worker.
pub trait EnvFactory: Sync {
    type Env: Env + Send;
    fn make(&self) -> Result<Self::Env, String>;
}

impl<E: Env + Send, F: Fn() -> Result<E, String> + Sync> EnvFactory for F {
    type Env = E;
    fn make(&self) -> Result<E, String> {
        self()
    }
}

/// Errors of a run, each naming what failed.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("invalid config: {0}")]
    Config(String),
    #[error("environment: {0}")]
    Env(String),
    #[error("demos: {0}")]
    Demos(String),
    #[error("{path}: {msg}")]
    Io { path: PathBuf, msg: String },
    #[error("checkpoint {path}: {msg}")]
    Checkpoint { path: PathBuf, msg: String },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
    move |e| TrainError::Io { path: path.to_path_buf(), msg: e.to_string() }
}

/// One row of `train.csv`: a finished training episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRow {
    pub episode: u64,
    /// Env steps after this episode.
    pub step: u64,
    pub length: usize,
    pub ret: f64,
    pub success: bool,
    pub noise: NoiseUsed,
    /// Success rate of the last 10 training episodes (the shut-off's window).
    pub recent_success: f64,
    /// Means over the `rl_train` calls during the episode (`None` before the first).
    pub updates: Option<UpdateStats>,
    /// The latest DGN refit.
    pub refit: Option<RefitStats>,
    pub wall_s: f64,
}

pub const TRAIN_CSV_HEADER: &str = "episode,step,length,return,success,noise,recent_success,\
critic_loss,actor_loss,q_mean,dgn_nll,sigma_diag_mean,delta_sq_mean,wall_s";

impl EpisodeRow {
    fn csv(&self) -> String {
        let opt = |v: Option<f64>| v.map(|x| format!("{x:.6}")).unwrap_or_default();
        let u = self.updates;
        let r = self.refit;
        format!(
            "{},{},{},{},{},{},{:.2},{},{},{},{},{},{},{:.1}",
            self.episode,
            self.step,
            self.length,
            self.ret,
            self.success as u8,
            match self.noise {
                NoiseUsed::Gaussian => "gaussian",
                NoiseUsed::Dgn => "dgn",
                NoiseUsed::DgnShutOff => "dgn_off",
            },
            self.recent_success,
            opt(u.map(|u| u.critic_loss)),
            opt(u.map(|u| u.actor_loss)),
            opt(u.map(|u| u.q_mean)),
            opt(r.map(|r| r.nll_last_epoch)),
            opt(r.map(|r| r.sigma_diag_mean)),
            opt(r.map(|r| r.delta_sq_mean)),
            self.wall_s,
        )
    }
}

/// One row of `eval.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalRow {
    pub step: u64,
    pub success_rate: f64,
    pub mean_return: f64,
    pub episodes: usize,
    pub mean_length: f64,
}

pub const EVAL_CSV_HEADER: &str = "step,success_rate,mean_return,episodes,mean_length";

impl EvalRow {
    fn csv(&self) -> String {
        format!(
            "{},{:.4},{:.4},{},{:.1}",
            self.step, self.success_rate, self.mean_return, self.episodes, self.mean_length
        )
    }
}

/// What a run reports as it goes (progress bars, printing).
#[allow(unused_variables)]
pub trait Observer {
    fn started(&mut self, cfg: &TrainConfig, from_step: u64) {}
    fn warmup(&mut self, done: usize, total: usize) {}
    fn episode(&mut self, row: &EpisodeRow) {}
    fn eval(&mut self, row: &EvalRow) {}
    fn refit(&mut self, step: u64, stats: &RefitStats) {}
    fn checkpoint(&mut self, step: u64, dir: &Path) {}
}

/// Reports nothing.
pub struct Silent;
impl Observer for Silent {}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub evals: Vec<EvalRow>,
    pub episodes: u64,
    pub steps: u64,
}

/// Counters and small state, saved with each checkpoint as JSON.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
struct Counters {
    step: u64,
    episode: u64,
    rl_calls: u64,
    refits: u64,
    shutoff: Option<ShutOff>,
    last_refit: Option<(f64, f64, f64, f64)>,
    wall_s: f64,
    train_rows: u64,
    eval_rows: u64,
}

/// The demos as the learners use them.
fn demo_buffers(cfg: &TrainConfig, demos: &[Trajectory]) -> Result<EpisodeReplay, TrainError> {
    let mut buf = EpisodeReplay::new(cfg.replay.clone());
    for (k, d) in demos.iter().enumerate() {
        let cut = d.truncated_at_first_reward().ok_or_else(|| {
            TrainError::Demos(format!(
                "demo {k} has no step with reward 1; the replay preload cuts each demo at its \
                 first success (rl/replay.py:247-249)"
            ))
        })?;
        buf.add(cut);
    }
    Ok(buf)
}

/// Runs (or, with `resume`, continues) a training run in `out`.
///
/// `demos` are the first-N demonstrations (already limited to `cfg.demos.num`), their states
/// stacked exactly as the env's observations are.
pub fn train<F: EnvFactory>(
    cfg: &TrainConfig,
    factory: &F,
    demos: &[Trajectory],
    out: &Path,
    resume: bool,
    observer: &mut dyn Observer,
) -> Result<Summary, TrainError> {
    cfg.validate().map_err(TrainError::Config)?;
    crate::tune_allocator();
    let mut env = factory.make().map_err(TrainError::Env)?;
    let (obs_dim, action_dim) = (env.obs_dim(), env.action_dim());
    if let Some(d) = demos.iter().find(|d| (d.obs_dim, d.action_dim) != (obs_dim, action_dim)) {
        return Err(TrainError::Demos(format!(
            "demo state/action dims ({}, {}) differ from the env's ({obs_dim}, {action_dim})",
            d.obs_dim, d.action_dim
        )));
    }
    fs::create_dir_all(out).map_err(io_err(out))?;
    fs::write(out.join("config.toml"), cfg.to_toml()).map_err(io_err(out))?;
    let nets = cfg.nets(obs_dim, action_dim);
    let device = Device::flex().autodiff();
    let (mut agent, mut dgn) =
        with_burn_rng(&device, stream_seed(cfg.seed, Stream::Init, 0), || {
            let agent = Td3Agent::new(cfg.td3.clone(), &nets, &device);
            let dgn = match cfg.algo {
                Algo::Dgn => Some(DataGuidedNoise::new(
                    cfg.dgn.clone(),
                    &nets.cov,
                    &nets.global_cov,
                    demos,
                    &device,
                )),
                Algo::Rlpd => None,
            };
            (agent, dgn)
        });
    let demo_buf = demo_buffers(cfg, demos)?;
    let demo_buf = (cfg.td3.mix_rate < 1.0).then_some(demo_buf);
    let mut replay = EpisodeReplay::new(cfg.replay.clone());
    let mut c = Counters { shutoff: Some(ShutOff::new(&cfg.dgn)), ..Default::default() };

    let ckpt_root = out.join("checkpoints");
    let loaded = if resume { load_latest(&ckpt_root, cfg, &nets, &device, demos)? } else { None };
    let resumed = loaded.is_some();
    if let Some((a, d, r, counters)) = loaded {
        agent = a;
        if let (Some(dgn), Some(loaded)) = (dgn.as_mut(), d) {
            *dgn = loaded;
        }
        replay = r;
        c = counters;
    } else {
        for d in demo_buf.iter().flat_map(|b| b.iter()) {
            replay.add(d.clone());
        }
        if demo_buf.is_none() {
            for d in demos {
                if let Some(cut) = d.truncated_at_first_reward() {
                    replay.add(cut);
                }
            }
        }
    }
    let mut train_csv = CsvLog::open(&out.join("train.csv"), TRAIN_CSV_HEADER, c.train_rows)?;
    let mut eval_csv = CsvLog::open(&out.join("eval.csv"), EVAL_CSV_HEADER, c.eval_rows)?;
    let mut evals = eval_csv.rows.clone();
    observer.started(cfg, c.step);

    // 2. Warm-up (skipped when resuming: checkpoints are only written after it).
    if !resumed {
        for k in 0..cfg.warmup_episodes as u64 {
            let mut rng = stream_rng(cfg.seed, Stream::WarmUp, k);
            let mut obs = env.reset(stream_seed(cfg.seed, Stream::WarmUpReset, k));
            let mut traj = Trajectory::new(obs_dim, action_dim);
            for _ in 0..cfg.horizon {
                let a: Vec<f32> = (0..action_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
                let s = env.step(&a);
                traj.push(&obs, &a, s.reward);
                traj.success |= s.success;
                obs = s.obs;
                if s.terminated || s.truncated {
                    break;
                }
            }
            replay.add(traj);
            observer.warmup(k as usize + 1, cfg.warmup_episodes);
        }
    }

    let started = Instant::now();
    let wall_before = c.wall_s;
    let wall = |started: &Instant| wall_before + started.elapsed().as_secs_f64();
    let mut eval_envs: Vec<F::Env> = Vec::new();
    let mut batch = Batch::default();
    let mut last_ckpt = c.step;
    let mut refit_stats: Option<RefitStats> = c.last_refit.map(|(a, b, d, e)| RefitStats {
        nll_last_epoch: a,
        sigma_diag_mean: b,
        delta_sq_mean: d,
        nll_first_epoch: e,
        gradient_steps: 0,
    });
    let mut episode: Option<(Vec<f32>, Trajectory, f64)> = None;
    let mut ep_updates = (UpdateStats::default(), 0usize);

    // 3. The loop over env steps (evaluating at step 0, every `eval_every`, and at the end).
    loop {
        if c.step.is_multiple_of(cfg.eval_every) && c.eval_rows == c.step / cfg.eval_every {
            let row = evaluate(cfg, factory, &mut eval_envs, &agent, c.step)?;
            eval_csv.append(&row.csv())?;
            c.eval_rows += 1;
            observer.eval(&row);
            evals.push(row);
        }
        if c.step >= cfg.steps {
            break;
        }
        if let Some(dgn) = dgn.as_mut() {
            if c.step.is_multiple_of(cfg.dgn.update_every) {
                let mut rng = stream_rng(cfg.seed, Stream::Refit, c.refits);
                let seed = stream_seed(cfg.seed, Stream::Refit, c.refits) ^ 0x5EED;
                // Dropout masks come from burn's device RNG, seeded per refit.
                let stats =
                    with_burn_rng(&device, seed, || dgn.refit(agent.actor_eval(), &mut rng));
                c.refits += 1;
                observer.refit(c.step, &stats);
                refit_stats = Some(stats);
            }
        }
        let (obs, traj, ret) = episode.get_or_insert_with(|| {
            let seed = stream_seed(cfg.seed, Stream::TrainEpisode, c.episode);
            (env.reset(seed), Trajectory::new(obs_dim, action_dim), 0.0)
        });
        // Eq. 1 / 3: a = clamp(π(s) + ε).
        let mut rng = stream_rng(cfg.seed, Stream::Exploration, c.step);
        let mu = agent.act_mean(obs, 1);
        let shutoff = c.shutoff.as_ref().expect("shut-off state");
        let (eps, used) = noise(
            dgn.as_ref().map(|d| (d, shutoff)),
            cfg.exploration_std,
            obs,
            action_dim,
            &mut rng,
        );
        let action = perturb(&mu, &eps);
        let s = env.step(&action);
        traj.push(obs, &action, s.reward);
        traj.success |= s.success;
        *ret += s.reward as f64;
        *obs = s.obs;
        c.step += 1;
        let finished = s.terminated || s.truncated || traj.len() >= cfg.horizon;
        // The finished episode enters the replay before this step's update, as in the official
        // loop; its row then reports the updates made during it.
        let done = finished.then(|| {
            let (_, traj, ret) = episode.take().expect("episode");
            let (success, length) = (traj.success, traj.len());
            replay.add(traj);
            c.shutoff.as_mut().expect("shut-off state").record(success);
            (success, length, ret)
        });
        if c.step.is_multiple_of(cfg.td3.update_every) {
            let mut rng = stream_rng(cfg.seed, Stream::Update, c.rl_calls);
            let u = agent.rl_train(&replay, demo_buf.as_ref(), &mut rng, &mut batch);
            c.rl_calls += 1;
            ep_updates.0.critic_loss += u.critic_loss;
            ep_updates.0.actor_loss += u.actor_loss;
            ep_updates.0.q_mean += u.q_mean;
            ep_updates.1 += 1;
        }
        if let Some((success, length, ret)) = done {
            let updates = (ep_updates.1 > 0).then(|| {
                let n = ep_updates.1 as f64;
                let u = ep_updates.0;
                UpdateStats {
                    critic_loss: u.critic_loss / n,
                    actor_loss: u.actor_loss / n,
                    q_mean: u.q_mean / n,
                }
            });
            ep_updates = (UpdateStats::default(), 0);
            let row = EpisodeRow {
                episode: c.episode,
                step: c.step,
                length,
                ret,
                success,
                noise: used,
                recent_success: c.shutoff.as_ref().expect("shut-off state").rate(),
                updates,
                refit: refit_stats,
                wall_s: wall(&started),
            };
            c.episode += 1;
            train_csv.append(&row.csv())?;
            c.train_rows += 1;
            observer.episode(&row);
        }
        // 4. Checkpoints at episode boundaries, so no env state needs saving.
        if finished && (c.step - last_ckpt >= cfg.checkpoint_every || c.step >= cfg.steps) {
            c.wall_s = wall(&started);
            c.last_refit = refit_stats
                .map(|r| (r.nll_last_epoch, r.sigma_diag_mean, r.delta_sq_mean, r.nll_first_epoch));
            let dir = save_checkpoint(&ckpt_root, &agent, dgn.as_ref(), &replay, &c)?;
            observer.checkpoint(c.step, &dir);
            last_ckpt = c.step;
        }
    }
    Ok(Summary { evals, episodes: c.episode, steps: c.step })
}

/// `eval_episodes` episodes with the deterministic mean action, spread over worker threads; each
/// episode's reset seed depends only on the round and its index, so the result does not depend
/// on the thread count.
pub fn evaluate<F: EnvFactory>(
    cfg: &TrainConfig,
    factory: &F,
    envs: &mut Vec<F::Env>,
    agent: &Td3Agent,
    step: u64,
) -> Result<EvalRow, TrainError> {
    let n = cfg.eval_episodes;
    let workers = crate::threads(cfg.threads).min(n.max(1));
    while envs.len() < workers {
        envs.push(factory.make().map_err(TrainError::Env)?);
    }
    let round = step / cfg.eval_every;
    let horizon = cfg.horizon;
    let mut results = vec![(0.0f64, false, 0usize); n];
    std::thread::scope(|s| {
        let chunks: Vec<Vec<usize>> =
            (0..workers).map(|w| (w..n).step_by(workers).collect()).collect();
        let handles: Vec<_> = envs
            .iter_mut()
            .zip(chunks)
            .map(|(env, idx)| {
                let actor = agent.actor_eval().clone();
                s.spawn(move || {
                    let plain = Device::flex();
                    idx.into_iter()
                        .map(|i| {
                            let seed = EVAL_SEED_BASE + round * n as u64 + i as u64;
                            (i, run_greedy(env, &actor, &plain, seed, horizon))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (i, r) in h.join().expect("evaluation worker panicked") {
                results[i] = r;
            }
        }
    });
    let nf = n.max(1) as f64;
    Ok(EvalRow {
        step,
        success_rate: results.iter().filter(|r| r.1).count() as f64 / nf,
        mean_return: results.iter().map(|r| r.0).sum::<f64>() / nf,
        episodes: n,
        mean_length: results.iter().map(|r| r.2 as f64).sum::<f64>() / nf,
    })
}

fn run_greedy<E: Env>(
    env: &mut E,
    actor: &crate::nets::Actor,
    device: &Device,
    seed: u64,
    horizon: usize,
) -> (f64, bool, usize) {
    let mut obs = env.reset(seed);
    let (mut ret, mut success) = (0.0, false);
    for t in 0..horizon {
        let d = obs.len();
        let mu = crate::tensors::host(actor.forward(crate::tensors::matrix(&obs, 1, d, device)));
        let s = env.step(&mu);
        ret += s.reward as f64;
        success |= s.success;
        obs = s.obs;
        if s.terminated || s.truncated {
            return (ret, success, t + 1);
        }
    }
    (ret, success, horizon)
}

/// An append-only CSV whose rows beyond a checkpoint are dropped on resume.
struct CsvLog {
    path: PathBuf,
    file: BufWriter<File>,
    rows: Vec<EvalRow>,
}

impl CsvLog {
    fn open(path: &Path, header: &str, keep_rows: u64) -> Result<CsvLog, TrainError> {
        let mut lines = vec![header.to_string()];
        if keep_rows > 0 {
            let f = File::open(path).map_err(io_err(path))?;
            let old: Vec<String> =
                BufReader::new(f).lines().collect::<Result<_, _>>().map_err(io_err(path))?;
            if old.first().map(String::as_str) != Some(header) || old.len() < keep_rows as usize + 1
            {
                return Err(TrainError::Io {
                    path: path.to_path_buf(),
                    msg: format!("expected header {header:?} and ≥ {keep_rows} rows to resume"),
                });
            }
            lines.extend(old[1..=keep_rows as usize].iter().cloned());
        }
        let tmp = path.with_extension("csv.tmp");
        fs::write(&tmp, lines.join("\n") + "\n").map_err(io_err(&tmp))?;
        fs::rename(&tmp, path).map_err(io_err(path))?;
        let rows = if header == EVAL_CSV_HEADER {
            lines[1..].iter().filter_map(|l| parse_eval_row(l)).collect()
        } else {
            Vec::new()
        };
        let file = OpenOptions::new().append(true).open(path).map_err(io_err(path))?;
        Ok(CsvLog { path: path.to_path_buf(), file: BufWriter::new(file), rows })
    }

    fn append(&mut self, line: &str) -> Result<(), TrainError> {
        writeln!(self.file, "{line}").and_then(|_| self.file.flush()).map_err(io_err(&self.path))
    }
}

/// Parses an `eval.csv` row.
pub fn parse_eval_row(line: &str) -> Option<EvalRow> {
    let f: Vec<&str> = line.split(',').collect();
    Some(EvalRow {
        step: f.first()?.parse().ok()?,
        success_rate: f.get(1)?.parse().ok()?,
        mean_return: f.get(2)?.parse().ok()?,
        episodes: f.get(3)?.parse().ok()?,
        mean_length: f.get(4)?.parse().ok()?,
    })
}

// ---- checkpoints ---------------------------------------------------------------------------

const LATEST: &str = "LATEST";

fn ckpt_err(path: &Path) -> impl FnOnce(String) -> TrainError + '_ {
    move |msg| TrainError::Checkpoint { path: path.to_path_buf(), msg }
}

/// Writes `step-<S>/` under `root` in a temporary directory, renames it into place, then points
/// `LATEST` at it (temp file + rename), so a kill at any moment leaves the previous checkpoint
/// intact. Older checkpoints are removed afterwards.
fn save_checkpoint(
    root: &Path,
    agent: &Td3Agent,
    dgn: Option<&DataGuidedNoise>,
    replay: &EpisodeReplay,
    c: &Counters,
) -> Result<PathBuf, TrainError> {
    let name = format!("step-{:09}", c.step);
    let dir = root.join(&name);
    let tmp = root.join(format!(".{name}.tmp"));
    let _ = fs::remove_dir_all(&tmp);
    fs::create_dir_all(&tmp).map_err(io_err(&tmp))?;
    let err = ckpt_err(&tmp);
    let rec = |e: burn::store::RecordError| e.to_string();
    (|| -> Result<(), String> {
        agent.save_nets(&tmp)?;
        if let Some(d) = dgn {
            d.net.clone().save_file(tmp.join("cov.bpk")).map_err(rec)?;
            d.opt.save(tmp.join("cov_optim.bpk")).map_err(rec)?;
        }
        let mut w =
            BufWriter::new(File::create(tmp.join("replay.bin")).map_err(|e| e.to_string())?);
        replay.write_to(&mut w).and_then(|_| w.flush()).map_err(|e| e.to_string())?;
        let json = serde_json::to_string_pretty(c).map_err(|e| e.to_string())?;
        fs::write(tmp.join("state.json"), json).map_err(|e| e.to_string())?;
        Ok(())
    })()
    .map_err(err)?;
    let _ = fs::remove_dir_all(&dir);
    fs::rename(&tmp, &dir).map_err(io_err(&dir))?;
    let latest_tmp = root.join(".LATEST.tmp");
    fs::write(&latest_tmp, &name).map_err(io_err(&latest_tmp))?;
    fs::rename(&latest_tmp, root.join(LATEST)).map_err(io_err(root))?;
    if let Ok(entries) = fs::read_dir(root) {
        for e in entries.flatten() {
            let n = e.file_name().to_string_lossy().to_string();
            if n.starts_with("step-") && n != name {
                let _ = fs::remove_dir_all(e.path());
            }
        }
    }
    Ok(dir)
}

type Loaded = (Td3Agent, Option<DataGuidedNoise>, EpisodeReplay, Counters);

fn load_latest(
    root: &Path,
    cfg: &TrainConfig,
    nets: &NetsConfig,
    device: &Device,
    demos: &[Trajectory],
) -> Result<Option<Loaded>, TrainError> {
    let latest = root.join(LATEST);
    if !latest.exists() {
        return Ok(None);
    }
    let name = fs::read_to_string(&latest).map_err(io_err(&latest))?;
    let dir = root.join(name.trim());
    let err = |msg: String| TrainError::Checkpoint { path: dir.clone(), msg };
    let load = |file: &str| ModuleRecord::load(dir.join(file)).map_err(|e| format!("{file}: {e}"));
    let inner = || -> Result<Loaded, String> {
        let actor = nets.actor.init(device).try_load_record(load("actor.bpk")?);
        let critic = nets.critic.init(device).try_load_record(load("critic.bpk")?);
        let mut agent = Td3Agent::from_parts(
            cfg.td3.clone(),
            actor.map_err(|e| format!("actor.bpk: {e}"))?,
            critic.map_err(|e| format!("critic.bpk: {e}"))?,
            device,
        );
        agent.load_nets_state(&dir, nets)?;
        let dgn = match cfg.algo {
            Algo::Dgn => {
                let fresh = if cfg.dgn.global {
                    CovNet::Global(nets.global_cov.init(device))
                } else {
                    CovNet::Mlp(nets.cov.init(device))
                };
                let net =
                    fresh.try_load_record(load("cov.bpk")?).map_err(|e| format!("cov.bpk: {e}"))?;
                let mut d = DataGuidedNoise::with_net(
                    cfg.dgn.clone(),
                    net,
                    nets.cov.obs_dim,
                    demos,
                    device,
                );
                crate::td3::reload_optimizer(&mut d.opt, &dir, "cov_optim.bpk")?;
                d.refresh_eval();
                Some(d)
            }
            Algo::Rlpd => None,
        };
        let f = File::open(dir.join("replay.bin")).map_err(|e| format!("replay.bin: {e}"))?;
        let replay = EpisodeReplay::read_from(cfg.replay.clone(), &mut BufReader::new(f))
            .map_err(|e| format!("replay.bin: {e}"))?;
        let json =
            fs::read_to_string(dir.join("state.json")).map_err(|e| format!("state.json: {e}"))?;
        let c: Counters = serde_json::from_str(&json).map_err(|e| format!("state.json: {e}"))?;
        Ok((agent, dgn, replay, c))
    };
    inner().map(Some).map_err(err)
}
