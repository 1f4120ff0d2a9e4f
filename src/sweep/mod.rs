//! `dgn sweep`: a spec's grid of runs under one directory, run by child processes or a Slurm
//! job array, re-runnable (finished runs are skipped, unfinished ones resume).
//!
//! A sweep directory holds `manifest.json` (every run's resolved config), `spec.toml` (a copy
//! of the spec) and one run directory per run (`<task>/<method>[__k=v…]/seed<N>`, each a normal
//! `dgn train` run directory). Both executors only ever call `dgn sweep run-task DIR --index I`,
//! which starts or resumes run `I` of the manifest; so the two give identical runs.

pub mod local;
pub mod slurm;
pub mod spec;
pub mod status;

use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use spec::{PlannedRun, Spec};

/// The manifest's format version; `dgn plot` reads it too.
pub const MANIFEST_FORMAT: u32 = 1;
const MANIFEST: &str = "manifest.json";
/// Written by `run-task` into a run directory: who runs it, or how it ended.
const STATE: &str = "sweep-state.json";

/// `manifest.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    pub format: u32,
    pub name: String,
    /// The spec file, as given on the command line.
    pub spec: String,
    #[serde(default)]
    pub description: String,
    pub runs: Vec<PlannedRun>,
}

impl Manifest {
    pub fn load(sweep_dir: &Path) -> Result<Manifest, String> {
        let path = sweep_dir.join(MANIFEST);
        if !path.is_file() {
            return Err(format!(
                "{}: not a sweep directory (no {MANIFEST}; `dgn sweep SPEC.toml` makes one)",
                sweep_dir.display()
            ));
        }
        let text = fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let m: Manifest =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        if m.format != MANIFEST_FORMAT {
            return Err(format!(
                "{}: manifest format {}; this dgn-rs reads format {MANIFEST_FORMAT}",
                path.display(),
                m.format
            ));
        }
        Ok(m)
    }

    fn save(&self, sweep_dir: &Path) -> Result<(), String> {
        let text = serde_json::to_string_pretty(self).expect("manifest serialises");
        write_atomic(&sweep_dir.join(MANIFEST), text.as_bytes())
    }
}

/// Expands `spec_path` into `sweep_dir`: checks every existing run directory against its
/// config, generates the datasets the runs need, and writes the manifest. `spec` was loaded
/// from `spec_path`.
pub fn plan(
    spec: &Spec,
    spec_path: &Path,
    sweep_dir: &Path,
    extra: &[(String, String)],
) -> Result<Manifest, String> {
    fs::create_dir_all(sweep_dir).map_err(|e| format!("{}: {e}", sweep_dir.display()))?;
    let runs = spec
        .expand(&spec::spec_dir(spec_path), extra)
        .map_err(|e| format!("{}: {e}", spec_path.display()))?;
    for run in &runs {
        check_existing(sweep_dir, run)?;
    }
    let text =
        fs::read_to_string(spec_path).map_err(|e| format!("{}: {e}", spec_path.display()))?;
    write_atomic(&sweep_dir.join("spec.toml"), text.as_bytes())?;
    let manifest = Manifest {
        format: MANIFEST_FORMAT,
        name: spec.name.clone(),
        spec: spec_path.display().to_string(),
        description: spec.description.clone(),
        runs,
    };
    manifest.save(sweep_dir)?;
    Ok(manifest)
}

/// The demo files the runs read, made before any run starts (so parallel runs never race to
/// generate the same file).
pub fn prepare_datasets(sweep_dir: &Path, manifest: &Manifest) -> Result<(), String> {
    let mut done = std::collections::BTreeSet::new();
    for run in &manifest.runs {
        let cfg = spec::run_config_in(sweep_dir, run)?;
        if cfg.demos.num == 0 {
            continue;
        }
        let task = cfg.task;
        match &run.dataset {
            // `cfg.demos.path` is the dataset's path resolved in `sweep_dir`.
            Some(d) if done.insert(d.path.clone()) && !Path::new(&cfg.demos.path).is_file() => {
                let path = Path::new(&cfg.demos.path);
                eprintln!(
                    "generating {} ({} {} demos, seed {})",
                    path.display(),
                    d.n,
                    d.style,
                    d.seed
                );
                let style = crate::demos::DatasetStyle::parse(&d.style)?;
                let spec = crate::demos::DemoSpec::new(task, d.n, style, d.seed);
                crate::demos::generate_atomic(&spec, path, false)?;
            }
            None if cfg.demos.path.is_empty() && done.insert(run.task.clone()) => {
                crate::demos::default_dataset(task, true)?;
            }
            _ => {}
        }
    }
    Ok(())
}

