//! `dgn sweep` end to end on Lift: a tiny grid run locally (skipped when finished, resumed
//! when not, refused over a run with another config) and as a real Slurm job array, whose
//! runs must equal the local ones.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn dgn(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dgn")).args(args).output().expect("dgn runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// 2 methods × 2 seeds of 200 Lift steps, evaluated at 0, 100 and 200.
const TINY: &str = r#"
name = "tiny"
tasks = ["lift"]
methods = ["dgn", "rlpd"]
seeds = [1, 2]
[set]
steps = 200
eval_every = 100
eval_episodes = 2
warmup_episodes = 1
checkpoint_every = 100
"#;

const RUNS: [&str; 4] = ["lift/dgn/seed1", "lift/dgn/seed2", "lift/rlpd/seed1", "lift/rlpd/seed2"];

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dgn-sweep-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    fs::write(dir.join("tiny.toml"), TINY).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A run's logs with the wall-clock column (train.csv's last) dropped.
fn logs(run: &Path) -> (String, String) {
    let eval = fs::read_to_string(run.join("eval.csv")).unwrap();
    let train = fs::read_to_string(run.join("train.csv")).unwrap();
    let train = train.lines().map(|l| l.rsplit_once(',').unwrap().0).collect::<Vec<_>>().join("\n");
    (eval, train)
}

