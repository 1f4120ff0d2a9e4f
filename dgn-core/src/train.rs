//! The training loop shared by every method (`train_rl.py:328-526` of the official code, and
//! `train_iql.py` for IQL). A method is a config: it picks the [`Agent`], the [`Exploration`],
//! an optional pretraining phase and the warm-up policy. [`train`] reads top to bottom:
//!
//! 1. Build (or restore from the latest checkpoint) the agent, exploration and replay. The demos
//!    go into the replay and a frozen demo buffer, cut at their first reward.
//! 2. Pretrain: IBRL's BC policy, RFT's actor BC, IQL's offline updates (none for RLPD/DGN).
//! 3. Warm-up: `warmup_episodes` episodes into the replay (random; IBRL's BC policy; RFT's
//!    pretrained actor), not counted as steps.
//! 4. For each env step: evaluate every `eval_every` steps; DGN refits every 1000 steps; act;
//!    step; store finished episodes; update every `update_every` steps; log; checkpoint.
//! 5. Write `DONE`: the run reached `steps` (sweeps skip such runs).
//!
//! Env errors ([`crate::env::EnvError`]): a failed reset is retried from a seed drawn from the
//! failed one ([`crate::rng::retry_seed`]); a failed step ends its episode, which keeps the
//! transitions before it. Both are counted (`train.csv`'s `unstable_episodes` and
//! `failed_resets`, `eval.csv`'s `env_errors`). `max_consecutive_env_failures` of them in a row
//! stop the run with [`TrainError::EnvFailures`], with no checkpoint or `DONE` at that point,
//! so a resume continues from the last checkpoint.
//!
//! All randomness is counter-based ([`crate::rng`]), so a resumed run needs only the counters.
//! `algo = "bc"` runs [`behaviour_cloning`] alone.
//!
//! A run directory holds `config.toml`, `train.csv` (one [`EpisodeRow`] per training episode),
//! `eval.csv` (one [`EvalRow`] per evaluation), RFT's `pretrain.csv`, IBRL's `eval_greedy.csv`
//! and `bc/`, `checkpoints/`, `DONE`, and TensorBoard events files (`events.out.tfevents.*`, one
//! per start of the run) holding the CSVs' rows as scalars under the tags of
//! [`TB_TRAIN_COLUMNS`].

use std::fs::{self, File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Device;

use crate::agent::{Agent, AgentStats, Batches, UpdateDiag};
use crate::bc::{BcLearner, BcSelect, DemoPairs};
use crate::checkpoint::{self, Counters, EnvFailures};
use crate::config::{Algo, DemoCut, TrainConfig};
use crate::device::DeviceError;
use crate::dgn::{DataGuidedNoise, RefitStats, ShutOff};
use crate::diagnostics::{iql_values, online_due, rft_update_stats, DiagLog};
use crate::env::{Env, EnvError};
use crate::exploration::{Exploration, NoiseUsed};
use crate::ibrl::IbrlChoice;
use crate::iql::{IqlAgent, IqlStats};
use crate::nets::{Actor, NetsConfig};
use crate::replay::EpisodeReplay;
use crate::rft::{Rft, RftReference};
use crate::rng::{stream_rng, stream_seed, with_burn_rng, Stream};
use crate::td3::{Bootstrap, Learner, Td3Agent, UpdateStats};
use crate::tensorboard::EventWriter;
use crate::timing::Timings;
use crate::trajectory::Trajectory;

use crate::policy::Policy;
use crate::rollout::{
    evaluate, reset_retrying, warmup_episode, EnvFactory, EvalPolicy, EvalRow, EvalSettings,
    WarmupPolicy,
};

/// Errors of a run, each naming what failed.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The config failed [`TrainConfig::validate`] (the message names the keys).
    #[error("invalid config: {0}")]
    Config(String),
    /// The learner's device cannot be used (the message names the missing feature or library).
    #[error(transparent)]
    Device(#[from] DeviceError),
    /// The [`EnvFactory`] could not make an environment.
    #[error("environment: {0}")]
    Env(String),
    /// The demos do not fit the run (too few, other dims, or against [`crate::DemoCut`]).
    #[error("demos: {0}")]
    Demos(String),
    /// Reading or writing a file of the run directory failed.
    #[error("{path}: {msg}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        msg: String,
    },
    /// A checkpoint could not be written or restored.
    #[error("checkpoint {path}: {msg}")]
    Checkpoint {
        /// The checkpoint directory.
        path: PathBuf,
        /// What went wrong.
        msg: String,
    },
    /// `count` (= `max_consecutive_env_failures`) env failures in a row; `last` is the last.
    #[error(
        "the environment failed {count} times in a row, reaching max_consecutive_env_failures \
         = {count}; the last failure, in {during}: {last}. No checkpoint or DONE was written for \
         this point: resuming continues from the last checkpoint"
    )]
    EnvFailures {
        /// Failures in a row.
        count: u64,
        /// Where the last one happened.
        during: String,
        /// The last failure.
        last: EnvError,
    },
    /// [`Observer::should_stop`] asked the run to stop (a Ctrl-C, a time limit). In the RL loop
    /// the run stopped at an episode's end, after a checkpoint: `resume` continues it exactly.
    /// In pretraining or warm-up, which resume does not checkpoint, it starts over.
    #[error("stopped at env step {step}, as the caller asked{}", if *.checkpointed { "; the checkpoint there resumes the run" } else { " (before the RL loop: a resume starts the run over)" })]
    Stopped {
        /// The env step reached.
        step: u64,
        /// Whether a checkpoint was written at `step`.
        checkpointed: bool,
    },
}

impl EnvFailures {
    /// Counts a failure; `Err` once `bound` come in a row.
    fn failed(
        &mut self,
        bound: u64,
        e: EnvError,
        during: String,
        observer: &mut dyn Observer,
    ) -> Result<(), TrainError> {
        self.streak += 1;
        observer.env_error(&during, &e);
        if self.streak >= bound {
            return Err(TrainError::EnvFailures { count: self.streak, during, last: e });
        }
        Ok(())
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
    move |e| TrainError::Io { path: path.to_path_buf(), msg: e.to_string() }
}

/// One row of `train.csv`: a finished training episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRow {
    /// The episode's index in the run, from 0.
    pub episode: u64,
    /// Env steps after this episode.
    pub step: u64,
    /// Env steps of the episode.
    pub length: usize,
    /// The sum of its rewards.
    pub ret: f64,
    /// Whether any step reported [`Step::success`](crate::Step::success).
    pub success: bool,
    /// Which exploration chose its last action.
    pub noise: NoiseUsed,
    /// Success rate of the last 10 training episodes (the shut-off's window).
    pub recent_success: f64,
    /// Means over the update calls during the episode (`None` before the first).
    pub updates: Option<AgentStats>,
    /// The latest DGN refit.
    pub refit: Option<RefitStats>,
    /// IBRL: the share of the episode's actions that came from the BC policy.
    pub bc_share: Option<f64>,
    /// The run's env failures so far (this episode's included).
    pub env_failures: EnvFailures,
    /// Wall-clock seconds of the run so far (over all its starts).
    pub wall_s: f64,
}

/// `train.csv`'s header: one column per [`EpisodeRow`] field.
pub const TRAIN_CSV_HEADER: &str = "episode,step,length,return,success,noise,recent_success,\
critic_loss,actor_loss,q_mean,dgn_nll,sigma_diag_mean,delta_sq_mean,bc_share,rft_ratio,v_loss,\
unstable_episodes,failed_resets,wall_s";

/// `train.csv`'s header before the env-failure counts, which a resumed run upgrades (see
/// [`CsvLog::open`]).
const TRAIN_CSV_HEADER_V2: &str = "episode,step,length,return,success,noise,recent_success,\
critic_loss,actor_loss,q_mean,dgn_nll,sigma_diag_mean,delta_sq_mean,bc_share,rft_ratio,v_loss,\
wall_s";

