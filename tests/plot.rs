//! `dgn plot` end to end on fake sweep and run directories with known values.

use std::fs;
use std::path::{Path, PathBuf};
mod common;
use common::dgn;

/// A fresh, empty directory for one test.
fn fresh(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dgn-plot-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const HEADER: &str = "step,success_rate,mean_return,episodes,mean_length";
const STEPS: [u64; 3] = [0, 5000, 10000];
const TASKS: [&str; 2] = ["lift", "can"];
const METHODS: [(&str, &str); 2] = [("dgn", "DGN"), ("rlpd", "RLPD")];

/// The success rate of a fake run: DGN at lift over seeds 1–3 is 0.1/0.2/0.3 at step 0,
/// 0.45/0.55/0.65 at 5000 and 0.8/0.9/1.0 at 10000; RLPD is a third of that; can is half.
fn value(task: usize, method: usize, seed: u64, step: usize) -> f64 {
    let dgn = 0.2 + 0.35 * step as f64 + 0.1 * (seed as f64 - 2.0);
    dgn / (1 + 2 * method) as f64 / (1 + task) as f64
}

fn eval_csv(rows: impl Iterator<Item = (u64, f64)>) -> String {
    let mut s = format!("{HEADER}\n");
    for (step, v) in rows {
        s += &format!("{step},{v:.4},{v:.4},50,150.0\n");
    }
    s
}

/// A sweep of 2 tasks × 2 methods × 3 seeds, plus a listed run that has not started.
fn fake_sweep(root: &Path) {
    let mut runs = Vec::new();
    for (t, task) in TASKS.iter().enumerate() {
        for (m, (method, label)) in METHODS.iter().enumerate() {
            for seed in 1..=3u64 {
                let dir = format!("{task}/{method}/seed{seed}");
                fs::create_dir_all(root.join(&dir)).unwrap();
                let rows = STEPS.iter().enumerate().map(|(i, &st)| (st, value(t, m, seed, i)));
                fs::write(root.join(&dir).join("eval.csv"), eval_csv(rows)).unwrap();
                runs.push(serde_json::json!({"dir": dir, "task": task, "method": method,
                    "label": label, "seed": seed, "overrides": [["steps", "10000"]]}));
            }
        }
    }
    runs.push(serde_json::json!({"dir": "lift/dgn/seed4", "task": "lift", "method": "dgn",
        "label": "DGN", "seed": 4, "overrides": []}));
    let manifest = serde_json::json!({"format": 1, "name": "fake", "spec": "x.toml",
        "created": "today", "runs": runs});
    fs::write(root.join("manifest.json"), manifest.to_string()).unwrap();
}

/// `task,label,step` → `(n, mean, se)` from a `FIG.csv`.
fn read_csv(path: &Path) -> Vec<(String, usize, f64, Option<f64>)> {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("task,label,step,n,mean,se"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 6, "{l}");
            let se = (!f[5].is_empty()).then(|| f[5].parse().unwrap());
            (
                format!("{},{},{}", f[0], f[1], f[2]),
                f[3].parse().unwrap(),
                f[4].parse().unwrap(),
                se,
            )
        })
        .collect()
}

