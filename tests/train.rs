//! `dgn train` and the robosuite `Env` adapter: state composition, demo loading, the shipped
//! configs, a tiny real Lift run through the CLI, and its error messages.

use std::path::{Path, PathBuf};
use std::process::Command;

use dgn_core::{Algo, Env, TrainConfig};
use dgn_rs::rl_env::{load_demos, state_keys, TaskEnv};
use dgn_rs::train::RunConfig;
use dgn_rs::train::{resolve_config, shipped_config, shipped_config_stem, ConfigRequest, Flags};
use envs::TaskKind;

const DEMOS: &str = "tests/fixtures/robomimic/dgn_written_lift.hdf5";

fn dgn() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dgn"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dgn-train-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Stacked state sizes of the official wrapper (`env/robosuite_wrapper.py:24-58`): 57 / 69 / 69 / 159.
#[test]
fn policy_states_have_the_official_sizes_and_order() {
    for (task, dim) in [
        (TaskKind::Lift, 57),
        (TaskKind::Can, 69),
        (TaskKind::Square, 69),
        (TaskKind::ToolHang, 159),
    ] {
        let mut env = TaskEnv::new(task, 10).unwrap();
        assert_eq!((env.obs_dim(), env.action_dim()), (dim, 7), "{task}");
        let s = env.reset(3).unwrap();
        assert_eq!(s.len(), dim);
        let frame = dim / 3;
        assert!(s[frame..].iter().all(|x| *x == 0.0), "{task}: older frames zero-padded");
        let step = env.step(&[0.0; 7]).unwrap();
        assert_eq!(&step.obs[frame..2 * frame], &s[..frame], "{task}: newest frame first");
    }
    assert_eq!(state_keys(TaskKind::ToolHang)[0], "object");
    assert_eq!(state_keys(TaskKind::Lift)[3], "object");
}

/// Demos stack their frames the way the env does: the first stacked state of a demo equals the
/// env's reset state for that demo's recorded initial state (both start from the same obs).
#[test]
fn demos_load_as_stacked_trajectories() {
    let demos = load_demos(Path::new(DEMOS), TaskKind::Lift, None, 3).unwrap();
    assert_eq!(demos.len(), 3);
    for d in &demos {
        assert_eq!((d.obs_dim, d.action_dim), (57, 7));
        assert!(d.success && d.rewards.iter().any(|r| *r >= 1.0));
        assert!(d.obs_row(0)[19..].iter().all(|x| *x == 0.0));
        assert_eq!(&d.obs_row(1)[19..38], &d.obs_row(0)[..19]);
        assert!(d.actions.iter().all(|a| (-1.0..=1.0).contains(a)));
    }
    let two = load_demos(Path::new(DEMOS), TaskKind::Lift, Some("train"), 2).unwrap();
    assert_eq!(two.len(), 2);
    let e = load_demos(Path::new(DEMOS), TaskKind::Lift, None, 5).unwrap_err();
    assert!(e.contains("asked for 5 demos but the selection has 3") && e.contains(DEMOS), "{e}");
    let e = load_demos(Path::new(DEMOS), TaskKind::Can, None, 1).unwrap_err();
    assert!(e.contains("names env \"Lift\"") && e.contains(DEMOS), "{e}");
    let e = load_demos(Path::new("no/such.hdf5"), TaskKind::Lift, None, 1).unwrap_err();
    assert!(e.contains("no/such.hdf5"), "{e}");
}

/// The shipped configs carry the official per-task values (`release/cfgs/robomimic_rl/*_state_*.yaml` and the DGN README).
#[test]
fn shipped_configs_mirror_the_official_values() {
    for (task, horizon, warmup) in [
        (TaskKind::Lift, 200, 20),
        (TaskKind::Can, 200, 40),
        (TaskKind::Square, 300, 50),
        (TaskKind::ToolHang, 900, 50),
    ] {
        for algo in [Algo::Dgn, Algo::Rlpd] {
            for preset in ["paper", "cpu"] {
                let c = RunConfig::from_toml(shipped_config(task, algo, preset).unwrap()).unwrap();
                assert_eq!((c.task, c.algo), (task, algo));
                assert_eq!((c.horizon, c.warmup_episodes, c.demos.num), (horizon, warmup, 50));
                assert_eq!(c.td3, Default::default());
                assert_eq!(c.dgn, Default::default());
                assert_eq!(c.exploration_std, 0.1);
                if preset == "paper" {
                    assert_eq!((c.steps, c.eval_every, c.eval_episodes), (400_000, 25_000, 100));
                }
                let file =
                    format!("configs/{}.toml", shipped_config_stem(task, algo, preset).unwrap());
                assert_eq!(
                    std::fs::read_to_string(&file).unwrap(),
                    shipped_config(task, algo, preset).unwrap()
                );
            }
        }
    }
}