impl EpisodeRow {
    fn csv(&self) -> String {
        let opt = |v: Option<f64>| v.map(|x| format!("{x:.6}")).unwrap_or_default();
        let (u, r) = (self.updates, self.refit);
        format!(
            "{},{},{},{},{},{},{:.2},{},{},{},{},{},{},{},{},{},{},{},{:.1}",
            self.episode,
            self.step,
            self.length,
            self.ret,
            self.success as u8,
            self.noise.name(),
            self.recent_success,
            opt(u.map(|u| u.update.critic_loss)),
            opt(u.map(|u| u.update.actor_loss)),
            opt(u.map(|u| u.update.q_mean)),
            opt(r.map(|r| r.nll_last_epoch)),
            opt(r.map(|r| r.sigma_diag_mean)),
            opt(r.map(|r| r.delta_sq_mean)),
            opt(self.bc_share),
            opt(u.and_then(|u| u.rft_ratio)),
            opt(u.and_then(|u| u.v_loss)),
            self.env_failures.unstable_episodes,
            self.env_failures.failed_resets,
            self.wall_s,
        )
    }
}

/// `eval.csv`'s header: one column per [`EvalRow`] field.
pub const EVAL_CSV_HEADER: &str = "step,success_rate,mean_return,episodes,mean_length,env_errors";

/// The evaluation CSVs' header before `env_errors`, which a resumed run upgrades.
const EVAL_CSV_HEADER_V2: &str = "step,success_rate,mean_return,episodes,mean_length";

/// The `train.csv` columns a run also writes to TensorBoard, as `train/<column>` at the row's
/// `step`. Every CSV of a run goes into its events file this way, under these stable tags:
///
/// | tags | from | step |
/// |---|---|---|
/// | `train/return`, `train/success`, `train/length`, `train/recent_success`, `train/critic_loss`, `train/actor_loss`, `train/q_mean`, `train/dgn_nll`, `train/sigma_diag_mean`, `train/delta_sq_mean`, `train/bc_share`, `train/rft_ratio`, `train/v_loss`, `train/unstable_episodes`, `train/failed_resets` | `train.csv` | env steps at the episode's end |
/// | `eval/success_rate`, `eval/mean_return`, `eval/mean_length`, `eval/env_errors` ([`TB_EVAL_COLUMNS`]) | `eval.csv` | env steps |
/// | `eval_greedy/…`, the same four | IBRL's `eval_greedy.csv` | env steps |
/// | `pretrain/…`, the same four | RFT's `pretrain.csv` | gradient steps |
/// | `bc/…`, the same four | a BC run's `eval.csv` (IBRL's `bc/` too) | gradient steps |
///
/// A field the CSV leaves empty (a statistic the method lacks, or none yet: before the first
/// update or refit) writes no scalar. The values are the CSV's, as f32, so TensorBoard shows
/// what the CSVs hold, and a resumed run can write again, from its CSVs, the kept rows that its
/// `SessionLog.START` at the checkpoint's step hides (see [`crate::advanced::tensorboard`]).
pub const TB_TRAIN_COLUMNS: [&str; 15] = [
    "return",
    "success",
    "length",
    "recent_success",
    "critic_loss",
    "actor_loss",
    "q_mean",
    "dgn_nll",
    "sigma_diag_mean",
    "delta_sq_mean",
    "bc_share",
    "rft_ratio",
    "v_loss",
    "unstable_episodes",
    "failed_resets",
];

/// The evaluation CSVs' columns written to TensorBoard (see [`TB_TRAIN_COLUMNS`]).
pub const TB_EVAL_COLUMNS: [&str; 4] = ["success_rate", "mean_return", "mean_length", "env_errors"];

fn eval_csv(r: &EvalRow) -> String {
    format!(
        "{},{:.4},{:.4},{},{:.1},{}",
        r.step, r.success_rate, r.mean_return, r.episodes, r.mean_length, r.env_errors
    )
}

/// What a run reports as it goes (progress bars, printing). Every method does nothing by
/// default; [`Silent`] is the observer that reports nothing.
#[allow(unused_variables)]
pub trait Observer {
    /// The run starts (or resumes) at env step `from_step`.
    fn started(&mut self, cfg: &TrainConfig, from_step: u64) {}
    /// Progress of a pretraining phase (`"bc"`, `"rft"`, `"iql"`) in gradient steps.
    fn pretrain(&mut self, phase: &str, done: usize, total: usize) {}
    /// An evaluation during pretraining (its `step` counts gradient steps).
    fn pretrain_eval(&mut self, phase: &str, row: &EvalRow) {}
    /// `done` of `total` warm-up episodes have run.
    fn warmup(&mut self, done: usize, total: usize) {}
    /// A training episode finished (its `train.csv` row).
    fn episode(&mut self, row: &EpisodeRow) {}
    /// An evaluation finished (its `eval.csv` row).
    fn eval(&mut self, row: &EvalRow) {}
    /// Right after [`eval`](Self::eval): the policy that evaluation measured and its episodes'
    /// reset seeds in order, for observers that look at the episodes (`dgn train
    /// --video-every`). Replaying seed `seeds[i]` under `policy` on a fresh env repeats episode
    /// `i`, except for IBRL, whose evaluation samples its soft choice where [`Policy`] takes
    /// the greedy one.
    fn eval_policy(&mut self, step: u64, policy: &Policy, seeds: &[u64]) {}
    /// DGN refitted its covariance model at env step `step`.
    fn refit(&mut self, step: u64, stats: &RefitStats) {}
    /// A checkpoint was written to `dir`.
    fn checkpoint(&mut self, step: u64, dir: &Path) {}
    /// A failed reset or step of a warm-up or training episode (`during` names which); it is
    /// counted, and the run goes on unless it completes `max_consecutive_env_failures` in a row.
    /// Evaluations count theirs in [`EvalRow::env_errors`].
    fn env_error(&mut self, during: &str, error: &EnvError) {}
    /// Something the run chose for itself that its caller should know, such as burn's learner
    /// standing in for the fused one on a GPU.
    fn note(&mut self, msg: &str) {}
    /// Asked at each training episode's end and at each progress report of pretraining and
    /// warm-up: `true` stops the run there with [`TrainError::Stopped`] (checkpointed first in
    /// the RL loop), so a caller can stop cleanly instead of killing the process.
    fn should_stop(&mut self) -> bool {
        false
    }
}

/// [`TrainError::Stopped`] before the RL loop, where nothing is checkpointed.
fn stop_if_asked(observer: &mut dyn Observer) -> Result<(), TrainError> {
    match observer.should_stop() {
        true => Err(TrainError::Stopped { step: 0, checkpointed: false }),
        false => Ok(()),
    }
}

/// Reports nothing.
pub struct Silent;
impl Observer for Silent {}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Every evaluation of the run (a resumed run's earlier ones included), as in `eval.csv`.
    pub evals: Vec<EvalRow>,
    /// Training episodes run.
    pub episodes: u64,
    /// Env steps run (BC: gradient steps).
    pub steps: u64,
}

/// What [`train`] returns: the trained policy and how the run went.
#[derive(Debug, Clone)]
pub struct Trained {
    /// The policy at the end of the run; also in the run directory, for [`Policy::load`].
    pub policy: Policy,
    /// The evaluations and counts.
    pub summary: Summary,
    /// Where the RL loop's time went (this start of the run only).
    pub timings: Timings,
}

/// Runs (or, with `resume`, continues from its latest checkpoint) a training run in the run
/// directory `out`, and returns the trained policy.
///
/// `factory` makes the environments (one to train in, one per evaluation thread). `demos` are
/// the demonstrations in index order, their states laid out exactly as the env's observations:
/// the first `demos.num` are used (at least that many must be given; BC and IBRL's BC policy take
/// the first `bc.num_demos`). How each demo enters the replay is [`crate::DemoCut`].
///
/// `out` receives `config.toml`, the CSV logs and TensorBoard events, `checkpoints/`, the
/// newest policy in `policy/` and, at the end, `DONE`.
pub fn train<F: EnvFactory>(
    cfg: &TrainConfig,
    factory: &F,
    demos: &[Trajectory],
    out: &Path,
    resume: bool,
    observer: &mut dyn Observer,
) -> Result<Trained, TrainError> {
    train_with_extra_keys(cfg, "", factory, demos, out, resume, observer)
}

