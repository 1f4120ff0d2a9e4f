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

mod bc;
mod learner_choice;
mod log;
mod observer;
mod pretrain;
mod run;

use std::fs::{self};
use std::path::Path;

use crate::config::{Algo, TrainConfig};
use crate::timing::Timings;
use crate::trajectory::Trajectory;

use crate::error::{io_err, TrainError};
use crate::method;
use crate::policy::Policy;
use crate::rollout::{EnvFactory, EvalPolicy, EvalRow};
use bc::behaviour_cloning;
use learner_choice::on_device;
use run::Run;

pub use log::{EpisodeRow, EVAL_CSV_HEADER, TB_EVAL_COLUMNS, TB_TRAIN_COLUMNS, TRAIN_CSV_HEADER};
pub use observer::{Observer, Silent};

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
    train_method(cfg, extra_keys, method::build, factory, demos, out, resume, observer)
}

/// [`train_with_extra_keys`] with the method `build` makes instead of `cfg.algo`'s (a test's
/// own method: `method/random.rs`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn train_method<F: EnvFactory>(
    cfg: &TrainConfig,
    extra_keys: &str,
    build: method::Build,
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
    let mut run = Run::start(cfg, build, factory, demos, (out, &learner), resume, observer)?;
    observer.started(cfg, run.c.step);
    if !run.resumed {
        run.pretrain(observer)?; // 2.
        run.warm_up(observer)?; // 3.
    }
    // 4.
    run.start_loop();
    loop {
        run.evaluate_if_due(observer)?;
        if run.c.step >= cfg.steps || run.reached_stop_success() {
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
    run.record_timings(true)?;
    let policy = run.policy();
    save_policy(&policy, cfg, out)?;
    fs::write(out.join("DONE"), "").map_err(io_err(out))?;
    let timings = run.timings;
    Ok(Trained { policy, summary: run.summary(), timings })
}

/// `config.toml`: the caller's `extra_keys`, then `cfg`.
pub(super) fn config_file_text(cfg: &TrainConfig, extra_keys: &str) -> Result<String, TrainError> {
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
pub(super) fn save_policy(
    policy: &Policy,
    cfg: &TrainConfig,
    out: &Path,
) -> Result<(), TrainError> {
    let dir = out.join("policy");
    policy.save(&dir, cfg).map_err(|msg| TrainError::Io { path: dir, msg })
}
