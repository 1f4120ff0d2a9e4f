//! `dgn inspect`: what is in a robomimic/robosuite demo file.

use std::fmt::Write as _;
use std::path::Path;

use envs::robomimic::DemoFile;

/// A human-readable summary: demos, lengths, masks, keys and shapes, action ranges, and whether
/// each demo ends in success (its last reward, where the file has rewards).
pub fn inspect(path: &Path) -> Result<String, String> {
    let f = DemoFile::open(path).map_err(|e| e.to_string())?;
    let demos = f.demos().map_err(|e| e.to_string())?;
    let mut out = String::new();
    let task = crate::replay::detect_task(&f)
        .map(|t| t.to_string())
        .unwrap_or_else(|e| format!("unknown ({e})"));
    writeln!(out, "{}", path.display()).unwrap();
    writeln!(out, "  task      {task}").unwrap();
    if demos.is_empty() {
        writeln!(out, "  demos     0").unwrap();
        return Ok(out);
    }
    let mut lengths = Vec::new();
    let (mut lo, mut hi) = ([f64::INFINITY; 7], [f64::NEG_INFINITY; 7]);
    let (mut with_rewards, mut successes) = (0, 0);
    for d in &demos {
        let a = f.array(&format!("data/{d}/actions")).map_err(|e| e.to_string())?;
        if a.cols != 7 {
            return Err(format!(
                "{}: data/{d}/actions has {} columns, expected 7",
                path.display(),
                a.cols
            ));
        }
        lengths.push(a.rows);
        for r in 0..a.rows {
            for (c, &v) in a.row(r).iter().enumerate() {
                lo[c] = lo[c].min(v);
                hi[c] = hi[c].max(v);
            }
        }
        let rp = format!("data/{d}/rewards");
        if f.has(&rp) {
            with_rewards += 1;
            let r = f.array(&rp).map_err(|e| e.to_string())?;
            if r.data.last().is_some_and(|&x| x > 0.0) {
                successes += 1;
            }
        }
    }
    let total: usize = lengths.iter().sum();
    let mean = total as f64 / lengths.len() as f64;
    writeln!(
        out,
        "  demos     {} ({} samples; length min {} mean {:.1} max {})",
        demos.len(),
        total,
        lengths.iter().min().unwrap(),
        mean,
        lengths.iter().max().unwrap()
    )
    .unwrap();
    if with_rewards > 0 {
        writeln!(out, "  success   {successes}/{with_rewards} demos end with reward > 0").unwrap();
    } else {
        writeln!(out, "  success   (no rewards stored)").unwrap();
    }
    let masks = f.masks().map_err(|e| e.to_string())?;
    for (m, list) in &masks {
        writeln!(out, "  mask      {m}: {} demos", list.len()).unwrap();
    }
    let first = &demos[0];
    for group in ["", "obs", "next_obs"] {
        let g = if group.is_empty() {
            format!("data/{first}")
        } else {
            format!("data/{first}/{group}")
        };
        if !f.has(&g) {
            continue;
        }
        let mut keys = f.members(&g).map_err(|e| e.to_string())?;
        keys.sort();
        for k in keys {
            let p = format!("{g}/{k}");
            if let Ok(a) = f.array(&p) {
                writeln!(
                    out,
                    "  {:<9} {:<32} ({}, {})",
                    if group.is_empty() { "dataset" } else { group },
                    k,
                    a.rows,
                    a.cols
                )
                .unwrap();
            }
        }
    }
    let range: Vec<String> = (0..7).map(|c| format!("[{:.2}, {:.2}]", lo[c], hi[c])).collect();
    writeln!(out, "  actions   {}", range.join(" ")).unwrap();
    if lo.iter().any(|&v| v < -1.0) || hi.iter().any(|&v| v > 1.0) {
        writeln!(
            out,
            "  warning   actions outside [-1, 1] (raw robosuite demos; training refuses them)"
        )
        .unwrap();
    }
    Ok(out)
}
