//! The root package: the `dgn` command line's subcommands, over `envs` and `dgn-core`.

pub mod bench;
pub mod bench_learner;
pub mod bench_peak;
pub mod bench_render;
pub mod bench_train;
pub mod claims;
pub mod curves;
pub mod demos;
pub mod inspect;
pub mod plot;
pub mod progress;
pub mod replay;
pub mod rl_env;
pub mod run_dir;
pub mod state;
pub mod sweep;
pub mod train;
pub mod validate;
pub mod verdict;
pub mod video;

/// The commit this `dgn` was built from (`git rev-parse`, `-dirty` with uncommitted changes to
/// tracked files; `unknown` outside a git checkout), recorded with every sweep run.
pub const BUILD_COMMIT: &str = env!("DGN_BUILD_COMMIT");
