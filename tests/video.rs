//! `dgn video` and `dgn train --video-every`: GIFs of demo files and of policies, headless.

mod common;

use std::path::Path;

use common::{dgn, tmp};
use envs::robomimic::DemoFile;

const DEMOS: &str = "tests/fixtures/robomimic/dgn_written_lift.hdf5";

/// (frames, width, height) of a GIF, read back with the `gif` decoder.
fn gif_frames(path: &Path) -> (usize, u16, u16) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut d = gif::DecodeOptions::new().read_info(file).unwrap();
    let (w, h) = (d.width(), d.height());
    let mut n = 0;
    while d.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    (n, w, h)
}

fn demo_lengths(path: &str) -> Vec<(String, usize)> {
    let f = DemoFile::open(path).unwrap();
    f.demos()
        .unwrap()
        .into_iter()
        .map(|d| {
            let rows = f.array(&format!("data/{d}/states")).unwrap().rows;
            (d, rows)
        })
        .collect()
}

/// `dgn train` of a tiny RLPD run on Lift into `out` (small nets, 2 fixture demos, 25-step
/// episodes), with `extra` flags for the budget, evaluations and videos: (exit code, stderr).
fn tiny_lift_rlpd(out: &str, extra: &[&str]) -> (i32, String) {
    let mut args = vec!["train", "--task", "lift", "--algo", "rlpd", "--preset", "cpu"];
    args.extend(["--threads", "1", "--demos", DEMOS, "--num-demos", "2", "--quiet", "--out", out]);
    for kv in ["warmup_episodes=1", "hidden=32", "td3.batch_size=32", "horizon=25"] {
        args.extend(["--set", kv]);
    }
    args.extend_from_slice(extra);
    let (code, _, stderr) = dgn(&args);
    (code, stderr)
}

