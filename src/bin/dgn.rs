//! `dgn`: the dgn-rs command line.

use std::path::{Path, PathBuf};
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
        /// Physics order to replay in (fast or robosuite). Default: the one the file records
        /// (dgn-rs demos), else robosuite's (robosuite's and robomimic's own files).
        #[arg(long, value_parser = envs::PhysicsOrder::parse)]
        physics: Option<envs::PhysicsOrder>,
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
        /// Physics order to simulate in (fast or robosuite), recorded in data@env_args.
        #[arg(long, default_value = "fast", value_parser = envs::PhysicsOrder::parse)]
        physics: envs::PhysicsOrder,
        /// Output HDF5 file.
        #[arg(short = 'o', long = "out")]
        out: PathBuf,
        /// Print the generation statistics as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Summarise a robomimic/robosuite demo file: demos, lengths, masks, keys, action ranges.
    /// Exits non-zero, after a `problems:` section, if the file fails the checks `dgn replay`
    /// and training run.
    Inspect {
        file: PathBuf,
        /// What the file must be fit for: train, replay or any (both).
        #[arg(long = "for", value_enum, default_value = "any")]
        purpose: dgn_rs::inspect::Purpose,
        /// Print one JSON object (summary, problems, usable_for_*) instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Train DGN or a baseline (RLPD, IBRL, RFT, IQL, BC) on a task; writes config.toml,
    /// eval.csv, train.csv and checkpoints.
    Train(Box<TrainArgs>),
    /// Run a sweep spec's grid of runs (experiments/*.toml) locally or as a Slurm job array;
    /// re-running skips finished runs and resumes unfinished ones. `dgn sweep status DIR`
    /// shows where each run stands.
    Sweep(Box<SweepArgs>),
    /// Plot an eval.csv column (success rate) vs env steps, mean ± s.e. over seeds, one panel
    /// per task, from sweep directories (manifest.json) or run directories; writes FIG.csv too.
    Plot(PlotArgs),
    /// The paper's claims C1–C5, each read by its decision rule (docs/RESULTS.md) from its
    /// figure's published sweep ROOT/fig{3..7}_SCALE: supported, not supported, inconclusive,
    /// or not yet measured while a curve lacks 3 seeds at the budget. Prints a markdown table.
    Claims {
        /// Where the published sweeps are (scripts/sweep-publish --to ROOT).
        #[arg(default_value = "docs/sweeps")]
        root: PathBuf,
        /// The sweeps' scale suffix: fig3_<SCALE>.
        #[arg(long, default_value = "cpu")]
        scale: String,
        /// The env steps a seed must reach to count.
        #[arg(long, default_value_t = 30000)]
        budget: u64,
    },
    /// Render a run's policy, or a demo file's demos, to an animated GIF (headless: EGL and
    /// Mesa's software rasteriser, no display or GPU). Frames are captioned with the episode,
    /// step and success; an episode's last frame has a green (success) or red border.
    Video(Box<VideoArgs>),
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
    /// Headless frame time (render and read-back of a captioned frame) against the env step,
    /// and the GIF encoder's time per frame, over one random-action episode.
    Render {
        #[arg(long, value_parser = parse_task, default_value = "lift")]
        task: TaskKind,
        #[arg(long, default_value = "frontview")]
        camera: String,
        #[arg(long, default_value = "320x240", value_parser = parse_size)]
        size: (usize, usize),
        #[arg(long, default_value_t = 200)]
        frames: usize,
        /// Anti-aliasing samples per pixel (MuJoCo's default: 4).
        #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(0..=16))]
        msaa: u32,
        #[arg(long)]
        json: bool,
    },
    /// One short training run of a shipped config and where its loop's time went per env step
    /// (learner, env, acting, evaluation, DGN, replay, logging, checkpoints), measured in that
    /// run, with overhead_ratio = wall / (learner + env). Pretraining is cut short.
    Train {
        #[arg(long, value_parser = parse_task, default_value = "lift")]
        task: TaskKind,
        #[arg(long, default_value = "dgn", value_parser = dgn_core::Algo::parse)]
        algo: dgn_core::Algo,
        #[arg(long, default_value = "cpu")]
        preset: String,
        #[arg(long, default_value_t = 5000)]
        steps: u64,
        /// Tensor-backend threads (0 = all cores).
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// KEY=VALUE config overrides (e.g. --set eval_every=1000), applied last.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        #[arg(long)]
        json: bool,
    },
    /// The CPU's FP32 peak (a register FMA loop) and a 1024³ GEMM, for the learner's efficiency.
    Peak {
        /// Threads of the all-core figure (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        #[arg(long)]
        json: bool,
    },
    /// Critic/actor updates per second and the DGN refit time at batch 256 on Lift's dimensions.
    Learner {
        /// paper (3x1024) or cpu (3x256).
        #[arg(long, default_value = "cpu", value_parser = dgn_core::Preset::parse)]
        preset: dgn_core::Preset,
        /// Timed updates of each kind.
        #[arg(long, default_value_t = 40)]
        iters: usize,
        /// Tensor-backend threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Leave glibc's malloc thresholds at their defaults (to measure `tune_allocator`).
        #[arg(long)]
        default_malloc: bool,
        /// The critic's implementation: fused (default) or burn (the reference path).
        #[arg(long, default_value = "fused", value_parser = dgn_core::Learner::parse)]
        learner: dgn_core::Learner,
        /// Where the learner runs: cpu, or cuda[:N] (a build with --features cuda; the learner
        /// is then burn's).
        #[arg(long, default_value = "cpu", value_parser = dgn_core::Compute::parse)]
        device: dgn_core::Compute,
        #[arg(long)]
        json: bool,
    },
}