/// [`train`], with top-level keys of the caller's own (TOML, e.g. the `dgn` binary's
/// `task = "lift"`) written first in the run's `config.toml`. They must not be keys of
/// [`TrainConfig`]; the rest of the file is `cfg.to_toml()`.
pub fn train_with_extra_keys<F: EnvFactory>(
    cfg: &TrainConfig,
    extra_keys: &str,
    factory: &F,
    demos: &[Trajectory],
    out: &Path,
    resume: bool,
    observer: &mut dyn Observer,
) -> Result<Trained, TrainError> {
    cfg.validate().map_err(TrainError::Config)?;
    // The device is probed first, so a missing GPU library fails the run before it writes.
    let learner = cfg.device.device()?.autodiff();
    let cfg = &on_device(cfg, resume, out, observer)?;
    let config_file = config_file_text(cfg, extra_keys)?;
    fs::create_dir_all(out).map_err(io_err(out))?;
    fs::write(out.join("config.toml"), config_file).map_err(io_err(out))?;
    if cfg.algo == Algo::Bc {
        let (actor, summary) = behaviour_cloning(cfg, factory, demos, out, observer)?;
        let (obs_dim, action_dim) = actor.dims();
        let policy = Policy::new(EvalPolicy::Mean(actor), obs_dim, action_dim);
        return Ok(Trained { policy, summary, timings: Timings::default() });
    }
    // `DONE` marks a finished run for sweeps and `ibrl.bc_run`; a (re)started run is not one.
    let _ = fs::remove_file(out.join("DONE"));
    // 1.
    let mut run = Run::start(cfg, factory, demos, (out, &learner), resume, observer)?;
    observer.started(cfg, run.c.step);
    if !run.resumed {
        run.pretrain(observer)?; // 2.
        run.warm_up(observer)?; // 3.
    }
    // 4.
    let (loop_start, first_step) = (Instant::now(), run.c.step);
    loop {
        run.evaluate_if_due(observer)?;
        if run.c.step >= cfg.steps {
            break;
        }
        run.refit_if_due(observer);
        let action = run.act(observer)?;
        let finished = run.step_and_store(&action);
        run.update_if_due();
        if let Some(mut episode) = finished {
            let error = episode.error.take();
            run.log_episode(episode, observer)?;
            if let Some((e, during)) = error {
                // After the row that counts it, so a stopped run's train.csv shows it.
                run.c.env_failures.failed(cfg.max_consecutive_env_failures, e, during, observer)?;
            }
            run.checkpoint_if_due(observer)?;
            if observer.should_stop() {
                return Err(run.stop(observer));
            }
        }
    }
    run.timings.wall = loop_start.elapsed();
    run.timings.steps = run.c.step - first_step;
    let policy = run.policy();
    save_policy(&policy, cfg, out)?;
    fs::write(out.join("DONE"), "").map_err(io_err(out))?;
    let timings = run.timings;
    Ok(Trained { policy, summary: run.summary(), timings })
}

/// The Adam files of the fused learners in a checkpoint (TD3's actor and critic, IQL's Q and V).
const FUSED_ADAM_FILES: [&str; 4] =
    ["critic_adam.bin", "actor_adam.bin", "iql_q_adam.bin", "iql_v_adam.bin"];

/// The config a run trains with on `cfg.device`. The fused learners are hand-written CPU code
/// over host buffers, so on a GPU burn's learner stands in (`td3.learner`, or `iql.learner` for
/// IQL, becomes `"burn"`), with a note to the observer. The run's `config.toml` records the
/// learner that trained, so the run resumes with it on the CPU too. A checkpoint of a fused
/// learner holds its Adam state in the fused learner's own layout, which burn's cannot read: on
/// a GPU it is refused with an error that says to resume on the CPU. BC (`algo = "bc"`, and
/// IBRL's BC pretraining) trains on the CPU whatever the device.
fn on_device(
    cfg: &TrainConfig,
    resume: bool,
    out: &Path,
    observer: &mut dyn Observer,
) -> Result<TrainConfig, TrainError> {
    let mut cfg = cfg.clone();
    if !cfg.device.is_gpu() {
        return Ok(cfg);
    }
    if cfg.algo == Algo::Bc {
        observer.note(&format!(
            "algo = \"bc\" trains on the CPU (--device {} is not used)",
            cfg.device
        ));
        return Ok(cfg);
    }
    let root = out.join("checkpoints");
    let latest = if resume { checkpoint::latest(&root).map_err(ckpt(&root))? } else { None };
    if let Some(checkpoint::Found { dir, .. }) = latest {
        if let Some(f) = FUSED_ADAM_FILES.iter().find(|f| dir.join(f).exists()) {
            let msg = format!(
                "{f}: this checkpoint was trained by a fused learner, which runs on the CPU only \
                 (its Adam state is in the fused learner's own layout, not burn's); resume it \
                 with --device cpu"
            );
            return Err(TrainError::Checkpoint { path: dir, msg });
        }
    }
    let (key, learner) = match cfg.algo {
        Algo::Iql => ("iql.learner", &mut cfg.iql.learner),
        _ => ("td3.learner", &mut cfg.td3.learner),
    };
    if *learner == Learner::Fused {
        *learner = Learner::Burn;
        observer.note(&format!(
            "--device {}: {key} = \"burn\" instead of \"fused\" (the fused learner is CPU code); \
             the run's config.toml records it",
            cfg.device
        ));
    }
    Ok(cfg)
}

/// `config.toml`: the caller's `extra_keys`, then `cfg`.
fn config_file_text(cfg: &TrainConfig, extra_keys: &str) -> Result<String, TrainError> {
    let extra: toml::Table = toml::from_str(extra_keys)
        .map_err(|e| TrainError::Config(format!("extra config keys: {e}")))?;
    let own = toml::Table::try_from(cfg).expect("config serialises");
    if let Some(k) = extra.keys().find(|k| own.contains_key(*k)) {
        return Err(TrainError::Config(format!("extra config key `{k}` is a TrainConfig key")));
    }
    let extra =
        if extra.is_empty() { String::new() } else { toml::to_string(&extra).expect("a table") };
    Ok(extra + &cfg.to_toml())
}

/// Writes the run's newest policy (`policy/`).
fn save_policy(policy: &Policy, cfg: &TrainConfig, out: &Path) -> Result<(), TrainError> {
    let dir = out.join("policy");
    policy.save(&dir, cfg).map_err(|msg| TrainError::Io { path: dir, msg })
}

/// A finished training episode, before it is logged.
struct Finished {
    noise: NoiseUsed,
    success: bool,
    length: usize,
    ret: f64,
    bc_share: Option<f64>,
    /// The step error that ended the episode, and which episode it was.
    error: Option<(EnvError, String)>,
}

/// The episode in progress.
struct Episode {
    obs: Vec<f32>,
    traj: Trajectory,
    ret: f64,
    bc_actions: usize,
    last_source: NoiseUsed,
}

/// The state of a run between steps.
struct Run<'a, F: EnvFactory> {
    cfg: &'a TrainConfig,
    factory: &'a F,
    out: &'a Path,
    env: F::Env,
    eval_envs: Vec<F::Env>,
    agent: Agent,
    exploration: Exploration,
    replay: EpisodeReplay,
    /// The frozen demo buffer (`bc_replay`): RLPD's 50/50 half, RFT's BC batches.
    demo_buf: EpisodeReplay,
    warmup: WarmupPolicy,
    c: Counters,
    resumed: bool,
    episode: Option<Episode>,
    ep_updates: (AgentStats, usize),
    batches: Batches,
    train_csv: CsvLog,
    eval_csv: CsvLog,
    /// IBRL's greedy evaluations, when `ibrl.greedy_eval` is on.
    greedy_csv: Option<CsvLog>,
    tb: Tb,
    /// `diag.csv` and the demo states it probes the actor on (IQL and RFT).
    diag: Option<(DiagLog, Vec<f32>)>,
    evals: Vec<EvalRow>,
    started: Instant,
    wall_before: f64,
    last_ckpt: u64,
    timings: Timings,
}