/// `TrainConfig::<method>()` is the method's shipped Lift config (paper preset), task aside.
#[test]
fn the_method_constructors_are_the_shipped_lift_configs() {
    for &algo in Algo::ALL {
        let shipped = RunConfig::from_toml(shipped_config(TaskKind::Lift, algo, "paper").unwrap());
        assert_eq!(shipped.unwrap().train, TrainConfig::for_algo(algo), "{algo}");
    }
    assert_eq!(TrainConfig::default(), TrainConfig::dgn());
}

/// The baselines' shipped configs carry the official per-task values: the state YAMLs'
/// (`release/cfgs/robomimic_rl/*_state_{ibrl,rft}.yaml`: demos / steps / log_per_step), BC's
/// (`bc/*_state.yaml`: num_data / num_epoch; actor dropout 0.5, mix_rl_rate 1) and IQL's
/// (`iql_configs/*.yaml`: demos / steps / log, 100 eval episodes, no warm-up). The `cpu` variants keep the
/// method's values but cap the budget and evaluate every 2500 steps on 50 episodes.
#[test]
fn baseline_configs_mirror_the_official_yamls() {
    use dgn_core::{BcConfig, IbrlConfig, IqlConfig, RftConfig, RftReference};
    // task, horizon, warm-up, cpu step cap, ibrl (demos, steps, log), rft (demos, steps),
    // iql (demos, steps, log), bc (demos, epochs)
    type Row = (
        TaskKind,
        usize,
        usize,
        u64,
        (usize, u64, u64),
        (usize, u64),
        (usize, u64, u64),
        (usize, usize),
    );
    let rows: [Row; 4] = [
        (
            TaskKind::Lift,
            200,
            20,
            100_000,
            (50, 1_400_000, 50_000),
            (10, 200_000),
            // Every 5000 steps, as its offline phase evaluates (`train_iql.py:540-545`; issue 23).
            (10, 200_000, 5_000),
            (10, 10),
        ),
        (
            TaskKind::Can,
            200,
            40,
            100_000,
            (10, 200_000, 10_000),
            (10, 200_000),
            (50, 550_000, 5_000),
            (10, 10),
        ),
        (
            TaskKind::Square,
            300,
            50,
            200_000,
            (50, 300_000, 10_000),
            (50, 300_000),
            (50, 550_000, 12_500),
            (50, 20),
        ),
        (
            TaskKind::ToolHang,
            900,
            50,
            300_000,
            (50, 1_400_000, 50_000),
            (50, 300_000),
            (50, 550_000, 12_500),
            (200, 30),
        ),
    ];
    for (task, horizon, warmup, cap, ibrl, rft, iql, bc) in rows {
        for preset in ["paper", "cpu"] {
            let cpu = preset == "cpu";
            let load = |algo| {
                let c = RunConfig::from_toml(shipped_config(task, algo, preset).unwrap()).unwrap();
                assert_eq!((c.task, c.algo, c.horizon), (task, algo, horizon));
                assert_eq!(c.exploration_std, 0.1);
                assert_eq!(
                    c.eval_episodes,
                    if cpu {
                        50
                    } else if algo == Algo::Iql {
                        100
                    } else {
                        50
                    }
                );
                c
            };
            let budget =
                |steps: u64, log: u64| if cpu { (steps.min(cap), 2500) } else { (steps, log) };
            // ToolHang's 200 BC demos exceed the default dataset's 50 at the cpu preset.
            let bc_demos = if cpu { bc.0.min(50) } else { bc.0 };
            // BC evaluates for `eval_episode_len`: 300, ToolHang 900 (`bc/dataset.py:26,186`).
            let eval_horizon = if task == TaskKind::ToolHang { 900 } else { 300 };

            let c = load(Algo::Ibrl);
            assert_eq!((c.steps, c.eval_every), budget(ibrl.1, ibrl.2), "{task:?} ibrl");
            assert_eq!((c.demos.num, c.warmup_episodes, c.actor_dropout), (ibrl.0, warmup, 0.5));
            assert_eq!(c.td3, dgn_core::Td3Config { mix_rate: 1.0, ..Default::default() });
            assert_eq!(
                c.bc,
                BcConfig { epochs: bc.1, num_demos: bc_demos, eval_horizon, ..Default::default() }
            );
            assert_eq!(c.ibrl, IbrlConfig::default());
            assert_eq!((c.ibrl.beta, c.bc.dropout, c.bc.grad_clip), (10.0, 0.0, 100.0));

            let c = load(Algo::Rft);
            assert_eq!((c.steps, c.eval_every), budget(rft.1, 10_000), "{task:?} rft");
            assert_eq!((c.demos.num, c.warmup_episodes, c.actor_dropout), (rft.0, warmup, 0.0));
            assert_eq!(c.td3.mix_rate, 1.0);
            assert_eq!(c.rft, RftConfig::default());
            assert_eq!((c.rft.pretrain_epochs, c.rft.pretrain_epoch_len), (5, 10_000));
            assert_eq!((c.rft.bc_coef, c.rft.reference), (0.1, RftReference::Init));

            let c = load(Algo::Iql);
            assert_eq!((c.steps, c.eval_every), budget(iql.1, iql.2), "{task:?} iql");
            assert_eq!((c.demos.num, c.warmup_episodes), (iql.0, 0));
            assert_eq!(c.iql, IqlConfig::default());
            assert_eq!((c.iql.expectile, c.iql.beta, c.iql.weight_clip), (0.8, 3.0, 100.0));
            assert_eq!((c.iql.offline_updates, c.iql.update_every), (25_000, 1));

            let c = load(Algo::Bc);
            assert_eq!(
                c.bc,
                BcConfig { epochs: bc.1, num_demos: bc_demos, eval_horizon, ..Default::default() }
            );
            assert_eq!((c.bc.epoch_len, c.bc.batch_size, c.bc.lr), (10_000, 256, 1e-4));
            for algo in [Algo::Ibrl, Algo::Rft, Algo::Iql, Algo::Bc] {
                let file =
                    format!("configs/{}.toml", shipped_config_stem(task, algo, preset).unwrap());
                let text = std::fs::read_to_string(&file).unwrap();
                assert_eq!(text, shipped_config(task, algo, preset).unwrap(), "{file}");
            }
        }
    }
}