#[test]
fn sweep_to_png_with_table_csv_and_markdown() {
    let root = fresh("sweep-png");
    let sweep = root.join("sweep");
    fake_sweep(&sweep);
    let png = root.join("figs/fig.png");
    let (code, out, err) = dgn(&["plot", s(&sweep), "-o", s(&png), "--table"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("skipping") && err.contains("seed4"), "{err}");

    let bytes = fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    assert_eq!((be(16), be(20)), (960, 360), "two panels in a row");

    let rows = read_csv(&root.join("figs/fig.csv"));
    assert_eq!(rows.len(), TASKS.len() * METHODS.len() * STEPS.len());
    let keys: Vec<&str> = rows.iter().step_by(3).map(|r| r.0.as_str()).collect();
    assert_eq!(keys, ["lift,DGN,0", "lift,RLPD,0", "can,DGN,0", "can,RLPD,0"]);
    // lift DGN at 10000: 0.8, 0.9, 1.0 → mean 0.9, sd 0.1, se 0.1 / √3.
    let r = rows.iter().find(|r| r.0 == "lift,DGN,10000").unwrap();
    assert_eq!(r.1, 3);
    assert!((r.2 - 0.9).abs() < 1e-6 && (r.3.unwrap() - 0.1 / 3f64.sqrt()).abs() < 1e-6, "{r:?}");
    // can RLPD at 5000: (0.45, 0.55, 0.65) / 6 → mean 0.091667, se (0.1 / 6) / √3.
    let r = rows.iter().find(|r| r.0 == "can,RLPD,5000").unwrap();
    assert!((r.2 - 0.55 / 6.0).abs() < 1e-4, "{r:?}");
    assert!((r.3.unwrap() - 0.1 / 6.0 / 3f64.sqrt()).abs() < 1e-4, "{r:?}");

    assert!(out.contains("### lift") && out.contains("### can"), "{out}");
    let header = "| label | n | 0 | 5000 | 10000 | first step mean ≥ 80 % |";
    assert!(out.contains(header), "{out}");
    assert!(out.contains("| DGN | 3 | 20.0 ± 5.8 | 55.0 ± 5.8 | 90.0 ± 5.8 | 10000 |"), "{out}");
    assert!(out.contains("| RLPD | 3 | 6.7 ± 1.9 | 18.3 ± 1.9 | 30.0 ± 1.9 | – |"), "{out}");
    assert_eq!(fs::read_to_string(root.join("figs/fig.md")).unwrap(), out);
    // The verdict: per-seed areas and DGN − RLPD with its Welch interval, per task.
    assert!(out.contains("### lift: against DGN, budget 10000 steps"), "{out}");
    assert!(out.contains("| DGN | 3 |") && out.contains("| reference |"), "{out}");
    let verdict = |l: &str| l.starts_with("| RLPD | 3 |") && l.ends_with("| DGN > RLPD |");
    assert!(out.lines().any(verdict), "RLPD's verdict row: {out}");
    let (code, other, err) =
        dgn(&["plot", s(&sweep), "-o", s(&png), "--table", "--reference", "RLPD"]);
    assert_eq!(code, 0, "{err}");
    // The same finding from the other side: a negative difference, read the same way.
    let flipped = |l: &str| l.starts_with("| DGN | 3 |") && l.contains("| -36.7 [");
    assert!(other.contains("against RLPD") && other.lines().any(flipped), "{other}");
    assert!(other.lines().any(|l| flipped(l) && l.ends_with("| DGN > RLPD |")), "{other}");
    let (code, _, err) = dgn(&["plot", s(&sweep), "-o", s(&png), "--table", "--reference", "X"]);
    assert_eq!(code, 1);
    assert!(err.contains("--reference \"X\": no such method in task lift"), "{err}");
}

#[test]
fn the_rendered_figure_shows_the_first_curve_in_its_colour() {
    let root = fresh("sweep-rgb");
    fake_sweep(&root);
    let runs = dgn_rs::plot::load_runs(&[root], "eval.csv", "success_rate").unwrap();
    assert_eq!(runs.len(), 12);
    let curves = dgn_rs::plot::aggregate(&runs);
    let size = dgn_rs::plot::figure_size(2);
    let rgb = dgn_rs::plot::render_rgb(&curves, "success_rate", size).unwrap();
    let c = dgn_rs::plot::PALETTE[0];
    let first = rgb.chunks(3).filter(|p| p == &[c.0, c.1, c.2]).count();
    assert!(first > 100, "{first} pixels of the first curve's colour");
    let white = rgb.chunks(3).filter(|p| p == &[255, 255, 255]).count();
    assert!(white < rgb.len() / 3, "not all white");
}

#[test]
fn sweep_to_svg_names_tasks_and_labels() {
    let root = fresh("sweep-svg");
    let sweep = root.join("sweep");
    fake_sweep(&sweep);
    let svg = root.join("fig.svg");
    let (code, out, err) = dgn(&["plot", s(&sweep), "-o", s(&svg), "--width", "800"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.is_empty(), "no table without --table: {out}");
    let text = fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("width=\"800\""), "{}", &text[..200]);
    // plotters writes each `<text>`'s content on a line of its own.
    for word in ["DGN", "RLPD", "lift", "can", "env steps", "success rate (%)"] {
        assert!(text.contains(&format!(">\n{word}\n</text>")), "{word} missing");
    }
    assert!(root.join("fig.csv").is_file());
    assert!(!root.join("fig.md").exists());
}

#[test]
fn plain_run_directories_group_by_task_and_algo() {
    let root = fresh("runs");
    for (name, seed, v) in [("a", 1, 0.2), ("b", 2, 0.6)] {
        let dir = root.join("lift").join(name);
        fs::create_dir_all(&dir).unwrap();
        let cfg = format!("task = \"lift\"\nalgo = \"dgn\"\nseed = {seed}\n[demos]\nnum = 50\n");
        fs::write(dir.join("config.toml"), cfg).unwrap();
        fs::write(dir.join("eval.csv"), eval_csv([(0, v), (2500, v)].into_iter())).unwrap();
    }
    fs::create_dir_all(root.join("lift/c")).unwrap();
    fs::write(root.join("lift/c/config.toml"), "task = \"lift\"\nalgo = \"dgn\"\nseed = 3\n")
        .unwrap();
    let fig = root.join("p.svg");
    let (code, _, err) = dgn(&["plot", s(&root), "-o", s(&fig)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("skipping") && err.contains("lift/c"), "{err}");
    let rows = read_csv(&root.join("p.csv"));
    assert_eq!(rows.len(), 2);
    assert_eq!((rows[0].0.as_str(), rows[0].1), ("lift,dgn,0", 2));
    assert!((rows[0].2 - 0.4).abs() < 1e-6 && (rows[0].3.unwrap() - 0.2).abs() < 1e-6, "{rows:?}");

    // A run directory on its own is one run: no band, no s.e.
    let (code, _, err) = dgn(&["plot", s(&root.join("lift/a")), "-o", s(&fig)]);
    assert_eq!(code, 0, "{err}");
    let rows = read_csv(&root.join("p.csv"));
    assert_eq!((rows[0].1, rows[0].3), (1, None));
}

#[test]
fn empty_and_missing_directories_fail_clearly() {
    let root = fresh("empty");
    let fig = root.join("x.png");
    let (code, _, err) = dgn(&["plot", s(&root), "-o", s(&fig)]);
    assert_eq!(code, 1);
    assert!(err.contains(s(&root)) && err.contains("no runs with eval.csv"), "{err}");
    let missing = root.join("nope");
    let (code, _, err) = dgn(&["plot", s(&missing), "-o", s(&fig)]);
    assert_eq!(code, 1);
    assert!(err.contains(&format!("{}: no such directory", s(&missing))), "{err}");
    assert!(!fig.exists());
}

#[test]
fn unknown_metric_lists_the_columns() {
    let root = fresh("metric");
    fake_sweep(&root);
    let fig = root.join("x.png");
    let (code, _, err) = dgn(&["plot", s(&root), "-o", s(&fig), "--metric", "succes"]);
    assert_eq!(code, 1);
    assert!(err.contains("eval.csv: no column \"succes\""), "{err}");
    assert!(
        err.contains("columns: step, success_rate, mean_return, episodes, mean_length"),
        "{err}"
    );
    let (code, _, err) = dgn(&["plot", s(&root), "-o", s(&fig), "--metric", "mean_return"]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn bad_inputs_fail_with_the_file_named() {
    let root = fresh("bad");
    fake_sweep(&root);
    let fig = root.join("x.png");
    let (code, _, err) = dgn(&["plot", s(&root), "-o", s(&root.join("x.pdf"))]);
    assert_eq!(code, 1);
    assert!(err.contains("expected a .png or .svg file"), "{err}");

    let csv = root.join("can/rlpd/seed2/eval.csv");
    fs::write(&csv, format!("{HEADER}\n0,0.1,0.1,50,150.0\n5000,0.2,0.2\n")).unwrap();
    let (code, _, err) = dgn(&["plot", s(&root), "-o", s(&fig)]);
    assert_eq!(code, 1);
    assert!(err.contains(&format!("{}:3: expected 5 comma-separated fields", s(&csv))), "{err}");

    let manifest = root.join("manifest.json");
    fs::write(&manifest, r#"{"format": 2, "runs": []}"#).unwrap();
    let (code, _, err) = dgn(&["plot", s(&root), "-o", s(&fig)]);
    assert_eq!(code, 1);
    assert!(err.contains("format 2; expected format 1"), "{err}");
    fs::write(&manifest, r#"{"format": 1, "runs": ["#).unwrap();
    let (code, _, err) = dgn(&["plot", s(&root), "-o", s(&fig)]);
    assert_eq!(code, 1);
    assert!(err.contains(&format!("{}: not valid JSON", s(&manifest))), "{err}");
}

#[test]
fn table_steps_pick_columns_and_reject_unknown_steps() {
    let root = fresh("steps");
    fake_sweep(&root);
    let fig = root.join("x.svg");
    let (code, out, err) =
        dgn(&["plot", s(&root), "-o", s(&fig), "--table", "--table-steps", "0,10000"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("| label | n | 0 | 10000 | first step mean ≥ 80 % |"), "{out}");
    let (code, _, err) =
        dgn(&["plot", s(&root), "-o", s(&fig), "--table", "--table-steps", "7500"]);
    assert_eq!(code, 1);
    assert!(err.contains("no evaluation at step 7500"), "{err}");
}

#[test]
fn a_manifest_panel_replaces_the_task_as_the_panel() {
    let root = fresh("panel");
    let mut runs = Vec::new();
    for (method, panel) in [("ibrl", None), ("ibrl_mh", Some("lift, mh worse"))] {
        let dir = format!("lift/{method}/seed1");
        fs::create_dir_all(root.join(&dir)).unwrap();
        fs::write(root.join(&dir).join("eval.csv"), eval_csv([(0, 0.5)].into_iter())).unwrap();
        runs.push(serde_json::json!({"dir": dir, "task": "lift", "panel": panel, "label": "IBRL", "seed": 1}));
    }
    let manifest = serde_json::json!({"format": 1, "name": "p", "spec": "p.toml", "runs": runs});
    fs::write(root.join("manifest.json"), manifest.to_string()).unwrap();
    let fig = root.join("fig.png");
    let (code, _, err) = dgn(&["plot", s(&root), "-o", s(&fig)]);
    assert_eq!(code, 0, "{err}");
    let csv = fs::read_to_string(root.join("fig.csv")).unwrap();
    assert!(
        csv.contains("\nlift,IBRL,0,1,0.5") && csv.contains("\"lift, mh worse\",IBRL,0,1,0.5"),
        "{csv}"
    );
    fs::remove_dir_all(&root).unwrap();
}
