use std::path::{Path, PathBuf};

use super::spec::Spec;
use super::*;

fn spec(text: &str) -> Result<Spec, String> {
    let dir =
        std::env::temp_dir().join(format!("dgn-spec-{}-{}", std::process::id(), rand_suffix()));
    fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.toml");
    fs::write(&path, text).unwrap();
    Spec::load(&path)
}

fn rand_suffix() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    N.fetch_add(1, Ordering::Relaxed)
}

fn expand(s: &Spec) -> Vec<PlannedRun> {
    s.expand(Path::new("."), &[]).unwrap()
}

const FIG5: &str = r#"
name = "t"
tasks = ["lift", "can"]
methods = ["dgn", "dgn_global", "rlpd"]
seeds = [1, 2]
[set]
steps = 3000
[grid]
"demos.num" = [10, 50]
[method.dgn_global]
algo = "dgn"
label = "DGN (global)"
set = { "dgn.global" = true }
"#;

#[test]
fn the_grid_is_the_product_in_a_stable_order() {
    let runs = expand(&spec(FIG5).unwrap());
    assert_eq!(runs.len(), 2 * 3 * 2 * 2);
    assert_eq!(runs[0].dir, "lift/dgn__demos.num=10/seed1");
    assert_eq!(runs[1].dir, "lift/dgn__demos.num=10/seed2");
    assert_eq!(runs[2].dir, "lift/dgn__demos.num=50/seed1");
    assert_eq!(runs[4].dir, "lift/dgn_global__demos.num=10/seed1");
    assert_eq!(runs[12].task, "can");
    assert_eq!(runs[0].label, "DGN demos.num=10");
    assert_eq!(runs[4].label, "DGN (global) demos.num=10");
    assert_eq!(runs[8].label, "RLPD demos.num=10");
    let cfg = spec::run_config(&runs[5]).unwrap();
    assert!(cfg.dgn.global && cfg.steps == 3000 && cfg.demos.num == 10 && cfg.seed == 2);
    assert!(!spec::run_config(&runs[0]).unwrap().dgn.global);
    assert_eq!(spec::run_config(&runs[8]).unwrap().algo, dgn_core::Algo::Rlpd);
    // The base is the shipped cpu config: its values stay where the spec says nothing.
    assert_eq!(spec::run_config(&runs[12]).unwrap().warmup_episodes, 40);
}

#[test]
fn a_method_grid_sweeps_that_method_only_and_labels_follow_a_template() {
    let s = spec(
        r#"
name = "fig7"
label = "{label} h={cov_hidden}"
tasks = ["lift"]
methods = ["dgn", "rlpd"]
seeds = [3]
[method.dgn]
algo = "dgn"
grid = { cov_hidden = [64, 256] }
"#,
    )
    .unwrap();
    let runs = expand(&s);
    let dirs: Vec<&str> = runs.iter().map(|r| r.dir.as_str()).collect();
    assert_eq!(
        dirs,
        ["lift/dgn__cov_hidden=64/seed3", "lift/dgn__cov_hidden=256/seed3", "lift/rlpd/seed3"]
    );
    assert_eq!(runs[1].label, "DGN h=256");
    assert_eq!(runs[2].label, "RLPD");
    assert_eq!(spec::run_config(&runs[1]).unwrap().cov_hidden, 256);
}

#[test]
fn command_line_sets_come_after_the_spec_and_the_seed_last() {
    let s = spec(FIG5).unwrap();
    let extra =
        vec![("steps".to_string(), "500".to_string()), ("seed".to_string(), "99".to_string())];
    let runs = s.expand(Path::new("."), &extra).unwrap();
    let cfg = spec::run_config(&runs[1]).unwrap();
    assert_eq!((cfg.steps, cfg.seed), (500, 2));
}