fn bench_peak(threads: usize, json: bool) -> CliResult {
    dgn_core::set_threads(threads);
    let p = dgn_rs::bench_peak::bench_peak(dgn_core::threads(threads));
    if json {
        println!("{}", serde_json::to_string(&p)?);
    } else {
        println!(
            "FP32 peak ({} FMA loop): {:.1} GFLOP/s on 1 thread, {:.1} on {} threads; 1024³ gemm on 1 thread {:.1} GFLOP/s",
            p.isa, p.fma_gflop_per_s_1, p.fma_gflop_per_s_all, p.threads, p.gemm_1024_gflop_per_s_1
        );
    }
    Ok(())
}

fn bench_train(
    task: TaskKind,
    algo: dgn_core::Algo,
    preset: String,
    (steps, threads): (u64, usize),
    set: &[String],
    json: bool,
) -> CliResult {
    let overrides = parse_sets(set)?;
    let spec =
        dgn_rs::bench_train::TrainBenchSpec { task, algo, preset, steps, threads, overrides };
    let b = dgn_rs::bench_train::bench_train(&spec)?;
    if json {
        println!("{}", serde_json::to_string(&b)?);
    } else {
        print!("{}", dgn_rs::bench_train::table(&b));
    }
    Ok(())
}

fn bench_render(
    task: TaskKind,
    camera: &str,
    size: (usize, usize),
    frames: (usize, u32),
    json: bool,
) -> CliResult {
    let b = dgn_rs::bench_render::bench_render(task, camera, size, frames, 0)?;
    if json {
        println!("{}", serde_json::to_string(&b)?);
    } else {
        println!(
            "{} {} {}x{} ({} samples) on {}: {:.2} ms/frame vs {:.2} ms/env step ({:.2}x); GIF {:.2} ms/frame, {:.0} kB/frame",
            b.task,
            b.camera,
            b.width,
            b.height,
            b.multisamples,
            b.gl,
            b.render_ms,
            b.env_step_ms,
            b.render_per_env_step,
            b.gif_ms_per_frame,
            b.gif_bytes_per_frame / 1e3
        );
    }
    Ok(())
}

