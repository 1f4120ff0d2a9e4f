//! Episodes without learning: evaluation rounds and warm-up, for every method. A policy here is
//! a plain-device snapshot ([`EvalPolicy`]) that worker threads clone.

use burn::tensor::Device;
use rand::{Rng, RngExt};

use crate::env::{Env, EnvError};
use crate::error::TrainError;
use crate::ibrl::IbrlChoice;
use crate::nets::{Actor, CriticEnsemble, GaussianActor};
use crate::rng::{retry_seed, stream_rng, Stream};
use crate::td3::ACTION_LIMIT;
use crate::tensors::{host, matrix, min_rows};
use crate::trajectory::Trajectory;

/// Evaluation reset seeds are `EVAL_SEED_BASE + round · episodes + i`, the same for every run
/// seed (as `seed = (step // log_per_step) · num_eval_episode + i`, `train_rl.py:494-496`).
pub const EVAL_SEED_BASE: u64 = 1 << 40;

/// The reset seeds of evaluation `round`'s `episodes` episodes, in order (before any retry of a
/// failed reset).
pub fn eval_seeds(round: u64, episodes: usize) -> Vec<u64> {
    (0..episodes as u64).map(|i| EVAL_SEED_BASE + round * episodes as u64 + i).collect()
}

/// Makes environments: one for training, and one per evaluation worker. Any
/// `Fn() -> Result<E, String> + Sync` closure is one.
pub trait EnvFactory: Sync {
    /// The environment made.
    type Env: Env + Send;
    /// A fresh environment; `Err` stops the run with [`TrainError::Env`].
    fn make(&self) -> Result<Self::Env, String>;
}

impl<E: Env + Send, F: Fn() -> Result<E, String> + Sync> EnvFactory for F {
    type Env = E;
    fn make(&self) -> Result<E, String> {
        self()
    }
}

/// The evaluation action of each method.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // one per evaluation worker
pub enum EvalPolicy {
    /// `μ(s)`: TD3 / RLPD / DGN / RFT, and BC.
    Mean(Actor),
    /// IBRL: the soft choice between `μ(s)` and `π_BC(s)` by the target critic, sampled at
    /// evaluation too (`_act_ibrl_soft`, `rl/q_agent.py:342-410`).
    Ibrl { actor: Actor, choice: IbrlChoice, critic_target: CriticEnsemble, subset: usize },
    /// IQL: the tanh mean of its Gaussian policy.
    GaussianMean(GaussianActor),
}

impl EvalPolicy {
    /// The action for one state; `rng` serves IBRL's choice.
    pub fn act(&self, obs: &[f32], device: &Device, rng: &mut impl Rng) -> Vec<f32> {
        let d = obs.len();
        match self {
            EvalPolicy::Mean(actor) => host(actor.forward(matrix(obs, 1, d, device))),
            EvalPolicy::Ibrl { actor, choice, critic_target, subset } => {
                let mu = host(actor.forward(matrix(obs, 1, d, device)));
                let members = critic_target.members();
                let min_q = |pair: &[i64], o: &[f32], a: &[f32]| {
                    min_q_module(critic_target, pair, o, a, o.len() / d, device)
                };
                choice.select(obs, &mu, (members, *subset), rng, min_q).0
            }
            EvalPolicy::GaussianMean(actor) => {
                let (mean, _) = actor.forward(matrix(obs, 1, d, device));
                let lim = ACTION_LIMIT as f32;
                host(mean).into_iter().map(|m| m.clamp(-lim, lim)).collect()
            }
        }
    }
}

/// `min_{j∈pair} Qⱼ(s, a)` per row of `rows` states of a critic module on the plain device.
pub fn min_q_module(
    critic: &CriticEnsemble,
    pair: &[i64],
    obs: &[f32],
    actions: &[f32],
    rows: usize,
    device: &Device,
) -> Vec<f32> {
    use burn::tensor::{Int, Tensor, TensorData};
    let n = rows;
    let idx = Tensor::<1, Int>::from_data(TensorData::new(pair.to_vec(), [pair.len()]), device);
    let q = host(critic.select_members(idx).forward(
        matrix(obs, n, obs.len() / n, device),
        matrix(actions, n, actions.len() / n, device),
    ));
    min_rows(&q, n)
}