#[test]
fn bad_specs_are_clear_errors() {
    let cases: &[(&str, &str)] = &[
        ("name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"dgn\"]\nseeds = [1]\nsteps = 5\n", "unknown field `steps`"),
        ("name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"dgn\"]\nseeds = []\n", "`seeds` is empty: the grid has no runs"),
        ("name = \"t\"\ntasks = []\nmethods = [\"dgn\"]\nseeds = [1]\n", "`tasks` is empty"),
        (
            "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"dgn\"]\nseeds = [1]\n[grid]\n\"demos.num\" = []\n",
            "[grid]: `demos.num` is empty: the grid has no runs",
        ),
        (
            "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"dgn\"]\nseeds = [1]\n[grid]\n\"demos.num\" = 5\n",
            "`demos.num` must be an array",
        ),
        ("name = \"t\"\ntasks = [\"lfit\"]\nmethods = [\"dgn\"]\nseeds = [1]\n", "unknown variant `lfit`, expected one of `lift`, `can`, `square`, `tool_hang`"),
        (
            "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"sacfd\"]\nseeds = [1]\n",
            "method \"sacfd\" is not an algorithm (rlpd, dgn, ibrl, rft, iql, bc) and the spec has no [method.sacfd] table",
        ),
        (
            "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"x\"]\nseeds = [1]\n[method.x]\nalgo = \"calql\"\n",
            "unknown variant `calql`, expected one of `rlpd`, `dgn`, `ibrl`, `rft`, `iql`, `bc`",
        ),
        (
            "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"dgn\"]\nseeds = [1]\n[method.y]\nalgo = \"dgn\"\n",
            "[method.y] is not listed in `methods`",
        ),
        (
            "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"dgn\"]\nseeds = [1]\n[method.dgn]\nalgo = \"dgn\"\ncolour = 1\n",
            "unknown field `colour`",
        ),
        ("name = \"a b\"\ntasks = [\"lift\"]\nmethods = [\"dgn\"]\nseeds = [1]\n", "`name` = \"a b\""),
    ];
    for (text, want) in cases {
        let err = spec(text).unwrap_err();
        assert!(err.contains(want), "{want:?} not in {err:?}");
        assert!(err.contains("s.toml"), "{err}");
    }
}

#[test]
fn a_bad_override_or_config_file_names_the_run() {
    let s = spec(
        "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"dgn\"]\nseeds = [1]\n[set]\nsteps = -3\n",
    )
    .unwrap();
    let err = s.expand(Path::new("."), &[]).unwrap_err();
    assert!(err.starts_with("run lift/dgn seed 1: "), "{err}");
    let s = spec(
        "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"u\"]\nseeds = [1]\n[method.u]\nalgo = \"ibrl\"\nconfig = \"no/{task}_u.toml\"\n",
    )
    .unwrap();
    let err = s.expand(Path::new("/spec"), &[]).unwrap_err();
    assert!(err.contains("config = /spec/no/lift_u.toml: no such file"), "{err}");
}

#[test]
fn a_method_config_file_is_the_base_with_task_substituted() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let s = spec(
        "name = \"t\"\ntasks = [\"can\"]\nmethods = [\"u\"]\nseeds = [1]\n[method.u]\nalgo = \"ibrl\"\nconfig = \"configs/variants/{task}_ibrl_underfit_cpu.toml\"\n",
    )
    .unwrap();
    let runs = s.expand(&root, &[]).unwrap();
    let cfg = spec::run_config(&runs[0]).unwrap();
    assert_eq!((cfg.task, cfg.bc.epochs), (envs::TaskKind::Can, 2));
}

#[test]
fn datasets_live_in_the_sweep_directory() {
    let s = spec(
        "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"m\"]\nseeds = [1]\n[method.m]\nalgo = \"dgn\"\ndemos = \"mh\"\npanel = \"{task} (mh worse)\"\nset = { \"demos.filter\" = \"worse\" }\n[datasets.mh]\nstyle = \"mh\"\nn = 30\n",
    )
    .unwrap();
    let runs = expand(&s);
    let d = runs[0].dataset.as_ref().unwrap();
    // Relative to the sweep directory in the manifest, so a moved sweep finds its data.
    assert_eq!((d.path.as_str(), d.style.as_str(), d.n), ("data/lift_mh.hdf5", "mh", 30));
    let cfg = spec::run_config_in(Path::new("/moved/x"), &runs[0]).unwrap();
    assert_eq!(
        (cfg.demos.path.as_str(), cfg.demos.filter.as_str()),
        ("/moved/x/data/lift_mh.hdf5", "worse")
    );
    assert_eq!(runs[0].panel, "lift (mh worse)");
    let bad = "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"m\"]\nseeds = [1]\n[method.m]\nalgo = \"dgn\"\ndemos = \"nope\"\n";
    assert!(spec(bad).unwrap_err().contains("demos = \"nope\": no [datasets.nope] table"));
}