fn local_sweep(dir: &Path) -> PathBuf {
    let out = dir.join("local");
    let (code, stdout, err) =
        dgn(&["sweep", s(&dir.join("tiny.toml")), "--local", "--jobs", "2", "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("sweep tiny: 4 runs") && err.contains("(4 to run, 0 done"), "{err}");
    assert!(stdout.contains("4 runs: 4 done"), "{stdout}");
    assert!(err.contains("start  lift/dgn/seed1") && !err.contains("runs done"), "lines: {err}");
    for r in RUNS {
        let run = out.join(r);
        assert!(run.join("DONE").is_file(), "{r}: {err}");
        let events = fs::read_dir(&run).unwrap().filter(|e| {
            e.as_ref().unwrap().file_name().to_string_lossy().starts_with("events.out.tfevents.")
        });
        assert_eq!(events.count(), 1, "{r}: one TensorBoard events file per start");
        let (eval, _) = logs(&run);
        let steps: Vec<&str> = eval.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
        assert_eq!(steps, ["0", "100", "200"], "{r}");
    }
    out
}

/// On a terminal (a pty from `script`) `dgn sweep --local` draws a bar per running run under
/// one for the sweep (indicatif's `MultiProgress`), with its start and done lines above them;
/// into a file it prints the lines alone (`local_sweep`).
#[test]
fn a_local_sweep_on_a_terminal_shows_a_bar_per_running_run() {
    let dir = scratch("tty");
    let spec = dir.join("one-seed.toml");
    fs::write(&spec, TINY.replace("seeds = [1, 2]", "seeds = [1]")).unwrap();
    let out = dir.join("out");
    let cmd = format!(
        "{} sweep {} --local --jobs 2 --out {}",
        env!("CARGO_BIN_EXE_dgn"),
        s(&spec),
        s(&out)
    );
    let o = Command::new("script")
        .args(["-qec", &cmd, "/dev/null"])
        .env("TERM", "xterm")
        .output()
        .expect("script (util-linux) runs");
    let tty = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{tty}");
    assert!(tty.contains("runs done"), "the sweep's bar: {tty}");
    for run in ["lift/dgn/seed1", "lift/rlpd/seed1"] {
        assert!(tty.contains(&format!("{run} [")), "{run}'s bar: {tty}");
        assert!(tty.contains(&format!("done   {run}")), "{run}'s line: {tty}");
        assert!(out.join(run).join("DONE").is_file(), "{run}");
    }
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_local_sweep_runs_skips_finished_runs_resumes_and_refuses_other_configs() {
    let dir = scratch("local");
    let out = local_sweep(&dir);
    let manifest: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let dirs: Vec<&str> =
        manifest["runs"].as_array().unwrap().iter().map(|r| r["dir"].as_str().unwrap()).collect();
    assert_eq!(dirs, RUNS);
    assert_eq!(manifest["runs"][2]["label"], "RLPD");

    // Everything finished: nothing runs again.
    let spec = dir.join("tiny.toml");
    let (code, stdout, err) = dgn(&["sweep", s(&spec), "--local", "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("(0 to run, 4 done"), "{err}");
    assert!(stdout.contains("lift/rlpd/seed2") && stdout.contains("done"), "{stdout}");

    // An unfinished run resumes from its checkpoint, to the same logs.
    let run0 = out.join(RUNS[0]);
    let before = logs(&run0);
    fs::remove_file(run0.join("DONE")).unwrap();
    let (code, _, err) = dgn(&["sweep", s(&spec), "--local", "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("(1 to run, 3 done"), "{err}");
    assert!(fs::read_to_string(run0.join("sweep.log")).unwrap().contains("resuming at step"));
    assert_eq!(logs(&run0), before);

    // `dgn plot` reads the sweep's manifest: one curve per method over its 2 seeds.
    let fig = out.join("fig.png");
    let (code, table, err) = dgn(&["plot", s(&out), "-o", s(&fig), "--table"]);
    assert_eq!(code, 0, "{err}");
    assert!(table.contains("| DGN | 2 |") && table.contains("| RLPD | 2 |"), "{table}");
    assert!(fig.is_file() && out.join("fig.csv").is_file());

    // `status` reads the run directories.
    let (code, table, err) = dgn(&["sweep", "status", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(table.contains("200/200") && table.contains("4 runs: 4 done"), "{table}");

    // A run directory holding another config is refused, by name and key.
    let cfg = out.join(RUNS[1]).join("config.toml");
    let text = fs::read_to_string(&cfg).unwrap().replace("steps = 200", "steps = 300");
    fs::write(&cfg, text).unwrap();
    let (code, _, err) = dgn(&["sweep", s(&spec), "--local", "--out", s(&out)]);
    assert_eq!(code, 1);
    assert!(
        err.contains("lift/dgn/seed2/config.toml holds a run with another config (steps = 300)"),
        "{err}"
    );
    assert!(err.contains("wants steps = 200"), "{err}");
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_sweep_inputs_are_clear_errors() {
    let dir = scratch("bad");
    let (code, _, err) = dgn(&["sweep", s(&dir)]);
    assert_eq!(code, 1);
    assert!(err.contains("is a directory, expected a sweep spec"), "{err}");
    let (code, _, err) = dgn(&["sweep", "status", s(&dir)]);
    assert_eq!(code, 1);
    assert!(err.contains("not a sweep directory (no manifest.json"), "{err}");
    let bad = dir.join("bad.toml");
    fs::write(&bad, TINY.replace("seeds = [1, 2]", "seeds = [1, 2]\nseed = 3")).unwrap();
    let (code, _, err) = dgn(&["sweep", s(&bad)]);
    assert_eq!(code, 1);
    assert!(err.contains("bad.toml") && err.contains("unknown field `seed`"), "{err}");
    let (code, out, err) =
        dgn(&["sweep", s(&dir.join("tiny.toml")), "--dry-run", "--set", "steps=50"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("4 runs into sweeps/tiny"), "{out}");
    assert!(out.contains("lift/rlpd/seed2  [RLPD]  checkpoint_every=100 eval_episodes=2"), "{out}");
    assert!(out.contains("steps=50 seed=2"), "{out}");
    let (code, _, err) = dgn(&["sweep", s(&dir.join("tiny.toml")), "--set", "steps"]);
    assert_eq!(code, 1);
    assert!(err.contains("--set \"steps\": expected KEY=VALUE"), "{err}");
    fs::remove_dir_all(&dir).unwrap();
}

/// Several specs share one queue: Fig. 3 and Fig. 5 name the same store run, and
/// `dgn sweep A B --jobs 2` trains it once, for both sweeps, beside B's own run.
#[test]
fn several_specs_share_one_queue_and_a_shared_run_trains_once() {
    let dir = scratch("multi");
    let store = TINY.replace("seeds = [1, 2]", "seeds = [1]\nstore = \"../store\"");
    let a = dir.join("a.toml");
    let b = dir.join("b.toml");
    fs::write(&a, store.replace("name = \"tiny\"", "name = \"a\"").replace("\"rlpd\"", ""))
        .unwrap();
    fs::write(&b, store.replace("name = \"tiny\"", "name = \"b\"")).unwrap();
    let root = dir.join("sweeps");
    let (code, stdout, err) =
        dgn(&["sweep", s(&a), s(&b), "--local", "--jobs", "2", "--root", s(&root)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("sweep a: 1 runs") && err.contains("sweep b: 2 runs"), "{err}");
    assert_eq!(err.matches("start  ../store/lift/dgn-").count(), 1, "{err}");
    assert_eq!(err.matches("start  ../store/lift/rlpd-").count(), 1, "{err}");
    assert!(stdout.contains("1 runs: 1 done") && stdout.contains("2 runs: 2 done"), "{stdout}");
    let dgn_run: Vec<PathBuf> = fs::read_dir(root.join("store/lift"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("dgn-"))
        .collect();
    assert_eq!(dgn_run.len(), 1, "{dgn_run:?}");
    let provenance = fs::read_to_string(dgn_run[0].join("seed1/provenance.jsonl")).unwrap();
    assert_eq!(provenance.lines().count(), 1, "one attempt: {provenance}");
    assert!(provenance.contains("\"sweep\":\"a\""), "the first spec that names it: {provenance}");
    for (name, n) in [("a", 1), ("b", 2)] {
        let (code, table, err) = dgn(&["sweep", "status", s(&root.join(name))]);
        assert_eq!(code, 0, "{err}");
        assert!(table.contains(&format!("{n} runs: {n} done")), "{table}");
    }
    // Both again: nothing to run.
    let (code, _, err) = dgn(&["sweep", s(&a), s(&b), "--local", "--root", s(&root)]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("start  "), "{err}");
    // One directory cannot hold two sweeps, and Slurm takes one spec per submission.
    let (code, _, err) = dgn(&["sweep", s(&a), s(&b), "--out", s(&root)]);
    assert_eq!(code, 1);
    assert!(err.contains("--out names one sweep directory"), "{err}");
    let (code, _, err) = dgn(&["sweep", s(&a), s(&b), "--slurm", "--no-wait"]);
    assert_eq!(code, 1);
    assert!(err.contains("several specs run with --local only"), "{err}");
    fs::remove_dir_all(&dir).unwrap();
}

/// Whether a Slurm cluster answers; CI starts one (`scripts/slurm-local start`) and sets
/// `DGN_REQUIRE_SLURM=1`, so there a missing cluster fails instead of skipping.
fn slurm_up() -> bool {
    let up = Command::new("sinfo").args(["-h", "-o", "%T"]).output().is_ok_and(|o| {
        o.status.success()
            && String::from_utf8_lossy(&o.stdout)
                .lines()
                .any(|l| ["idle", "mixed", "allocated", "completing"].contains(&l.trim()))
    });
    if !up {
        assert!(
            std::env::var("DGN_REQUIRE_SLURM").as_deref() != Ok("1"),
            "DGN_REQUIRE_SLURM=1 but no Slurm cluster answers `sinfo` (start one: scripts/slurm-local start)"
        );
        eprintln!("SKIPPED slurm_sweep_equals_local: no Slurm cluster answers `sinfo` (scripts/slurm-local start makes one)");
    }
    up
}

#[test]
fn a_slurm_sweep_equals_the_local_one() {
    if !slurm_up() {
        return;
    }
    let dir = scratch("slurm");
    let local = local_sweep(&dir);
    let out = dir.join("slurm");
    let spec = dir.join("tiny.toml");
    let (code, stdout, err) = dgn(&[
        "sweep",
        s(&spec),
        "--slurm",
        "--cpus-per-task",
        "1",
        "--throttle",
        "2",
        "--poll",
        "0.5",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("submitted job array") && err.contains("(4 tasks)"), "{err}");
    assert!(stdout.contains("4 runs: 4 done"), "{stdout}");
    let script = fs::read_to_string(out.join("slurm/job.sh")).unwrap();
    assert!(script.contains("#SBATCH --array=0-3%2"), "{script}");
    for r in RUNS {
        assert!(out.join(r).join("DONE").is_file(), "{r}");
        assert_eq!(logs(&out.join(r)), logs(&local.join(r)), "{r}: Slurm and --local differ");
    }
    // One Slurm output file per array task.
    let outs = fs::read_dir(out.join("slurm"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".out"));
    assert_eq!(outs.count(), 4);
    // A task whose node died leaves `running` behind, with another host and a Slurm task that
    // has left the queue: the next submission resumes it, to the same logs.
    let run1 = out.join(RUNS[1]);
    let job = fs::read_to_string(run1.join("sweep-state.json")).unwrap();
    let job: serde_json::Value = serde_json::from_str(&job).unwrap();
    let held = serde_json::json!({"state": "running", "host": "gone-node", "pid": 1, "slurm": job["slurm"]});
    assert!(job["slurm"].as_str().unwrap().contains('_'), "{job}");
    fs::write(run1.join("sweep-state.json"), held.to_string()).unwrap();
    fs::remove_file(run1.join("DONE")).unwrap();
    let (code, table, err) = dgn(&["sweep", "status", s(&out)]);
    assert_eq!(code, 0, "{err}");
    let row = table.lines().find(|l| l.starts_with("lift/dgn/seed2 ")).unwrap();
    assert!(row.contains(" interrupted "), "{table}");
    let (code, _, err) = dgn(&["sweep", s(&spec), "--slurm", "--poll", "0.5", "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("(1 to run, 3 done") && err.contains("(1 tasks)"), "{err}");
    assert_eq!(logs(&run1), logs(&local.join(RUNS[1])), "the resumed run differs");

    // Re-submitting a finished sweep submits nothing.
    let (code, _, err) = dgn(&["sweep", s(&spec), "--slurm", "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("(0 to run, 4 done") && !err.contains("submitted"), "{err}");
    fs::remove_dir_all(&dir).unwrap();
}

/// Issue 26 §4: malformed sweep specs and `dgn plot` inputs, one per row: each exits 1 without
/// a panic and names the file and what in it is wrong.
#[test]
fn malformed_specs_and_plot_inputs_fail_clearly() {
    let dir = scratch("malformed");
    let head = "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"m\"]\nseeds = [1]\n";
    let specs: &[(&str, String, &[&str])] = &[
        ("bad TOML", "name = \"t\"\ntasks = [\"lift\"\n".into(), &["unclosed array"]),
        (
            "a wrong type",
            "name = \"t\"\ntasks = \"lift\"\nmethods = [\"dgn\"]\nseeds = [1]\n".into(),
            &["tasks = \"lift\"", "expected a sequence"],
        ),
        (
            "a grid over an unknown key",
            format!("{head}[method.m]\nalgo = \"dgn\"\n[grid]\n\"nope.key\" = [1, 2]\n"),
            &["unknown field `nope`"],
        ),
        (
            "a dataset with n = 0",
            format!("{head}[method.m]\nalgo = \"dgn\"\ndemos = \"d\"\n[datasets.d]\nn = 0\n"),
            &["[datasets.d] n must be > 0"],
        ),
        (
            "a config path that does not exist",
            format!("{head}[method.m]\nalgo = \"dgn\"\nconfig = \"nope/{{task}}.toml\"\n"),
            &["config = ", "nope/lift.toml: no such file"],
        ),
    ];
    for (i, (what, text, wants)) in specs.iter().enumerate() {
        let file = dir.join(format!("spec{i}.toml"));
        fs::write(&file, text).unwrap();
        let out_dir = dir.join(format!("out{i}"));
        let local = vec!["sweep", s(&file), "--local", "--out", s(&out_dir)];
        for args in [vec!["sweep", s(&file), "--dry-run"], local] {
            let (code, out, err) = dgn(&args);
            let all = format!("{out}{err}");
            assert_eq!(code, 1, "{what}: {all}");
            assert!(!all.contains("panicked"), "{what}: {all}");
            assert!(err.contains(&format!("spec{i}.toml")), "{what}: must name the spec: {err}");
            for w in *wants {
                assert!(err.contains(w), "{what}: must say {w:?}: {err}");
            }
        }
    }
    // `dgn plot`: a run with a truncated row, one with a non-numeric cell, one without the
    // metric's column, and a sweep without runs.
    let header = "step,success_rate,mean_return,episodes,mean_length,env_errors\n";
    let runs: &[(&str, String, &str)] = &[
        (
            "truncated",
            format!("{header}0,0.1,0.1,50,100,0\n25\n2500,0.2,0.2,50,90,0\n"),
            "eval.csv:3: expected 6 comma-separated fields, found 1",
        ),
        (
            "non-numeric",
            format!("{header}0,abc,0.1,50,100,0\n"),
            "eval.csv:2: expected a number, found \"abc\"",
        ),
        ("no-metric", "step,foo\n0,1\n".into(), "eval.csv: no column \"success_rate\""),
    ];
    for (name, csv, want) in runs {
        let run = dir.join(name);
        fs::create_dir_all(&run).unwrap();
        fs::write(run.join("config.toml"), "task = \"lift\"\nalgo = \"dgn\"\nseed = 1\n").unwrap();
        fs::write(run.join("eval.csv"), csv).unwrap();
        let (code, out, err) = dgn(&["plot", s(&run), "-o", s(&dir.join(format!("{name}.png")))]);
        assert_eq!(code, 1, "{name}: {out}{err}");
        assert!(
            !err.contains("panicked") && err.contains(*name) && err.contains(want),
            "{name}: {err}"
        );
    }
    let empty = dir.join("empty-sweep");
    fs::create_dir_all(&empty).unwrap();
    fs::write(empty.join("manifest.json"), r#"{"format":1,"name":"e","spec":"s","runs":[]}"#)
        .unwrap();
    let (code, _, err) = dgn(&["plot", s(&empty), "-o", s(&dir.join("e.png"))]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("empty-sweep") && err.contains("no runs with eval.csv"), "{err}");
    fs::remove_dir_all(&dir).unwrap();
}
