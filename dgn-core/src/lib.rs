//! dgn-core: Data-Guided Noise (DGN) and its baselines (RLPD, IBRL, RFT, IQL, BC) for
//! sample-efficient reinforcement learning from a few expert demonstrations, in pure Rust on
//! burn's CPU backend. It knows nothing of any simulator: an environment plugs in through
//! [`Env`], demonstrations are [`Trajectory`]s, a run is a [`TrainConfig`], and [`train`]
//! returns a [`Policy`].
//!
//! # Quick start
//!
//! A point on a line that must reach a goal, demos from a scripted expert, and DGN (a tiny
//! budget here; `examples/custom_env.rs` trains the same env to success):
//!
//! ```
//! use dgn_core::{train, Env, EnvError, Policy, Preset, Silent, Step, TrainConfig, Trajectory};
//!
//! /// State `[x, goal]`; an action moves x by up to 0.2; success within 0.1 of the goal.
//! #[derive(Default)]
//! struct Reach { x: f32, goal: f32 }
//!
//! impl Env for Reach {
//!     fn obs_dim(&self) -> usize { 2 }
//!     fn action_dim(&self) -> usize { 1 }
//!     fn reset(&mut self, seed: u64) -> Result<Vec<f32>, EnvError> {
//!         let u = |k: u64| {
//!             let z = (seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
//!             ((z ^ (z >> 31)).wrapping_mul(0x94D0_49BB_1331_11EB) >> 40) as f32 / 8388608.0 - 1.0
//!         };
//!         (self.x, self.goal) = (u(1), u(2));
//!         Ok(vec![self.x, self.goal])
//!     }
//!     fn step(&mut self, a: &[f32]) -> Result<Step, EnvError> {
//!         self.x = (self.x + 0.2 * a[0].clamp(-1.0, 1.0)).clamp(-1.0, 1.0);
//!         let success = (self.x - self.goal).abs() < 0.1;
//!         let obs = vec![self.x, self.goal];
//!         Ok(Step { obs, reward: success as u8 as f32, terminated: success, truncated: false, success })
//!     }
//! }
//!
//! // Ten demos of an expert that heads straight for the goal.
//! let expert = |s: &[f32]| vec![((s[1] - s[0]) / 0.2).clamp(-1.0, 1.0)];
//! let demos: Vec<Trajectory> = (0..10).map(|k| {
//!     let (mut env, mut demo) = (Reach::default(), Trajectory::new(2, 1));
//!     let mut s = env.reset(1_000 + k).unwrap();
//!     while !demo.success {
//!         let a = expert(&s);
//!         let step = env.step(&a).unwrap();
//!         demo.push(&s, &a, step.reward);
//!         (s, demo.success) = (step.obs, step.success);
//!     }
//!     demo
//! }).collect();
//!
//! let cfg = TrainConfig::dgn().preset(Preset::Cpu).hidden(32).steps(200).eval_every(200)
//!     .eval_episodes(2).warmup_episodes(2).horizon(20).checkpoint_every(200).threads(1)
//!     .num_demos(10);
//! let out = std::env::temp_dir().join(format!("dgn-core-quick-start-{}", std::process::id()));
//! let make = || -> Result<Reach, String> { Ok(Reach::default()) };
//! let trained = train(&cfg, &make, &demos, &out, false, &mut Silent)?;
//! let action = trained.policy.act(&[0.0, 0.5]);
//! assert_eq!(action.len(), 1);
//! // The run directory holds the policy too.
//! assert_eq!(Policy::load(&out)?.act(&[0.0, 0.5]), action);
//! # std::fs::remove_dir_all(&out).ok();
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Programs that train should call [`tune_allocator`] once at start-up (a 1.2–1.5× speed-up
//! under glibc); the library never changes the process's allocator itself.
//!
//! # Where the paper's §3 lives
//!
//! | paper | file |
//! |---|---|
//! | eq. 1 / eq. 3, `aₜ = π_θ(sₜ) + εₜ`, one exploration per method | `src/exploration.rs` |
//! | §3.2, `Σ_φ = A_φ A_φᵀ` from raw outputs, the Gaussian log-density | `src/mvn.rs` |
//! | §3.2, the covariance network (`CovMlp`, `GlobalCov`) | `src/nets/cov.rs` |
//! | eq. 2, the NLL fit every 1000 steps; eq. 3's sampling; §3.4 shut-off | `src/dgn.rs` |
//! | the RLPD/TD3 base DGN modifies | `src/td3.rs`, `src/replay.rs`; its fast path `src/fused/` |
//! | the baselines: BC, IBRL's soft choice, RFT's BC term, IQL | `src/bc.rs`, `src/ibrl.rs`, `src/rft.rs`, `src/iql.rs` |
//! | each method's learner behind one type | `src/agent.rs` |
//! | the training loop; evaluation and warm-up episodes | `src/train.rs`; `src/rollout.rs` |
//!
//! # Guarantees
//!
//! * **Determinism.** All randomness is counter-based, derived from `seed`: with a
//!   deterministic env, the same config, demos and thread count give bit-identical logs,
//!   checkpoints and policy (evaluations do not depend on the thread count).
//! * **Exact resume.** Checkpoints are written atomically at episode ends; a run killed at any
//!   moment and restarted with `resume = true` continues to the same result as one never
//!   interrupted.
//!
//! # Modules
//!
//! The crate root is the supported API; [`report`] holds what an [`Observer`] receives, and
//! [`advanced`] the building blocks (nets, maths, agents, replay) for benchmarks and research
//! code, without a stability promise.

#![warn(missing_docs)]

/// A fieldless enum (`named_enum! { "what it is"; enum … }`) with one lowercase name per variant: serde (de)serialises it by that name,
/// `name()` returns it and `parse()` reads it back with an error listing every name, from one
/// list instead of hand-written pairs.
/// `dgn-rs` uses it too, so it is exported; it is not part of the documented API.
#[doc(hidden)]
#[macro_export]
macro_rules! named_enum {
    ($what:literal; $(#[$m:meta])* $vis:vis enum $ty:ident {
        $($(#[$vm:meta])* $var:ident = $name:literal,)+
    }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
        $vis enum $ty {
            $($(#[$vm])* #[serde(rename = $name)] $var,)+
        }
        impl $ty {
            /// Every variant, in declaration order.
            pub const ALL: &'static [$ty] = &[$($ty::$var),+];
            /// The name used in configs and on the command line.
            pub fn name(self) -> &'static str {
                match self { $($ty::$var => $name,)+ }
            }
            /// The variant called `s`; the error lists the names.
            pub fn parse(s: &str) -> Result<$ty, String> {
                match s {
                    $($name => Ok($ty::$var),)+
                    _ => Err(format!(
                        concat!("unknown ", $what, " {:?}; expected one of: {}"),
                        s,
                        [$($name),+].join(", ")
                    )),
                }
            }
        }
        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
        impl std::str::FromStr for $ty {
            type Err = String;
            fn from_str(s: &str) -> Result<$ty, String> {
                $ty::parse(s)
            }
        }
    };
}

mod bc;
mod checkpoint;
mod config;
mod device;
mod dgn;
mod diagnostics;
mod env;
mod error;
mod exploration;
mod fused;
mod ibrl;
mod iql;
mod learner;
mod manifest;
mod method;
mod mvn;
mod nets;
mod policy;
mod polyak;
mod replay;
mod rft;
mod rng;
mod rollout;
mod td3;
mod tensorboard;
mod tensors;
mod timing;
mod train;
mod trajectory;
mod updates;

pub use bc::{BcConfig, BcSelect};
pub use config::{Algo, DemoConfig, DemoCut, TrainConfig};
pub use device::{Compute, DeviceError, GpuInfo};
pub use dgn::DgnConfig;
pub use env::{Env, EnvError, EnvErrorKind, Step};
pub use error::TrainError;
pub use ibrl::IbrlConfig;
pub use iql::IqlConfig;
pub use learner::Learner;
pub use nets::Preset;
pub use policy::Policy;
pub use replay::ReplayConfig;
pub use rft::{RftConfig, RftReference};
pub use rollout::EnvFactory;
pub use td3::Td3Config;
pub use timing::{Timings, TimingsFile};
pub use train::{train, Observer, Silent, Trained};
pub use trajectory::Trajectory;

/// What a run reports: the rows an [`Observer`] receives, which are also the rows of the run
/// directory's CSVs, and the tags under which they go to TensorBoard.
pub mod report {
    pub use crate::checkpoint::EnvFailures;
    pub use crate::dgn::RefitStats;
    pub use crate::exploration::NoiseUsed;
    pub use crate::rollout::EvalRow;
    pub use crate::td3::UpdateStats;
    pub use crate::train::{
        EpisodeRow, Summary, EVAL_CSV_HEADER, TB_EVAL_COLUMNS, TB_TRAIN_COLUMNS, TRAIN_CSV_HEADER,
    };
    pub use crate::updates::{AgentStats, UpdateDiag};
}

/// The building blocks under [`train`], for benchmarks, profiling, the `dgn` binary and tests:
/// the nets, the fused learner, TD3 and DGN's model, the replay, the counter-based RNG streams,
/// the TensorBoard reader. These follow the implementation and may change in any release; the
/// crate root is the supported API.
pub mod advanced {
    /// The burn version the nets are built with, for callers that touch modules or devices.
    pub use burn;

    pub use crate::config::set_toml_key;
    pub use crate::device::host_device;
    pub use crate::polyak::soft_update;
    pub use crate::tensors::host;
    pub use crate::train::train_with_extra_keys;

    /// The networks as burn modules (see the crate docs' table).
    pub mod nets {
        pub use crate::nets::*;
    }
    /// The multivariate normal `N(μ, L Lᵀ)` from raw network outputs.
    pub mod mvn {
        pub use crate::mvn::*;
    }
    /// The fused critic-ensemble and actor learner.
    pub mod fused {
        pub use crate::fused::*;
    }
    /// The TD3 agent RLPD, DGN, IBRL and RFT build on.
    pub mod td3 {
        pub use crate::td3::*;
    }
    /// DGN's covariance model and its fit.
    pub mod dgn {
        pub use crate::dgn::*;
    }
    /// The episode replay.
    pub mod replay {
        pub use crate::replay::*;
    }
    /// Counter-based random streams.
    pub mod rng {
        pub use crate::rng::*;
    }
    /// The TensorBoard events writer and reader.
    pub mod tensorboard {
        pub use crate::tensorboard::*;
    }
}

/// `n`, or the machine's available parallelism for 0.
pub fn threads(n: usize) -> usize {
    if n > 0 {
        n
    } else {
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
    }
}

/// Which of gemm's f32 micro-kernels this process multiplies with: `"x86_64-avx512"` (this
/// build has the `x86-v4` feature and the CPU has AVX-512F), `"x86_64-avx2"`, `"aarch64-neon"`
/// or `"baseline"`. They sum in different orders, so a run's bits depend on it (dgn-core's own
/// kernels do not: `fused/kernels.rs`'s fixed lanes give the same bits on every ISA). Sweeps
/// record it in each run's `provenance.jsonl`.
pub fn gemm_kernels() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if cfg!(feature = "x86-v4") && std::arch::is_x86_feature_detected!("avx512f") {
            return "x86_64-avx512";
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return "x86_64-avx2";
        }
    }
    #[cfg(target_arch = "aarch64")]
    return "aarch64-neon";
    #[allow(unreachable_code)]
    "baseline"
}

/// The level dgn-core's own kernels run at (`"avx512"`, `"avx2"` or `"baseline"`): the CPU's
/// best, or narrower where `DGN_SIMD` asks for it. Every level gives the same bits.
pub fn simd_kernels() -> &'static str {
    fused::kernels::simd_level().name()
}

#[doc(hidden)]
pub use fused::kernels::force_simd;
pub use fused::kernels::SimdLevel;

/// Keeps freed tensor buffers in the process heap instead of handing them back to the kernel.
///
/// Nearly every learner tensor (a `[5, 256, 256]` activation is 1.3 MB) is above glibc's
/// default mmap and trim thresholds, so each op's output was mapped, page-faulted in and
/// unmapped again: 27 % of a critic update was kernel time (`perf`). Raising the thresholds
/// makes `rl_train` 1.2–1.35× faster at the cpu preset and 1.2× (default build) to 1.5×
/// (`x86-v4`) at the paper preset (see `docs/BENCHMARKS.md`); results are bit-identical.
///
/// It changes the whole process's allocator, so [`train`] does not call it: a program that
/// trains should call it once at start-up (the `dgn` binary and the examples do). It is
/// idempotent, a no-op off glibc, and returns whether glibc took all three settings.
pub fn tune_allocator() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // 32 MiB is where glibc's own dynamic mmap threshold would top out on 64-bit; setting
        // any of the three turns that adjustment off, so all three are set.
        const MIB: libc::c_int = 1 << 20;
        // SAFETY: mallopt only changes allocator parameters; it is thread-safe in glibc.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, 32 * MIB) == 1
                && libc::mallopt(libc::M_TRIM_THRESHOLD, 1024 * MIB) == 1
                && libc::mallopt(libc::M_TOP_PAD, 64 * MIB) == 1
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

/// Sizes the global rayon pool the tensor backend runs on. Only the first call in a process
/// takes effect; returns whether this one did.
pub fn set_threads(n: usize) -> bool {
    rayon::ThreadPoolBuilder::new().num_threads(threads(n)).build_global().is_ok()
}

#[cfg(test)]
mod tests {
    /// glibc accepts all three settings (`mallopt` returns 1 for each).
    #[test]
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    fn glibc_takes_the_allocator_settings() {
        assert!(super::tune_allocator());
        assert!(super::tune_allocator(), "a second call is harmless");
    }
}
