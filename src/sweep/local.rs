//! `dgn sweep --local --jobs N`: the runs as child processes of this one, `N` at a time, each
//! `dgn sweep run-task` with its output in `<run>/sweep.log`.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::status;
use super::Manifest;

/// How often the running runs get a progress line.
const REPORT_EVERY: Duration = Duration::from_secs(60);

/// Runs `todo` (manifest indices) with `jobs` children of `threads` threads each. Returns the
/// runs that failed.
pub fn run(
    sweep_dir: &Path,
    manifest: &Manifest,
    todo: &[usize],
    jobs: usize,
    threads: usize,
) -> Result<Vec<String>, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the dgn binary: {e}"))?;
    let mut queue = todo.iter().copied();
    let mut running: Vec<(usize, Child, Instant)> = Vec::new();
    let (mut finished, mut failed) = (0, Vec::new());
    let mut last_report = Instant::now();
    loop {
        while running.len() < jobs {
            let Some(i) = queue.next() else { break };
            let run = &manifest.runs[i];
            let child = spawn(&exe, sweep_dir, i, threads, &sweep_dir.join(&run.dir))?;
            eprintln!("start  {}  ({} threads, log {}/sweep.log)", run.dir, threads, run.dir);
            running.push((i, child, Instant::now()));
        }
        if running.is_empty() {
            break;
        }
        std::thread::sleep(Duration::from_millis(200));
        let mut k = 0;
        while k < running.len() {
            let status = running[k].1.try_wait().map_err(|e| e.to_string())?;
            let Some(status) = status else {
                k += 1;
                continue;
            };
            let (i, _, started) = running.remove(k);
            finished += 1;
            let dir = &manifest.runs[i].dir;
            let took = crate::train::clock(started.elapsed());
            if status.success() {
                eprintln!(
                    "done   {dir}  [{finished}/{}] in {took}{}",
                    todo.len(),
                    last_eval(sweep_dir, &manifest.runs[i])
                );
            } else {
                eprintln!(
                    "FAILED {dir}  [{finished}/{}] after {took} ({status}); see {}/sweep.log",
                    todo.len(),
                    sweep_dir.join(dir).display()
                );
                failed.push(dir.clone());
            }
        }
        if last_report.elapsed() >= REPORT_EVERY && !running.is_empty() {
            last_report = Instant::now();
            report(sweep_dir, manifest, &running);
        }
    }
    Ok(failed)
}

fn spawn(
    exe: &Path,
    sweep_dir: &Path,
    index: usize,
    threads: usize,
    dir: &Path,
) -> Result<Child, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let log_path = dir.join("sweep.log");
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log_path)
        .map_err(|e| format!("{}: {e}", log_path.display()))?;
    let err = log.try_clone().map_err(|e| format!("{}: {e}", log_path.display()))?;
    Command::new(exe)
        .arg("sweep")
        .arg("run-task")
        .arg(sweep_dir)
        .args(["--index", &index.to_string(), "--threads", &threads.to_string()])
        .stdin(Stdio::null())
        .stdout(log)
        .stderr(err)
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", exe.display()))
}

/// One line with each running run's step and last evaluation.
fn report(sweep_dir: &Path, manifest: &Manifest, running: &[(usize, Child, Instant)]) {
    let parts: Vec<String> = running
        .iter()
        .filter_map(|(i, _, _)| {
            let r = status::run_status(sweep_dir, &manifest.runs[*i]).ok()?;
            let step = r.step.map(|s| s.to_string()).unwrap_or("-".into());
            let eval = r
                .last_eval
                .map(|(k, x)| format!(", eval {:.0}% @ {k}", 100.0 * x))
                .unwrap_or_default();
            Some(format!("{} step {step}/{}{eval}", r.dir, r.budget))
        })
        .collect();
    eprintln!("running: {}", parts.join("; "));
}

fn last_eval(sweep_dir: &Path, run: &super::PlannedRun) -> String {
    status::run_status(sweep_dir, run)
        .ok()
        .and_then(|r| r.last_eval)
        .map(|(k, x)| format!(", last eval {:.1}% @ {k}", 100.0 * x))
        .unwrap_or_default()
}