#[test]
fn config_diff_names_keys_and_ignores_threads() {
    let a: toml::Table = toml::from_str("threads = 1\nsteps = 5\n[dgn]\nglobal = false\n").unwrap();
    let b: toml::Table =
        toml::from_str("threads = 2\nsteps = 5\n[dgn]\nglobal = true\nextra = 1\n").unwrap();
    assert_eq!(
        config_diff(&a, &b),
        [
            ("dgn.extra".to_string(), "(absent)".to_string(), "1".to_string()),
            ("dgn.global".to_string(), "false".to_string(), "true".to_string())
        ]
    );
}

#[test]
fn array_ranges_compress_runs_of_indices() {
    assert_eq!(slurm::array_ranges(&[0, 1, 2, 3]), "0-3");
    assert_eq!(slurm::array_ranges(&[0, 2, 3, 7]), "0,2-3,7");
    assert_eq!(slurm::array_ranges(&[5]), "5");
}

#[test]
fn the_job_script_runs_each_task_resumably() {
    let o = slurm::SlurmOptions {
        spec: spec::SlurmSpec {
            partition: Some("gpu".into()),
            time: Some("1:00:00".into()),
            cpus_per_task: Some(4),
            throttle: Some(2),
            extra: vec!["--account=rl".into()],
            ..Default::default()
        },
        ..Default::default()
    };
    let s = slurm::script(Path::new("/bin/dgn"), Path::new("/s w"), "fig5", &[0, 1, 3], &o);
    for line in [
        "#SBATCH --array=0-1,3%2",
        "#SBATCH --cpus-per-task=4",
        "#SBATCH --partition=gpu",
        "#SBATCH --time=1:00:00",
        "#SBATCH --requeue",
        "#SBATCH --account=rl",
        "#SBATCH --output=/s w/slurm/%A_%a.out",
        "exec '/bin/dgn' sweep run-task '/s w' --index \"$SLURM_ARRAY_TASK_ID\" --threads \"${SLURM_CPUS_PER_TASK:-4}\"",
    ] {
        assert!(s.lines().any(|l| l == line), "{line:?} not in\n{s}");
    }
}

#[test]
fn run_state_reads_the_run_directory() {
    let dir = std::env::temp_dir().join(format!("dgn-state-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    assert_eq!(run_state(&dir), RunState::Pending);
    fs::write(dir.join("eval.csv"), "step\n").unwrap();
    assert_eq!(run_state(&dir), RunState::Interrupted);
    write_state(&dir, "running", "").unwrap();
    let me = RunState::Running { host: hostname(), pid: std::process::id(), slurm: slurm_task() };
    assert_eq!(run_state(&dir), me);
    // A dead pid on this host: interrupted, so the next sweep resumes it.
    let dead = StateFile {
        state: "running".into(),
        host: hostname(),
        pid: u32::MAX - 1,
        error: String::new(),
        slurm: String::new(),
    };
    fs::write(dir.join(STATE), serde_json::to_string(&dead).unwrap()).unwrap();
    assert_eq!(run_state(&dir), RunState::Interrupted);
    write_state(&dir, "failed", "boom").unwrap();
    assert_eq!(run_state(&dir), RunState::Failed("boom".into()));
    fs::write(dir.join("DONE"), "").unwrap();
    assert_eq!(run_state(&dir), RunState::Done);
    fs::remove_dir_all(&dir).unwrap();
}

/// `experiments/figN[_cpu].toml`, expanded.
fn figure(stem: &str) -> Vec<PlannedRun> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("experiments/{stem}.toml"));
    let s = Spec::load(&path).unwrap();
    s.expand(&spec::spec_dir(&path), &[]).unwrap()
}

