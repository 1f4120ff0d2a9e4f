//! Times one Adam update of the critic ensemble and of the actor (through `−min Q` of a frozen
//! critic copy) at batch 256
//! for the `paper` and `cpu` presets on Lift's dimensions (57-D stacked state, 7-D action), and
//! one forward of each at batch 1 (the rollout path). This is the measurement behind
//! `NetsConfig::cpu`'s doc comment.
//!
//! `cargo run -p dgn-core --release --example net_step_time [-- paper|cpu] [steps]`

use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Distribution, Tensor};
use dgn_core::advanced::nets::NetsConfig;
use dgn_core::Preset;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let presets = match args.get(1).map(String::as_str) {
        Some("paper") => vec![Preset::Paper],
        Some("cpu") => vec![Preset::Cpu],
        _ => vec![Preset::Cpu, Preset::Paper],
    };
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(30);
    let device = Device::flex().autodiff();
    device.seed(0);
    let (obs_dim, act_dim, batch) = (57, 7, 256);
    for preset in presets {
        let cfg = NetsConfig::preset(preset, obs_dim, act_dim);
        let mut critic = cfg.critic.init(&device);
        let mut actor = cfg.actor.init(&device);
        let mut critic_opt = AdamConfig::new().init();
        let mut actor_opt = AdamConfig::new().init();
        let s = Tensor::<2>::random([batch, obs_dim], Distribution::Normal(0.0, 1.0), &device);
        let a = Tensor::<2>::random([batch, act_dim], Distribution::Uniform(-1.0, 1.0), &device);
        let y = Tensor::<1>::random([batch], Distribution::Normal(0.0, 1.0), &device);
        let mut time_critic = 0.0;
        let mut time_actor = 0.0;
        for it in 0..steps + 3 {
            let t0 = Instant::now();
            let q = critic.forward(s.clone(), a.clone());
            let [m, b] = q.dims();
            let loss =
                (q - y.clone().unsqueeze::<2>().expand([m, b])).square().sum().div_scalar(b as f64);
            let grads = GradientsParams::from_grads(loss.backward(), &critic);
            critic = critic_opt.step(1e-4, critic, grads);
            let t1 = Instant::now();
            // The actor loss only needs ∂Q/∂a: a plain-device copy of the critic (`valid()`)
            // skips its weight gradients (measured 49 → 20 ms at the cpu preset).
            let pi = actor.forward(s.clone());
            let loss = -critic.valid().forward(s.clone(), pi).min_dim(0).mean();
            let grads = GradientsParams::from_grads(loss.backward(), &actor);
            actor = actor_opt.step(1e-4, actor, grads);
            let t2 = Instant::now();
            if it >= 3 {
                time_critic += (t1 - t0).as_secs_f64();
                time_actor += (t2 - t1).as_secs_f64();
            }
        }
        let (c, a_) = (time_critic / steps as f64, time_actor / steps as f64);
        let per_env_step = 2.5 * c + 0.5 * a_;
        let eval = actor.valid();
        let s1 = Tensor::<2>::random([1, obs_dim], Distribution::Normal(0.0, 1.0), &Device::flex());
        let t0 = Instant::now();
        for _ in 0..200 {
            let _ = eval.forward(s1.clone()).into_data();
        }
        let rollout = t0.elapsed().as_secs_f64() / 200.0;
        println!(
            "{preset:?}: critic {} params, actor {} params | critic step {:.1} ms, actor step {:.1} ms \
             | learning per env step {:.1} ms → 50k env steps {:.0} min | batch-1 actor {:.0} µs",
            critic.num_params(),
            actor.num_params(),
            c * 1e3,
            a_ * 1e3,
            per_env_step * 1e3,
            per_env_step * 50_000.0 / 60.0,
            rollout * 1e6,
        );
    }
}
