//! The state of a run between env steps, and each step of the loop in [`super::train`].

use std::fs::{self};
use std::path::Path;
use std::time::Instant;

use burn::tensor::Device;

use crate::agent::{Agent, AgentStats, Batches, UpdateDiag};
use crate::checkpoint::{self, Counters, EnvFailures};
use crate::config::{Algo, DemoCut, TrainConfig};
use crate::dgn::{DataGuidedNoise, ShutOff};
use crate::diagnostics::{iql_values, online_due, rft_update_stats, DiagLog};
use crate::env::{Env, EnvError};
use crate::exploration::{Exploration, NoiseUsed};
use crate::ibrl::IbrlChoice;
use crate::iql::{IqlAgent, IqlStats};
use crate::nets::{Actor, NetsConfig};
use crate::replay::EpisodeReplay;
use crate::rft::{Rft, RftReference};
use crate::rng::{stream_rng, stream_seed, with_burn_rng, Stream};
use crate::td3::{Bootstrap, Td3Agent, UpdateStats};
use crate::timing::Timings;
use crate::trajectory::Trajectory;

use super::bc::ibrl_bc_policy;
use super::log::{eval_csv, CsvLog, EpisodeRow, Tb, TbColumns, EVAL_CSV_HEADER, TRAIN_CSV_HEADER};
use super::observer::{stop_if_asked, Observer};
use super::{save_policy, Summary};
use crate::error::{io_err, TrainError};
use crate::policy::Policy;
use crate::rollout::{
    evaluate, reset_retrying, warmup_episode, EnvFactory, EvalPolicy, EvalRow, EvalSettings,
    WarmupPolicy,
};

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
    pub(super) agent: Agent,
    pub(super) exploration: Exploration,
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
    /// IBRL's greedy evaluations, when `ibrl.greedy_eval` is on.
    pub(super) greedy_csv: Option<CsvLog>,
    pub(super) tb: Tb,
    /// `diag.csv` and the demo states it probes the actor on (IQL and RFT).
    pub(super) diag: Option<(DiagLog, Vec<f32>)>,
    pub(super) evals: Vec<EvalRow>,
    pub(super) started: Instant,
    pub(super) wall_before: f64,
    pub(super) last_ckpt: u64,
    pub(super) timings: Timings,
}

impl<'a, F: EnvFactory> Run<'a, F> {
    /// Builds the method's agent and exploration (and IBRL's BC policy), or restores them.
    /// `learner` is the autodiff device the agent trains on; the nets are initialised on the
    /// host (so a seed gives the same nets on every device) and moved there.
    pub(super) fn start(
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
    pub(super) fn pretrain(&mut self, observer: &mut dyn Observer) -> Result<(), TrainError> {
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
        let policy = self.exploration.eval_policy(&self.agent);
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

    pub(super) fn refit_if_due(&mut self, observer: &mut dyn Observer) {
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
        let (a, source) = self.exploration.act(&mut self.agent, &ep.obs, &self.c.shutoff, &mut rng);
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
        match error {
            Some(_) => self.c.env_failures.unstable_episodes += 1,
            None => self.c.env_failures.streak = 0,
        }
        let ibrl = matches!(self.exploration, Exploration::Ibrl { .. });
        let bc_share = ibrl.then(|| ep.bc_actions as f64 / length.max(1) as f64);
        Some(Finished { noise: ep.last_source, success, length, ret: ep.ret, bc_share, error })
    }

    /// One update call every `update_every` env steps.
    pub(super) fn update_if_due(&mut self) {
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
        let eval = self.exploration.eval_policy(&self.agent);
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
pub(super) fn build_method(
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
