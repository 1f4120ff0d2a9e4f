//! `dgn`: the dgn-rs command line.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use clap::{Parser, Subcommand};
use envs::sim::{Data, Model, ObjKind, Warning};
use envs::TaskKind;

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
    /// Replay every demo of a robosuite/robomimic HDF5 file open-loop against its recorded states.
    Replay {
        file: PathBuf,
        /// Task, if the file does not say (lift, can, square, tool_hang).
        #[arg(long, value_parser = parse_task)]
        task: Option<TaskKind>,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Generate robomimic-format demos with the scripted experts (successful episodes only).
    Demos {
        #[arg(long, value_parser = parse_task)]
        task: TaskKind,
        /// Number of successful demos to keep.
        #[arg(long)]
        n: usize,
        /// ph: one proficient strategy; mh: three operators (better/okay/worse) with masks.
        #[arg(long, default_value = "ph", value_parser = dgn_rs::demos::DatasetStyle::parse)]
        style: dgn_rs::demos::DatasetStyle,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output HDF5 file.
        #[arg(short = 'o', long = "out")]
        out: PathBuf,
        /// Print the generation statistics as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Summarise a robomimic/robosuite demo file: demos, lengths, masks, keys, action ranges.
    Inspect { file: PathBuf },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: Bench,
    },
}

#[derive(Subcommand)]
enum Bench {
    /// Single-thread env steps/s under random actions vs raw mj_step on the same model.
    Env {
        #[arg(long, value_parser = parse_task, default_value = "lift")]
        task: TaskKind,
        #[arg(long, default_value_t = 400)]
        steps: usize,
        #[arg(long, default_value_t = 3)]
        reps: usize,
        /// Take the objects robosuite parks at (10, 10, 10) out of the contact solve
        /// (EnvConfig::simulate_parked_objects = false).
        #[arg(long)]
        skip_parked_contacts: bool,
        #[arg(long)]
        json: bool,
    },
}

fn parse_task(s: &str) -> Result<TaskKind, String> {
    TaskKind::parse(s)
        .ok_or_else(|| format!("unknown task {s:?}; expected one of lift, can, square, tool_hang"))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model { file, steps } => model_info(&file, steps),
        Command::Replay { file, task, json } => replay(&file, task, json),
        Command::Demos { task, n, style, seed, out, json } => {
            demos(task, n, style, seed, &out, json)
        }
        Command::Inspect { file } => {
            dgn_rs::inspect::inspect(&file).map(|s| print!("{s}")).map_err(Into::into)
        }
        Command::Bench { what: Bench::Env { task, steps, reps, skip_parked_contacts, json } } => {
            bench_env(task, steps, reps, !skip_parked_contacts, json)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

type CliResult = Result<(), Box<dyn std::error::Error>>;

fn demos(
    task: TaskKind,
    n: usize,
    style: dgn_rs::demos::DatasetStyle,
    seed: u64,
    out: &std::path::Path,
    json: bool,
) -> CliResult {
    let stats = dgn_rs::demos::generate(task, n, style, seed, out, !json)?;
    if json {
        println!("{}", serde_json::to_string(&stats)?);
    } else {
        println!(
            "{}: {} demos ({} samples, mean length {:.1}) from {} attempts ({:.0}% success) -> {}",
            stats.task,
            stats.demos,
            stats.samples,
            stats.mean_length,
            stats.attempts,
            100.0 * stats.success_rate,
            out.display()
        );
    }
    Ok(())
}

fn replay(file: &std::path::Path, task: Option<TaskKind>, json: bool) -> CliResult {
    let r = dgn_rs::replay::replay_file(file, task)?;
    if json {
        println!("{}", serde_json::to_string(&r)?);
        return Ok(());
    }
    println!("{}: max |Δqpos| {:.3e}", r.file, r.max_qpos_err);
    for d in &r.demos {
        println!(
            "  {:<10} {:>5} steps  max |Δqpos| {:.3e}  success recorded {} replayed {}",
            d.name, d.steps, d.max_qpos_err, d.recorded_success, d.replayed_success
        );
        for (k, e) in &d.max_obs_err {
            println!("      obs {k:<28} {e:.3e}");
        }
    }
    Ok(())
}

fn bench_env(task: TaskKind, steps: usize, reps: usize, parked: bool, json: bool) -> CliResult {
    if steps == 0 || reps == 0 {
        return Err("--steps and --reps must be positive".into());
    }
    let mut runs: Vec<_> = (0..reps)
        .map(|r| dgn_rs::bench::bench_env(task, steps, r as u64, parked))
        .collect::<Result<_, _>>()?;
    runs.sort_by(|a, b| a.env_steps_per_s.total_cmp(&b.env_steps_per_s));
    let median = runs[runs.len() / 2].clone();
    if json {
        println!("{}", serde_json::json!({"median": median, "runs": runs}));
        return Ok(());
    }
    println!(
        "{task}: {:.1} env steps/s (median of {reps}; min {:.1}, max {:.1}); env step {:.0} µs; raw mj_step {:.1} µs; env step / (25 × mj_step) = {:.3}; {:.1} contacts; reset {:.2} ms",
        median.env_steps_per_s,
        runs[0].env_steps_per_s,
        runs[runs.len() - 1].env_steps_per_s,
        median.env_step_us,
        median.mj_step_us,
        median.overhead_ratio,
        median.mean_contacts,
        median.reset_ms
    );
    Ok(())
}

fn model_info(file: &std::path::Path, steps: usize) -> CliResult {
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