#[test]
fn overrides_and_their_errors_name_the_key() {
    let req = |o: &[(&str, &str)]| ConfigRequest {
        overrides: o.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect(),
        ..Default::default()
    };
    let c = resolve_config(&req(&[("td3.tau", "0.005"), ("dgn.update_every", "500")])).unwrap();
    assert_eq!((c.td3.tau, c.dgn.update_every, c.task), (0.005, 500, TaskKind::Lift));
    let e = resolve_config(&req(&[("td3.taux", "1")])).unwrap_err();
    assert!(e.contains("taux") && e.contains("configs/lift_dgn_cpu.toml"), "{e}");
    let e = resolve_config(&req(&[("task", "\"stack\"")])).unwrap_err();
    assert!(e.contains("`task` = \"stack\""), "{e}");
    let e = resolve_config(&req(&[("replay.gamma", "2")])).unwrap_err();
    assert!(e.contains("`replay.gamma` must be in [0, 1]"), "{e}");
    // The learner switch: the reference path by name, and a clear error for anything else.
    let c = resolve_config(&req(&[])).unwrap();
    assert_eq!(c.td3.learner, dgn_core::Learner::Fused);
    let c = resolve_config(&req(&[("td3.learner", "\"burn\"")])).unwrap();
    assert_eq!(c.td3.learner, dgn_core::Learner::Burn);
    let e = resolve_config(&req(&[("td3.learner", "\"gpu\"")])).unwrap_err();
    assert!(e.contains("gpu") && e.contains("fused") && e.contains("burn"), "{e}");
}

