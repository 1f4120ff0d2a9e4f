//! Behaviour cloning (`algo = "bc"`), and IBRL's frozen BC policy.

use std::fs::{self};
use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Device;

use crate::bc::{BcLearner, BcSelect, DemoPairs};
use crate::config::TrainConfig;
use crate::env::Env;
use crate::nets::{Actor, NetsConfig};
use crate::rng::{stream_rng, stream_seed, with_burn_rng, Stream};
use crate::trajectory::Trajectory;

use super::log::{eval_csv, CsvLog, Tb, EVAL_CSV_HEADER};
use super::observer::{stop_if_asked, Observer};
use super::run::check_demo_dims;
use super::{save_policy, Summary};
use crate::error::{io_err, TrainError};
use crate::policy::Policy;
use crate::rollout::{evaluate, EnvFactory, EvalPolicy, EvalSettings};

/// The BC file of a finished BC run directory, by [`BcSelect`].
pub(super) fn bc_file(dir: &Path, select: BcSelect) -> PathBuf {
    dir.join(match select {
        BcSelect::Best => "bc_best.bpk",
        BcSelect::Last => "bc_last.bpk",
    })
}

/// Trains BC on the first `bc.num_demos` demos (`demos.num` if 0) into `out`: `eval.csv` (its
/// `step` counts gradient steps), `bc_best.bpk`, `bc_last.bpk`, then `DONE`. Deterministic, so
/// an interrupted BC run simply starts over. Returns the selected policy.
pub(super) fn behaviour_cloning<F: EnvFactory>(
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

pub(super) fn load_bc(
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
pub(super) fn ibrl_bc_policy<F: EnvFactory>(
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