impl<'a, F: EnvFactory> Run<'a, F> {
    /// Builds the method's agent and exploration (and IBRL's BC policy), or restores them.
    /// `learner` is the autodiff device the agent trains on; the nets are initialised on the
    /// host (so a seed gives the same nets on every device) and moved there.
    fn start(
        cfg: &'a TrainConfig,
        factory: &'a F,
        demos: &[Trajectory],
        (out, learner): (&'a Path, &Device),
        resume: bool,
        observer: &mut dyn Observer,
    ) -> Result<Self, TrainError> {
        let env = factory.make().map_err(TrainError::Env)?;
        let (obs_dim, action_dim) = (env.obs_dim(), env.action_dim());
        check_demo_dims(demos, obs_dim, action_dim)?;
        let rl_demos = &demos[..cfg.demos.num.min(demos.len())];
        let nets = cfg.nets(obs_dim, action_dim);
        let device = crate::device::host_device().autodiff();
        let bc_policy = match cfg.algo {
            Algo::Ibrl => Some(ibrl_bc_policy(cfg, factory, demos, out, &nets, observer)?),
            _ => None,
        };
        let init_seed = stream_seed(cfg.seed, Stream::Init, 0);
        let (mut agent, mut exploration) = with_burn_rng(&device, init_seed, || {
            build_method(cfg, &nets, rl_demos, bc_policy, &device)
        });
        let demo_buf = demo_buffer(cfg, rl_demos)?;
        let ckpt_root = out.join("checkpoints");
        let found =
            if resume { checkpoint::latest(&ckpt_root).map_err(ckpt(&ckpt_root))? } else { None };
        let latest = found.map(|f| {
            for n in &f.notes {
                observer.note(n);
            }
            f.dir
        });
        if latest.is_none() {
            // A checkpoint loads straight onto the learner's device; fresh nets move there.
            agent = agent.moved(&nets, learner).map_err(TrainError::Config)?;
        }
        let (c, replay) = match &latest {
            Some(dir) => {
                let c = checkpoint::read_counters(dir).map_err(ckpt(dir))?;
                let replay = checkpoint::restore(
                    dir,
                    &mut agent,
                    &mut exploration,
                    &nets,
                    cfg.replay.clone(),
                    learner,
                )
                .map_err(ckpt(dir))?;
                (c, replay)
            }
            None => {
                let mut replay = EpisodeReplay::new(cfg.replay.clone());
                for d in demo_buf.iter() {
                    replay.add(d.clone());
                }
                (fresh_counters(cfg), replay)
            }
        };
        // A fresh run's START at 0 hides an older run's events in `out`, as its CSVs are
        // rewritten; a resumed one's hides what the killed run logged past the checkpoint.
        let mut tb = Tb::create(out, c.step)?;
        let train_csv =
            CsvLog::open(&out.join("train.csv"), TRAIN_CSV_HEADER, c.train_rows, "train", &mut tb)?;
        let eval_csv =
            CsvLog::open(&out.join("eval.csv"), EVAL_CSV_HEADER, c.eval_rows, "eval", &mut tb)?;
        let greedy_csv = if cfg.algo == Algo::Ibrl && cfg.ibrl.greedy_eval {
            let path = out.join("eval_greedy.csv");
            Some(CsvLog::open(&path, EVAL_CSV_HEADER, c.eval_rows, "eval_greedy", &mut tb)?)
        } else {
            None
        };
        let pretrained = matches!(cfg.algo, Algo::Rft | Algo::Iql);
        if latest.is_some() && pretrained && out.join("pretrain.csv").is_file() {
            // Pretraining is not redone, but its gradient steps may lie past the START.
            let path = out.join("pretrain.csv");
            let text = fs::read_to_string(&path).map_err(io_err(&path))?;
            let cols = TbColumns::new("pretrain", EVAL_CSV_HEADER);
            tb.rows_since(&cols, text.lines().skip(1))?;
        }
        let diag = match pretrained {
            true => {
                let path = out.join("diag.csv");
                let log = DiagLog::open(&path, latest.is_none()).map_err(io_err(&path))?;
                let probe = demo_buf.iter().flat_map(|d| d.obs.iter().copied()).collect();
                Some((log, probe))
            }
            false => None,
        };
        Ok(Run {
            cfg,
            factory,
            out,
            env,
            eval_envs: Vec::new(),
            agent,
            exploration,
            replay,
            warmup: WarmupPolicy::Uniform,
            demo_buf,
            resumed: latest.is_some(),
            episode: None,
            ep_updates: (AgentStats::default(), 0),
            batches: Batches::default(),
            evals: eval_csv.rows.clone(),
            train_csv,
            eval_csv,
            greedy_csv,
            tb,
            diag,
            started: Instant::now(),
            wall_before: c.wall_s,
            last_ckpt: c.step,
            timings: Timings::default(),
            c,
        })
    }

    /// 2. The method's pretraining, and the warm-up policy it leaves.
    fn pretrain(&mut self, observer: &mut dyn Observer) -> Result<(), TrainError> {
        let cfg = self.cfg;
        match &mut self.agent {
            Agent::Rft(r) => {
                let (epochs, len) = (cfg.rft.pretrain_epochs, cfg.rft.pretrain_epoch_len);
                let path = self.out.join("pretrain.csv");
                let mut log = CsvLog::open(&path, EVAL_CSV_HEADER, 0, "pretrain", &mut self.tb)?;
                for epoch in 0..epochs {
                    for k in 0..len {
                        let step = (epoch * len + k) as u64;
                        let b = self.demo_buf.sample(
                            &mut stream_rng(cfg.seed, Stream::Pretrain, step),
                            r.td3.cfg.batch_size,
                        );
                        r.pretrain_step(&b);
                        if k % 500 == 499 {
                            observer.pretrain("rft", epoch * len + k + 1, epochs * len);
                            stop_if_asked(observer)?;
                        }
                    }
                    let policy = EvalPolicy::Mean(r.td3.actor_eval().clone());
                    let step = ((epoch + 1) * len) as u64;
                    let row = eval_round(
                        cfg,
                        self.factory,
                        &mut self.eval_envs,
                        &policy,
                        epoch as u64,
                        step,
                    )?;
                    log.append(&eval_csv(&row), &mut self.tb)?;
                    observer.pretrain_eval("rft", &row);
                }
                if cfg.rft.reference == RftReference::Pretrained {
                    r.set_reference_to_actor();
                }
                self.warmup = WarmupPolicy::Policy(EvalPolicy::Mean(r.td3.actor_eval().clone()));
            }
            Agent::Iql(q) => {
                let (n, every) = (cfg.iql.offline_updates, cfg.iql.offline_eval_every);
                let path = self.out.join("pretrain.csv");
                // The file exists when an offline evaluation is due, as RFT's always does.
                let mut log = match every > 0 && n >= every {
                    true => {
                        Some(CsvLog::open(&path, EVAL_CSV_HEADER, 0, "pretrain", &mut self.tb)?)
                    }
                    false => None,
                };
                let (diag, probe) = self.diag.as_mut().expect("IQL logs diag.csv");
                let diag_path = diag.path().to_path_buf();
                let mut diag_rows = |k: usize, q: &IqlAgent, s: Option<&IqlStats>| {
                    let v = iql_values(q, probe, s);
                    diag.rows("offline", k as u64, 0, &v).map_err(io_err(&diag_path))
                };
                diag_rows(0, q, None)?;
                for k in 0..n {
                    let mut rng = stream_rng(cfg.seed, Stream::Pretrain, k as u64);
                    let b = self.replay.sample(&mut rng, q.cfg.batch_size);
                    let s = q.update(&b, &mut rng);
                    if k % 500 == 499 {
                        observer.pretrain("iql", k + 1, n);
                        stop_if_asked(observer)?;
                        diag_rows(k + 1, q, Some(&s))?;
                    }
                    if let Some(log) = log.as_mut().filter(|_| (k + 1) % every == 0) {
                        // `train_iql.py:540-545`: the mean action, after each offline epoch.
                        let policy = EvalPolicy::GaussianMean(q.policy());
                        let (round, step) = (((k + 1) / every - 1) as u64, (k + 1) as u64);
                        let row = eval_round(
                            cfg,
                            self.factory,
                            &mut self.eval_envs,
                            &policy,
                            round,
                            step,
                        )?;
                        log.append(&eval_csv(&row), &mut self.tb)?;
                        observer.pretrain_eval("iql", &row);
                    }
                }
            }
            Agent::Td3(_) => {
                if let Exploration::Ibrl { choice, .. } = &self.exploration {
                    self.warmup = WarmupPolicy::Policy(EvalPolicy::Mean(choice.bc.clone()));
                }
            }
        }
        Ok(())
    }

    /// 3. Warm-up episodes into the replay (skipped when resuming: checkpoints come later).
    fn warm_up(&mut self, observer: &mut dyn Observer) -> Result<(), TrainError> {
        let (n, bound) = (self.cfg.warmup_episodes, self.cfg.max_consecutive_env_failures);
        for k in 0..n {
            let f = &mut self.c.env_failures;
            let (traj, error) = warmup_episode(
                &mut self.env,
                &self.warmup,
                (self.cfg.seed, k as u64),
                self.cfg.horizon,
                |e| {
                    f.failed_resets += 1;
                    f.failed(bound, e, format!("the reset of warm-up episode {k}"), observer)
                },
            )?;
            if !traj.is_empty() {
                self.replay.add(traj);
            }
            match error {
                Some(e) => {
                    f.unstable_episodes += 1;
                    f.failed(bound, e, format!("warm-up episode {k}"), observer)?;
                }
                None => f.streak = 0,
            }
            observer.warmup(k + 1, n);
            stop_if_asked(observer)?;
        }
        Ok(())
    }

    /// Evaluates at step 0, every `eval_every` steps and at the end (once per step).
    fn evaluate_if_due(&mut self, observer: &mut dyn Observer) -> Result<(), TrainError> {
        let every = self.cfg.eval_every;
        if !self.c.step.is_multiple_of(every) || self.c.eval_rows != self.c.step / every {
            return Ok(());
        }
        let t0 = Instant::now();
        let policy = self.agent.eval_policy(&self.exploration);
        let round = self.c.step / every;
        let row =
            eval_round(self.cfg, self.factory, &mut self.eval_envs, &policy, round, self.c.step)?;
        if let (Some(log), EvalPolicy::Ibrl { choice, .. }) = (&mut self.greedy_csv, &policy) {
            let mut greedy = policy.clone();
            if let EvalPolicy::Ibrl { choice: c, .. } = &mut greedy {
                *c = IbrlChoice { greedy: true, ..choice.clone() };
            }
            let (envs, step) = (&mut self.eval_envs, self.c.step);
            let g = eval_round(self.cfg, self.factory, envs, &greedy, round, step)?;
            log.append(&eval_csv(&g), &mut self.tb)?;
        }
        self.eval_csv.append(&eval_csv(&row), &mut self.tb)?;
        self.c.eval_rows += 1;
        observer.eval(&row);
        let seeds = crate::rollout::eval_seeds(round, self.cfg.eval_episodes);
        observer.eval_policy(self.c.step, &self.policy(), &seeds);
        self.evals.push(row);
        self.timings.evaluation += t0.elapsed();
        Ok(())
    }

    fn refit_if_due(&mut self, observer: &mut dyn Observer) {
        let (seed, k) = (self.cfg.seed, self.c.refits);
        let mut rng = stream_rng(seed, Stream::Refit, k);
        // Dropout masks come from burn's device RNG, seeded per refit.
        let dropout_seed = stream_seed(seed, Stream::Refit, k) ^ 0x5EED;
        let t0 = Instant::now();
        let refit = self.exploration.maybe_refit(&self.agent, self.c.step, &mut rng, dropout_seed);
        self.timings.dgn += t0.elapsed();
        if let Some(stats) = refit {
            self.c.refits += 1;
            observer.refit(self.c.step, &stats);
            self.c.last_refit = Some(stats);
        }
    }

    /// Eq. 1 / 3: the exploration action at the current state, after starting an episode if
    /// none is in progress. `Err`: resets failed `max_consecutive_env_failures` times in a row.
    fn act(&mut self, observer: &mut dyn Observer) -> Result<Vec<f32>, TrainError> {
        let seed = self.cfg.seed;
        if self.episode.is_none() {
            let t0 = Instant::now();
            let (k, bound) = (self.c.episode, self.cfg.max_consecutive_env_failures);
            let f = &mut self.c.env_failures;
            let obs =
                reset_retrying(&mut self.env, stream_seed(seed, Stream::TrainEpisode, k), |e| {
                    f.failed_resets += 1;
                    f.failed(bound, e, format!("the reset of training episode {k}"), observer)
                })?;
            let traj = Trajectory::new(obs.len(), self.env.action_dim());
            self.episode = Some(Episode {
                obs,
                traj,
                ret: 0.0,
                bc_actions: 0,
                last_source: NoiseUsed::Gaussian,
            });
            self.timings.env += t0.elapsed();
        }
        let ep = self.episode.as_mut().expect("an episode in progress");
        let mut rng = stream_rng(seed, Stream::Exploration, self.c.step);
        let t0 = Instant::now();
        let (a, source) = self.exploration.act(&mut self.agent, &ep.obs, &self.c.shutoff, &mut rng);
        self.timings.acting += t0.elapsed();
        ep.bc_actions += (source == NoiseUsed::IbrlBc) as usize;
        ep.last_source = source;
        Ok(a)
    }

    /// Steps the env; a finished episode goes into the replay (before this step's update, as
    /// in the official loop). A failed step counts as an env step but yields no transition; it
    /// ends the episode, whose earlier transitions are kept.
    fn step_and_store(&mut self, action: &[f32]) -> Option<Finished> {
        let ep = self.episode.as_mut().expect("an episode in progress");
        self.c.step += 1;
        let t0 = Instant::now();
        let stepped = self.env.step(action);
        self.timings.env += t0.elapsed();
        let error = match stepped {
            Ok(s) => {
                ep.traj.push(&ep.obs, action, s.reward);
                ep.traj.success |= s.success;
                ep.ret += s.reward as f64;
                ep.obs = s.obs;
                if !(s.terminated || s.truncated || ep.traj.len() >= self.cfg.horizon) {
                    return None;
                }
                None
            }
            Err(e) => Some((e, format!("training episode {}", self.c.episode))),
        };
        let ep = self.episode.take().expect("an episode in progress");
        let (success, length) = (ep.traj.success, ep.traj.len() + error.is_some() as usize);
        if !ep.traj.is_empty() {
            let t0 = Instant::now();
            self.replay.add(ep.traj);
            self.timings.replay += t0.elapsed();
        }
        self.c.shutoff.record(success);
        match error {
            Some(_) => self.c.env_failures.unstable_episodes += 1,
            None => self.c.env_failures.streak = 0,
        }
        let ibrl = matches!(self.exploration, Exploration::Ibrl { .. });
        let bc_share = ibrl.then(|| ep.bc_actions as f64 / length.max(1) as f64);
        Some(Finished { noise: ep.last_source, success, length, ret: ep.ret, bc_share, error })
    }

    /// One update call every `update_every` env steps.
    fn update_if_due(&mut self) {
        let every = match &self.agent {
            Agent::Iql(q) => q.cfg.update_every,
            a => a.td3().expect("TD3").cfg.update_every,
        };
        if !self.c.step.is_multiple_of(every) {
            return;
        }
        let t0 = Instant::now();
        let mut rng = stream_rng(self.cfg.seed, Stream::Update, self.c.updates);
        let s = self.agent.update(&self.replay, &self.demo_buf, &mut rng, &mut self.batches);
        if let Some((log, probe)) = self.diag.as_mut().filter(|_| online_due(self.c.updates)) {
            let values = match (&self.agent, s.diag) {
                (Agent::Iql(q), UpdateDiag::Iql(st)) => iql_values(q, probe, Some(&st)),
                (Agent::Rft(r), UpdateDiag::Rft { bc_mse }) => rft_update_stats(
                    s.rft_ratio.unwrap_or(0.0),
                    bc_mse,
                    r.cfg.bc_coef,
                    s.update.actor_loss,
                ),
                _ => Vec::new(),
            };
            // A diagnostic that cannot be written stops nothing: the run is what matters.
            if let Err(e) = log.rows("online", self.c.updates, self.c.step, &values) {
                eprintln!("warning: {}: {e}; diag.csv stops here", log.path().display());
                self.diag = None;
            }
        }
        self.c.updates += 1;
        let (sum, n) = &mut self.ep_updates;
        sum.update.critic_loss += s.update.critic_loss;
        sum.update.actor_loss += s.update.actor_loss;
        sum.update.q_mean += s.update.q_mean;
        sum.rft_ratio = s.rft_ratio.map(|r| r + sum.rft_ratio.unwrap_or(0.0));
        sum.v_loss = s.v_loss.map(|v| v + sum.v_loss.unwrap_or(0.0));
        *n += 1;
        self.timings.learner += t0.elapsed();
    }

    fn log_episode(&mut self, f: Finished, observer: &mut dyn Observer) -> Result<(), TrainError> {
        let t0 = Instant::now();
        let (sum, n) = std::mem::take(&mut self.ep_updates);
        let updates = (n > 0).then(|| {
            let k = n as f64;
            AgentStats {
                update: UpdateStats {
                    critic_loss: sum.update.critic_loss / k,
                    actor_loss: sum.update.actor_loss / k,
                    q_mean: sum.update.q_mean / k,
                },
                rft_ratio: sum.rft_ratio.map(|r| r / k),
                v_loss: sum.v_loss.map(|v| v / k),
                diag: UpdateDiag::None,
            }
        });
        let row = EpisodeRow {
            episode: self.c.episode,
            step: self.c.step,
            length: f.length,
            ret: f.ret,
            success: f.success,
            noise: f.noise,
            recent_success: self.c.shutoff.rate(),
            updates,
            refit: self.c.last_refit,
            bc_share: f.bc_share,
            env_failures: self.c.env_failures,
            wall_s: self.wall(),
        };
        self.c.episode += 1;
        self.train_csv.append(&row.csv(), &mut self.tb)?;
        self.c.train_rows += 1;
        observer.episode(&row);
        self.timings.logging += t0.elapsed();
        Ok(())
    }

    /// Checkpoints at episode ends, so no env state needs saving.
    fn checkpoint_if_due(&mut self, observer: &mut dyn Observer) -> Result<(), TrainError> {
        if self.c.step - self.last_ckpt < self.cfg.checkpoint_every && self.c.step < self.cfg.steps
        {
            return Ok(());
        }
        self.checkpoint(observer)
    }

    fn checkpoint(&mut self, observer: &mut dyn Observer) -> Result<(), TrainError> {
        let t0 = Instant::now();
        self.c.wall_s = self.wall();
        let root = self.out.join("checkpoints");
        let dir = checkpoint::save(&root, &self.agent, &self.exploration, &self.replay, &self.c)
            .map_err(ckpt(&root))?;
        save_policy(&self.policy(), self.cfg, self.out)?;
        observer.checkpoint(self.c.step, &dir);
        self.last_ckpt = self.c.step;
        self.timings.checkpoint += t0.elapsed();
        Ok(())
    }

    /// Stops at this episode's end, asked to: a checkpoint here (unless one was just written)
    /// so that a resume goes on from this step.
    fn stop(&mut self, observer: &mut dyn Observer) -> TrainError {
        let step = self.c.step;
        if self.last_ckpt != step {
            if let Err(e) = self.checkpoint(observer) {
                return e;
            }
        }
        TrainError::Stopped { step, checkpointed: true }
    }

    /// The agent's deterministic policy (see [`Policy`]).
    fn policy(&self) -> Policy {
        let eval = self.agent.eval_policy(&self.exploration);
        Policy::new(eval, self.env.obs_dim(), self.env.action_dim())
    }

    fn wall(&self) -> f64 {
        self.wall_before + self.started.elapsed().as_secs_f64()
    }

    fn summary(self) -> Summary {
        Summary { evals: self.evals, episodes: self.c.episode, steps: self.c.step }
    }
}

/// One evaluation round of `cfg.eval_episodes` episodes.
fn eval_round<F: EnvFactory>(
    cfg: &TrainConfig,
    factory: &F,
    envs: &mut Vec<F::Env>,
    policy: &EvalPolicy,
    round: u64,
    step: u64,
) -> Result<EvalRow, TrainError> {
    let settings = EvalSettings {
        workers: crate::threads(cfg.threads),
        episodes: cfg.eval_episodes,
        horizon: cfg.horizon,
        max_env_failures: cfg.max_consecutive_env_failures,
    };
    evaluate(factory, envs, policy, &settings, (cfg.seed, round, step))
}

/// The counters of a run that has not taken a step.
fn fresh_counters(cfg: &TrainConfig) -> Counters {
    Counters {
        format: checkpoint::FORMAT,
        step: 0,
        episode: 0,
        updates: 0,
        refits: 0,
        shutoff: ShutOff::new(&cfg.dgn),
        last_refit: None,
        wall_s: 0.0,
        train_rows: 0,
        eval_rows: 0,
        env_failures: EnvFailures::default(),
    }
}

/// The agent and exploration of `cfg.algo` (burn's RNG, seeded by the caller, initialises them).
fn build_method(
    cfg: &TrainConfig,
    nets: &NetsConfig,
    demos: &[Trajectory],
    bc_policy: Option<Actor>,
    device: &Device,
) -> (Agent, Exploration) {
    let gaussian = Exploration::Gaussian { std: cfg.exploration_std };
    match cfg.algo {
        Algo::Rlpd => (Agent::Td3(Td3Agent::new(cfg.td3.clone(), nets, device)), gaussian),
        Algo::Dgn => {
            let agent = Td3Agent::new(cfg.td3.clone(), nets, device);
            let dgn =
                DataGuidedNoise::new(cfg.dgn.clone(), &nets.cov, &nets.global_cov, demos, device);
            (Agent::Td3(agent), Exploration::Dgn(Box::new(dgn)))
        }
        Algo::Ibrl => {
            let mut agent = Td3Agent::new(cfg.td3.clone(), nets, device);
            let choice = IbrlChoice::new(bc_policy.expect("IBRL's BC policy"), &cfg.ibrl);
            agent.bootstrap = Bootstrap::Ibrl(choice.clone());
            (Agent::Td3(agent), Exploration::Ibrl { choice, std: cfg.exploration_std })
        }
        Algo::Rft => {
            let agent = Td3Agent::new(cfg.td3.clone(), nets, device);
            (Agent::Rft(Rft::new(agent, cfg.rft.clone())), gaussian)
        }
        Algo::Iql => {
            let (obs_dim, action_dim) = (nets.actor.obs_dim, nets.actor.action_dim);
            let agent =
                IqlAgent::new(cfg.iql.clone(), obs_dim, action_dim, nets.actor.hidden, device);
            (Agent::Iql(agent), Exploration::Policy)
        }
        Algo::Bc => unreachable!("BC runs without the env-step loop"),
    }
}

fn check_demo_dims(
    demos: &[Trajectory],
    obs_dim: usize,
    action_dim: usize,
) -> Result<(), TrainError> {
    if let Some(d) = demos.iter().find(|d| (d.obs_dim, d.action_dim) != (obs_dim, action_dim)) {
        return Err(TrainError::Demos(format!(
            "demo state/action dims ({}, {}) differ from the env's ({obs_dim}, {action_dim})",
            d.obs_dim, d.action_dim
        )));
    }
    Ok(())
}

/// The frozen demo buffer: each demo as [`DemoCut`] says (by default cut at its first reward,
/// `rl/replay.py:247-249`).
fn demo_buffer(cfg: &TrainConfig, demos: &[Trajectory]) -> Result<EpisodeReplay, TrainError> {
    let mut buf = EpisodeReplay::new(cfg.replay.clone());
    for (k, d) in demos.iter().enumerate() {
        let kept = match cfg.demos.cut {
            DemoCut::Whole => d.clone(),
            DemoCut::FirstReward => d.truncated_at_first_reward().ok_or_else(|| {
                TrainError::Demos(format!(
                    "demo {k} has no step with reward ≥ 1; with demos.cut = \"first_reward\" (the \
                     default, for sparse 0/1 success rewards) each demo is cut right after its \
                     first such step (rl/replay.py:247-249). For dense or other rewards set \
                     demos.cut = \"whole\" to keep every demo as recorded"
                ))
            })?,
        };
        buf.add(kept);
    }
    Ok(buf)
}

fn ckpt(path: &Path) -> impl Fn(String) -> TrainError + '_ {
    move |msg| TrainError::Checkpoint { path: path.to_path_buf(), msg }
}