/// The command line's typed flags set their fields of the parsed config, with no trip through
/// TOML strings; a `--set` of the same key still wins, as it is applied last.
#[test]
fn flags_set_typed_fields_and_a_set_of_the_same_key_wins() {
    let flags = Flags {
        seed: Some(9),
        steps: Some(1234),
        demos: Some("d/x.hdf5".into()),
        num_demos: Some(7),
        ..Flags::default()
    };
    let req = ConfigRequest { flags: flags.clone(), ..Default::default() };
    let c = resolve_config(&req).unwrap();
    assert_eq!((c.seed, c.steps, c.demos.path.as_str(), c.demos.num), (9, 1234, "d/x.hdf5", 7));
    let set = vec![("steps".to_string(), "777".to_string())];
    let c = resolve_config(&ConfigRequest { flags, overrides: set, ..Default::default() }).unwrap();
    assert_eq!((c.seed, c.steps), (9, 777));
}

/// A real (tiny) Lift run through the CLI: small nets and budget, two fixture demos.
#[test]
fn dgn_train_runs_lift_end_to_end() {
    let out = tmp("lift");
    let o = dgn()
        .args(["train", "--task", "lift", "--algo", "dgn", "--preset", "cpu", "--seed", "2"])
        .args(["--steps", "60", "--eval-every", "30", "--eval-episodes", "2", "--threads", "1"])
        .args(["--demos", DEMOS, "--num-demos", "2", "--quiet", "--out"])
        .arg(&out)
        .args(["--set", "warmup_episodes=1", "--set", "hidden=32", "--set", "td3.batch_size=32"])
        .args(["--set", "horizon=30", "--set", "dgn.update_every=30"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let eval = std::fs::read_to_string(out.join("eval.csv")).unwrap();
    let rows: Vec<&str> = eval.lines().collect();
    assert!(rows[0].starts_with("step,success_rate,mean_return,episodes"));
    let steps: Vec<&str> = rows[1..].iter().map(|r| r.split(',').next().unwrap()).collect();
    assert_eq!(steps, vec!["0", "30", "60"]);
    let train = std::fs::read_to_string(out.join("train.csv")).unwrap();
    assert_eq!(train.lines().count(), 3, "{train}"); // header + two 30-step episodes
    assert!(train.lines().nth(2).unwrap().contains(",dgn,"));
    let cfg =
        RunConfig::from_toml(&std::fs::read_to_string(out.join("config.toml")).unwrap()).unwrap();
    assert_eq!((cfg.task, cfg.steps, cfg.demos.num, cfg.hidden), (TaskKind::Lift, 60, 2, 32));
    // The trained policy comes back from the run directory with the env's dims.
    let policy = dgn_core::Policy::load(&out).unwrap();
    assert_eq!((policy.obs_dim(), policy.action_dim()), (57, 7));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("step  success"), "{stdout}");

    // The same directory is refused without --resume; --resume of a finished run is a no-op
    // that keeps the logs.
    let again =
        dgn().args(["train", "--quiet", "--steps", "60", "--out"]).arg(&out).output().unwrap();
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("already holds a run"));
    let resumed = dgn().args(["train", "--quiet", "--resume"]).arg(&out).output().unwrap();
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    assert_eq!(std::fs::read_to_string(out.join("eval.csv")).unwrap(), eval);

    // A flipped byte in its one checkpoint: --resume exits 1 naming the checkpoint and the
    // file, with nothing trained; a flipped byte in the policy is refused by name too.
    let latest = std::fs::read_to_string(out.join("checkpoints/LATEST")).unwrap();
    let flip = |file: &Path| {
        let mut b = std::fs::read(file).unwrap();
        let mid = b.len() / 2;
        b[mid] ^= 0x01;
        std::fs::write(file, b).unwrap();
    };
    flip(&out.join("checkpoints").join(latest.trim()).join("nets.bpk"));
    let o = dgn().args(["train", "--quiet", "--resume"]).arg(&out).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let want = format!("checkpoint {} is damaged: nets.bpk: CRC-32", latest.trim());
    assert!(stderr.contains("no intact checkpoint") && stderr.contains(&want), "{stderr}");
    assert_eq!(std::fs::read_to_string(out.join("eval.csv")).unwrap(), eval);
    flip(&out.join("policy/actor.bpk"));
    let Err(e) = dgn_core::Policy::load(&out) else { panic!("a corrupt policy is refused") };
    let e = e.to_string();
    assert!(e.contains("policy") && e.contains("actor.bpk: CRC-32"), "{e}");
    std::fs::remove_dir_all(&out).unwrap();
}