/// The Square pilot: DGN and RLPD, one seed, to 150k steps or the first evaluation ≥ 80 %.
#[test]
fn the_square_pilot_stops_at_80_percent_or_150k_steps() {
    let runs = figure("square_pilot_cpu");
    let labels: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(labels, ["DGN", "RLPD"]);
    for r in &runs {
        let c = spec::run_config(r).unwrap();
        assert_eq!((r.task.as_str(), c.seed, c.steps), ("square", 1, 150_000), "{}", r.dir);
        assert_eq!(c.stop_at_success, Some(0.8), "{}", r.dir);
        assert_eq!((c.eval_every, c.eval_episodes, c.demos.num), (2_500, 50, 50), "{}", r.dir);
        assert_eq!(c.preset.name(), "cpu");
    }
}

#[test]
fn the_figure_specs_carry_the_papers_settings() {
    for n in 3..=7 {
        for (stem, paper) in [(format!("fig{n}"), true), (format!("fig{n}_cpu"), false)] {
            let runs = figure(&stem);
            let mut seeds = std::collections::BTreeMap::<(String, String), Vec<u64>>::new();
            for r in &runs {
                let c = spec::run_config(r).unwrap();
                seeds.entry((r.panel.clone(), r.label.clone())).or_default().push(c.seed);
                let want = if paper { (400_000, 25_000, 100) } else { (30_000, 2_500, 50) };
                assert_eq!((c.steps, c.eval_every, c.eval_episodes), want, "{stem} {}", r.dir);
                assert_eq!(c.preset.name(), if paper { "paper" } else { "cpu" }, "{stem}");
            }
            assert!(seeds.values().all(|s| s.len() >= 3), "{stem}: every curve needs ≥ 3 seeds");
        }
    }
    let labels = |stem: &str| -> Vec<String> {
        // Each label once, in the order of its first run (the specs start seed 1 of every
        // curve first).
        let mut l: Vec<String> = Vec::new();
        for r in figure(stem) {
            if !l.contains(&r.label) {
                l.push(r.label);
            }
        }
        l
    };
    assert_eq!(
        labels("fig3_cpu"),
        [
            "DGN",
            "RLPD",
            "IQL",
            "RFT",
            "IBRL",
            "RFT (remedy: pretrained reference)",
            "IQL (remedy: log σ ≥ −5)"
        ]
    );
    assert_eq!(figure("fig3").len(), 4 * 5 * 3);
    assert_eq!(labels("fig5_cpu"), ["DGN", "DGN (global Σ)", "RLPD"]);
    assert!(figure("fig5").iter().filter(|r| r.method == "dgn_global").all(|r| spec::run_config(
        r
    )
    .unwrap()
    .dgn
    .global));
    assert_eq!(
        labels("fig6_cpu"),
        [
            "DGN, 10 demos",
            "DGN, 50 demos",
            "DGN, 100 demos",
            "RLPD, 10 demos",
            "RLPD, 50 demos",
            "RLPD, 100 demos"
        ]
    );
    assert_eq!(
        labels("fig7_cpu"),
        ["DGN (hidden 64)", "DGN (hidden 128)", "DGN (hidden 256)", "RLPD"]
    );
    // Fig. 4: DGN on IBRL's dropout actor; IBRL's underfit BC; the mh-worse panel.
    for r in figure("fig4") {
        let c = spec::run_config(&r).unwrap();
        match r.method.as_str() {
            "dgn_dropout" | "dgn_dropout_mh" => assert_eq!(c.actor_dropout, 0.5),
            "ibrl_underfit" => assert_eq!(c.bc.epochs, 2),
            _ => {}
        }
        if r.method.ends_with("_mh") {
            assert_eq!((c.demos.filter.as_str(), c.demos.num), ("worse", 50));
            assert_eq!(r.panel, format!("{}, mh worse", r.task));
            assert_eq!(r.dataset.as_ref().unwrap().style, "mh");
        }
    }
}

