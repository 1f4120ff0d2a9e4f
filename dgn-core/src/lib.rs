//! dgn-core: Data-Guided Noise (DGN) and its baselines for sample-efficient RL from a few expert
//! demonstrations. This crate knows nothing of MuJoCo; environments plug in through [`Env`].
//!
//! Where the paper's §3 lives:
//!
//! | paper | file |
//! |---|---|
//! | eq. 1 / eq. 3, `aₜ = π_θ(sₜ) + εₜ`, one [`exploration::Exploration`] per method | [`exploration`] |
//! | §3.2, `Σ_φ = A_φ A_φᵀ` from raw outputs, the Gaussian log-density | [`mvn`] |
//! | §3.2, the covariance network | [`nets`] (`CovMlp`, `GlobalCov`) |
//! | eq. 2, the NLL fit every 1000 steps; eq. 3's sampling; §3.4 shut-off | [`dgn`] |
//! | the RLPD/TD3 base DGN modifies | [`td3`], [`replay`]; its critic's fast path [`fused`] |
//! | the baselines: BC, IBRL's soft choice, RFT's BC term, IQL | [`bc`], [`ibrl`], [`rft`], [`iql`] |
//! | each method's learner behind one type | [`agent`] |
//! | the training loop; evaluation and warm-up episodes | [`train`]; [`rollout`] |
//!
//! * [`mvn`]: the multivariate normal `N(μ, L Lᵀ)` built from raw network outputs, with a
//!   hand-written forward substitution and plain-`f64` references.
//! * [`nets`]: the actor, the batched critic ensemble, the DGN covariance MLP and its global
//!   ablation, the BC policy, and the `paper` / `cpu` size presets, as burn 0.22 modules.
//! * [`config`]: every hyper-parameter as a serde field with the official default.
//! * [`fused`]: the default learner of the critic ensemble and the actor, hand-written forward
//!   and backward passes on `gemm` with one-pass Adam and Polyak, tested against burn's
//!   autodiff (`td3.learner = "burn"`).

/// A fieldless enum (`named_enum! { "what it is"; enum … }`) with one lowercase name per variant: serde (de)serialises it by that name,
/// `name()` returns it and `parse()` reads it back with an error listing every name, from one
/// list instead of hand-written pairs.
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

pub mod agent;
pub mod bc;
pub mod checkpoint;
pub mod config;
pub mod dgn;
pub mod env;
pub mod exploration;
pub mod fused;
pub mod ibrl;
pub mod iql;
pub mod mvn;
pub mod nets;
pub mod polyak;
pub mod replay;
pub mod rft;
pub mod rng;
pub mod rollout;
pub mod td3;
pub mod tensorboard;
pub mod tensors;
pub mod train;
pub mod trajectory;

/// The burn version the nets are built with, for callers that touch modules or devices.
pub use burn;
pub use config::{Algo, TrainConfig};
pub use env::{Env, EnvError, EnvErrorKind, Step};
pub use mvn::MultivariateNormal;
pub use nets::Preset;
pub use trajectory::Trajectory;

/// `n`, or the machine's available parallelism for 0.
pub fn threads(n: usize) -> usize {
    if n > 0 {
        n
    } else {
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
    }
}

/// Keeps freed tensor buffers in the process heap instead of handing them back to the kernel.
///
/// Nearly every learner tensor (a `[5, 256, 256]` activation is 1.3 MB) is above glibc's
/// default mmap and trim thresholds, so each op's output was mapped, page-faulted in and
/// unmapped again: 27 % of a critic update was kernel time (`perf`). Raising the thresholds
/// makes `rl_train` 1.2–1.35× faster at the cpu preset and 1.2× (default build) to 1.5×
/// (`x86-v4`) at the paper preset (see `docs/BENCHMARKS.md`); results are bit-identical. [`train::train`] and `dgn bench` call
/// it; it is idempotent, a no-op off glibc, and returns whether glibc took all three settings.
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