#[test]
fn a_demo_files_video_has_each_demos_length_in_frames() {
    let lengths = demo_lengths(DEMOS);
    assert!(lengths.len() >= 2);
    let (a, b) = (&lengths[0], &lengths[1]);

    // One after another: every state of each demo is a frame.
    let out = tmp("video", "demos.gif");
    let names = format!("{},{}", a.0, b.0);
    let (code, stdout, stderr) = dgn(&[
        "video",
        "--demos",
        DEMOS,
        "--demo",
        &names,
        "--size",
        "96x72",
        "--json",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(gif_frames(&out), (a.1 + b.1, 96, 72));
    assert_eq!(summary["frames"], a.1 + b.1);
    for (e, (name, len)) in summary["episodes"].as_array().unwrap().iter().zip([a, b]) {
        assert_eq!(
            (e["name"].as_str().unwrap(), e["length"].as_u64().unwrap()),
            (name.as_str(), *len as u64)
        );
        assert_eq!(e["frames"], *len as u64);
        // dgn-rs writes successful demos only.
        assert_eq!(e["success"], true);
    }

    // Side by side: as many frames as the longer demo; every third state (and the last).
    let grid = tmp("video", "grid.gif");
    let (code, _, stderr) = dgn(&[
        "video",
        "--demos",
        DEMOS,
        "--episodes",
        "2",
        "--grid",
        "--stride",
        "3",
        "--size",
        "64x48",
        "-o",
        grid.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let longest = a.1.max(b.1);
    let expect = (longest - 1).div_ceil(3) + 1;
    // Two 64-pixel cells and the 4-pixel gap between them.
    assert_eq!(gif_frames(&grid), (expect, 64 + 4 + 64, 48));
}

/// Bad `dgn video` input, from the command line and on disk: usage errors exit 2 with clap's
/// message; everything else exits 1 naming the file, flag or value, and nothing panics.
#[test]
fn video_errors_are_clear() {
    let out = tmp("video", "err.gif");
    let out = out.to_str().unwrap();
    // A tiny run whose policy we can then damage, and that kept no per-checkpoint policies.
    let run = tmp("video", "err-run");
    let _ = std::fs::remove_dir_all(&run);
    let r = run.to_str().unwrap();
    let (code, stderr) =
        tiny_lift_rlpd(r, &["--steps", "30", "--eval-every", "30", "--eval-episodes", "1"]);
    assert_eq!(code, 0, "{stderr}");
    let damaged = tmp("video", "err-damaged");
    let _ = std::fs::remove_dir_all(&damaged);
    std::fs::create_dir_all(&damaged).unwrap();
    for f in std::fs::read_dir(run.join("policy")).unwrap() {
        let f = f.unwrap();
        std::fs::copy(f.path(), damaged.join(f.file_name())).unwrap();
    }
    let actor = damaged.join("actor.bpk");
    let mut bytes = std::fs::read(&actor).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&actor, bytes).unwrap();
    let d = damaged.to_str().unwrap();
    let cases: Vec<(Vec<&str>, i32, &str)> = vec![
        (
            vec!["--demos", DEMOS, "--camera", "front"],
            1,
            "no camera named \"front\"; it has: frontview",
        ),
        (vec!["--demos", DEMOS, "--size", "10x10"], 2, "expected WIDTHxHEIGHT"),
        (vec!["--demos", DEMOS, "--size", "320by240"], 2, "expected WIDTHxHEIGHT"),
        (vec!["--demos", DEMOS, "--stride", "0"], 2, "0 is not in 1..=100"),
        (vec!["--demos", DEMOS, "--msaa", "99"], 2, "--msaa"),
        (vec!["--demos", DEMOS, "--demo", "demo_999"], 1, "demo_999"),
        (vec!["--demos", DEMOS, "--episodes", "0"], 2, "0 is not in 1..=64"),
        (vec!["--demos", DEMOS, "--demo", "demo_0,"], 1, "an empty demo name"),
        (vec!["--demos", DEMOS, "--look", "neon"], 2, "--look"),
        (vec!["--demos", "tests/fixtures/no-such.hdf5"], 1, "no-such.hdf5"),
        (vec!["/nonexistent/run"], 1, "/nonexistent/run"),
        (vec![r, "--checkpoint", "500"], 1, "no policy kept for checkpoint 500"),
        (vec![r, "--episodes", "65"], 2, "65 is not in 1..=64"),
        (vec![d], 1, "actor.bpk: CRC-32"),
    ];
    for (args, want, needle) in cases {
        let mut all = vec!["video"];
        all.extend_from_slice(&args);
        all.extend_from_slice(&["-o", out]);
        let (code, _, stderr) = dgn(&all);
        assert_eq!(code, want, "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    for dir in [run, damaged] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn without_egl_the_error_names_the_packages() {
    let out = tmp("video", "no-egl.gif");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_dgn"))
        .args(["video", "--demos", DEMOS, "-o", out.to_str().unwrap()])
        .env("DGN_EGL_LIBRARY", "libEGL-not-installed.so.1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(stderr.contains("libEGL-not-installed.so.1 cannot be loaded"), "{stderr}");
    assert!(stderr.contains("apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"), "{stderr}");
    assert!(!out.exists());
}

/// `--video-every` films the evaluations' own episodes: the same seeds under the same
/// deterministic policy, so each video's lengths and successes are its `eval.csv` row's.
#[test]
fn train_video_every_films_the_evaluation_episodes() {
    let out = tmp("video", "run");
    let _ = std::fs::remove_dir_all(&out);
    let run = out.to_str().unwrap();
    let (code, stderr) = tiny_lift_rlpd(
        run,
        &[
            "--seed",
            "1",
            "--steps",
            "60",
            "--eval-every",
            "30",
            "--eval-episodes",
            "2",
            "--video-every",
            "60",
            "--video-episodes",
            "2",
            "--set",
            "checkpoint_every=25",
            "--keep-policies",
        ],
    );
    assert_eq!(code, 0, "{stderr}");
    let eval = std::fs::read_to_string(out.join("eval.csv")).unwrap();
    let mut filmed = 0;
    for row in eval.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        let (step, success_rate, mean_length) = (f[0], f[1], f[4]);
        let stem = format!("eval-step-{:0>9}", step);
        let json = out.join("videos").join(format!("{stem}.json"));
        // Step 0 and 60 (the multiple of 60, which is also the last); not 30.
        if step == "30" {
            assert!(!json.exists());
            continue;
        }
        filmed += 1;
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let eps = v["episodes"].as_array().unwrap();
        assert_eq!(eps.len(), 2);
        // The evaluation's reset seeds: EVAL_SEED_BASE + round · episodes + i.
        let round = step.parse::<u64>().unwrap() / 30;
        let seeds: Vec<u64> = (0..2).map(|i| (1u64 << 40) + round * 2 + i).collect();
        assert_eq!(v["seeds"], serde_json::json!(seeds));
        let lengths: Vec<f64> = eps.iter().map(|e| e["length"].as_f64().unwrap()).collect();
        let wins = eps.iter().filter(|e| e["success"] == true).count();
        assert_eq!((lengths[0] + lengths[1]) / 2.0, mean_length.parse::<f64>().unwrap(), "{row}");
        assert_eq!(wins as f64 / 2.0, success_rate.parse::<f64>().unwrap(), "{row}");
        // Side by side, a frame every 2 steps plus the first (and the last).
        let longest = lengths.iter().cloned().fold(0.0, f64::max) as usize;
        let (frames, w, _) = gif_frames(&out.join("videos").join(format!("{stem}.gif")));
        assert_eq!(frames, longest.div_ceil(2) + 1);
        assert_eq!(w, 320 + 4 + 320);
    }
    assert_eq!(filmed, 2);
    let index = std::fs::read_to_string(out.join("videos/README.md")).unwrap();
    assert!(
        index.contains("(eval-step-000000000.gif)") && index.contains("(eval-step-000000060.gif)")
    );

    // `dgn video` on the run: its newest policy, the run's task and horizon.
    let gif = out.join("policy.gif");
    let (code, stdout, stderr) = dgn(&[
        "video",
        run,
        "--episodes",
        "2",
        "--seed",
        "5",
        "--json",
        "-o",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let eps = v["episodes"].as_array().unwrap();
    assert_eq!(
        (eps[0]["name"].as_str(), eps[1]["name"].as_str()),
        (Some("seed 5"), Some("seed 6"))
    );
    let total: u64 = eps.iter().map(|e| e["frames"].as_u64().unwrap()).sum();
    assert!(eps.iter().all(|e| e["length"].as_u64().unwrap() <= 25));
    assert_eq!(gif_frames(&gif).0 as u64, total);
    // A policy directory works as well as the run directory.
    let (code, _, stderr) =
        dgn(&["video", out.join("policy").to_str().unwrap(), "-o", gif.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");

    // --keep-policies kept each checkpoint's policy (checkpoints come at episode ends, every
    // 25 steps here: 25 and 50; the budget ends the run mid-episode at 60); --checkpoint
    // films one, and a step without one lists those kept.
    let mut kept: Vec<String> = std::fs::read_dir(out.join("policies"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    kept.sort();
    assert_eq!(kept, ["step-000000025", "step-000000050"]);
    // A kept policy is the one its checkpoint wrote: the same files as policy/ has.
    let files = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(files(&out.join("policies/step-000000050")), files(&out.join("policy")));
    let (code, stdout, stderr) = dgn(&[
        "video",
        run,
        "--checkpoint",
        "25",
        "--seed",
        "5",
        "--json",
        "-o",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("\"seed 5\""), "{stdout}");
    let (code, _, stderr) = dgn(&["video", run, "--checkpoint", "7", "-o", gif.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(stderr.contains("no policy kept for checkpoint 7 (kept: 25, 50)"), "{stderr}");
    std::fs::remove_dir_all(&out).unwrap();
}