/// Every run's demos, checked before the first run starts: each distinct (file, filter,
/// count) is loaded once, as the run will load it, and every run that cannot get its demos is
/// named in one error.
pub fn check_demos(sweep_dir: &Path, manifest: &Manifest, runs: &[usize]) -> Result<(), String> {
    let mut seen =
        std::collections::BTreeMap::<(String, String, usize, String), Option<String>>::new();
    let mut bad = Vec::new();
    for &i in runs {
        let run = &manifest.runs[i];
        let cfg = spec::run_config_in(sweep_dir, run)?;
        let need = crate::train::demo_count(&cfg);
        let key =
            (cfg.demos.path.clone(), cfg.demos.filter.clone(), need, cfg.task.name().to_string());
        let err =
            seen.entry(key).or_insert_with(|| crate::train::demos_for(&cfg, false).err()).clone();
        if let Some(e) = err {
            bad.push(format!("{}: {e}", run.dir));
        }
    }
    match bad.len() {
        0 => Ok(()),
        n => Err(format!(
            "{n} of {} runs cannot get their demos, so none was started:\n  {}",
            runs.len(),
            bad.join("\n  ")
        )),
    }
}

/// An existing run directory must hold this run's config (bar `threads`).
fn check_existing(sweep_dir: &Path, run: &PlannedRun) -> Result<(), String> {
    let file = sweep_dir.join(&run.dir).join("config.toml");
    if !file.is_file() {
        return Ok(());
    }
    let text = fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    let have: toml::Table =
        toml::from_str(&text).map_err(|e| format!("{}: {e}", file.display()))?;
    let want: toml::Table = toml::from_str(&run.config).expect("manifest config is TOML");
    let mut diff = config_diff(&have, &want);
    // A stored run's key names its data by content: the same demos reached through another
    // file (the default set, or a larger generated one) are the same run. A generated
    // dataset's path is the manifest's (relative to the sweep), and the run directory holds it
    // resolved from wherever the sweep was.
    if run.key.is_some() || run.dataset.is_some() {
        diff.retain(|(k, _, _)| k != "demos.path");
    }
    // A store's key names the widths the nets get, so Fig. 7's explicit `cov_hidden = 128`
    // and Fig. 3's `cov_hidden = 0` (the preset's 128) are one run: compare widths, not the
    // spelling (spec::run_key).
    if run.key.is_some() && diff.iter().any(|(k, _, _)| k == "hidden" || k == "cov_hidden") {
        let widths = |t: toml::Table| {
            crate::train::RunConfig::from_table(t).ok().map(|c| spec::net_widths(&c))
        };
        if widths(have).is_some_and(|w| Some(w) == widths(want)) {
            diff.retain(|(k, _, _)| k != "hidden" && k != "cov_hidden");
        }
    }
    if diff.is_empty() {
        return Ok(());
    }
    Err(format!(
        "{} holds a run with another config ({}); this sweep's spec wants {}. Delete that run \
         directory, or give the sweep another --out",
        file.display(),
        diff.iter().map(|(k, a, _)| format!("{k} = {a}")).collect::<Vec<_>>().join(", "),
        diff.iter().map(|(k, _, b)| format!("{k} = {b}")).collect::<Vec<_>>().join(", "),
    ))
}

/// `(key, have, want)` for every leaf that differs, `threads` aside (the executor's choice).
fn config_diff(have: &toml::Table, want: &toml::Table) -> Vec<(String, String, String)> {
    let (a, b) = (leaves(have), leaves(want));
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    let missing = || "(absent)".to_string();
    keys.into_iter()
        .filter(|k| k.as_str() != "threads" && a.get(*k) != b.get(*k))
        .map(|k| {
            let (x, y) = (a.get(k).cloned(), b.get(k).cloned());
            (k.clone(), x.unwrap_or_else(missing), y.unwrap_or_else(missing))
        })
        .collect()
}

fn leaves(t: &toml::Table) -> std::collections::BTreeMap<String, String> {
    spec::flatten_values(t).into_iter().map(|(k, v)| (k, v.to_string())).collect()
}

