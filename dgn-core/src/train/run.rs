//! The state of a run between env steps, and each step of the loop in [`super::train`].

use std::fs;
use std::path::Path;
use std::time::Instant;

use burn::tensor::Device;

use super::bc::ibrl_bc_policy;
use super::log::{eval_csv, CsvLog, EpisodeRow, Tb, TbColumns, EVAL_CSV_HEADER, TRAIN_CSV_HEADER};
use super::observer::{stop_if_asked, Observer};
use super::pretrain::{point_dir, Point, PretrainRun};
use super::{save_policy, Summary};
use crate::checkpoint::{self, Counters, EnvFailures};
use crate::config::{DemoCut, TrainConfig};
use crate::dgn::ShutOff;
use crate::diagnostics::{online_due, DiagLog};
use crate::env::{Env, EnvError};
use crate::error::{io_err, TrainError};
use crate::exploration::NoiseUsed;
use crate::method::{self, Method};
use crate::policy::Policy;
use crate::replay::EpisodeReplay;
use crate::rng::{stream_rng, stream_seed, with_burn_rng, Stream};
use crate::rollout::{
    evaluate, reset_retrying, warmup_episode, EnvFactory, EvalPolicy, EvalRow, EvalSettings,
    WarmupPolicy,
};
use crate::td3::UpdateStats;
use crate::timing::{Timings, TimingsFile};
use crate::trajectory::Trajectory;
use crate::updates::{AgentStats, Batches, UpdateDiag};

