//! `dgn inspect`: what is in a robomimic/robosuite demo file, and whether it can be used: the
//! checks of [`crate::validate`], which `dgn replay` and training also run.

use std::fmt::Write as _;
use std::path::Path;

use envs::robomimic::DemoFile;

use crate::validate::{self, Problem};

/// One dataset of the first demo: its key and shape.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Dataset {
    /// `""` for `data/demo_k/<key>`, else `obs` or `next_obs`.
    pub group: String,
    pub key: String,
    pub shape: [usize; 2],
}

/// What `dgn inspect` reports (`--json` prints it as is).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    pub file: String,
    pub task: Option<String>,
    /// The physics order the file records (dgn-rs demos only).
    pub physics: Option<envs::PhysicsOrder>,
    pub demos: usize,
    pub lengths: Vec<usize>,
    pub samples: usize,
    /// Demos with a `rewards` dataset, and those of them whose last reward is > 0.
    pub with_rewards: usize,
    pub successes: usize,
    pub masks: Vec<(String, usize)>,
    pub datasets: Vec<Dataset>,
    /// Per action column: [min, max] over all demos (finite values only).
    pub action_range: Vec<[f64; 2]>,
    pub usable_for_training: bool,
    pub usable_for_replay: bool,
    pub problems: Vec<Problem>,
}

/// Reads the summary and runs every check; fails only when the file cannot be opened at all.
pub fn summarize(path: &Path) -> Result<Summary, String> {
    let f = DemoFile::open(path).map_err(|e| e.to_string())?;
    let check = validate::check(&f, None, None);
    let demos = f.demos().unwrap_or_default();
    let mut s = Summary {
        file: path.display().to_string(),
        task: check.task.map(|t| t.to_string()),
        physics: check.physics,
        demos: demos.len(),
        lengths: Vec::new(),
        samples: 0,
        with_rewards: 0,
        successes: 0,
        masks: f.masks().unwrap_or_default().into_iter().map(|(m, l)| (m, l.len())).collect(),
        datasets: Vec::new(),
        action_range: Vec::new(),
        usable_for_training: !check.problems.iter().any(|p| p.blocks.training()),
        usable_for_replay: !check.problems.iter().any(|p| p.blocks.replay()),
        problems: check.problems,
    };
    let mut range: Vec<[f64; 2]> = Vec::new();
    for d in &demos {
        let Ok(a) = f.array(&format!("data/{d}/actions")) else { continue };
        s.lengths.push(a.rows);
        if range.len() < a.cols {
            range.resize(a.cols, [f64::INFINITY, f64::NEG_INFINITY]);
        }
        for (i, &v) in a.data.iter().enumerate().filter(|(_, v)| v.is_finite()) {
            let r = &mut range[i % a.cols];
            *r = [r[0].min(v), r[1].max(v)];
        }
        let rp = format!("data/{d}/rewards");
        if let Ok(r) = f.array(&rp) {
            s.with_rewards += 1;
            s.successes += usize::from(r.data.last().is_some_and(|&x| x > 0.0));
        }
    }
    s.samples = s.lengths.iter().sum();
    s.action_range = range;
    if let Some(first) = demos.first() {
        for group in ["", "obs", "next_obs"] {
            let g = match group {
                "" => format!("data/{first}"),
                _ => format!("data/{first}/{group}"),
            };
            let Ok(mut keys) = f.members(&g) else { continue };
            keys.sort();
            for key in keys {
                if let Ok(a) = f.array(&format!("{g}/{key}")) {
                    let group = group.to_string();
                    s.datasets.push(Dataset { group, key, shape: [a.rows, a.cols] });
                }
            }
        }
    }
    Ok(s)
}

/// The human-readable form: demos, lengths, masks, keys and shapes, action ranges, success, and a
/// `problems:` section saying what each problem blocks.
pub fn render(s: &Summary) -> String {
    let mut out = String::new();
    let w = &mut out;
    writeln!(w, "{}", s.file).unwrap();
    writeln!(w, "  task      {}", s.task.as_deref().unwrap_or("unknown")).unwrap();
    if let Some(p) = s.physics {
        writeln!(w, "  physics   {} (recorded by dgn-rs)", p.name()).unwrap();
    }
    match (s.lengths.iter().min(), s.lengths.iter().max()) {
        (Some(lo), Some(hi)) => {
            let mean = s.samples as f64 / s.lengths.len() as f64;
            writeln!(
                w,
                "  demos     {} ({} samples; length min {lo} mean {mean:.1} max {hi})",
                s.demos, s.samples
            )
            .unwrap();
        }
        _ => writeln!(w, "  demos     {}", s.demos).unwrap(),
    }
    if s.with_rewards > 0 {
        writeln!(w, "  success   {}/{} demos end with reward > 0", s.successes, s.with_rewards)
            .unwrap();
    } else if s.demos > 0 {
        writeln!(w, "  success   (no rewards stored)").unwrap();
    }
    for (m, n) in &s.masks {
        writeln!(w, "  mask      {m}: {n} demos").unwrap();
    }
    for d in &s.datasets {
        let group = if d.group.is_empty() { "dataset" } else { d.group.as_str() };
        writeln!(w, "  {group:<9} {:<32} ({}, {})", d.key, d.shape[0], d.shape[1]).unwrap();
    }
    if !s.action_range.is_empty() {
        let r: Vec<String> =
            s.action_range.iter().map(|[lo, hi]| format!("[{lo:.2}, {hi:.2}]")).collect();
        writeln!(w, "  actions   {}", r.join(" ")).unwrap();
    }
    if s.problems.is_empty() {
        writeln!(w, "  usable    for training and replay").unwrap();
        return out;
    }
    let usable = match (s.usable_for_training, s.usable_for_replay) {
        (true, false) => "for training only",
        (false, true) => "for replay only",
        _ => "for neither training nor replay",
    };
    writeln!(w, "  usable    {usable}").unwrap();
    writeln!(w, "problems:").unwrap();
    for p in &s.problems {
        let blocks = match p.blocks {
            validate::Blocks::Training => "blocks training",
            validate::Blocks::Replay => "blocks replay",
            validate::Blocks::Both => "blocks training and replay",
        };
        writeln!(w, "  {}: {} [{blocks}]", p.at, p.message).unwrap();
    }
    out
}

/// What `dgn inspect --for` requires of the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Purpose {
    #[value(name = "train", alias = "training")]
    Training,
    Replay,
    /// Both (the default): any problem fails.
    Any,
}

impl Purpose {
    /// Whether a file with this summary is fit for the purpose (the exit status of inspect).
    pub fn fits(self, s: &Summary) -> bool {
        match self {
            Purpose::Training => s.usable_for_training,
            Purpose::Replay => s.usable_for_replay,
            Purpose::Any => s.usable_for_training && s.usable_for_replay,
        }
    }
}
