//! `dgn sweep --local --jobs N`: the runs as child processes of this one, `N` at a time, each
//! `dgn sweep run-task` with its output in `<run>/sweep.log`.

use std::io::IsTerminal;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

use super::status;
use super::{Manifest, PlannedRun};

/// How often the running runs get a progress line (no terminal: a log file reads these).
const REPORT_EVERY: Duration = Duration::from_secs(60);
/// How often the bars are brought up to date from the run directories.
const REDRAW_EVERY: Duration = Duration::from_secs(2);

/// One run to start: run `index` of the manifest of sweep `sweep` (an index into the sweeps).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    pub sweep: usize,
    pub index: usize,
}

/// Runs `todo` in order, over one or several sweeps (`dgn sweep A.toml B.toml`: one queue, so
/// no core idles at the end of A while B waits), with `jobs` children of `threads` threads each.
/// Returns the runs that failed.
pub fn run(
    sweeps: &[(std::path::PathBuf, Manifest)],
    todo: &[Job],
    jobs: usize,
    threads: usize,
) -> Result<Vec<String>, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the dgn binary: {e}"))?;
    let at = |j: Job| (sweeps[j.sweep].0.as_path(), &sweeps[j.sweep].1.runs[j.index]);
    let mut queue = todo.iter().copied().enumerate();
    // (position in `todo`, the child, when it started)
    let mut running: Vec<(usize, Child, Instant)> = Vec::new();
    let (mut finished, mut failed) = (0, Vec::new());
    let mut progress = Progress::new(todo.len(), std::io::stderr().is_terminal());
    loop {
        while running.len() < jobs {
            let Some((pos, job)) = queue.next() else { break };
            let (sweep_dir, run) = at(job);
            let child = spawn(&exe, sweep_dir, job.index, threads, &sweep_dir.join(&run.dir))?;
            progress.line(&format!(
                "start  {}  ({} threads, log {}/sweep.log)",
                run.dir, threads, run.dir
            ));
            progress.started(pos, run);
            running.push((pos, child, Instant::now()));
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
            let (pos, _, started) = running.remove(k);
            progress.finished(pos);
            finished += 1;
            let (sweep_dir, run) = at(todo[pos]);
            let dir = &run.dir;
            let took = crate::progress::clock(started.elapsed());
            if status.success() {
                progress.line(&format!(
                    "done   {dir}  [{finished}/{}] in {took}{}",
                    todo.len(),
                    last_eval(sweep_dir, run)
                ));
            } else {
                progress.line(&format!(
                    "FAILED {dir}  [{finished}/{}] after {took} ({status}); see {}/sweep.log",
                    todo.len(),
                    sweep_dir.join(dir).display()
                ));
                failed.push(sweep_dir.join(dir).display().to_string());
            }
        }
        let live: Vec<(&Path, &PlannedRun)> =
            running.iter().map(|(pos, _, _)| at(todo[*pos])).collect();
        progress.tick(&running.iter().map(|r| r.0).collect::<Vec<_>>(), &live);
    }
    progress.close();
    Ok(failed)
}

/// Where the sweep shows its progress: on a terminal one bar per running run under one for
/// the sweep (indicatif's `MultiProgress`), elsewhere (a log file, `nohup`) a line a minute.
enum Progress {
    Lines {
        last: Instant,
    },
    Bars {
        multi: MultiProgress,
        sweep: ProgressBar,
        runs: Vec<(usize, ProgressBar)>,
        last: Instant,
    },
}

impl Progress {
    fn new(total: usize, terminal: bool) -> Self {
        if !terminal {
            return Progress::Lines { last: Instant::now() };
        }
        Self::bars(total, MultiProgress::new())
    }

    fn bars(total: usize, multi: MultiProgress) -> Self {
        let sweep = multi.add(ProgressBar::new(total as u64));
        sweep.set_style(style("sweep [{bar:24}] {pos}/{len} runs done, {elapsed_precise}"));
        sweep.enable_steady_tick(Duration::from_secs(1));
        Progress::Bars { multi, sweep, runs: Vec::new(), last: Instant::now() }
    }

    /// A line that stays (above the bars, on a terminal).
    fn line(&self, text: &str) {
        match self {
            Progress::Lines { .. } => eprintln!("{text}"),
            Progress::Bars { multi, .. } => {
                let _ = multi.println(text);
            }
        }
    }

