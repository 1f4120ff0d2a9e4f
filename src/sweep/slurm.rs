//! `dgn sweep --slurm`: one `sbatch` job array, one array task per unfinished run.
//!
//! Each array task runs `dgn sweep run-task DIR` with `SLURM_ARRAY_TASK_ID` as the manifest
//! index, so a requeued or preempted task resumes its run from the last checkpoint. We use
//! Slurm as the scheduler and only poll `squeue` for the job to leave the queue.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use super::spec::SlurmSpec;

/// The job's resources: the spec's `[slurm]` table with the command-line flags on top.
#[derive(Debug, Clone, Default)]
pub struct SlurmOptions {
    pub spec: SlurmSpec,
    pub no_wait: bool,
    pub poll: Duration,
}

impl SlurmOptions {
    pub fn cpus(&self) -> usize {
        self.spec.cpus_per_task.unwrap_or(1).max(1)
    }
}

/// `0-3,5,7-8` for sorted indices.
pub fn array_ranges(idx: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && idx[j + 1] == idx[j] + 1 {
            j += 1;
        }
        parts.push(if i == j { idx[i].to_string() } else { format!("{}-{}", idx[i], idx[j]) });
        i = j + 1;
    }
    parts.join(",")
}

/// The job-array script for the manifest indices `todo`.
pub fn script(
    exe: &Path,
    sweep_dir: &Path,
    name: &str,
    todo: &[usize],
    o: &SlurmOptions,
) -> String {
    let s = &o.spec;
    let throttle = s.throttle.map(|t| format!("%{t}")).unwrap_or_default();
    let logs = sweep_dir.join("slurm");
    let mut lines = vec![
        "#!/bin/bash".to_string(),
        format!("#SBATCH --job-name=dgn-{name}"),
        format!("#SBATCH --array={}{throttle}", array_ranges(todo)),
        format!("#SBATCH --cpus-per-task={}", o.cpus()),
        "#SBATCH --ntasks=1".into(),
        format!("#SBATCH --output={}/%A_%a.out", logs.display()),
        // A preempted or failed-node task goes back in the queue and resumes its checkpoint.
        "#SBATCH --requeue".into(),
        "#SBATCH --open-mode=append".into(),
    ];
    if let Some(p) = &s.partition {
        lines.push(format!("#SBATCH --partition={p}"));
    }
    if let Some(t) = &s.time {
        lines.push(format!("#SBATCH --time={t}"));
    }
    if let Some(m) = &s.mem {
        lines.push(format!("#SBATCH --mem={m}"));
    }
    lines.extend(s.extra.iter().map(|e| format!("#SBATCH {e}")));
    lines.push("set -euo pipefail".into());
    lines.push(format!(
        "exec {} sweep run-task {} --index \"$SLURM_ARRAY_TASK_ID\" --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\"",
        sh_quote(&exe.display().to_string()),
        sh_quote(&sweep_dir.display().to_string()),
        o.cpus()
    ));
    lines.join("\n") + "\n"
}

fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// Writes the script, submits it, and (unless `no_wait`) waits for the job to leave the queue.
/// Returns the job id.
pub fn submit(
    sweep_dir: &Path,
    name: &str,
    todo: &[usize],
    o: &SlurmOptions,
) -> Result<String, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the dgn binary: {e}"))?;
    let abs = sweep_dir.canonicalize().map_err(|e| format!("{}: {e}", sweep_dir.display()))?;
    let logs = abs.join("slurm");
    std::fs::create_dir_all(&logs).map_err(|e| format!("{}: {e}", logs.display()))?;
    let path: PathBuf = logs.join("job.sh");
    super::write_atomic(&path, script(&exe, &abs, name, todo, o).as_bytes())?;
    let out = slurm_cmd("sbatch", &["--parsable", &path.display().to_string()])?;
    // `--parsable` prints `jobid` or `jobid;cluster`.
    let job = out.trim().split(';').next().unwrap_or("").to_string();
    if job.is_empty() || !job.chars().all(|c| c.is_ascii_digit()) {
        return Err(format!("sbatch printed {out:?}, expected a job id"));
    }
    eprintln!("submitted job array {job} ({} tasks): {}", todo.len(), path.display());
    if !o.no_wait {
        wait(&job, o.poll)?;
    }
    Ok(job)
}

/// Polls `squeue` until the job has no task left in the queue, printing state changes.
fn wait(job: &str, poll: Duration) -> Result<(), String> {
    let mut last = String::new();
    loop {
        let out = slurm_cmd("squeue", &["-h", "-j", job, "-o", "%T"])?;
        if out.trim().is_empty() {
            return Ok(());
        }
        let mut counts: Vec<(String, usize)> = Vec::new();
        for s in out.lines().map(str::trim).filter(|s| !s.is_empty()) {
            match counts.iter_mut().find(|(k, _)| k == s) {
                Some((_, n)) => *n += 1,
                None => counts.push((s.to_string(), 1)),
            }
        }
        let now: Vec<String> =
            counts.iter().map(|(k, n)| format!("{n} {}", k.to_lowercase())).collect();
        let now = now.join(", ");
        if now != last {
            eprintln!("job {job}: {now}");
            last = now;
        }
        std::thread::sleep(poll);
    }
}

/// Runs a Slurm client command; a missing command or a non-zero exit is an error with its
/// stderr.
fn slurm_cmd(cmd: &str, args: &[&str]) -> Result<String, String> {
    let out = Command::new(cmd).args(args).output().map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            format!("`{cmd}` not found: --slurm needs Slurm's client commands on PATH")
        } else {
            format!("{cmd}: {e}")
        }
    })?;
    if !out.status.success() {
        return Err(format!(
            "`{cmd} {}` failed ({}): {}",
            args.join(" "),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Whether Slurm still lists the array task `<job>_<task>` (or job); `true` when `squeue`
/// cannot tell, so that a run is never started twice.
pub fn queued(task: &str) -> bool {
    match slurm_cmd("squeue", &["-h", "-j", task, "-o", "%i"]) {
        Ok(out) => !out.trim().is_empty(),
        // squeue rejects ids it no longer knows ("Invalid job id specified").
        Err(e) => !e.contains("Invalid job id"),
    }
}

/// Whether a Slurm cluster answers here (`sinfo` runs and lists a node).
pub fn cluster_available() -> bool {
    slurm_cmd("sinfo", &["-h", "-o", "%T"]).map(|s| !s.trim().is_empty()).unwrap_or(false)
}