// ---- behaviour cloning -------------------------------------------------------------------------

/// The BC file of a finished BC run directory, by [`BcSelect`].
fn bc_file(dir: &Path, select: BcSelect) -> PathBuf {
    dir.join(match select {
        BcSelect::Best => "bc_best.bpk",
        BcSelect::Last => "bc_last.bpk",
    })
}

/// Trains BC on the first `bc.num_demos` demos (`demos.num` if 0) into `out`: `eval.csv` (its
/// `step` counts gradient steps), `bc_best.bpk`, `bc_last.bpk`, then `DONE`. Deterministic, so
/// an interrupted BC run simply starts over. Returns the selected policy.
fn behaviour_cloning<F: EnvFactory>(
    cfg: &TrainConfig,
    factory: &F,
    demos: &[Trajectory],
    out: &Path,
    observer: &mut dyn Observer,
) -> Result<(Actor, Summary), TrainError> {
    let bc = &cfg.bc;
    let want = if bc.num_demos > 0 { bc.num_demos } else { cfg.demos.num };
    if demos.len() < want {
        return Err(TrainError::Demos(format!(
            "bc.num_demos = {want} but only {} demos were given",
            demos.len()
        )));
    }
    let env = factory.make().map_err(TrainError::Env)?;
    check_demo_dims(demos, env.obs_dim(), env.action_dim())?;
    let nets = cfg.nets(env.obs_dim(), env.action_dim());
    let pairs = DemoPairs::new(&demos[..want]);
    let device = Device::flex().autodiff();
    let plain = device.clone().inner();
    let mut learner = with_burn_rng(&device, stream_seed(cfg.seed, Stream::Init, 1), || {
        BcLearner::new(bc, nets.bc.actor_config().init(&device), cfg.td3.learner)
    });
    fs::create_dir_all(out).map_err(io_err(out))?;
    let _ = fs::remove_file(out.join("DONE"));
    // BC always starts over, so its START at 0 hides an interrupted attempt's events.
    let mut tb = Tb::create(out, 0)?;
    let mut log = CsvLog::open(&out.join("eval.csv"), EVAL_CSV_HEADER, 0, "bc", &mut tb)?;
    let (mut envs, mut evals) = (Vec::new(), Vec::new());
    let (mut obs, mut act) = (Vec::new(), Vec::new());
    let mut best = f64::NEG_INFINITY;
    let total = bc.epochs * bc.epoch_len;
    for epoch in 0..bc.epochs {
        for k in 0..bc.epoch_len {
            let step = epoch * bc.epoch_len + k;
            let mut rng = stream_rng(cfg.seed, Stream::Pretrain, step as u64);
            pairs.sample(&mut rng, bc.batch_size, &mut obs, &mut act);
            learner.step(bc, &obs, &act, bc.batch_size, &mut rng);
            if step % 500 == 499 {
                observer.pretrain("bc", step + 1, total);
                stop_if_asked(observer)?;
            }
        }
        let policy = learner.policy(&plain);
        let settings = EvalSettings {
            workers: crate::threads(cfg.threads),
            episodes: bc.eval_episodes,
            horizon: bc.eval_horizon,
            max_env_failures: cfg.max_consecutive_env_failures,
        };
        let step = ((epoch + 1) * bc.epoch_len) as u64;
        let mean = EvalPolicy::Mean(policy.clone());
        let row = evaluate(factory, &mut envs, &mean, &settings, (cfg.seed, epoch as u64, step))?;
        log.append(&eval_csv(&row), &mut tb)?;
        observer.pretrain_eval("bc", &row);
        let save = |file: &Path| {
            policy
                .clone()
                .save_file(file)
                .map_err(|e| TrainError::Io { path: file.to_path_buf(), msg: e.to_string() })
        };
        if row.success_rate > best {
            best = row.success_rate;
            save(&bc_file(out, BcSelect::Best))?;
        }
        save(&bc_file(out, BcSelect::Last))?;
        evals.push(row);
    }
    let chosen = load_bc(out, cfg, &nets, &plain)?;
    let (obs_dim, action_dim) = chosen.dims();
    save_policy(&Policy::new(EvalPolicy::Mean(chosen.clone()), obs_dim, action_dim), cfg, out)?;
    fs::write(out.join("DONE"), "").map_err(io_err(out))?;
    Ok((chosen, Summary { evals, episodes: 0, steps: total as u64 }))
}

