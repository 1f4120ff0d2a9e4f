//! Where a critic update's time goes (cpu preset, batch 256, Lift dims): TD target, forward,
//! backward, Adam, Polyak. `cargo run -p dgn-core --release --example profile_critic [-- paper]`

use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Distribution, Tensor};
use dgn_core::advanced::nets::NetsConfig;
use dgn_core::Preset;

fn main() {
    let preset = match std::env::args().nth(1).as_deref() {
        Some("paper") => Preset::Paper,
        _ => Preset::Cpu,
    };
    let dev = Device::flex().autodiff();
    let plain = Device::flex();
    let mut nets = NetsConfig::preset(preset, 57, 7);
    // Ablations for profiling: NO_LN=1 drops the LayerNorms, MEMBERS=k changes the ensemble size.
    if std::env::var("NO_LN").is_ok() {
        nets.critic.layer_norm = false;
    }
    if let Some(m) = std::env::var("MEMBERS").ok().and_then(|v| v.parse().ok()) {
        nets.critic.members = m;
    }
    let members = nets.critic.members;
    let mut critic = nets.critic.init(&dev);
    let mut target = critic.valid();
    let actor_t = nets.actor.init(&plain);
    let mut opt = AdamConfig::new().with_epsilon(1e-8).init();
    let s = Tensor::<2>::random([256, 57], Distribution::Normal(0.0, 1.0), &plain);
    let a = Tensor::<2>::random([256, 7], Distribution::Uniform(-1.0, 1.0), &plain);
    let (mut t_tgt, mut t_fwd, mut t_bwd, mut t_opt, mut t_pol) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let n = 30;
    for it in 0..n + 5 {
        let t0 = Instant::now();
        let a2 = actor_t.forward(s.clone());
        let y = target.forward(s.clone(), a2).min_dim(0).reshape([256]);
        let _ = y.clone().into_data();
        let t1 = Instant::now();
        let sd = Tensor::<2>::from_data(s.clone().into_data(), &dev);
        let ad = Tensor::<2>::from_data(a.clone().into_data(), &dev);
        let q = critic.forward(sd, ad);
        let yd =
            Tensor::<1>::from_data(y.into_data(), &dev).unsqueeze::<2>().expand([members, 256]);
        let loss = (q - yd).square().sum_dim(0).mean();
        let _ = loss.clone().into_data();
        let t2 = Instant::now();
        let grads = GradientsParams::from_grads(loss.backward(), &critic);
        let t3 = Instant::now();
        critic = opt.step(1e-4, critic, grads);
        let _ = critic.head.bias.val().into_data();
        let t4 = Instant::now();
        target = dgn_core::advanced::soft_update(target, &critic, 0.01);
        let _ = target.head.bias.val().into_data();
        let t5 = Instant::now();
        if it >= 5 {
            t_tgt += (t1 - t0).as_secs_f64();
            t_fwd += (t2 - t1).as_secs_f64();
            t_bwd += (t3 - t2).as_secs_f64();
            t_opt += (t4 - t3).as_secs_f64();
            t_pol += (t5 - t4).as_secs_f64();
        }
    }
    let ms = |x: f64| 1e3 * x / n as f64;
    println!(
        "{preset:?} (members {members}, LayerNorm {}): target {:.1} ms | forward+loss {:.1} ms | backward {:.1} ms | Adam {:.1} ms | Polyak {:.1} ms | total {:.1} ms",
        nets.critic.layer_norm,
        ms(t_tgt), ms(t_fwd), ms(t_bwd), ms(t_opt), ms(t_pol), ms(t_tgt + t_fwd + t_bwd + t_opt + t_pol)
    );
}
