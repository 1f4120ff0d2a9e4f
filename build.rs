//! Records the commit `dgn` is built from (`dgn_rs::BUILD_COMMIT`), so each sweep run can say
//! which code trained it. Outside a git checkout (a crate tarball) it is `unknown`.
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = match git(&["rev-parse", "--short=12", "HEAD"]) {
        Some(c) if !c.is_empty() => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{c}-dirty")
            } else {
                c
            }
        }
        _ => "unknown".to_string(),
    };
    println!("cargo:rustc-env=DGN_BUILD_COMMIT={commit}");
    // A new commit, a change of branch, or an edit of the sources the binary is built from.
    for path in [
        ".git/HEAD",
        ".git/index",
        ".git/refs/heads",
        "src",
        "dgn-core/src",
        "envs/src",
        "mujoco-sys/src",
    ] {
        println!("cargo:rerun-if-changed={path}");
    }
}