/// Issue 23's fairness rule: in every figure spec, every method that shares a panel, BC
/// included, learns from the same demos (count, file content, filter), unless the figure
/// varies them (Fig. 6's `demos.num` grid, compared within each count).
#[test]
fn the_figure_specs_give_every_method_the_same_demos() {
    for n in 3..=7 {
        for stem in [format!("fig{n}"), format!("fig{n}_cpu")] {
            let mut demos = std::collections::BTreeMap::<(String, usize), Vec<String>>::new();
            for r in figure(&stem) {
                let c = spec::run_config(&r).unwrap();
                let data = match &r.dataset {
                    // ph sets are prefix-consistent: the first N of any of them are the same.
                    Some(d) if d.style == "ph" => format!("ph seed {}", d.seed),
                    Some(d) => format!("{} n {} seed {}", d.style, d.n, d.seed),
                    None => "ph seed 0".into(),
                };
                let what = format!("{} demos of {data} filter {:?}", c.demos.num, c.demos.filter);
                demos.entry((r.panel.clone(), c.demos.num)).or_default().push(what.clone());
                if c.trains_bc() {
                    let bc = if c.bc.num_demos == 0 { c.demos.num } else { c.bc.num_demos };
                    assert_eq!(bc, c.demos.num, "{stem} {}: BC clones {bc} demos", r.dir);
                }
            }
            for ((panel, _), whats) in &demos {
                assert!(whats.windows(2).all(|w| w[0] == w[1]), "{stem} panel {panel}: {whats:?}");
            }
            // Fig. 6 is the one figure that varies the count; the others use 50 throughout.
            let counts: std::collections::BTreeSet<usize> = demos.keys().map(|k| k.1).collect();
            let want: Vec<usize> = if n == 6 { vec![10, 50, 100] } else { vec![50] };
            assert_eq!(counts.into_iter().collect::<Vec<_>>(), want, "{stem}");
        }
    }
}

/// The figure specs share one run store per scale: a run two figures name is one directory.
#[test]
fn figures_share_runs_through_the_store() {
    let dirs = |stem: &str| -> std::collections::BTreeMap<String, String> {
        figure(stem).into_iter().filter(|r| r.panel == r.task).map(|r| (r.label, r.dir)).collect()
    };
    let (f3, f5, f6, f7) = (dirs("fig3_cpu"), dirs("fig5_cpu"), dirs("fig6_cpu"), dirs("fig7_cpu"));
    // The last seed's directory of each curve.
    assert!(f3["DGN"].starts_with("../store_cpu/lift/dgn-"), "{}", f3["DGN"]);
    assert_eq!(f3["DGN"], f5["DGN"]);
    assert_eq!(f3["DGN"], f6["DGN, 50 demos"]);
    assert_eq!(f3["DGN"], f7["DGN (hidden 128)"]);
    assert_eq!(f3["RLPD"], f6["RLPD, 50 demos"]);
    assert_eq!(f3["RLPD"], f7["RLPD"]);
    assert_ne!(f3["DGN"], f5["DGN (global Σ)"]);
    assert_ne!(f6["DGN, 10 demos"], f6["DGN, 100 demos"]);
    let f4 = dirs("fig4_cpu");
    assert_eq!(f3["IBRL"], f4["IBRL"]);
    // Distinct runs over all five figures: Fig. 3's 21, then 3 + 12 + 12 + 6 new ones.
    let mut all = std::collections::BTreeSet::new();
    for n in 3..=7 {
        all.extend(figure(&format!("fig{n}_cpu")).into_iter().map(|r| r.dir));
    }
    assert_eq!(all.len(), 21 + 3 + 12 + 12 + 6);
}

