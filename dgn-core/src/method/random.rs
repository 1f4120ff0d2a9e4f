//! A method that exists to prove the "adding a method" checklist (`docs/ARCHITECTURE.md`):
//! uniform random actions, with TD3 learning from them. It touches nothing but this file and
//! its `mod` line: its test hands [`build`] to the loop in place of the registry's, where a real
//! method would add its `Algo` variant and `method::build` arm.

use std::path::Path;

use burn::tensor::Device;
use rand::rngs::StdRng;
use rand::RngExt;

use super::{td3_base, Method};
use crate::config::TrainConfig;
use crate::exploration::NoiseUsed;
use crate::nets::{Actor, NetsConfig};
use crate::replay::EpisodeReplay;
use crate::rollout::EvalPolicy;
use crate::td3::{Td3Agent, ACTION_LIMIT};
use crate::trajectory::Trajectory;
use crate::updates::{AgentStats, Batches};

struct RandomTd3 {
    agent: Td3Agent,
}

/// The method's [`super::Build`].
fn build(
    cfg: &TrainConfig,
    nets: &NetsConfig,
    _demos: &[Trajectory],
    _bc: Option<Actor>,
    device: &Device,
) -> Box<dyn Method> {
    Box::new(RandomTd3 { agent: Td3Agent::new(cfg.td3.clone(), nets, device) })
}

impl Method for RandomTd3 {
    fn moved(
        self: Box<Self>,
        nets: &NetsConfig,
        device: &Device,
    ) -> Result<Box<dyn Method>, String> {
        Ok(Box::new(Self { agent: self.agent.moved(nets, device)? }))
    }

    /// Uniform in `(−1, 1)` per dimension: the method's own action, whatever the actor says.
    fn act(&mut self, _obs: &[f32], rng: &mut StdRng) -> (Vec<f32>, NoiseUsed) {
        let lim = ACTION_LIMIT as f32;
        let d = td3_base::action_dim(&self.agent);
        ((0..d).map(|_| rng.random_range(-lim..lim)).collect(), NoiseUsed::Policy)
    }

    fn update_every(&self) -> u64 {
        self.agent.cfg.update_every
    }

    fn update(
        &mut self,
        replay: &EpisodeReplay,
        demos: &EpisodeReplay,
        rng: &mut StdRng,
        b: &mut Batches,
    ) -> AgentStats {
        td3_base::update(&mut self.agent, replay, demos, rng, b)
    }

    fn eval_policy(&self) -> EvalPolicy {
        td3_base::mean_policy(&self.agent)
    }

    fn save(&self, dir: &Path) -> Result<(), String> {
        td3_base::save(&self.agent, dir)
    }

    fn load(&mut self, dir: &Path, nets: &NetsConfig, device: &Device) -> Result<(), String> {
        td3_base::load(&mut self.agent, dir, nets, device)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Env, EnvError, Step};
    use crate::train::{train_method, Silent};

    /// A 1-D point to push past x = 1 in 10 steps.
    struct Line {
        x: f32,
        t: usize,
    }

    impl Env for Line {
        fn obs_dim(&self) -> usize {
            1
        }
        fn action_dim(&self) -> usize {
            1
        }
        fn reset(&mut self, seed: u64) -> Result<Vec<f32>, EnvError> {
            (self.x, self.t) = ((seed % 3) as f32 * 0.1, 0);
            Ok(vec![self.x])
        }
        fn step(&mut self, a: &[f32]) -> Result<Step, EnvError> {
            self.x += 0.25 * a[0].clamp(-1.0, 1.0);
            self.t += 1;
            let success = self.x > 1.0;
            let (terminated, truncated) = (success, !success && self.t >= 10);
            Ok(Step {
                obs: vec![self.x],
                reward: success as u8 as f32,
                terminated,
                truncated,
                success,
            })
        }
    }

    fn config(steps: u64) -> TrainConfig {
        TrainConfig::from_toml(&format!(
            "algo = \"rlpd\"\npreset = \"cpu\"\nhidden = 16\nseed = 5\nsteps = {steps}\n\
             eval_every = 100\neval_episodes = 4\nwarmup_episodes = 2\nhorizon = 10\n\
             threads = 1\ncheckpoint_every = 50\nexploration_std = 0.1\n\
             [demos]\nnum = 0\n[td3]\nbatch_size = 16\nmix_rate = 1.0\n"
        ))
        .unwrap()
    }

    fn run(steps: u64, out: &Path, resume: bool) -> String {
        let factory = || Ok::<_, String>(Line { x: 0.0, t: 0 });
        train_method(&config(steps), "", build, &factory, &[], out, resume, &mut Silent).unwrap();
        let rows = std::fs::read_to_string(out.join("train.csv")).unwrap();
        // Without the wall-clock column.
        rows.lines().map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n").collect()
    }

    /// The loop runs the method it is handed: its own actions (uniform, so the episodes mostly
    /// fail and the noise column says `policy`), TD3's updates logged, evaluations of the TD3
    /// actor, checkpoints that resume exactly.
    #[test]
    fn a_method_from_one_file_trains_checkpoints_and_resumes() {
        let dir = std::env::temp_dir().join(format!("dgn-core-random-{}", std::process::id()));
        let (whole, split) = (dir.join("whole"), dir.join("split"));
        let _ = std::fs::remove_dir_all(&dir);
        let rows = run(200, &whole, false);
        let last: Vec<&str> = rows.lines().last().unwrap().split(',').collect();
        let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
        let col = |name: &str| last[header.iter().position(|c| *c == name).unwrap()];
        assert_eq!(col("noise"), "policy");
        assert!(col("critic_loss").parse::<f64>().unwrap().is_finite(), "{last:?}");
        let eval = std::fs::read_to_string(whole.join("eval.csv")).unwrap();
        let steps: Vec<&str> = eval.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
        assert_eq!(steps, ["0", "100", "200"]);
        // Stopped at 100 steps and resumed to 200, it writes the same rows.
        run(100, &split, false);
        std::fs::remove_file(split.join("DONE")).unwrap();
        assert_eq!(run(200, &split, true), rows);
        assert_eq!(std::fs::read_to_string(split.join("eval.csv")).unwrap(), eval);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