fn load_bc(
    dir: &Path,
    cfg: &TrainConfig,
    nets: &NetsConfig,
    plain: &Device,
) -> Result<Actor, TrainError> {
    let file = bc_file(dir, cfg.bc.select);
    let err = |msg: String| TrainError::Io { path: file.clone(), msg };
    let record = ModuleRecord::load(&file).map_err(|e| err(e.to_string()))?;
    nets.bc
        .actor_config()
        .init(plain)
        .try_load_record(record)
        .map_err(|e| err(format!("{e} (a BC policy for other state/action dims or widths?)")))
}

/// IBRL's frozen BC policy: from `ibrl.bc_run`, or this run's `bc/` (trained first if absent).
fn ibrl_bc_policy<F: EnvFactory>(
    cfg: &TrainConfig,
    factory: &F,
    demos: &[Trajectory],
    out: &Path,
    nets: &NetsConfig,
    observer: &mut dyn Observer,
) -> Result<Actor, TrainError> {
    let plain = Device::flex();
    if !cfg.ibrl.bc_run.is_empty() {
        let dir = Path::new(&cfg.ibrl.bc_run);
        if !dir.join("DONE").is_file() {
            return Err(TrainError::Config(format!(
                "ibrl.bc_run = {:?} is not a finished `dgn train --algo bc` run (no DONE file)",
                cfg.ibrl.bc_run
            )));
        }
        return load_bc(dir, cfg, nets, &plain);
    }
    let dir = out.join("bc");
    if dir.join("DONE").is_file() {
        return load_bc(&dir, cfg, nets, &plain);
    }
    behaviour_cloning(cfg, factory, demos, &dir, observer).map(|(p, _)| p)
}

