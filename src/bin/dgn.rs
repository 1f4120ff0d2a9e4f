//! `dgn`: the dgn-rs command line.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use clap::{Parser, Subcommand};
use envs::sim::{Data, Model, ObjKind, Warning};

#[derive(Parser)]
#[command(name = "dgn", version, about = "Data-Guided Noise on robosuite tasks over MuJoCo")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Load an MJCF model, print its sizes and named objects, and time raw mj_step.
    Model {
        /// Path to the MJCF file.
        file: PathBuf,
        /// Number of mj_step calls to time (0 skips stepping).
        #[arg(long, default_value_t = 2000)]
        steps: usize,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model { file, steps } => model_info(&file, steps),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn model_info(file: &std::path::Path, steps: usize) -> Result<(), Box<dyn std::error::Error>> {
    let version = envs::sim::mujoco_version()?;
    let t0 = Instant::now();
    let model = Arc::new(Model::from_xml_file(file)?);
    let load_s = t0.elapsed().as_secs_f64();
    println!("model      {}", model.origin());
    println!("mujoco     {version} (load {:.3} s)", load_s);
    println!(
        "sizes      nq {} nv {} nu {} nbody {} njnt {} ngeom {} nsite {} nmesh {}",
        model.nq(),
        model.nv(),
        model.nu(),
        model.nbody(),
        model.njnt(),
        model.ngeom(),
        model.nsite(),
        model.nmesh()
    );
    println!("timestep   {} s, state length {}", model.timestep(), model.state_len());
    let names = |kind, n: usize| -> String {
        (0..n).filter_map(|i| model.name(kind, i)).collect::<Vec<_>>().join(" ")
    };
    println!("joints     {}", names(ObjKind::Joint, model.njnt()));
    println!("actuators  {}", names(ObjKind::Actuator, model.nu()));
    println!("sites      {}", names(ObjKind::Site, model.nsite()));
    if steps == 0 {
        return Ok(());
    }
    let mut data = Data::new(model.clone())?;
    let t0 = Instant::now();
    for _ in 0..steps {
        data.step()?;
    }
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "mj_step    {steps} steps in {dt:.3} s: {:.1} µs/step, {:.0} steps/s, {:.0}× real time",
        1e6 * dt / steps as f64,
        steps as f64 / dt,
        steps as f64 * model.timestep() / dt
    );
    let warned: Vec<String> = Warning::ALL
        .iter()
        .filter(|&&w| data.warning_count(w) > 0)
        .map(|w| format!("{w:?}×{}", data.warning_count(*w)))
        .collect();
    if !warned.is_empty() {
        println!("warnings   {}", warned.join(" "));
    }
    Ok(())
}