#[derive(clap::Args)]
struct TrainArgs {
    /// A TOML config (see configs/); otherwise the shipped configs/<task>_<algo>[_cpu].toml.
    #[arg(long)]
    config: Option<PathBuf>,
    #[arg(long, value_parser = parse_task)]
    task: Option<TaskKind>,
    /// rlpd, dgn, ibrl, rft, iql or bc.
    #[arg(long, value_parser = dgn_core::Algo::parse)]
    algo: Option<dgn_core::Algo>,
    /// paper (official 3x1024 nets) or cpu (3x256); picks the shipped config without --config.
    #[arg(long)]
    preset: Option<String>,
    #[arg(long)]
    seed: Option<u64>,
    /// Run directory (default runs/<task>_<algo>_<preset>_seed<S>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Env-step budget.
    #[arg(long)]
    steps: Option<u64>,
    #[arg(long)]
    eval_every: Option<u64>,
    #[arg(long)]
    eval_episodes: Option<usize>,
    /// A robomimic HDF5 demo file (default: the task's generated default dataset).
    #[arg(long)]
    demos: Option<PathBuf>,
    /// Use the first N demos.
    #[arg(long)]
    num_demos: Option<usize>,
    /// Use the demos of mask/<FILTER> (e.g. worse).
    #[arg(long)]
    filter: Option<String>,
    /// Threads for the tensor backend and evaluation (0 = all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Any config field: --set td3.tau=0.005 --set dgn.update_every=500 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Continue the run in DIR from its latest checkpoint (with its config.toml).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["config", "task", "algo", "preset", "seed", "out", "steps", "eval_every", "eval_episodes", "demos", "num_demos", "filter", "set"])]
    resume: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Film evaluations: at the first one at or past every N env steps (and the last), its
    /// first --video-episodes episodes side by side into <run>/videos/eval-step-<S>.gif.
    #[arg(long, value_name = "N")]
    video_every: Option<u64>,
    /// Episodes per evaluation video (at most eval_episodes).
    #[arg(long, default_value_t = 2, requires = "video_every")]
    video_episodes: usize,
    /// Keep a copy of the policy at every checkpoint in <run>/policies/step-<S>/ (a run
    /// otherwise keeps only its newest), for `dgn video RUN --checkpoint S`.
    #[arg(long)]
    keep_policies: bool,
    /// Where the learner trains: cpu, or cuda[:N] (a build with --features cuda). Not part of
    /// the run's config: a run resumes on either device.
    #[arg(long, default_value = "cpu", value_parser = dgn_core::Compute::parse)]
    device: dgn_core::Compute,
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct SweepArgs {
    #[command(subcommand)]
    cmd: Option<SweepCmd>,
    /// The sweep spec (see experiments/README.md). Several specs (--local) share one queue in
    /// the order given, and a run two of them name (a shared store's run) trains once.
    #[arg(required = true)]
    spec: Vec<PathBuf>,
    /// The sweep directory (default sweeps/<spec name>); one spec only.
    #[arg(long, conflicts_with = "root")]
    out: Option<PathBuf>,
    /// Each spec's sweep directory is ROOT/<spec name> (default sweeps).
    #[arg(long)]
    root: Option<PathBuf>,
    /// Any config field for every run, after the spec's: --set steps=15000 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Print the runs the spec expands to and exit.
    #[arg(long)]
    dry_run: bool,
    /// Run as child processes here (the default).
    #[arg(long, conflicts_with = "slurm")]
    local: bool,
    /// Runs at once (--local).
    #[arg(long, default_value_t = 1, conflicts_with = "slurm")]
    jobs: usize,
    /// Threads per run (--local; 0: the cores shared out over the jobs).
    #[arg(long, default_value_t = 0, conflicts_with = "slurm")]
    threads: usize,
    /// Submit one sbatch job array, one task per unfinished run.
    #[arg(long)]
    slurm: bool,
    #[arg(long, requires = "slurm")]
    partition: Option<String>,
    /// Time limit per task (sbatch --time, e.g. 12:00:00).
    #[arg(long, requires = "slurm")]
    time: Option<String>,
    /// CPUs per task; each run uses that many threads.
    #[arg(long, requires = "slurm")]
    cpus_per_task: Option<usize>,
    #[arg(long, requires = "slurm")]
    mem: Option<String>,
    /// At most this many tasks at once (--array=…%N).
    #[arg(long, requires = "slurm")]
    throttle: Option<usize>,
    /// More #SBATCH options, verbatim (repeatable): --sbatch-arg=--account=rl
    #[arg(long = "sbatch-arg", requires = "slurm", allow_hyphen_values = true)]
    sbatch_arg: Vec<String>,
    /// Return after submitting, printing the job id.
    #[arg(long, requires = "slurm")]
    no_wait: bool,
    /// Seconds between squeue polls.
    #[arg(long, default_value_t = 2.0, requires = "slurm")]
    poll: f64,
}

#[derive(Subcommand)]
enum SweepCmd {
    /// One line per run of a sweep directory: state, last step, last evaluation.
    Status {
        dir: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// Start or resume run INDEX of a sweep (what the executors run; INDEX defaults to
    /// $SLURM_ARRAY_TASK_ID).
    #[command(hide = true)]
    RunTask {
        dir: PathBuf,
        #[arg(long)]
        index: Option<usize>,
        #[arg(long, default_value_t = 1)]
        threads: usize,
    },
}

fn parse_sets(sets: &[String]) -> Result<Vec<(String, String)>, String> {
    sets.iter()
        .map(|kv| {
            let (k, v) =
                kv.split_once('=').ok_or_else(|| format!("--set {kv:?}: expected KEY=VALUE"))?;
            Ok((k.trim().to_string(), v.trim().to_string()))
        })
        .collect()
}

fn sweep(a: SweepArgs) -> CliResult {
    use dgn_rs::sweep;
    match a.cmd {
        Some(SweepCmd::Status { dir, json }) => {
            let rows = sweep::status::collect(&dir)?;
            if json {
                println!("{}", serde_json::to_string(&rows)?);
            } else {
                print!("{}", sweep::status::table(&rows));
            }
            return Ok(());
        }
        Some(SweepCmd::RunTask { dir, index, threads }) => {
            let index = match index {
                Some(i) => i,
                None => std::env::var("SLURM_ARRAY_TASK_ID")
                    .ok()
                    .and_then(|v| v.parse().ok())
                    .ok_or("run-task: no --index and no SLURM_ARRAY_TASK_ID")?,
            };
            return Ok(sweep::run_task(&dir, index, threads)?);
        }
        None => {}
    }
    if a.spec.is_empty() {
        return Err("a sweep spec is required".into());
    }
    let place = sweep::Place { out: a.out.as_deref(), root: a.root.as_deref() };
    let extra = parse_sets(&a.set)?;
    if a.dry_run {
        print!("{}", sweep::dry_run(&a.spec, place, &extra)?);
        return Ok(());
    }
    let exec = if a.slurm {
        if !(a.poll > 0.0 && a.poll.is_finite()) {
            return Err(format!("--poll {}: expected a positive number of seconds", a.poll).into());
        }
        sweep::Executor::Slurm(sweep::slurm::SlurmOptions {
            spec: sweep::spec::SlurmSpec {
                partition: a.partition,
                time: a.time,
                cpus_per_task: a.cpus_per_task,
                mem: a.mem,
                throttle: a.throttle,
                extra: a.sbatch_arg,
            },
            no_wait: a.no_wait,
            poll: std::time::Duration::from_secs_f64(a.poll),
        })
    } else {
        sweep::Executor::Local { jobs: a.jobs, threads: a.threads }
    };
    Ok(sweep::sweep(&a.spec, place, &extra, exec)?)
}

fn train(a: TrainArgs) -> CliResult {
    use dgn_rs::train::{resolve_config, ConfigRequest, Flags};
    let (cfg, out, resume) = if let Some(dir) = &a.resume {
        let file = dir.join("config.toml");
        if !file.is_file() {
            return Err(format!("--resume {}: no config.toml there", dir.display()).into());
        }
        let flags = Flags { threads: a.threads, ..Flags::default() };
        let req = ConfigRequest { file: Some(file), flags, ..Default::default() };
        (resolve_config(&req)?, dir.clone(), true)
    } else {
        if let Some(p) = &a.demos {
            if !p.is_file() {
                return Err(format!("--demos {}: no such file", p.display()).into());
            }
        }
        let flags = Flags {
            seed: a.seed,
            steps: a.steps,
            eval_every: a.eval_every,
            eval_episodes: a.eval_episodes,
            threads: a.threads,
            demos: a.demos.clone(),
            num_demos: a.num_demos,
            filter: a.filter.clone(),
        };
        let req = ConfigRequest {
            file: a.config.clone(),
            task: a.task,
            algo: a.algo,
            preset: a.preset.clone(),
            flags,
            overrides: parse_sets(&a.set)?,
        };
        let cfg = resolve_config(&req)?;
        let out = a.out.clone().unwrap_or_else(|| {
            PathBuf::from(format!(
                "runs/{}_{}_{}_seed{}",
                cfg.task.name(),
                cfg.algo.name(),
                cfg.preset.name(),
                cfg.seed
            ))
        });
        if out.join("checkpoints").exists() || out.join("eval.csv").exists() {
            return Err(format!(
                "{} already holds a run; continue it with --resume {0} or pick another --out",
                out.display()
            )
            .into());
        }
        (cfg, out, false)
    };
    let mut cfg = cfg;
    cfg.train.device = a.device;
    eprintln!("run directory {}", out.display());
    let mut obs = dgn_rs::train::ProgressObserver::new(!a.quiet).with_task(cfg.task);
    if let Some(every) = a.video_every {
        obs = obs.with_videos(dgn_rs::video::EvalVideos::new(&out, &cfg, every, a.video_episodes)?);
    }
    if a.keep_policies {
        obs = obs.keeping_policies(&out);
    }
    // dgn-core leaves the allocator alone; this program opts in (see its docs).
    dgn_core::tune_allocator();
    let summary = dgn_rs::train::run(&cfg, &out, resume, &mut obs)?;
    drop(obs);
    print!("{}", dgn_rs::train::success_curve(&summary.evals));
    Ok(())
}

#[derive(clap::Args)]
struct VideoArgs {
    /// A run directory (its newest policy: the latest checkpoint's, or the finished run's), or
    /// a policy directory (a run's policy/ or a copy of it kept aside).
    #[arg(required_unless_present = "demos", conflicts_with = "demos")]
    run: Option<PathBuf>,
    /// The policy a checkpoint at env step S kept (a run trained with --keep-policies), instead
    /// of the newest.
    #[arg(long, value_name = "S", requires = "run")]
    checkpoint: Option<u64>,
    /// Render this demo file's demos instead (robomimic/robosuite HDF5), from their states.
    #[arg(long, value_name = "FILE")]
    demos: Option<PathBuf>,
    /// The demos to render, comma-separated (default: the first --episodes).
    #[arg(long, value_delimiter = ',', requires = "demos")]
    demo: Vec<String>,
    /// The task, if the demo file does not say.
    #[arg(long, value_parser = parse_task, requires = "demos")]
    task: Option<TaskKind>,
    /// Policy episodes, or demos, to render.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=64))]
    episodes: u64,
    /// Reset seed of the first policy episode (episode i resets from SEED + i).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A camera of the scene (frontview, agentview, birdview, sideview, robot0_robotview,
    /// robot0_eye_in_hand) or `free`.
    #[arg(long, default_value = "frontview")]
    camera: String,
    /// Pixels of each episode's frame, WIDTHxHEIGHT.
    #[arg(long, default_value = "320x240", value_parser = parse_size)]
    size: (usize, usize),
    /// Show the episodes side by side, COLUMNS per row (no value: one row), instead of one
    /// after another.
    #[arg(long, value_name = "COLUMNS", num_args = 0..=1, default_missing_value = "0")]
    grid: Option<usize>,
    /// A frame every STRIDE env steps (the GIF still plays in real time).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=100))]
    stride: u64,
    /// Colours: groups (by role: arm, gripper, table, floor, and a sky) or plain (the
    /// models' own collision colours).
    #[arg(long, default_value = "groups", value_parser = parse_look)]
    look: envs::sim::Look,
    /// Anti-aliasing samples per pixel (0: none, ~3x faster to render).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(0..=16))]
    msaa: u32,
    /// The GIF to write.
    #[arg(short = 'o', long = "out")]
    out: PathBuf,
    /// Print what was written as JSON.
    #[arg(long)]
    json: bool,
}

fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let sides = envs::sim::SIDE_PIXELS;
    let (lo, hi) = (sides.start(), sides.end());
    let bad = || format!("size {s:?}: expected WIDTHxHEIGHT, e.g. 320x240, each {lo} to {hi}");
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    let (w, h): (usize, usize) = (w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?);
    if !sides.contains(&w) || !sides.contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

fn parse_look(s: &str) -> Result<envs::sim::Look, String> {
    match s {
        "groups" => Ok(envs::sim::Look::Groups),
        "plain" => Ok(envs::sim::Look::Plain),
        _ => Err(format!("unknown look {s:?}: expected groups or plain")),
    }
}

fn video(a: VideoArgs) -> CliResult {
    use dgn_rs::video::{video_of_demos, video_of_run, VideoOptions};
    let opts = VideoOptions {
        camera: envs::sim::Camera::parse(&a.camera),
        width: a.size.0,
        height: a.size.1,
        stride: a.stride as usize,
        layout: match a.grid {
            Some(columns) => envs::video::Layout::Grid { columns },
            None => envs::video::Layout::Sequence,
        },
        look: a.look,
        multisamples: a.msaa,
    };
    let episodes = a.episodes as usize;
    let summary = match (&a.run, &a.demos) {
        (Some(run), None) => {
            let policy = dgn_rs::video::policy_dir(run, a.checkpoint)?;
            video_of_run(&policy, (episodes, a.seed), &opts, &a.out)?
        }
        (None, Some(file)) => video_of_demos(file, a.task, (&a.demo, episodes), &opts, &a.out)?,
        _ => unreachable!("clap requires exactly one of RUN and --demos"),
    };
    if a.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        for e in &summary.episodes {
            let outcome = if e.success { "success" } else { "failure" };
            println!("{}: {} steps, {outcome}, {} frames", e.name, e.length, e.frames);
        }
        println!("{} frames -> {}", summary.frames, summary.out);
    }
    Ok(())
}

#[derive(clap::Args)]
struct PlotArgs {
    /// Sweep directories (with manifest.json) or directories searched for runs (config.toml
    /// and eval.csv).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// The figure: FIG.png or FIG.svg; FIG.csv (and FIG.md with --table) are written beside it.
    #[arg(short = 'o', long = "out")]
    out: PathBuf,
    /// The column to plot.
    #[arg(long, default_value = "success_rate")]
    metric: String,
    /// Each run's CSV log (eval.csv, eval_greedy.csv or pretrain.csv).
    #[arg(long, default_value = "eval.csv")]
    file: String,
    /// Also print a markdown table per task (and write FIG.md).
    #[arg(long)]
    table: bool,
    /// The table's step columns (default: all).
    #[arg(long, value_delimiter = ',', requires = "table")]
    table_steps: Option<Vec<u64>>,
    /// With --table on success rate: the method every other one is compared with (per-seed
    /// areas, Welch 95 % intervals). Default: each task's first method.
    #[arg(long, requires = "table")]
    reference: Option<String>,
    /// Figure width in pixels (default 480 per panel).
    #[arg(long, value_parser = clap::value_parser!(u32).range(64..=20000))]
    width: Option<u32>,
    /// Figure height in pixels (default 360 per panel row).
    #[arg(long, value_parser = clap::value_parser!(u32).range(64..=20000))]
    height: Option<u32>,
}

fn plot(a: PlotArgs) -> CliResult {
    let opts = dgn_rs::plot::PlotOptions {
        dirs: a.dirs,
        out: a.out,
        metric: a.metric,
        file: a.file,
        table: a.table,
        table_steps: a.table_steps,
        reference: a.reference,
        width: a.width,
        height: a.height,
    };
    if let Some(table) = dgn_rs::plot::run(&opts)? {
        print!("{table}");
    }
    Ok(())
}

fn claims(root: &Path, scale: &str, budget: u64) -> CliResult {
    if !root.is_dir() {
        return Err(format!(
            "{}: no such directory (expected the published sweeps)",
            root.display()
        )
        .into());
    }
    print!("{}", dgn_rs::claims::table(root, scale, budget)?);
    Ok(())
}

fn parse_task(s: &str) -> Result<TaskKind, String> {
    TaskKind::parse(s)
        .ok_or_else(|| format!("unknown task {s:?}; expected one of lift, can, square, tool_hang"))
}

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`dgn replay … | head`), as Unix tools do, instead of
    // panicking in println!.
    // SAFETY: restoring a signal's default disposition at start-up, before any thread exists.
    unsafe { libc::signal(libc::SIGPIPE, libc::SIG_DFL) };
    let cli = Cli::parse();
    // Refused here, not warned about inside the kernels: a typo must not quietly bench the
    // CPU's default path.
    if let Err(e) = dgn_core::SimdLevel::from_env() {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let result = match cli.command {
        Command::Model { file, steps } => model_info(&file, steps),
        Command::Replay { file, task, physics, json } => replay(&file, task, physics, json),
        Command::Demos { task, n, style, seed, physics, out, json } => {
            let spec = dgn_rs::demos::DemoSpec { task, n, style, seed, physics };
            demos(&spec, &out, json)
        }
        Command::Inspect { file, purpose, json } => inspect(&file, purpose, json),
        Command::Train(args) => train(*args),
        Command::Sweep(args) => sweep(*args),
        Command::Plot(args) => plot(args),
        Command::Claims { root, scale, budget } => claims(&root, &scale, budget),
        Command::Video(args) => video(*args),
        Command::Bench {
            what: Bench::Learner { preset, iters, threads, default_malloc, learner, device, json },
        } => {
            if !default_malloc {
                dgn_core::tune_allocator();
            }
            bench_learner(preset, iters, threads, (learner, device), json)
        }
        Command::Bench { what: Bench::Peak { threads, json } } => bench_peak(threads, json),
        Command::Bench { what: Bench::Train { task, algo, preset, steps, threads, set, json } } => {
            bench_train(task, algo, preset, (steps, threads), &set, json)
        }
        Command::Bench { what: Bench::Render { task, camera, size, frames, msaa, json } } => {
            bench_render(task, &camera, size, (frames, msaa), json)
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

fn demos(spec: &dgn_rs::demos::DemoSpec, out: &std::path::Path, json: bool) -> CliResult {
    let stats = dgn_rs::demos::generate(spec, out, !json)?;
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

fn inspect(file: &std::path::Path, purpose: dgn_rs::inspect::Purpose, json: bool) -> CliResult {
    let s = dgn_rs::inspect::summarize(file)?;
    if json {
        println!("{}", serde_json::to_string(&s)?);
    } else {
        print!("{}", dgn_rs::inspect::render(&s));
    }
    if !purpose.fits(&s) {
        let n = s.problems.len();
        return Err(format!("{}: {n} problem(s); see `problems:` above", file.display()).into());
    }
    Ok(())
}

fn replay(
    file: &std::path::Path,
    task: Option<TaskKind>,
    physics: Option<envs::PhysicsOrder>,
    json: bool,
) -> CliResult {
    let r = dgn_rs::replay::replay_file(file, task, physics)?;
    if json {
        println!("{}", serde_json::to_string(&r)?);
        return Ok(());
    }
    println!("{} ({} physics): max |Δqpos| {:.3e}", r.file, r.physics, r.max_qpos_err);
    for d in &r.demos {
        println!(
            "  {:<10} {:>5} steps  max |Δqpos| {:.3e}  success recorded {} replayed {}",
            d.name, d.steps, d.max_qpos_err, d.recorded_success, d.replayed_success
        );
        for (k, e) in &d.max_obs_err {
            println!("      obs {k:<28} {e:.3e}");
        }
        for (k, why) in &d.not_compared {
            println!("      obs {k:<28} not compared at every step: {why}");
        }
    }
    Ok(())
}

fn bench_learner(
    preset: dgn_core::Preset,
    iters: usize,
    threads: usize,
    (learner, device): (dgn_core::Learner, dgn_core::Compute),
    json: bool,
) -> CliResult {
    use dgn_rs::bench_learner::BenchSpec;
    if iters == 0 {
        return Err("--iters must be positive".into());
    }
    dgn_core::set_threads(threads);
    let threads = dgn_core::threads(threads);
    let warmup = (iters / 4).max(3);
    let spec = BenchSpec { preset, learner, device, iters, warmup, threads };
    let b = dgn_rs::bench_learner::bench_learner(spec)?;
    if json {
        println!("{}", serde_json::to_string(&b)?);
        return Ok(());
    }
    println!(
        "{} preset, {} learner on {} ({} threads, batch {}, gemm {}, simd {}): critic {:.1} updates/s ({} params, {:.1} GFLOP/s), actor {:.1} updates/s ({} params), rl_train (5 critic + 1 actor) {:.1} ms, DGN refit {:.0} ms over {} pairs, batch-1 act {:.0} µs",
        b.preset, b.learner, b.gpu.as_deref().unwrap_or(b.device.as_str()), b.threads, b.batch, b.gemm_kernels, b.simd, b.critic_updates_per_s, b.critic_params,
        b.critic_gflop_per_s, b.actor_updates_per_s, b.actor_params, b.rl_train_ms, b.refit_ms,
        b.refit_pairs, b.act_us
    );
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