/// Where a run stands, from its directory alone.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    Pending,
    /// `run-task` holds it (on this host with a live pid, or on another host); `slurm` is the
    /// holder's `<array job>_<task>` when Slurm ran it.
    Running {
        host: String,
        pid: u32,
        slurm: String,
    },
    /// Started, not finished, nobody on it: the next sweep resumes it.
    Interrupted,
    Failed(String),
    Done,
}

impl RunState {
    pub fn name(&self) -> &'static str {
        match self {
            RunState::Pending => "pending",
            RunState::Running { .. } => "running",
            RunState::Interrupted => "interrupted",
            RunState::Failed(_) => "failed",
            RunState::Done => "done",
        }
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct StateFile {
    state: String,
    host: String,
    pid: u32,
    #[serde(default)]
    error: String,
    #[serde(default)]
    slurm: String,
}

pub fn run_state(dir: &Path) -> RunState {
    if dir.join("DONE").is_file() {
        return RunState::Done;
    }
    let recorded: Option<StateFile> =
        fs::read_to_string(dir.join(STATE)).ok().and_then(|t| serde_json::from_str(&t).ok());
    match recorded {
        Some(s) if s.state == "running" => {
            // The holder is alive if its pid is (here), if Slurm still lists its task (another
            // node), or if nothing can tell (another host, no Slurm).
            let alive = if s.host == hostname() {
                pid_alive(s.pid)
            } else {
                s.slurm.is_empty() || slurm::queued(&s.slurm)
            };
            match alive {
                true => RunState::Running { host: s.host, pid: s.pid, slurm: s.slurm },
                false => RunState::Interrupted,
            }
        }
        Some(s) if s.state == "failed" => RunState::Failed(s.error),
        _ if dir.join("checkpoints").is_dir() || dir.join("eval.csv").is_file() => {
            RunState::Interrupted
        }
        _ => RunState::Pending,
    }
}

/// Starts or resumes run `index` of the sweep in `sweep_dir`, in this process.
pub fn run_task(sweep_dir: &Path, index: usize, threads: usize) -> Result<(), String> {
    let manifest = Manifest::load(sweep_dir)?;
    let run = manifest
        .runs
        .get(index)
        .ok_or_else(|| format!("--index {index}: the sweep has runs 0..{}", manifest.runs.len()))?;
    let dir = sweep_dir.join(&run.dir);
    match run_state(&dir) {
        RunState::Done => {
            eprintln!("{}: done, skipping", run.dir);
            return Ok(());
        }
        // A requeued Slurm task finds its own earlier attempt's state, maybe from another node.
        RunState::Running { slurm, .. } if !slurm.is_empty() && slurm == slurm_task() => {}
        RunState::Running { host, pid, .. } if host != hostname() || pid != std::process::id() => {
            return Err(format!("{}: already running as pid {pid} on {host}", run.dir));
        }
        _ => {}
    }
    check_existing(sweep_dir, run)?;
    let mut cfg = spec::run_config_in(sweep_dir, run)?;
    cfg.threads = threads;
    fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    write_state(&dir, "running", "")?;
    record_provenance(&dir, &manifest.name, threads)?;
    eprintln!("{} (run {index} of sweep {}), {threads} thread(s)", run.dir, manifest.name);
    let mut observer = crate::progress::ProgressObserver::new(false).with_task(cfg.task);
    dgn_core::tune_allocator();
    // `resume = true` starts afresh where there is no checkpoint yet.
    let result = crate::train::run(&cfg, &dir, true, &mut observer);
    match &result {
        Ok(_) => write_state(&dir, "done", "")?,
        Err(e) => write_state(&dir, "failed", e)?,
    }
    result.map(|_| ())
}

/// Appends this attempt to the run's `provenance.jsonl`: the commit of the `dgn` that trains it
/// (with `-dirty` for uncommitted changes at build time), the sweep that started it, the host,
/// the threads, the CPU and the gemm kernels it multiplies with (a run's bits depend on them),
/// and the time. A resumed run has one line per attempt.
fn record_provenance(dir: &Path, sweep: &str, threads: usize) -> Result<(), String> {
    use std::io::Write as _;
    let line = serde_json::json!({
        "commit": crate::BUILD_COMMIT,
        "sweep": sweep,
        "host": hostname(),
        "threads": threads,
        "cpu": crate::bench_train::cpu_model(),
        "gemm_kernels": dgn_core::gemm_kernels(),
        "started_unix_s": std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0),
    });
    let path = dir.join("provenance.jsonl");
    let mut f = fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    writeln!(f, "{line}").map_err(|e| format!("{}: {e}", path.display()))
}

