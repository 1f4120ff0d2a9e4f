//! Counter-based random streams. Every random draw of a run comes from a generator seeded by
//! `(run seed, stream, counter)` — the env-step or update index — instead of one long-lived
//! generator. A resumed run therefore needs only its counters to continue bit-for-bit, and adding
//! a draw to one stream never shifts another.

use rand::rngs::StdRng;
use rand::SeedableRng;

/// The independent streams of a training run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// Environment reset seeds of training episodes (counter: episode index).
    TrainEpisode = 1,
    /// Exploration noise (counter: env step).
    Exploration = 2,
    /// Replay sampling, target-subset and smoothing noise of one `rl_train` call (counter: call).
    Update = 3,
    /// Shuffling and dropout of one DGN refit (counter: refit index).
    Refit = 4,
    /// Warm-up episodes' random actions (counter: warm-up episode).
    WarmUp = 5,
    /// IBRL's choices during evaluation episodes (counter: `round · episodes + episode`).
    Eval = 6,
    /// Network initialisation.
    Init = 7,
    /// Environment reset seeds of warm-up episodes (counter: warm-up episode).
    WarmUpReset = 8,
    /// Minibatches and dropout of pretraining: BC epochs, RFT's actor pretraining, IQL's offline
    /// updates (counter: gradient step).
    Pretrain = 9,
    /// Reset seeds that replace a failed one (keyed by the failed episode's first seed; counter:
    /// attempt), see [`retry_seed`].
    ResetRetry = 10,
}

/// SplitMix64's finaliser: a bijective 64-bit mix with full avalanche.
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 64-bit seed for `(seed, stream, counter)`.
pub fn stream_seed(seed: u64, stream: Stream, counter: u64) -> u64 {
    mix64(mix64(mix64(seed) ^ stream as u64) ^ counter)
}

/// The reset seed of retry `attempt` (1, 2, …) of an episode whose first reset seed `first`
/// failed. It depends on nothing else, so a retried evaluation episode is the same for every
/// run seed and thread count, and a retried training episode the same after a resume.
pub fn retry_seed(first: u64, attempt: u64) -> u64 {
    stream_seed(first, Stream::ResetRetry, attempt)
}

/// A generator for `(seed, stream, counter)`.
pub fn stream_rng(seed: u64, stream: Stream, counter: u64) -> StdRng {
    StdRng::seed_from_u64(stream_seed(seed, stream, counter))
}

/// burn's random tensors (initialisers, dropout masks) draw from a generator that the backend
/// may share across threads, so two runs in one process could interleave their draws. Every use
/// in this crate seeds it and draws under this lock.
static BURN_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Runs `f` with burn's RNG seeded to `seed`, exclusive of other users in this crate.
pub fn with_burn_rng<T>(device: &burn::tensor::Device, seed: u64, f: impl FnOnce() -> T) -> T {
    let _guard = BURN_RNG.lock().unwrap_or_else(|e| e.into_inner());
    device.seed(seed);
    f()
}

/// Standard-normal `f32` draws (Box–Muller on two uniforms, both outputs used).
pub fn fill_normal(rng: &mut impl rand::Rng, out: &mut [f32]) {
    use rand::RngExt;
    let mut i = 0;
    while i < out.len() {
        let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
        let u2: f64 = rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let th = std::f64::consts::TAU * u2;
        out[i] = (r * th.cos()) as f32;
        if i + 1 < out.len() {
            out[i + 1] = (r * th.sin()) as f32;
        }
        i += 2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_and_counters_are_independent_and_repeatable() {
        let a = stream_rng(1, Stream::Update, 5).random::<u64>();
        assert_eq!(a, stream_rng(1, Stream::Update, 5).random::<u64>());
        assert_ne!(a, stream_rng(1, Stream::Update, 6).random::<u64>());
        assert_ne!(a, stream_rng(1, Stream::Refit, 5).random::<u64>());
        assert_ne!(a, stream_rng(2, Stream::Update, 5).random::<u64>());
    }

    #[test]
    fn normal_draws_have_unit_moments() {
        let mut rng = stream_rng(0, Stream::Exploration, 0);
        let mut x = vec![0f32; 200_001];
        fill_normal(&mut rng, &mut x);
        let n = x.len() as f64;
        let mean = x.iter().map(|v| *v as f64).sum::<f64>() / n;
        let var = x.iter().map(|v| (*v as f64 - mean).powi(2)).sum::<f64>() / n;
        // 5 standard errors: 5/√n ≈ 0.011 for the mean, 5·√(2/n) ≈ 0.016 for the variance.
        assert!(mean.abs() < 0.011, "{mean}");
        assert!((var - 1.0).abs() < 0.016, "{var}");
    }
}
