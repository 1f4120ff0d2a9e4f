//! `dgn sweep status DIR`: one line per run, from the run directories alone (works while the
//! runs are going, and on a cluster's shared filesystem).

use std::path::Path;

use super::{run_state, spec, Manifest, PlannedRun, RunState};

/// What `status` shows for one run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunStatus {
    pub dir: String,
    pub label: String,
    pub state: String,
    /// The env step of the last logged training episode (BC: gradient steps of the last eval).
    pub step: Option<u64>,
    pub budget: u64,
    /// The last evaluation: `(step, success rate)`.
    pub last_eval: Option<(u64, f64)>,
    pub note: String,
}

pub fn collect(sweep_dir: &Path) -> Result<Vec<RunStatus>, String> {
    let manifest = Manifest::load(sweep_dir)?;
    manifest.runs.iter().map(|run| run_status(sweep_dir, run)).collect()
}

/// One run's line, from its directory under `sweep_dir`.
pub fn run_status(sweep_dir: &Path, run: &PlannedRun) -> Result<RunStatus, String> {
    let dir = sweep_dir.join(&run.dir);
    let cfg = spec::run_config(run)?;
    let state = run_state(&dir);
    let last_eval = last_row(&dir.join("eval.csv"))
        .and_then(|r| Some((r.first()?.parse().ok()?, r.get(1)?.parse().ok()?)));
    let step = match state {
        RunState::Done => Some(cfg.steps),
        _ => last_row(&dir.join("train.csv"))
            .and_then(|r| r.get(1)?.parse().ok())
            .or(last_eval.map(|e| e.0)),
    };
    let note = match &state {
        RunState::Running { host, pid, slurm } if !slurm.is_empty() => {
            format!("pid {pid} on {host}, Slurm task {slurm}")
        }
        RunState::Running { host, pid, .. } => format!("pid {pid} on {host}"),
        RunState::Failed(e) => e.lines().next().unwrap_or("").to_string(),
        _ => String::new(),
    };
    Ok(RunStatus {
        dir: run.dir.clone(),
        label: run.label.clone(),
        state: state.name().into(),
        step,
        budget: cfg.steps,
        last_eval,
        note,
    })
}

/// The status table, with a one-line count by state.
pub fn table(rows: &[RunStatus]) -> String {
    let w = rows.iter().map(|r| r.dir.chars().count()).max().unwrap_or(3).max(3);
    let lw = rows.iter().map(|r| r.label.chars().count()).max().unwrap_or(5).max(5);
    let mut s = format!(
        "{:<w$}  {:<lw$}  {:<11}  {:>17}  {:>16}\n",
        "run", "label", "state", "step", "last eval"
    );
    for r in rows {
        let step = match r.step {
            Some(k) => format!("{k}/{}", r.budget),
            None => format!("-/{}", r.budget),
        };
        let eval = r
            .last_eval
            .map(|(k, rate)| format!("{:.1}% @ {k}", 100.0 * rate))
            .unwrap_or_else(|| "-".into());
        s += &format!("{:<w$}  {:<lw$}  {:<11}  {step:>17}  {eval:>16}", r.dir, r.label, r.state);
        if !r.note.is_empty() {
            s += &format!("  {}", r.note);
        }
        s.push('\n');
    }
    let mut counts: Vec<(String, usize)> = Vec::new();
    for r in rows {
        match counts.iter_mut().find(|(k, _)| *k == r.state) {
            Some((_, n)) => *n += 1,
            None => counts.push((r.state.clone(), 1)),
        }
    }
    let summary: Vec<String> = counts.iter().map(|(k, n)| format!("{n} {k}")).collect();
    s += &format!("{} runs: {}\n", rows.len(), summary.join(", "));
    s
}

/// The last data row of a CSV file, split on commas.
fn last_row(path: &Path) -> Option<Vec<String>> {
    let text = std::fs::read_to_string(path).ok()?;
    let line = text.lines().skip(1).filter(|l| !l.trim().is_empty()).last()?;
    Some(line.split(',').map(str::to_string).collect())
}