// ---- logs ---------------------------------------------------------------------------------------

/// Older CSV layouts that a resumed run rewrites to the current one: `(header, older header,
/// the older row in the current layout)`. Fields the older run did not log stay empty.
#[allow(clippy::type_complexity)]
const CSV_UPGRADES: [(&str, &str, fn(&str) -> String); 2] = [
    (TRAIN_CSV_HEADER, TRAIN_CSV_HEADER_V2, train_row_from_v2),
    (EVAL_CSV_HEADER, EVAL_CSV_HEADER_V2, eval_row_from_v2),
];

/// Empty `unstable_episodes,failed_resets` before the last field (`wall_s`).
fn train_row_from_v2(line: &str) -> String {
    match line.rsplit_once(',') {
        Some((head, wall)) => format!("{head},,,{wall}"),
        None => line.to_string(),
    }
}

fn eval_row_from_v2(line: &str) -> String {
    format!("{line},")
}

/// An append-only CSV whose rows beyond a checkpoint are dropped on resume; each row also goes
/// to the run's events file.
struct CsvLog {
    path: PathBuf,
    file: BufWriter<File>,
    rows: Vec<EvalRow>,
    tb: TbColumns,
}

impl CsvLog {
    /// Opens `path` keeping its first `keep_rows` rows; those at or past `tb`'s START step are
    /// written to `tb` again (under `prefix`), since the START hides their first copies.
    fn open(
        path: &Path,
        header: &str,
        keep_rows: u64,
        prefix: &'static str,
        tb: &mut Tb,
    ) -> Result<CsvLog, TrainError> {
        let mut lines = vec![header.to_string()];
        if keep_rows > 0 {
            let f = File::open(path).map_err(io_err(path))?;
            let old: Vec<String> =
                BufReader::new(f).lines().collect::<Result<_, _>>().map_err(io_err(path))?;
            let found = old.first().map(String::as_str);
            let upgrade = CSV_UPGRADES
                .iter()
                .find(|(new, older, _)| *new == header && found == Some(*older))
                .map(|u| u.2);
            if (found != Some(header) && upgrade.is_none()) || old.len() < keep_rows as usize + 1 {
                return Err(TrainError::Io {
                    path: path.to_path_buf(),
                    msg: format!("expected header {header:?} and ≥ {keep_rows} rows to resume"),
                });
            }
            let kept = old[1..=keep_rows as usize].iter();
            lines.extend(kept.map(|l| upgrade.map_or_else(|| l.clone(), |u| u(l))));
        }
        let tmp = path.with_extension("csv.tmp");
        fs::write(&tmp, lines.join("\n") + "\n").map_err(io_err(&tmp))?;
        fs::rename(&tmp, path).map_err(io_err(path))?;
        let rows = if header == EVAL_CSV_HEADER {
            lines[1..].iter().filter_map(|l| parse_eval_row(l)).collect()
        } else {
            Vec::new()
        };
        let cols = TbColumns::new(prefix, header);
        tb.rows_since(&cols, lines[1..].iter().map(String::as_str))?;
        let file = OpenOptions::new().append(true).open(path).map_err(io_err(path))?;
        Ok(CsvLog { path: path.to_path_buf(), file: BufWriter::new(file), rows, tb: cols })
    }

