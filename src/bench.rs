//! `dgn bench env`: single-thread env steps/s under random actions, against the raw cost of the
//! 25 `mj_step`s an env step contains, on the same scene and from the same state, as MuJoCo
//! computes them unaided (its own fluid model and sensors: `envs::env::load_scene_unaided`). The
//! env's own scene computes the same physics bit for bit with less work (`envs::load_scene`), so
//! the env step can cost less than 25 raw steps.

use std::sync::Arc;
use std::time::Instant;

use envs::sim::Data;
use envs::{EnvConfig, RobosuiteEnv, TaskKind};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

#[derive(Debug, Clone, serde::Serialize)]
pub struct EnvBench {
    pub task: String,
    pub env_steps: usize,
    pub env_steps_per_s: f64,
    pub env_step_us: f64,
    pub mj_step_us: f64,
    /// env step time / (25 × raw mj_step time); below 1 where the env's exact shortcuts save
    /// more than the controller costs.
    pub overhead_ratio: f64,
    pub mean_contacts: f64,
    /// Mean wall time of a randomised `reset(seed)` (Lift re-sizes its cube: a model copy).
    pub reset_ms: f64,
}

/// Runs `steps` env steps with uniform random actions in one episode (as robosuite's benchmark,
/// whose horizon is 1000, does), then the same number of 25-substep blocks of raw `mj_step` with
/// the arm held by PD + bias torques. Resets are timed separately.
pub fn bench_env(
    task: TaskKind,
    steps: usize,
    seed: u64,
    parked_contacts: bool,
) -> Result<EnvBench, String> {
    let cfg = EnvConfig {
        horizon: usize::MAX,
        terminate_on_success: false,
        simulate_parked_objects: parked_contacts,
        ..EnvConfig::new(task)
    };
    let mut env = RobosuiteEnv::new(cfg).map_err(|e| e.to_string())?;
    let mut rng = StdRng::seed_from_u64(seed);
    let resets = 10;
    let t0 = Instant::now();
    for i in 0..resets {
        env.reset(seed + i).map_err(|e| e.to_string())?;
    }
    let reset_ms = 1e3 * t0.elapsed().as_secs_f64() / resets as f64;
    env.reset(seed).map_err(|e| e.to_string())?;
    let warm = 10;
    let (mut contacts, mut t_env) = (0usize, 0.0);
    for i in 0..steps + warm {
        let a: Vec<f64> = (0..7).map(|_| rng.random_range(-1.0..1.0)).collect();
        let t0 = Instant::now();
        let out = env.step(&a).map_err(|e| e.to_string())?;
        if i >= warm {
            t_env += t0.elapsed().as_secs_f64();
            contacts += env.data().ncon();
        }
        if out.unstable {
            return Err(format!("{task}: simulation became unstable at bench step {i}"));
        }
    }
    // Raw physics on the same scene, as MuJoCo runs it unaided, from a fresh reset state (Lift:
    // the scene's cube size, not the episode's).
    env.reset(seed).map_err(|e| e.to_string())?;
    let unaided = envs::env::load_scene_unaided(env.config()).map_err(|e| e.to_string())?;
    let mut data = Data::new(Arc::new(unaided)).map_err(|e| e.to_string())?;
    data.set_state(&env.state()).map_err(|e| e.to_string())?;
    let ids = env.robot().ids.clone();
    let hold: Vec<f64> = ids.arm_qpos.iter().map(|&i| data.qpos()[i]).collect();
    let substeps = envs::env::SUBSTEPS * steps;
    let t0 = Instant::now();
    for _ in 0..substeps {
        // qfrc_bias is from the previous step's forward pass: a PD + gravity hold, as the
        // feasibility study measured raw mj_step.
        for (j, &target) in hold.iter().enumerate() {
            let (q, qd, b) = (
                data.qpos()[ids.arm_qpos[j]],
                data.qvel()[ids.arm_dof[j]],
                data.qfrc_bias()[ids.arm_dof[j]],
            );
            let u =
                (b + 100.0 * (target - q) - 20.0 * qd).clamp(ids.torque_lo[j], ids.torque_hi[j]);
            data.ctrl_mut()[ids.arm_act[j]] = u;
        }
        data.step().map_err(|e| e.to_string())?;
    }
    let t_raw = t0.elapsed().as_secs_f64();
    let env_step_us = 1e6 * t_env / steps as f64;
    let mj_step_us = 1e6 * t_raw / substeps as f64;
    Ok(EnvBench {
        task: task.name().to_string(),
        env_steps: steps,
        env_steps_per_s: steps as f64 / t_env,
        env_step_us,
        mj_step_us,
        overhead_ratio: env_step_us / (envs::env::SUBSTEPS as f64 * mj_step_us),
        mean_contacts: contacts as f64 / steps as f64,
        reset_ms,
    })
}
