//! Where a fused critic update's time goes (batch 256, Lift dims): TD target (burn target actor
//! plus 2 target members), forward + backward, Adam + Polyak, and the actor step's critic part.
//! `cargo run -p dgn-core --release --example profile_fused [-- paper] [THREADS]`

use std::time::Instant;

use burn::tensor::{Device, Distribution, Tensor};
use dgn_core::advanced::fused::adam::AdamHyper;
use dgn_core::advanced::fused::{FusedCritic, Params};
use dgn_core::advanced::host;
use dgn_core::advanced::nets::NetsConfig;
use dgn_core::Preset;

fn main() {
    let mut args = std::env::args().skip(1);
    let preset = match args.next().as_deref() {
        Some("paper") => Preset::Paper,
        _ => Preset::Cpu,
    };
    dgn_core::set_threads(args.next().and_then(|t| t.parse().ok()).unwrap_or(1));
    dgn_core::tune_allocator();
    let plain = Device::flex();
    let nets = NetsConfig::preset(preset, 57, 7);
    let critic = nets.critic.init(&plain);
    let actor_t = nets.actor.init(&plain);
    let mut f = FusedCritic::from_modules(&critic, &critic, AdamHyper::with_epsilon(1e-8)).unwrap();
    let (b, d_in) = (256, 64);
    let x = host(Tensor::<2>::random([b, d_in], Distribution::Uniform(-1.0, 1.0), &plain));
    let y = host(Tensor::<1>::random([b], Distribution::Uniform(-1.0, 1.0), &plain));
    let s = Tensor::<2>::random([b, 57], Distribution::Uniform(-1.0, 1.0), &plain);
    let iters = 30;
    let time = |name: &str, f: &mut dyn FnMut()| {
        for _ in 0..3 {
            f();
        }
        let mut ms: Vec<f64> = (0..iters)
            .map(|_| {
                let t = Instant::now();
                f();
                1e3 * t.elapsed().as_secs_f64()
            })
            .collect();
        ms.sort_by(f64::total_cmp);
        println!("{name:<40} median {:7.2} ms, min {:7.2} ms", ms[iters / 2], ms[0]);
    };
    time("target actor forward (burn)", &mut || {
        std::hint::black_box(host(actor_t.forward(s.clone())));
    });
    time("target: 2 members forward", &mut || {
        std::hint::black_box(f.q_values(Params::Target, &[3, 1], &x, b));
    });
    time("online: 5 members forward", &mut || {
        std::hint::black_box(f.q_values(Params::Online, &[0, 1, 2, 3, 4], &x, b));
    });
    time("loss + backward (5 members)", &mut || {
        std::hint::black_box(f.loss_and_grad(&x, &y));
    });
    time("update (loss + backward + Adam/Polyak)", &mut || {
        std::hint::black_box(f.update(&x, &y, 1e-4, 0.01));
    });
    time("actor's critic part (fwd + dQ/da)", &mut || {
        std::hint::black_box(f.min_q_loss_and_input_grad(&x, b, 57));
    });
}
