//! dgn-core as a stranger uses it: a crate outside this workspace that depends on it by path,
//! implements `Env`, trains and loads the policy back; and the `custom_env` example, run.

use std::path::{Path, PathBuf};
use std::process::Command;

/// `examples/custom_env.rs` trains its 1-D reach env and its policy reloads from the run
/// directory (the example asserts that itself). Cargo builds examples for integration tests, so
/// the binary is beside this test's.
#[test]
fn the_custom_env_example_trains_and_reloads_its_policy() {
    let exe = example_binary("custom_env");
    let out = std::env::temp_dir().join(format!("dgn-core-example-{}", std::process::id()));
    let o = Command::new(&exe).arg(&out).output().expect("the custom_env example runs");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("  step  success"), "{stdout}");
    // Deterministic: this seed reaches 100 % by step 6000 (a 50-episode evaluation).
    let last: f64 = stdout
        .split("final success ")
        .nth(1)
        .and_then(|s| s.split('%').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no final success in {stdout}"));
    assert!(last >= 80.0, "{stdout}");
    let _ = std::fs::remove_dir_all(&out);
}

fn example_binary(name: &str) -> PathBuf {
    // target/<profile>/deps/downstream-<hash> → target/<profile>/examples/<name>
    let me = std::env::current_exe().unwrap();
    let profile_dir = me.parent().and_then(Path::parent).unwrap();
    let exe = profile_dir.join("examples").join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(exe.is_file(), "{} not built (cargo test builds examples)", exe.display());
    exe
}

/// A scratch crate in a temporary directory, outside the workspace, with dgn-core as a path
/// dependency and nothing locked: `cargo build --offline` resolves dgn-core's caret requirements
/// from the local registry cache. It implements `Env`, trains 300 steps of DGN and reloads the
/// policy. A clean build of burn takes long (about 9 min on 2 cores; 15 s once built), so this
/// runs only with `DGN_DOWNSTREAM_CRATE=1`
/// (`.ci/run` sets it); its target directory, `target/downstream-crate`, is kept between runs.
#[test]
fn a_crate_outside_the_workspace_trains_with_dgn_core() {
    if std::env::var("DGN_DOWNSTREAM_CRATE").as_deref() != Ok("1") {
        eprintln!("skipped: set DGN_DOWNSTREAM_CRATE=1 to build a crate against dgn-core");
        return;
    }
    let core = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("dgn-core-downstream-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("src")).unwrap();
    let manifest = format!(
        "[package]\nname = \"downstream\"\nversion = \"0.0.0\"\nedition = \"2021\"\n\n\
         [dependencies]\ndgn-core = {{ path = {:?} }}\n\n\
         [profile.release]\ndebug = \"line-tables-only\"\n\n[workspace]\n",
        core.display().to_string()
    );
    std::fs::write(dir.join("Cargo.toml"), manifest).unwrap();
    std::fs::write(dir.join("src/main.rs"), MAIN).unwrap();
    let target = core.parent().unwrap().join("target/downstream-crate");
    let run_dir = dir.join("run");
    let o = Command::new(env!("CARGO"))
        .args(["run", "--offline", "--release", "--quiet", "--"])
        .arg(&run_dir)
        .current_dir(&dir)
        .env("CARGO_TARGET_DIR", &target)
        .output()
        .expect("cargo runs");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("loaded policy: obs_dim 3, action_dim 2, 2 actions in [-1, 1]: true"),
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The scratch crate: a 2-D reach with the goal in the state, as a stranger would write it.
const MAIN: &str = r#"
use dgn_core::{train, Env, EnvError, Policy, Preset, Silent, Step, TrainConfig, Trajectory};

struct Plane { p: [f32; 2], t: usize }

impl Env for Plane {
    fn obs_dim(&self) -> usize { 3 }
    fn action_dim(&self) -> usize { 2 }
    fn reset(&mut self, seed: u64) -> Result<Vec<f32>, EnvError> {
        let x = ((seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as f32) / 8388608.0 - 1.0;
        (self.p, self.t) = ([x, -x], 0);
        Ok(vec![self.p[0], self.p[1], self.t as f32])
    }
    fn step(&mut self, a: &[f32]) -> Result<Step, EnvError> {
        for (p, a) in self.p.iter_mut().zip(a) { *p += 0.2 * a.clamp(-1.0, 1.0); }
        self.t += 1;
        let success = self.p.iter().all(|p| p.abs() < 0.1);
        let obs = vec![self.p[0], self.p[1], self.t as f32];
        Ok(Step { obs, reward: -self.p[0].abs() - self.p[1].abs(), terminated: success, truncated: false, success })
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).expect("a run directory"));
    // Dense negative rewards: the demos are kept whole.
    let demos: Vec<Trajectory> = (0..4).map(|k| {
        let (mut env, mut d) = (Plane { p: [0.0; 2], t: 0 }, Trajectory::new(3, 2));
        let mut s = env.reset(100 + k).unwrap();
        while !d.success && d.len() < 20 {
            let a: Vec<f32> = s[..2].iter().map(|p| (-p / 0.2).clamp(-1.0, 1.0)).collect();
            let step = env.step(&a).unwrap();
            d.push(&s, &a, step.reward);
            (s, d.success) = (step.obs, step.success);
        }
        d
    }).collect();
    let cfg = TrainConfig::dgn().preset(Preset::Cpu).hidden(32).steps(300).eval_every(150)
        .eval_episodes(2).warmup_episodes(2).horizon(20).checkpoint_every(150).threads(1)
        .num_demos(4).demo_cut(dgn_core::DemoCut::Whole);
    let make = || -> Result<Plane, String> { Ok(Plane { p: [0.0; 2], t: 0 }) };
    let trained = train(&cfg, &make, &demos, &out, false, &mut Silent)?;
    let policy = Policy::load(&out)?;
    let a = policy.act(&[0.5, -0.5, 0.0]);
    assert_eq!(a, trained.policy.act(&[0.5, -0.5, 0.0]));
    let ok = a.iter().all(|x| (-1.0..=1.0).contains(x));
    println!("loaded policy: obs_dim {}, action_dim {}, {} actions in [-1, 1]: {ok}",
        policy.obs_dim(), policy.action_dim(), a.len());
    Ok(())
}
"#;
