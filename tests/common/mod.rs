//! Helpers the integration tests that drive the `dgn` binary share.

use std::path::PathBuf;
use std::process::Command;

/// Runs `dgn ARGS…`: (exit code, stdout, stderr).
pub fn dgn(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dgn")).args(args).output().expect("dgn runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `name` in this test process's scratch directory `dgn-<tag>-<pid>` (created).
#[allow(dead_code)] // not every test crate that shares this module needs it
pub fn tmp(tag: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dgn-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}