fn write_state(dir: &Path, state: &str, error: &str) -> Result<(), String> {
    let s = StateFile {
        state: state.into(),
        host: hostname(),
        pid: std::process::id(),
        error: error.into(),
        slurm: slurm_task(),
    };
    write_atomic(&dir.join(STATE), serde_json::to_string(&s).expect("serialises").as_bytes())
}

/// Writes through a temporary file and a rename, so readers never see half a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    fs::write(&tmp, bytes).map_err(|e| format!("{}: {e}", tmp.display()))?;
    fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

pub fn hostname() -> String {
    fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .or_else(|_| std::env::var("HOSTNAME"))
        .unwrap_or_else(|_| "localhost".into())
}

fn pid_alive(pid: u32) -> bool {
    PathBuf::from(format!("/proc/{pid}")).exists()
}

/// `<array job>_<task>` of the Slurm task this process runs in, or empty.
fn slurm_task() -> String {
    let var = |k: &str| std::env::var(k).unwrap_or_default();
    match (var("SLURM_ARRAY_JOB_ID"), var("SLURM_ARRAY_TASK_ID")) {
        (j, t) if !j.is_empty() && !t.is_empty() => format!("{j}_{t}"),
        _ => var("SLURM_JOB_ID"),
    }
}

/// The run indices that still need work (not done, not held by a live `run-task`).
pub fn todo(sweep_dir: &Path, manifest: &Manifest) -> Vec<usize> {
    (0..manifest.runs.len())
        .filter(|&i| {
            !matches!(
                run_state(&sweep_dir.join(&manifest.runs[i].dir)),
                RunState::Done | RunState::Running { .. }
            )
        })
        .collect()
}

/// How a sweep's runs are executed.
#[derive(Debug, Clone)]
pub enum Executor {
    /// Child processes, `jobs` at a time, `threads` each (0: the cores shared out).
    Local {
        jobs: usize,
        threads: usize,
    },
    Slurm(slurm::SlurmOptions),
}