    fn append(&mut self, line: &str, tb: &mut Tb) -> Result<(), TrainError> {
        let f = &mut self.file;
        writeln!(f, "{line}").and_then(|_| f.flush()).map_err(io_err(&self.path))?;
        tb.row(&self.tb, line)?;
        tb.flush()
    }
}

/// Which columns of a CSV go to TensorBoard, and under which tags.
struct TbColumns {
    step: usize,
    /// `(column index, tag)`.
    tags: Vec<(usize, String)>,
}

impl TbColumns {
    /// [`TB_TRAIN_COLUMNS`] of `train.csv`, or [`TB_EVAL_COLUMNS`] of an evaluation CSV.
    fn new(prefix: &str, header: &str) -> TbColumns {
        let names: Vec<&str> = header.split(',').collect();
        let wanted: &[&str] =
            if header == TRAIN_CSV_HEADER { &TB_TRAIN_COLUMNS } else { &TB_EVAL_COLUMNS };
        let index = |c: &str| names.iter().position(|n| *n == c).expect("a column of the header");
        let tags = wanted.iter().map(|c| (index(c), format!("{prefix}/{c}"))).collect();
        TbColumns { step: index("step"), tags }
    }
}

/// A run's events file ([`crate::tensorboard`]), which begins with a `SessionLog.START`.
struct Tb {
    w: EventWriter,
    /// The START's step: TensorBoard hides the run's earlier events from this step on.
    start: u64,
}

impl Tb {
    fn create(dir: &Path, start: u64) -> Result<Tb, TrainError> {
        let mut w = EventWriter::create(dir).map_err(io_err(dir))?;
        w.session_start(start).map_err(io_err(w.path()))?;
        let mut tb = Tb { w, start };
        tb.flush()?;
        Ok(tb)
    }

    /// The numeric fields of a CSV row at its step; empty fields write nothing.
    fn row(&mut self, cols: &TbColumns, line: &str) -> Result<(), TrainError> {
        let fields: Vec<&str> = line.split(',').collect();
        let Some(step) = fields.get(cols.step).and_then(|s| s.parse::<u64>().ok()) else {
            return Ok(());
        };
        for (k, tag) in &cols.tags {
            if let Some(v) = fields.get(*k).and_then(|f| f.parse::<f64>().ok()) {
                self.w.scalar(tag, step, v as f32).map_err(io_err(self.w.path()))?;
            }
        }
        Ok(())
    }

    /// Writes the rows (kept from before the START) at or past the START's step again.
    fn rows_since<'l>(
        &mut self,
        cols: &TbColumns,
        lines: impl Iterator<Item = &'l str>,
    ) -> Result<(), TrainError> {
        for line in lines {
            let step = line.split(',').nth(cols.step).and_then(|s| s.parse::<u64>().ok());
            if step.is_some_and(|s| s >= self.start) {
                self.row(cols, line)?;
            }
        }
        self.flush()
    }

    fn flush(&mut self) -> Result<(), TrainError> {
        self.w.flush().map_err(io_err(self.w.path()))
    }
}

/// Parses an `eval.csv` row.
fn parse_eval_row(line: &str) -> Option<EvalRow> {
    let f: Vec<&str> = line.split(',').collect();
    Some(EvalRow {
        step: f.first()?.parse().ok()?,
        success_rate: f.get(1)?.parse().ok()?,
        mean_return: f.get(2)?.parse().ok()?,
        episodes: f.get(3)?.parse().ok()?,
        mean_length: f.get(4)?.parse().ok()?,
        // Empty in rows upgraded from before the column.
        env_errors: f.get(5).and_then(|e| e.parse().ok()).unwrap_or(0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Compute;

    #[derive(Default)]
    struct Notes(Vec<String>);
    impl Observer for Notes {
        fn note(&mut self, msg: &str) {
            self.0.push(msg.to_string());
        }
    }

    fn scratch(tag: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("dgn-core-on-device-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    /// On the CPU nothing changes; on a GPU burn's learner replaces the fused one (with a
    /// note), in the section the method trains with; BC stays as it is.
    #[test]
    fn a_gpu_run_trains_with_burns_learner() {
        let out = scratch("fresh");
        let cpu = TrainConfig::dgn();
        assert_eq!(on_device(&cpu, false, &out, &mut Notes::default()).unwrap(), cpu);
        let mut notes = Notes::default();
        let gpu =
            on_device(&cpu.clone().device(Compute::Cuda(0)), false, &out, &mut notes).unwrap();
        assert_eq!((gpu.td3.learner, gpu.iql.learner), (Learner::Burn, Learner::Fused));
        assert!(notes.0[0].contains("td3.learner = \"burn\""), "{:?}", notes.0);
        let iql = TrainConfig::iql().device(Compute::Cuda(1));
        let gpu = on_device(&iql, false, &out, &mut Notes::default()).unwrap();
        assert_eq!((gpu.td3.learner, gpu.iql.learner), (Learner::Fused, Learner::Burn));
        let mut notes = Notes::default();
        let bc = TrainConfig::bc().device(Compute::Cuda(0));
        assert_eq!(on_device(&bc, false, &out, &mut notes).unwrap(), bc);
        assert!(notes.0[0].contains("trains on the CPU"), "{:?}", notes.0);
    }

    /// A fused learner's checkpoint resumes on the CPU only; burn's resumes anywhere.
    #[test]
    fn a_fused_checkpoint_is_refused_on_a_gpu_before_anything_is_written() {
        let out = scratch("resume");
        let dir = out.join("checkpoints/step-000000100");
        fs::create_dir_all(&dir).unwrap();
        fs::write(out.join("checkpoints/LATEST"), "step-000000100").unwrap();
        fs::write(dir.join("critic_optim.bpk"), "").unwrap();
        let gpu = TrainConfig::rlpd().device(Compute::Cuda(0));
        let burn = on_device(&gpu, true, &out, &mut Notes::default()).unwrap();
        assert_eq!(burn.td3.learner, Learner::Burn);
        fs::write(dir.join("critic_adam.bin"), "").unwrap();
        let e = on_device(&gpu, true, &out, &mut Notes::default()).unwrap_err().to_string();
        assert!(e.contains("critic_adam.bin") && e.contains("resume it with --device cpu"), "{e}");
        let cpu = on_device(&TrainConfig::rlpd(), true, &out, &mut Notes::default()).unwrap();
        assert_eq!(cpu.td3.learner, Learner::Fused);
        fs::remove_dir_all(&out).unwrap();
    }
}
