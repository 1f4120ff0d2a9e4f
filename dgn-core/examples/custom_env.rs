//! DGN on an environment of your own: a point on a line that must reach a goal, 30 demos from
//! a scripted expert, and a run that prints its success curve and acts with the policy it gets
//! back (and with the one it reloads from the run directory).
//!
//! `cargo run --release -p dgn-core --example custom_env [-- OUT_DIR]`

use dgn_core::report::EvalRow;
use dgn_core::{
    train, Env, EnvError, Observer, Policy, Preset, Step, Td3Config, TrainConfig, Trajectory,
};

/// State `[x, goal]`; an action moves x by up to 0.2; success within 0.1 of the goal, which
/// ends the episode with reward 1 (every other step: 0).
#[derive(Default)]
struct Reach {
    x: f32,
    goal: f32,
}

impl Env for Reach {
    fn obs_dim(&self) -> usize {
        2
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, seed: u64) -> Result<Vec<f32>, EnvError> {
        // Two uniform draws in [-1, 1) from the seed: the same seed, the same episode.
        let u = |k: u64| {
            let z =
                (seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            ((z ^ (z >> 31)).wrapping_mul(0x94D0_49BB_1331_11EB) >> 40) as f32 / 8388608.0 - 1.0
        };
        (self.x, self.goal) = (u(1), u(2));
        Ok(vec![self.x, self.goal])
    }
    fn step(&mut self, a: &[f32]) -> Result<Step, EnvError> {
        self.x = (self.x + 0.2 * a[0].clamp(-1.0, 1.0)).clamp(-1.0, 1.0);
        let success = (self.x - self.goal).abs() < 0.1;
        let obs = vec![self.x, self.goal];
        Ok(Step {
            obs,
            reward: success as u8 as f32,
            terminated: success,
            truncated: false,
            success,
        })
    }
}

/// The expert heads straight for the goal.
fn expert(s: &[f32]) -> Vec<f32> {
    vec![((s[1] - s[0]) / 0.2).clamp(-1.0, 1.0)]
}

fn demos(n: u64) -> Vec<Trajectory> {
    (0..n)
        .map(|k| {
            let (mut env, mut demo) = (Reach::default(), Trajectory::new(2, 1));
            let mut s = env.reset(1_000 + k).expect("the toy env always resets");
            while !demo.success {
                let a = expert(&s);
                let step = env.step(&a).expect("the toy env never fails");
                demo.push(&s, &a, step.reward);
                (s, demo.success) = (step.obs, step.success);
            }
            demo
        })
        .collect()
}

/// Prints each evaluation as a bar.
struct Curve;

impl Observer for Curve {
    fn eval(&mut self, row: &EvalRow) {
        let bar = "#".repeat((row.success_rate * 40.0).round() as usize);
        println!("{:>6}  {:>5.1}%  {bar}", row.step, 100.0 * row.success_rate);
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The library leaves the process's allocator alone; a training program opts in.
    dgn_core::tune_allocator();
    let out = std::env::args().nth(1).map(std::path::PathBuf::from).unwrap_or_else(|| {
        std::env::temp_dir().join(format!("dgn-core-custom-env-{}", std::process::id()))
    });
    let cfg = TrainConfig::dgn()
        .preset(Preset::Cpu)
        .hidden(64)
        .seed(1)
        .steps(10_000)
        .eval_every(1_000)
        .eval_episodes(50)
        .warmup_episodes(5)
        .horizon(20)
        .checkpoint_every(5_000)
        .threads(2)
        .num_demos(30)
        .td3_config(Td3Config { batch_size: 64, ..Td3Config::default() });
    dgn_core::set_threads(cfg.threads);
    let started = std::time::Instant::now();
    println!("  step  success");
    let make = || -> Result<Reach, String> { Ok(Reach::default()) };
    let trained = train(&cfg, &make, &demos(30), &out, false, &mut Curve)?;
    let last = trained.summary.evals.last().map_or(0.0, |e| e.success_rate);
    println!(
        "trained {} steps in {:.1} s; final success {:.0}%; run directory {}",
        trained.summary.steps,
        started.elapsed().as_secs_f64(),
        100.0 * last,
        out.display()
    );
    let policy = Policy::load(&out)?;
    let state = [-0.5, 0.5];
    println!("policy at {state:?}: {:?} (the expert: {:?})", policy.act(&state), expert(&state));
    assert_eq!(policy.act(&state), trained.policy.act(&state), "the run directory's policy");
    Ok(())
}