/// `dgn sweep SPEC…`: plan each spec, make the datasets, run what is unfinished, print the
/// status. Several specs (`--local` only) share one queue in the order given, and a run two of
/// them name (a shared store's run) is started once.
pub fn sweep(
    specs: &[PathBuf],
    place: Place<'_>,
    extra: &[(String, String)],
    exec: Executor,
) -> Result<(), String> {
    if specs.len() > 1 && place.out.is_some() {
        return Err("--out names one sweep directory: with several specs, each goes to \
                    sweeps/<its name>; use --root DIR for DIR/<its name>"
            .into());
    }
    if specs.len() > 1 && matches!(exec, Executor::Slurm(_)) {
        return Err("several specs run with --local only: submit each spec with its own \
                    `dgn sweep SPEC --slurm`"
            .into());
    }
    let mut sweeps: Vec<(PathBuf, Manifest)> = Vec::new();
    let mut jobs: Vec<local::Job> = Vec::new();
    let mut queued = std::collections::BTreeSet::new();
    // The first spec's `[slurm]` table (Slurm takes one spec).
    let mut slurm_spec = None;
    for spec_path in specs {
        let spec = Spec::load(spec_path)?;
        slurm_spec.get_or_insert_with(|| spec.slurm.clone());
        let sweep_dir = place.dir(&spec);
        let manifest = plan(&spec, spec_path, &sweep_dir, extra)?;
        let todo = todo(&sweep_dir, &manifest);
        eprintln!(
            "sweep {}: {} runs in {} ({} to run, {} done or running elsewhere)",
            manifest.name,
            manifest.runs.len(),
            sweep_dir.display(),
            todo.len(),
            manifest.runs.len() - todo.len()
        );
        if !todo.is_empty() {
            prepare_datasets(&sweep_dir, &manifest)?;
            check_demos(&sweep_dir, &manifest, &todo)?;
        }
        for index in todo {
            // A store's run is one directory whichever sweep names it.
            if queued.insert(lexical(&sweep_dir.join(&manifest.runs[index].dir))) {
                jobs.push(local::Job { sweep: sweeps.len(), index });
            }
        }
        sweeps.push((sweep_dir, manifest));
    }
    let print_status = |sweeps: &[(PathBuf, Manifest)]| -> Result<(), String> {
        for (dir, _) in sweeps {
            print!("{}", status::table(&status::collect(dir)?));
        }
        Ok(())
    };
    if jobs.is_empty() {
        return print_status(&sweeps);
    }
    match exec {
        Executor::Local { jobs: n, threads } => {
            let n = n.max(1);
            let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
            let threads = if threads > 0 { threads } else { (cores / n).max(1) };
            let failed = local::run(&sweeps, &jobs, n, threads)?;
            print_status(&sweeps)?;
            if !failed.is_empty() {
                return Err(format!(
                    "{} of {} runs failed: {}",
                    failed.len(),
                    jobs.len(),
                    failed.join(", ")
                ));
            }
        }
        Executor::Slurm(mut o) => {
            let (sweep_dir, manifest) = &sweeps[0];
            let todo: Vec<usize> = jobs.iter().map(|j| j.index).collect();
            o.spec = merge_slurm(&slurm_spec.unwrap_or_default(), &o.spec);
            let job = slurm::submit(sweep_dir, &manifest.name, &todo, &o)?;
            if o.no_wait {
                println!("{job}");
                return Ok(());
            }
            let rows = status::collect(sweep_dir)?;
            print!("{}", status::table(&rows));
            let bad: Vec<&str> = todo
                .iter()
                .map(|&i| &rows[i])
                .filter(|r| r.state != "done")
                .map(|r| r.dir.as_str())
                .collect();
            if !bad.is_empty() {
                return Err(format!(
                    "job {job} ended with {} of {} runs unfinished: {} (logs in {}/slurm/)",
                    bad.len(),
                    todo.len(),
                    bad.join(", "),
                    sweep_dir.display()
                ));
            }
        }
    }
    Ok(())
}

/// `path` made absolute with its `.` and `..` taken out by name (no file-system look-up: the
/// run directory may not exist yet), so two sweeps' spellings of one store run compare equal.
fn lexical(path: &Path) -> PathBuf {
    use std::path::Component;
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

/// Where a spec's sweep directory goes: `out` (one spec only), else `<root>/<spec name>`,
/// `root` defaulting to `sweeps`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Place<'a> {
    pub out: Option<&'a Path>,
    pub root: Option<&'a Path>,
}

impl Place<'_> {
    fn dir(&self, spec: &Spec) -> PathBuf {
        match self.out {
            Some(out) => out.to_path_buf(),
            None => self.root.unwrap_or(Path::new("sweeps")).join(&spec.name),
        }
    }
}

/// The flags' values where given, else the spec's.
fn merge_slurm(spec: &spec::SlurmSpec, flags: &spec::SlurmSpec) -> spec::SlurmSpec {
    spec::SlurmSpec {
        partition: flags.partition.clone().or(spec.partition.clone()),
        time: flags.time.clone().or(spec.time.clone()),
        cpus_per_task: flags.cpus_per_task.or(spec.cpus_per_task),
        mem: flags.mem.clone().or(spec.mem.clone()),
        throttle: flags.throttle.or(spec.throttle),
        extra: spec.extra.iter().chain(&flags.extra).cloned().collect(),
    }
}

/// `dgn sweep SPEC --dry-run`: the runs a spec expands to, without writing anything.
pub fn dry_run(
    specs: &[PathBuf],
    place: Place<'_>,
    extra: &[(String, String)],
) -> Result<String, String> {
    let mut s = String::new();
    for spec_path in specs {
        let spec = Spec::load(spec_path)?;
        let sweep_dir = place.dir(&spec);
        let runs = spec
            .expand(&spec::spec_dir(spec_path), extra)
            .map_err(|e| format!("{}: {e}", spec_path.display()))?;
        s += &format!("{} runs into {}\n", runs.len(), sweep_dir.display());
        for r in &runs {
            let keys: Vec<String> = r.overrides.iter().map(|(k, v)| format!("{k}={v}")).collect();
            s += &format!("{}  [{}]  {}\n", r.dir, r.label, keys.join(" "));
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests;