/// Resets `env` for an episode whose reset seed is `seed`. Each failure goes to `failed`: `Ok`
/// retries from [`retry_seed`]`(seed, attempt)`, `Err` gives up with that error.
pub fn reset_retrying<E: Env, X>(
    env: &mut E,
    seed: u64,
    mut failed: impl FnMut(EnvError) -> Result<(), X>,
) -> Result<Vec<f32>, X> {
    let mut attempt = 0;
    loop {
        let s = if attempt == 0 { seed } else { retry_seed(seed, attempt) };
        match env.reset(s) {
            Ok(obs) => return Ok(obs),
            Err(e) => failed(e)?,
        }
        attempt += 1;
    }
}

/// One evaluation episode: what it scored and the env errors it met.
#[derive(Debug, Clone, Default)]
pub struct EpisodeResult {
    pub ret: f64,
    pub success: bool,
    /// Env steps, a failed one included.
    pub length: usize,
    /// The failed resets before the episode started (`max_resets` of them if it never did).
    pub reset_errors: Vec<EnvError>,
    /// The step error that ended the episode.
    pub step_error: Option<EnvError>,
}

/// One episode of `policy` from reset seed `seed`, giving up after `max_resets` failed resets.
/// An episode that a step error ends is a failure with what it scored until then.
pub fn run_episode<E: Env>(
    env: &mut E,
    policy: &EvalPolicy,
    device: &Device,
    (seed, max_resets): (u64, u64),
    horizon: usize,
    rng: &mut impl Rng,
) -> EpisodeResult {
    let mut r = EpisodeResult::default();
    let reset = reset_retrying(env, seed, |e| {
        r.reset_errors.push(e);
        if r.reset_errors.len() as u64 >= max_resets {
            Err(())
        } else {
            Ok(())
        }
    });
    let Ok(mut obs) = reset else { return r };
    for _ in 0..horizon {
        let a = policy.act(&obs, device, rng);
        r.length += 1;
        match env.step(&a) {
            Ok(s) => {
                r.ret += s.reward as f64;
                r.success |= s.success;
                obs = s.obs;
                if s.terminated || s.truncated {
                    break;
                }
            }
            Err(e) => {
                r.step_error = Some(e);
                break;
            }
        }
    }
    r
}

/// One row of `eval.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalRow {
    /// Env steps of training before it (pretraining evaluations: gradient steps).
    pub step: u64,
    /// The share of episodes with a successful step.
    pub success_rate: f64,
    /// The mean sum of rewards.
    pub mean_return: f64,
    /// Episodes evaluated.
    pub episodes: usize,
    /// The mean episode length.
    pub mean_length: f64,
    /// Failed resets plus episodes that a step error ended (each such episode is a failure).
    pub env_errors: u64,
}

/// How an evaluation round runs.
#[derive(Debug, Clone, Copy)]
pub struct EvalSettings {
    /// Threads (each with its own env); at most one per episode.
    pub workers: usize,
    pub episodes: usize,
    pub horizon: usize,
    /// The round fails once this many env errors come in a row, in episode order (as
    /// `max_consecutive_env_failures` in training; a clean episode ends a streak).
    pub max_env_failures: u64,
}