/// Each baseline through the CLI on real Lift, tiny: BC's files, IBRL's BC phase, RFT's
/// pretraining log, and an evaluation at steps 0 and 30 for the RL methods.
#[test]
fn dgn_train_runs_each_baseline_on_lift() {
    for algo in ["bc", "ibrl", "rft", "iql"] {
        let out = tmp(&format!("lift-{algo}"));
        let o = dgn()
            .args(["train", "--task", "lift", "--algo", algo, "--preset", "cpu", "--seed", "2"])
            .args(["--steps", "30", "--eval-every", "30", "--eval-episodes", "1", "--threads", "1"])
            .args(["--demos", DEMOS, "--num-demos", "2", "--quiet", "--out"])
            .arg(&out)
            .args(["--set", "warmup_episodes=1", "--set", "hidden=32", "--set", "horizon=30"])
            .args(["--set", "td3.batch_size=32", "--set", "bc.batch_size=32"])
            .args(["--set", "bc.epochs=1", "--set", "bc.epoch_len=20", "--set", "bc.num_demos=2"])
            .args(["--set", "bc.eval_episodes=1", "--set", "rft.pretrain_epochs=1"])
            .args(["--set", "rft.pretrain_epoch_len=20", "--set", "iql.offline_updates=20"])
            .args(["--set", "iql.batch_size=32", "--set", "iql.offline_eval_every=10"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{algo}: {stderr}");
        let eval = std::fs::read_to_string(out.join("eval.csv")).unwrap();
        let steps: Vec<&str> = eval.lines().skip(1).map(|r| r.split(',').next().unwrap()).collect();
        if algo == "bc" {
            assert_eq!(steps, ["20"], "BC evaluates after each epoch of 20 updates");
            assert!(out.join("bc_best.bpk").is_file() && out.join("DONE").is_file());
        } else {
            assert_eq!(steps, ["0", "30"], "{algo}");
        }
        assert_eq!(out.join("bc/DONE").is_file(), algo == "ibrl", "{algo}");
        assert_eq!(out.join("pretrain.csv").is_file(), matches!(algo, "rft" | "iql"), "{algo}");
        if algo == "iql" {
            // Offline evaluations every `iql.offline_eval_every` updates (`train_iql.py:540-545`).
            let pre = std::fs::read_to_string(out.join("pretrain.csv")).unwrap();
            let at: Vec<&str> = pre.lines().skip(1).map(|r| r.split(',').next().unwrap()).collect();
            assert_eq!(at, ["10", "20"], "IQL's offline evaluations");
        }
        if matches!(algo, "rft" | "iql") {
            let diag = std::fs::read_to_string(out.join("diag.csv")).unwrap();
            assert!(diag.starts_with("phase,update,step,metric,value\n"), "{algo}");
            let metric = if algo == "iql" { "log_std_q50_6" } else { "bc_term" };
            // The first online update is logged, with the method's own metric.
            let first_update: Vec<Vec<&str>> = diag
                .lines()
                .map(|l| l.split(',').collect::<Vec<_>>())
                .filter(|f| f[0] == "online" && f[1] == "0")
                .collect();
            assert!(first_update.iter().any(|f| f[3] == metric), "{algo}: {diag}");
        }
        std::fs::remove_dir_all(&out).unwrap();
    }
}

#[test]
fn dgn_train_rejects_bad_arguments_clearly() {
    let cases: &[(&[&str], &str)] = &[
        (&["--set", "td3.tauu=1"], "tauu"),
        (&["--set", "novalue"], "expected KEY=VALUE"),
        (&["--demos", "missing.hdf5"], "--demos missing.hdf5: no such file"),
        (&["--algo", "sac"], "unknown algorithm \"sac\""),
        (&["--preset", "gpu"], "unknown preset \"gpu\""),
        (&["--config", "nope.toml"], "nope.toml"),
        (&["--resume", "/nonexistent-run"], "no config.toml"),
    ];
    for (args, want) in cases {
        let o = dgn().arg("train").args(*args).arg("--quiet").output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

/// Generated `ph` datasets are prefix-consistent: the first `k` demos of an `n`-demo file are
/// those of any larger file with the same seed. The sweep store relies on it
/// (`dgn_rs::sweep::spec::run_key`): DGN at 50 demos of Fig. 6's 100-demo set is Fig. 3's run
/// on the default 50.
#[test]
fn generated_ph_datasets_are_prefix_consistent() {
    let (small, big) =
        (tmp("prefix-2").with_extension("hdf5"), tmp("prefix-3").with_extension("hdf5"));
    for (n, file) in [(2, &small), (3, &big)] {
        let spec =
            dgn_rs::demos::DemoSpec::new(TaskKind::Lift, n, dgn_rs::demos::DatasetStyle::Ph, 7);
        dgn_rs::demos::generate(&spec, file, false).unwrap();
    }
    let a = load_demos(&small, TaskKind::Lift, None, 2).unwrap();
    let b = load_demos(&big, TaskKind::Lift, None, 3).unwrap();
    for k in 0..2 {
        assert_eq!(a[k].len(), b[k].len(), "demo {k}");
        assert!(a[k].obs == b[k].obs && a[k].actions == b[k].actions, "demo {k} differs");
    }
    let _ = std::fs::remove_file(&small);
    let _ = std::fs::remove_file(&big);
}

/// The cause of the HDF5 "unable to lock file, errno = 11" flake: HDF5 opens files without
/// `O_CLOEXEC`, so a `dgn` child spawned by a parallel test inherited an open demo file with its
/// lock. Our opens now mark the descriptor close-on-exec: a child sees no such descriptor.
#[test]
fn a_spawned_process_inherits_no_open_demo_file() {
    let f = envs::robomimic::DemoFile::open(DEMOS).unwrap();
    let out = Command::new("ls").args(["-l", "/proc/self/fd/"]).output().unwrap();
    let fds = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && fds.contains("/proc/"), "{fds}");
    assert!(!fds.contains("dgn_written_lift.hdf5"), "the child holds the demo file: {fds}");
    drop(f);
}

/// The states the learners see in demos are the states the env produces: replaying a generated
/// demo's actions from its recorded start reproduces its stacked states and its success.
#[test]
fn demo_states_match_the_env_states_they_were_recorded_from() {
    let file = tmp("demo-states").with_extension("hdf5");
    let spec = dgn_rs::demos::DemoSpec::new(TaskKind::Lift, 2, dgn_rs::demos::DatasetStyle::Ph, 0);
    dgn_rs::demos::generate(&spec, &file, false).unwrap();
    let demos = load_demos(&file, TaskKind::Lift, None, 2).unwrap();
    let mut env = TaskEnv::new(TaskKind::Lift, 200).unwrap();
    for (k, d) in demos.iter().enumerate() {
        // Lift's expert succeeds on every attempt, so demo k came from episode seed k.
        let mut s = env.reset_as_recorded(k as u64).unwrap();
        let mut worst = 0f32;
        let mut success = false;
        for t in 0..d.len() {
            for (a, b) in s.iter().zip(d.obs_row(t)) {
                worst = worst.max((a - b).abs());
            }
            let step = env.step(d.action_row(t)).unwrap();
            success |= step.success;
            s = step.obs;
            if step.terminated || step.truncated {
                break;
            }
        }
        println!("demo {k}: max |state − demo state| = {worst:.2e}");
        // Recorded obs are robomimic's (kinematics recomputed after the step, as
        // `dataset_states_to_obs.py` stores them); live obs are sampled right after the last
        // substep's mj_step with that substep's starting kinematics: 2 ms of motion, ≤ ~1 mm.
        assert!(worst < 2e-3, "demo {k}: states differ by {worst}");
        assert!(success, "demo {k} replays to success");
    }
    let _ = std::fs::remove_file(&file);
}
