//! Trains DGN on Lift with the `cpu` preset and the default demos (generated into the cache on
//! first use), showing progress, then prints the success curve.
//!
//! `cargo run --release --example lift [-- --steps N --seed S --algo rlpd --out DIR]`

use std::path::PathBuf;

use dgn_rs::train::{resolve_config, run, success_curve, ConfigRequest, ProgressObserver};
use envs::TaskKind;

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn real_main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut req = ConfigRequest {
        task: Some(TaskKind::Lift),
        algo: Some(dgn_core::Algo::Dgn),
        preset: Some("cpu".into()),
        ..Default::default()
    };
    let mut out = None;
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || it.next().cloned().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--steps" => req.overrides.push(("steps".into(), value()?)),
            "--seed" => req.overrides.push(("seed".into(), value()?)),
            "--threads" => req.overrides.push(("threads".into(), value()?)),
            "--eval-every" => req.overrides.push(("eval_every".into(), value()?)),
            "--algo" => req.algo = Some(dgn_core::Algo::parse(&value()?)?),
            "--out" => out = Some(PathBuf::from(value()?)),
            _ => {
                return Err(format!(
                    "unknown argument {flag}; see the doc comment of examples/lift.rs"
                ))
            }
        }
    }
    let cfg = resolve_config(&req)?;
    let out = out.unwrap_or_else(|| {
        let stamp = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        PathBuf::from(format!("runs/example-lift-{}-seed{}-{stamp}", cfg.algo.name(), cfg.seed))
    });
    println!(
        "Lift, {} (cpu preset), seed {}, {} env steps, eval every {} on {} episodes -> {}",
        cfg.algo.name(),
        cfg.seed,
        cfg.steps,
        cfg.eval_every,
        cfg.eval_episodes,
        out.display()
    );
    let mut obs = ProgressObserver::new(true).with_task(cfg.task);
    // dgn-core leaves the allocator alone; a training program opts in.
    dgn_core::tune_allocator();
    let summary = run(&cfg, &out, false, &mut obs)?;
    drop(obs);
    println!("\nsuccess curve (deterministic policy, {} episodes per point):", cfg.eval_episodes);
    print!("{}", success_curve(&summary.evals));
    Ok(())
}
