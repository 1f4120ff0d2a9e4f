//! Learning curves from run directories: each run's `(step, value)` series read from its CSV
//! log (`eval.csv` by default), found through a sweep's manifest or by searching for run
//! directories, then aggregated per (task, label) over seeds. `dgn plot` draws and tabulates
//! them; [`crate::verdict`] compares them.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use serde::Deserialize;

/// How deep below a DIR run directories are looked for (sweeps nest task/method/seed).
const MAX_DEPTH: usize = 6;

/// A run before its log is read: where it is and how it is grouped.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRef {
    pub dir: PathBuf,
    pub task: String,
    pub label: String,
    pub seed: Option<u64>,
}

/// One seed's curve: `(step, value)` sorted by step.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub task: String,
    pub label: String,
    pub seed: Option<u64>,
    pub points: Vec<(u64, f64)>,
}

/// The seeds' statistics at one evaluation step; `se` is NaN for a single seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat {
    pub step: u64,
    pub n: usize,
    pub mean: f64,
    pub se: f64,
}

/// One (task, label) curve over its seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub task: String,
    pub label: String,
    /// Runs aggregated (some may lack some steps).
    pub seeds: usize,
    pub points: Vec<Stat>,
}

// ---- runs ---------------------------------------------------------------------------------------

/// Every run of every DIR with its `file` read. Runs without the file yet (a sweep in progress)
/// are skipped with a note; a DIR that yields no run is an error, since it is most likely a typo.
pub fn load_runs(dirs: &[PathBuf], file: &str, metric: &str) -> Result<Vec<Run>, String> {
    let mut runs: Vec<Run> = Vec::new();
    for dir in dirs {
        let before = runs.len();
        for r in discover(dir)? {
            let csv = r.dir.join(file);
            if !csv.is_file() {
                eprintln!("note: skipping {} (no {file} yet)", r.dir.display());
                continue;
            }
            let points = read_series(&csv, metric)?;
            if points.is_empty() {
                eprintln!("note: skipping {} (no rows yet)", csv.display());
                continue;
            }
            let dup = runs.iter().any(|o| {
                r.seed.is_some() && (&o.task, &o.label, o.seed) == (&r.task, &r.label, r.seed)
            });
            if dup {
                eprintln!(
                    "warning: {}: {} / {} seed {} is already loaded; both count",
                    r.dir.display(),
                    r.task,
                    r.label,
                    r.seed.unwrap_or_default()
                );
            }
            runs.push(Run { task: r.task, label: r.label, seed: r.seed, points });
        }
        if runs.len() == before {
            return Err(format!(
                "{}: no runs with {file}: expected a sweep directory (manifest.json) or run \
                 directories (config.toml and {file}) below it",
                dir.display()
            ));
        }
    }
    Ok(runs)
}

/// The runs of one DIR: a sweep's `manifest.json`, or else the run directories below it.
pub fn discover(dir: &Path) -> Result<Vec<RunRef>, String> {
    if !dir.exists() {
        return Err(format!("{}: no such directory", dir.display()));
    }
    if !dir.is_dir() {
        return Err(format!(
            "{}: not a directory (expected a sweep or run directory)",
            dir.display()
        ));
    }
    let manifest = dir.join("manifest.json");
    if manifest.is_file() {
        return read_manifest(&manifest, dir);
    }
    let mut found = Vec::new();
    find_run_dirs(dir, MAX_DEPTH, &mut found)?;
    found.iter().map(|d| run_from_config(d)).collect()
}

/// `dgn sweep`'s manifest (format 1); fields it does not know are ignored.
#[derive(Deserialize)]
struct ManifestRun {
    dir: PathBuf,
    task: String,
    /// The figure panel when it is not the task (Fig. 4's "lift, mh worse").
    #[serde(default)]
    panel: Option<String>,
    label: Option<String>,
    method: Option<String>,
    seed: Option<u64>,
}

/// The runs a sweep lists, in its order (which orders the curves and panels); `dir`s are
/// relative to the sweep directory `root`.
fn read_manifest(path: &Path, root: &Path) -> Result<Vec<RunRef>, String> {
    let text =
        fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let doc: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| format!("{}: not valid JSON: {e}", path.display()))?;
    let format = doc.get("format");
    if format.and_then(serde_json::Value::as_u64) != Some(1) {
        let found = format.map_or("no `format`".to_string(), |f| format!("format {f}"));
        return Err(format!(
            "{}: {found}; expected format 1 (a manifest written by `dgn sweep`)",
            path.display()
        ));
    }
    let runs: Vec<ManifestRun> = doc
        .get("runs")
        .map(|r| serde_json::from_value(r.clone()))
        .ok_or_else(|| format!("{}: expected a `runs` array", path.display()))?
        .map_err(|e| format!("{}: `runs`: {e}", path.display()))?;
    runs.into_iter()
        .enumerate()
        .map(|(i, r)| {
            let label = r.label.or(r.method).ok_or_else(|| {
                format!("{}: runs[{i}] has neither `label` nor `method`", path.display())
            })?;
            let task = r.panel.unwrap_or(r.task);
            Ok(RunRef { dir: root.join(r.dir), task, label, seed: r.seed })
        })
        .collect()
}