impl EnvFailures {
    /// Counts a failure; `Err` once `bound` come in a row.
    pub(super) fn failed(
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

/// A finished training episode, before it is logged.
pub(super) struct Finished {
    pub(super) noise: NoiseUsed,
    pub(super) success: bool,
    pub(super) length: usize,
    pub(super) ret: f64,
    pub(super) bc_share: Option<f64>,
    /// The step error that ended the episode, and which episode it was.
    pub(super) error: Option<(EnvError, String)>,
}

/// The episode in progress.
pub(super) struct Episode {
    pub(super) obs: Vec<f32>,
    pub(super) traj: Trajectory,
    pub(super) ret: f64,
    pub(super) bc_actions: usize,
    pub(super) last_source: NoiseUsed,
}

/// The state of a run between steps.
pub(super) struct Run<'a, F: EnvFactory> {
    pub(super) cfg: &'a TrainConfig,
    pub(super) factory: &'a F,
    pub(super) out: &'a Path,
    pub(super) env: F::Env,
    pub(super) eval_envs: Vec<F::Env>,
    /// Everything method-specific ([`crate::method`]).
    pub(super) method: Box<dyn Method>,
    pub(super) replay: EpisodeReplay,
    /// The frozen demo buffer (`bc_replay`): RLPD's 50/50 half, RFT's BC batches.
    pub(super) demo_buf: EpisodeReplay,
    pub(super) warmup: WarmupPolicy,
    pub(super) c: Counters,
    pub(super) resumed: bool,
    pub(super) episode: Option<Episode>,
    pub(super) ep_updates: (AgentStats, usize),
    pub(super) batches: Batches,
    pub(super) train_csv: CsvLog,
    pub(super) eval_csv: CsvLog,
    /// A second, greedy evaluation's log (IBRL's `ibrl.greedy_eval`).
    pub(super) greedy_csv: Option<CsvLog>,
    pub(super) tb: Tb,
    /// `diag.csv` and the demo states it probes the actor on (IQL and RFT).
    pub(super) diag: Option<(DiagLog, Vec<f32>)>,
    pub(super) evals: Vec<EvalRow>,
    pub(super) started: Instant,
    pub(super) wall_before: f64,
    pub(super) last_ckpt: u64,
    pub(super) timings: Timings,
    /// When the RL loop started and where its timings go (step 4 on).
    pub(super) timed_loop: Option<(Instant, TimingsFile)>,
    /// The pretraining point a resumed run found, for [`pretrain`](Self::pretrain).
    pub(super) point: Option<Point>,
}

impl<'a, F: EnvFactory> Run<'a, F> {
    /// Builds the method (after IBRL's BC policy), or restores it.
    /// `learner` is the autodiff device the agent trains on; the nets are initialised on the
    /// host (so a seed gives the same nets on every device) and moved there.
    pub(super) fn start(
        cfg: &'a TrainConfig,
        build: method::Build,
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
        let bc_policy = match method::needs_bc_policy(cfg.algo) {
            true => Some(ibrl_bc_policy(cfg, factory, demos, out, &nets, observer)?),
            false => None,
        };
        let init_seed = stream_seed(cfg.seed, Stream::Init, 0);
        let mut method =
            with_burn_rng(&device, init_seed, || build(cfg, &nets, rl_demos, bc_policy, &device));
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
            method = method.moved(&nets, learner).map_err(TrainError::Config)?;
        }
        let (c, replay) = match &latest {
            Some(dir) => {
                let c = checkpoint::read_counters(dir).map_err(ckpt(dir))?;
                let replay =
                    checkpoint::restore(dir, method.as_mut(), &nets, cfg.replay.clone(), learner)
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
        let greedy_csv = if method.evaluates_greedily() {
            let path = out.join("eval_greedy.csv");
            Some(CsvLog::open(&path, EVAL_CSV_HEADER, c.eval_rows, "eval_greedy", &mut tb)?)
        } else {
            None
        };
        let pretrained = method.logs_diagnostics();
        if latest.is_some() && pretrained && out.join("pretrain.csv").is_file() {
            // Pretraining is not redone, but its gradient steps may lie past the START.
            let path = out.join("pretrain.csv");
            let text = fs::read_to_string(&path).map_err(io_err(&path))?;
            let cols = TbColumns::new("pretrain", EVAL_CSV_HEADER);
            tb.rows_since(&cols, text.lines().skip(1))?;
        }
        // A pretraining point counts only for a resumed run that has no checkpoint yet; any
        // other start discards it.
        let point = match resume && latest.is_none() {
            true => Point::find(out),
            false => {
                let _ = fs::remove_dir_all(point_dir(out));
                None
            }
        };
        let diag = match pretrained {
            true => {
                let path = out.join("diag.csv");
                let up_to_checkpoint = |_: u64, step: u64| step <= c.step;
                let up_to_point =
                    |update: u64, step: u64| point.as_ref().is_some_and(|p| p.keeps(update, step));
                let keep: Option<&dyn Fn(u64, u64) -> bool> = match (&latest, &point) {
                    (Some(_), _) => Some(&up_to_checkpoint),
                    (None, Some(_)) => Some(&up_to_point),
                    (None, None) => None,
                };
                let log = DiagLog::open(&path, keep).map_err(io_err(&path))?;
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
            method,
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
            timed_loop: None,
            point,
            c,
        })
    }

    /// 2. The method's pretraining, and the warm-up policy it leaves.
    pub(super) fn pretrain(&mut self, observer: &mut dyn Observer) -> Result<(), TrainError> {
        let mut p = PretrainRun {
            cfg: self.cfg,
            factory: self.factory,
            out: self.out,
            eval_envs: &mut self.eval_envs,
            demos: &self.demo_buf,
            replay: &self.replay,
            tb: &mut self.tb,
            log: None,
            diag: self.diag.as_mut(),
            observer,
            point: self.point.take(),
            kept_rows: 0,
        };
        self.warmup = self.method.pretrain(&mut p)?;
        Ok(())
    }

    /// 3. Warm-up episodes into the replay (skipped when resuming: checkpoints come later).
    pub(super) fn warm_up(&mut self, observer: &mut dyn Observer) -> Result<(), TrainError> {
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
    pub(super) fn evaluate_if_due(
        &mut self,
        observer: &mut dyn Observer,
    ) -> Result<(), TrainError> {
        let every = self.cfg.eval_every;
        if !self.c.step.is_multiple_of(every) || self.c.eval_rows != self.c.step / every {
            return Ok(());
        }
        let t0 = Instant::now();
        let policy = self.method.eval_policy();
        let round = self.c.step / every;
        let row =
            eval_round(self.cfg, self.factory, &mut self.eval_envs, &policy, round, self.c.step)?;
        let greedy = self.greedy_csv.as_mut().and_then(|log| {
            let greedy = self.method.greedy_eval_policy(&policy)?;
            Some((log, greedy))
        });
        if let Some((log, greedy)) = greedy {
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

    /// DGN's eq. 2 refit, when one is due (every 1000 steps from step 0).
    pub(super) fn refit_if_due(&mut self, observer: &mut dyn Observer) {
        let t0 = Instant::now();
        let refit = self.method.refit_if_due(self.c.step);
        self.timings.dgn += t0.elapsed();
        if let Some(stats) = refit {
            observer.refit(self.c.step, &stats);
        }
    }

    /// Eq. 1 / 3: the exploration action at the current state, after starting an episode if
    /// none is in progress. `Err`: resets failed `max_consecutive_env_failures` times in a row.
    pub(super) fn act(&mut self, observer: &mut dyn Observer) -> Result<Vec<f32>, TrainError> {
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
        let (a, source) = self.method.act(&ep.obs, &mut rng);
        self.timings.acting += t0.elapsed();
        ep.bc_actions += (source == NoiseUsed::IbrlBc) as usize;
        ep.last_source = source;
        Ok(a)
    }

    /// Steps the env; a finished episode goes into the replay (before this step's update, as
    /// in the official loop). A failed step counts as an env step but yields no transition; it
    /// ends the episode, whose earlier transitions are kept.
    pub(super) fn step_and_store(&mut self, action: &[f32]) -> Option<Finished> {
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
        self.method.episode_end(success);
        match error {
            Some(_) => self.c.env_failures.unstable_episodes += 1,
            None => self.c.env_failures.streak = 0,
        }
        let bc_share =
            self.method.logs_bc_share().then(|| ep.bc_actions as f64 / length.max(1) as f64);
        Some(Finished { noise: ep.last_source, success, length, ret: ep.ret, bc_share, error })
    }

    /// One update call every `update_every` env steps.
    pub(super) fn update_if_due(&mut self) {
        let every = self.method.update_every();
        if !self.c.step.is_multiple_of(every) {
            return;
        }
        let t0 = Instant::now();
        let mut rng = stream_rng(self.cfg.seed, Stream::Update, self.c.updates);
        let s = self.method.update(&self.replay, &self.demo_buf, &mut rng, &mut self.batches);
        if let Some((log, probe)) = self.diag.as_mut().filter(|_| online_due(self.c.updates)) {
            let values = self.method.diag_values(&s, probe);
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

    pub(super) fn log_episode(
        &mut self,
        f: Finished,
        observer: &mut dyn Observer,
    ) -> Result<(), TrainError> {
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
            refit: self.method.last_refit(),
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
    pub(super) fn checkpoint_if_due(
        &mut self,
        observer: &mut dyn Observer,
    ) -> Result<(), TrainError> {
        if self.c.step - self.last_ckpt < self.cfg.checkpoint_every && self.c.step < self.cfg.steps
        {
            return Ok(());
        }
        self.checkpoint(observer)
    }

    pub(super) fn checkpoint(&mut self, observer: &mut dyn Observer) -> Result<(), TrainError> {
        let t0 = Instant::now();
        self.c.wall_s = self.wall();
        let root = self.out.join("checkpoints");
        let dir = checkpoint::save(&root, self.method.as_ref(), &self.replay, &self.c)
            .map_err(ckpt(&root))?;
        save_policy(&self.policy(), self.cfg, self.out)?;
        observer.checkpoint(self.c.step, &dir);
        self.last_ckpt = self.c.step;
        // A checkpoint supersedes the pretraining point: a resume starts after pretraining.
        let _ = fs::remove_dir_all(point_dir(self.out));
        self.timings.checkpoint += t0.elapsed();
        self.record_timings(false)
    }

    /// Whether the latest evaluation reached `stop_at_success`.
    pub(super) fn reached_stop_success(&self) -> bool {
        let last = self.evals.last().map(|e| e.success_rate);
        self.cfg.stop_at_success.is_some_and(|t| last.is_some_and(|r| r >= t))
    }

    /// Starts the RL loop's clock (step 4).
    pub(super) fn start_loop(&mut self) {
        self.timed_loop = Some((Instant::now(), TimingsFile::open(self.out, self.c.step)));
    }

    /// Brings the loop's wall time and step count up to now and rewrites this attempt's line
    /// of `timings.jsonl`.
    pub(super) fn record_timings(&mut self, finished: bool) -> Result<(), TrainError> {
        let Some((start, file)) = &self.timed_loop else { return Ok(()) };
        self.timings.wall = start.elapsed();
        self.timings.steps = self.c.step - file.first_step();
        file.write(&self.timings, finished).map_err(io_err(self.out))
    }

    /// Stops at this episode's end, asked to: a checkpoint here (unless one was just written)
    /// so that a resume goes on from this step.
    pub(super) fn stop(&mut self, observer: &mut dyn Observer) -> TrainError {
        let step = self.c.step;
        if self.last_ckpt != step {
            if let Err(e) = self.checkpoint(observer) {
                return e;
            }
        }
        TrainError::Stopped { step, checkpointed: true }
    }

    /// The agent's deterministic policy (see [`Policy`]).
    pub(super) fn policy(&self) -> Policy {
        let eval = self.method.eval_policy();
        Policy::new(eval, self.env.obs_dim(), self.env.action_dim())
    }

    pub(super) fn wall(&self) -> f64 {
        self.wall_before + self.started.elapsed().as_secs_f64()
    }

    pub(super) fn summary(self) -> Summary {
        Summary { evals: self.evals, episodes: self.c.episode, steps: self.c.step }
    }
}

/// One evaluation round of `cfg.eval_episodes` episodes.
pub(super) fn eval_round<F: EnvFactory>(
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
pub(super) fn fresh_counters(cfg: &TrainConfig) -> Counters {
    Counters {
        format: checkpoint::FORMAT,
        step: 0,
        episode: 0,
        updates: 0,
        shutoff: ShutOff::new(&cfg.dgn),
        wall_s: 0.0,
        train_rows: 0,
        eval_rows: 0,
        env_failures: EnvFailures::default(),
    }
}

pub(super) fn check_demo_dims(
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
pub(super) fn demo_buffer(
    cfg: &TrainConfig,
    demos: &[Trajectory],
) -> Result<EpisodeReplay, TrainError> {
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

pub(super) fn ckpt(path: &Path) -> impl Fn(String) -> TrainError + '_ {
    move |msg| TrainError::Checkpoint { path: path.to_path_buf(), msg }
}
