//! What an update call reports, and the scratch batches it reuses: the same for every method
//! (each method's learner is in [`crate::method`]).

use crate::replay::Batch;
use crate::td3::UpdateStats;

/// Scratch batches reused across updates.
#[derive(Default)]
pub struct Batches {
    pub main: Batch,
    pub bc: Batch,
}

/// What one update call reports (the means `train.csv` logs).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AgentStats {
    /// The TD3 (or IQL) losses.
    pub update: UpdateStats,
    /// RFT's dynamic BC ratio.
    pub rft_ratio: Option<f64>,
    /// IQL's value loss.
    pub v_loss: Option<f64>,
    /// What `diag.csv` logs of the update: IQL's own numbers, RFT's clamped BC MSE.
    pub diag: UpdateDiag,
}

/// The per-update numbers only `diag.csv` reads ([`crate::diagnostics`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum UpdateDiag {
    /// TD3's methods, and averages over an episode.
    #[default]
    None,
    /// IQL's update, whole.
    Iql(crate::iql::IqlStats),
    /// RFT's BC term before its coefficients.
    Rft {
        /// `mean_B ‖clamp(μ(s)) − a‖²` on the BC batch.
        bc_mse: f64,
    },
}