/// A store's run directory is keyed by config: the seed and the threads do not change the key,
/// any other value does, and the same demos through another file are the same run.
#[test]
fn store_keys_follow_the_config() {
    let text = |extra: &str| {
        format!(
            "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"dgn\"]\nseeds = [1, 2]\nstore = \"../s\"\n{extra}"
        )
    };
    let a = expand(&spec(&text("")).unwrap());
    assert_eq!(a.len(), 2);
    let parent = |d: &str| d.rsplit_once('/').unwrap().0.to_string();
    assert_eq!(parent(&a[0].dir), parent(&a[1].dir));
    assert!(a[1].dir.ends_with("/seed2") && a[0].key == a[1].key);
    let b = expand(&spec(&text("[set]\nthreads = 1\n")).unwrap());
    assert_eq!(a[0].dir, b[0].dir);
    let c = expand(&spec(&text("[set]\n\"dgn.global\" = true\n")).unwrap());
    assert_ne!(a[0].dir, c[0].dir);
    let d = expand(
        &spec(&text("[method.dgn]\nalgo = \"dgn\"\ndemos = \"big\"\n[datasets.big]\nn = 100\n"))
            .unwrap(),
    );
    assert_eq!(a[0].dir, d[0].dir, "the first 50 of a 100-demo ph set are the default 50");
    assert_eq!(d[0].dataset.as_ref().unwrap().path, "../s/data/lift_ph100_seed0.hdf5");
    let e = expand(
        &spec(&text(
            "[method.dgn]\nalgo = \"dgn\"\ndemos = \"mh\"\n[datasets.mh]\nstyle = \"mh\"\nn = 150\n",
        ))
        .unwrap(),
    );
    assert_ne!(a[0].dir, e[0].dir);
}

#[test]
fn seed_order_starts_one_seed_of_every_curve_first() {
    let text = "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"dgn\", \"rlpd\"]\nseeds = [1, 2]\n";
    let by_method = expand(&spec(text).unwrap());
    let by_seed = expand(&spec(&format!("{text}order = \"seed\"\n")).unwrap());
    let names = |runs: &[PlannedRun]| runs.iter().map(|r| r.dir.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&by_method),
        ["lift/dgn/seed1", "lift/dgn/seed2", "lift/rlpd/seed1", "lift/rlpd/seed2"]
    );
    assert_eq!(
        names(&by_seed),
        ["lift/dgn/seed1", "lift/rlpd/seed1", "lift/dgn/seed2", "lift/rlpd/seed2"]
    );
    let e = spec(&format!("{text}order = \"random\"\n")).unwrap_err();
    assert!(
        e.contains("order = \"random\"")
            && e.contains("expected `method` or `seed`")
            && e.contains("s.toml"),
        "{e}"
    );
}

/// Issue 26: a sweep checks every run's demos before it starts any: a run asking for more
/// demos than its file holds is named, with the file and the counts.
#[test]
fn runs_that_cannot_get_their_demos_stop_the_sweep_before_it_starts() {
    let demos = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/robomimic/dgn_written_lift.hdf5");
    let text = format!(
        "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"dgn\", \"rlpd\"]\nseeds = [1]\n\
         [set]\n\"demos.path\" = {:?}\n[method.dgn]\nalgo = \"dgn\"\nset = {{ \"demos.num\" = 50 }}\n\
         [method.rlpd]\nalgo = \"rlpd\"\nset = {{ \"demos.num\" = 2 }}\n",
        demos.display().to_string()
    );
    let runs = expand(&spec(&text).unwrap());
    let m = Manifest {
        format: MANIFEST_FORMAT,
        name: "t".into(),
        spec: "s.toml".into(),
        description: String::new(),
        runs,
    };
    let e = check_demos(Path::new("/sweeps/x"), &m, &[0, 1]).unwrap_err();
    assert!(e.starts_with("1 of 2 runs cannot get their demos"), "{e}");
    assert!(
        e.contains("lift/dgn/seed1")
            && e.contains("asked for 50 demos")
            && e.contains("dgn_written_lift.hdf5"),
        "{e}"
    );
    assert!(!e.contains("lift/rlpd/seed1"), "{e}");
    check_demos(Path::new("/sweeps/x"), &m, &[1]).unwrap();
}