/// Directories holding a `config.toml` at or below `dir` (not below a run directory: its
/// checkpoints are not runs), in sorted order so that curve order is reproducible.
fn find_run_dirs(dir: &Path, depth: usize, found: &mut Vec<PathBuf>) -> Result<(), String> {
    if dir.join("config.toml").is_file() {
        found.push(dir.to_path_buf());
        return Ok(());
    }
    if depth == 0 {
        return Ok(());
    }
    let entries = fs::read_dir(dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
    let mut subdirs: Vec<PathBuf> =
        entries.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_dir()).collect();
    subdirs.sort();
    for d in subdirs {
        find_run_dirs(&d, depth - 1, found)?;
    }
    Ok(())
}

/// A plain run directory's grouping from its `config.toml`: task, algo as the label, and seed.
/// Read as a generic table so that configs of older or newer versions still plot.
fn run_from_config(dir: &Path) -> Result<RunRef, String> {
    let path = dir.join("config.toml");
    let text =
        fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let doc: toml::Table = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let string = |k: &str| {
        doc.get(k)
            .and_then(toml::Value::as_str)
            .map(str::to_string)
            .ok_or_else(|| format!("{}: expected a string `{k}`", path.display()))
    };
    let seed =
        doc.get("seed").and_then(toml::Value::as_integer).and_then(|s| u64::try_from(s).ok());
    Ok(RunRef { dir: dir.to_path_buf(), task: string("task")?, label: string("algo")?, seed })
}

/// The `metric` column of a CSV log as sorted `(step, value)`.
pub fn read_series(path: &Path, metric: &str) -> Result<Vec<(u64, f64)>, String> {
    let text =
        fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse_series(&text, metric, &path.display().to_string())
}

/// [`read_series`] on text; errors start with `origin` and the line number. A repeated step
/// keeps its last row (a resumed run evaluates that step again). An unterminated last line that
/// does not parse is the row a running job is writing: skipped, not an error.
pub fn parse_series(text: &str, metric: &str, origin: &str) -> Result<Vec<(u64, f64)>, String> {
    let mut lines = text.lines();
    let header = lines.next().filter(|h| !h.trim().is_empty()).ok_or_else(|| {
        format!("{origin}: empty; expected a header such as step,success_rate,mean_return,…")
    })?;
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |name: &str| columns.iter().position(|c| *c == name);
    let step_col = find("step")
        .ok_or_else(|| format!("{origin}:1: expected a `step` column; header is {header:?}"))?;
    let col = find(metric).ok_or_else(|| {
        format!("{origin}: no column {metric:?}; columns: {}", columns.join(", "))
    })?;
    let rows: Vec<&str> = lines.collect();
    let mut points = BTreeMap::new();
    for (i, line) in rows.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let lineno = i + 2;
        match parse_row(line, columns.len(), step_col, col) {
            Ok((step, v)) => {
                points.insert(step, v);
            }
            Err(_) if i + 1 == rows.len() && !text.ends_with('\n') => {
                eprintln!("note: {origin}:{lineno}: skipping an unfinished last line {line:?}");
            }
            Err(e) => return Err(format!("{origin}:{lineno}: {e}; the line is {line:?}")),
        }
    }
    Ok(points.into_iter().collect())
}

fn parse_row(line: &str, ncols: usize, step_col: usize, col: usize) -> Result<(u64, f64), String> {
    let fields: Vec<&str> = line.split(',').map(str::trim).collect();
    if fields.len() != ncols {
        return Err(format!("expected {ncols} comma-separated fields, found {}", fields.len()));
    }
    let step = fields[step_col]
        .parse()
        .map_err(|_| format!("expected a whole-number step, found {:?}", fields[step_col]))?;
    let v =
        fields[col].parse().map_err(|_| format!("expected a number, found {:?}", fields[col]))?;
    Ok((step, v))
}

// ---- aggregation --------------------------------------------------------------------------------

/// Mean and standard error (sample standard deviation, n − 1, over √n); the s.e. is NaN for
/// fewer than two values, where it is undefined.
pub fn mean_se(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, f64::NAN);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// One curve per (task, label) in order of first appearance, with each step's statistics over
/// the seeds that have a row there (so seeds of different lengths still aggregate).
pub fn aggregate(runs: &[Run]) -> Vec<Curve> {
    let mut groups: Vec<(&str, &str, Vec<&Run>)> = Vec::new();
    for r in runs {
        match groups.iter_mut().find(|(t, l, _)| (*t, *l) == (r.task.as_str(), r.label.as_str())) {
            Some((_, _, members)) => members.push(r),
            None => groups.push((&r.task, &r.label, vec![r])),
        }
    }
    groups
        .into_iter()
        .map(|(task, label, members)| {
            let mut by_step: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
            for &(step, v) in members.iter().flat_map(|r| &r.points) {
                by_step.entry(step).or_default().push(v);
            }
            let points = by_step
                .into_iter()
                .map(|(step, vs)| {
                    let (mean, se) = mean_se(&vs);
                    Stat { step, n: vs.len(), mean, se }
                })
                .collect();
            Curve { task: task.into(), label: label.into(), seeds: members.len(), points }
        })
        .collect()
}

/// Tasks in order of first appearance: the panels.
pub fn task_order(curves: &[Curve]) -> Vec<&str> {
    first_appearances(curves.iter().map(|c| c.task.as_str()))
}

/// Labels in order of first appearance over all tasks: the colours.
pub fn label_order(curves: &[Curve]) -> Vec<&str> {
    first_appearances(curves.iter().map(|c| c.label.as_str()))
}

fn first_appearances<'a>(names: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for n in names {
        if !out.contains(&n) {
            out.push(n);
        }
    }
    out
}