/// `s.episodes` episodes of `policy` spread over up to `s.workers` threads (environments made
/// on demand into `envs`). Episode `i` of evaluation `round` resets from seed
/// `EVAL_SEED_BASE + round·episodes + i` and draws IBRL's choices from stream `Eval` with
/// the same counter, so the result, env errors included, does not depend on the thread count.
pub fn evaluate<F: EnvFactory>(
    factory: &F,
    envs: &mut Vec<F::Env>,
    policy: &EvalPolicy,
    s: &EvalSettings,
    (run_seed, round, step): (u64, u64, u64),
) -> Result<EvalRow, TrainError> {
    let (n, horizon, bound) = (s.episodes, s.horizon, s.max_env_failures);
    let workers = s.workers.clamp(1, n.max(1));
    while envs.len() < workers {
        envs.push(factory.make().map_err(TrainError::Env)?);
    }
    let mut results = vec![EpisodeResult::default(); n];
    let seeds = eval_seeds(round, n);
    let seeds = &seeds;
    std::thread::scope(|s| {
        let handles: Vec<_> = envs
            .iter_mut()
            .take(workers)
            .enumerate()
            .map(|(w, env)| {
                let policy = policy.clone();
                s.spawn(move || {
                    let plain = Device::flex();
                    (w..n)
                        .step_by(workers)
                        .map(|i| {
                            let k = round * n as u64 + i as u64;
                            let mut rng = stream_rng(run_seed, Stream::Eval, k);
                            let seed = (seeds[i], bound);
                            (i, run_episode(env, &policy, &plain, seed, horizon, &mut rng))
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
    let (mut streak, mut env_errors) = (0u64, 0u64);
    for (i, r) in results.iter().enumerate() {
        for e in r.reset_errors.iter().chain(&r.step_error) {
            env_errors += 1;
            streak += 1;
            if streak >= bound {
                return Err(TrainError::EnvFailures {
                    count: streak,
                    during: format!("evaluation episode {i} at step {step}"),
                    last: e.clone(),
                });
            }
        }
        if r.step_error.is_none() {
            streak = 0;
        }
    }
    let nf = n.max(1) as f64;
    Ok(EvalRow {
        step,
        success_rate: results.iter().filter(|r| r.success).count() as f64 / nf,
        mean_return: results.iter().map(|r| r.ret).sum::<f64>() / nf,
        episodes: n,
        mean_length: results.iter().map(|r| r.length as f64).sum::<f64>() / nf,
        env_errors,
    })
}

/// How warm-up episodes act (`train_rl.py:336-346`): uniform random by default, the
/// deterministic BC policy for IBRL and the pretrained actor for RFT.
#[allow(clippy::large_enum_variant)] // one per run
pub enum WarmupPolicy {
    Uniform,
    Policy(EvalPolicy),
}

/// Warm-up episode `k` of a run: reset seed and actions from the `WarmUp*` streams, failed
/// resets handled by `reset_failed` as in [`reset_retrying`]. Returns the transitions before a
/// failed step, if one ended the episode, and that step's error.
pub fn warmup_episode<E: Env, X>(
    env: &mut E,
    policy: &WarmupPolicy,
    (run_seed, k): (u64, u64),
    horizon: usize,
    reset_failed: impl FnMut(EnvError) -> Result<(), X>,
) -> Result<(Trajectory, Option<EnvError>), X> {
    let (obs_dim, action_dim) = (env.obs_dim(), env.action_dim());
    let mut rng = stream_rng(run_seed, Stream::WarmUp, k);
    let plain = Device::flex();
    let seed = crate::rng::stream_seed(run_seed, Stream::WarmUpReset, k);
    let mut obs = reset_retrying(env, seed, reset_failed)?;
    let mut traj = Trajectory::new(obs_dim, action_dim);
    for _ in 0..horizon {
        let a: Vec<f32> = match policy {
            WarmupPolicy::Uniform => (0..action_dim).map(|_| rng.random_range(-1.0..1.0)).collect(),
            WarmupPolicy::Policy(p) => p.act(&obs, &plain, &mut rng),
        };
        let s = match env.step(&a) {
            Ok(s) => s,
            Err(e) => return Ok((traj, Some(e))),
        };
        traj.push(&obs, &a, s.reward);
        traj.success |= s.success;
        obs = s.obs;
        if s.terminated || s.truncated {
            break;
        }
    }
    Ok((traj, None))
}
