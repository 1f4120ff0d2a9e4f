//! The root package: the `dgn` command line's subcommands, over `envs` and `dgn-core`.

pub mod bench;
pub mod bench_learner;
pub mod bench_peak;
pub mod bench_render;
pub mod demos;
pub mod inspect;
pub mod plot;
pub mod replay;
pub mod rl_env;
pub mod sweep;
pub mod train;
pub mod validate;
pub mod video;