/// Issue 25: a method's own label expands `{task}`, `{method}` and its grid keys; a key it does
/// not have is an error naming the method and the key, not a literal `{cov_hidden}` curve.
#[test]
fn method_labels_are_templates_and_unknown_keys_are_errors() {
    let text = |label: &str| {
        format!(
            "name = \"t\"\ntasks = [\"lift\"]\nmethods = [\"m\"]\nseeds = [1]\n[method.m]\nalgo = \"dgn\"\nlabel = {label:?}\ngrid = {{ cov_hidden = [64, 256] }}\n"
        )
    };
    let runs = expand(&spec(&text("DGN {cov_hidden} on {task}")).unwrap());
    let labels: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(labels, ["DGN 64 on lift", "DGN 256 on lift"]);
    let s = spec(&text("DGN {hidden}")).unwrap();
    let e = s.expand(Path::new("."), &[]).unwrap_err();
    assert!(
        e.contains("[method.m] label = \"DGN {hidden}\"") && e.contains("{hidden} is not"),
        "{e}"
    );
    assert!(e.contains("cov_hidden"), "names the keys it has: {e}");
    // Without a template the grid keys are appended, as before.
    let runs = expand(&spec(&text("DGN")).unwrap());
    assert_eq!(runs[0].label, "DGN cov_hidden=64");
}

/// Each attempt's provenance line names the commit, the CPU and the gemm kernels that trained
/// it, so a run that does not reproduce elsewhere shows why.
#[test]
fn provenance_records_the_commit_the_cpu_and_the_gemm_kernels() {
    let dir = std::env::temp_dir().join(format!("dgn-provenance-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    super::record_provenance(&dir, "t", 2).unwrap();
    super::record_provenance(&dir, "t", 1).unwrap();
    let text = fs::read_to_string(dir.join("provenance.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> =
        text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 2, "one line per attempt");
    assert_eq!(lines[0]["gemm_kernels"], dgn_core::gemm_kernels());
    assert_eq!(lines[0]["commit"], crate::BUILD_COMMIT);
    assert!(lines[0]["cpu"].as_str().is_some_and(|c| !c.is_empty()), "{text}");
    assert_eq!((lines[0]["threads"].as_u64(), lines[1]["threads"].as_u64()), (Some(2), Some(1)));
    fs::remove_dir_all(&dir).unwrap();
}

/// The finished campaign runs committed under `docs/sweeps/store_cpu` are keyed by their
/// resolved configs. A config field added without keeping old keys (a new field must be
/// skipped while unset, as `stop_at_success` is), or a changed default, would re-key them: the
/// figure specs would then plan fresh directories and silently train every run again. So every
/// committed run must still be one the figure specs plan, with the config they give it.
#[test]
fn the_committed_campaign_runs_are_still_the_ones_the_figure_specs_plan() {
    let docs = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/sweeps");
    // Every spec that plans a directory: Fig. 3's DGN is Fig. 7's `cov_hidden = 128` too.
    let mut planned = std::collections::BTreeMap::<String, Vec<(&str, PlannedRun)>>::new();
    for stem in ["fig3_cpu", "fig4_cpu", "fig5_cpu", "fig6_cpu", "fig7_cpu", "square_pilot_cpu"] {
        for run in figure(stem) {
            // The specs' store is `../store_cpu`, relative to their sweep directory.
            let dir = run.dir.strip_prefix("../").expect("a store run").to_string();
            planned.entry(dir).or_default().push((stem, run));
        }
    }
    let mut committed = 0;
    for task in fs::read_dir(docs.join("store_cpu")).unwrap() {
        let task = task.unwrap().path();
        if !task.is_dir() || task.ends_with("data") {
            continue;
        }
        for method in fs::read_dir(&task).unwrap() {
            for seed in fs::read_dir(method.unwrap().path()).unwrap() {
                let seed = seed.unwrap().path();
                if !seed.join("DONE").is_file() {
                    continue;
                }
                let rel = seed.strip_prefix(&docs).unwrap().to_str().unwrap().to_string();
                let runs = planned.get(&rel).unwrap_or_else(|| {
                    panic!("{rel}: committed, but no figure spec plans it (re-keyed?)")
                });
                // As each figure's sweep would check it before resuming (`plan` refuses a
                // directory holding another config). The run's `../store_cpu/…` is taken from
                // a sweep directory that exists (the OS resolves `..` through it).
                for (stem, run) in runs {
                    check_existing(&docs.join("fig3_cpu"), run)
                        .unwrap_or_else(|e| panic!("{stem}: {e}"));
                }
                committed += 1;
            }
        }
    }
    assert!(committed >= 15, "{committed} committed runs");
}