    fn started(&mut self, index: usize, run: &PlannedRun) {
        if let Progress::Bars { multi, runs, .. } = self {
            let bar = multi.add(ProgressBar::new(0));
            bar.set_style(style("{prefix} [{bar:24}] {pos}/{len} {msg}"));
            bar.set_prefix(run.dir.clone());
            bar.set_message("starting");
            runs.push((index, bar));
        }
    }

    fn finished(&mut self, index: usize) {
        if let Progress::Bars { multi, sweep, runs, .. } = self {
            if let Some(k) = runs.iter().position(|(i, _)| *i == index) {
                let (_, bar) = runs.remove(k);
                bar.finish_and_clear();
                multi.remove(&bar);
            }
            sweep.inc(1);
        }
    }

    /// `ids[k]` is the id [`Progress::started`] got for the run `live[k]` (its sweep, its run).
    fn tick(&mut self, ids: &[usize], live: &[(&Path, &PlannedRun)]) {
        match self {
            Progress::Lines { last } => {
                if last.elapsed() >= REPORT_EVERY && !live.is_empty() {
                    *last = Instant::now();
                    report(live);
                }
            }
            Progress::Bars { runs, last, .. } => {
                if last.elapsed() < REDRAW_EVERY {
                    return;
                }
                *last = Instant::now();
                for (id, bar) in runs.iter() {
                    let Some(k) = ids.iter().position(|i| i == id) else { continue };
                    let (sweep_dir, run) = live[k];
                    let Ok(r) = status::run_status(sweep_dir, run) else { continue };
                    bar.set_length(r.budget);
                    bar.set_position(r.step.unwrap_or(0));
                    bar.set_message(bar_message(&r, &sweep_dir.join(&run.dir)));
                }
            }
        }
    }

    fn close(self) {
        if let Progress::Bars { sweep, .. } = self {
            sweep.finish_and_clear();
        }
    }
}

fn style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template).expect("valid template").progress_chars("=> ")
}

/// The last evaluation once there is one; before the first training episode (BC, IQL's offline
/// updates, RFT's pretraining) the run's own last progress line.
fn bar_message(r: &status::RunStatus, run_dir: &Path) -> String {
    if let Some((k, x)) = r.last_eval {
        if r.step.is_some() {
            return format!("eval {:.0}% @ {k}", 100.0 * x);
        }
    }
    last_log_line(&run_dir.join("sweep.log")).unwrap_or_else(|| "starting".into())
}

/// The last non-empty line of `log` (its last 4 KiB), shortened to 60 characters.
fn last_log_line(log: &Path) -> Option<String> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = std::fs::File::open(log).ok()?;
    let len = f.metadata().ok()?.len();
    f.seek(SeekFrom::Start(len.saturating_sub(4096))).ok()?;
    let mut tail = Vec::new();
    f.read_to_end(&mut tail).ok()?;
    let text = String::from_utf8_lossy(&tail);
    // Bars drawn into the log end their lines with carriage returns.
    let line = text.split(['\n', '\r']).map(str::trim).rfind(|l| !l.is_empty())?;
    Some(line.chars().take(60).collect())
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
fn report(live: &[(&Path, &PlannedRun)]) {
    let parts: Vec<String> = live
        .iter()
        .filter_map(|(sweep_dir, run)| {
            let r = status::run_status(sweep_dir, run).ok()?;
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

fn last_eval(sweep_dir: &Path, run: &PlannedRun) -> String {
    status::run_status(sweep_dir, run)
        .ok()
        .and_then(|r| r.last_eval)
        .map(|(k, x)| format!(", last eval {:.1}% @ {k}", 100.0 * x))
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bar_shows_the_last_line_a_run_logged_bars_and_all() {
        let dir = std::env::temp_dir().join(format!("dgn-local-log-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join("sweep.log");
        assert_eq!(last_log_line(&log), None);
        let long = "x".repeat(100);
        std::fs::write(
            &log,
            format!("first\niql offline 500/25000\r iql offline 900/25000 \r\n\n{long}"),
        )
        .unwrap();
        assert_eq!(last_log_line(&log).unwrap(), "x".repeat(60));
        std::fs::write(&log, "first\niql offline 500/25000\r iql offline 900/25000 \r\n\n")
            .unwrap();
        assert_eq!(last_log_line(&log).unwrap(), "iql offline 900/25000");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
