//! The choice between the two implementations of every learner (TD3's critic ensemble and
//! actor, IQL's nets, BC).

use serde::{Deserialize, Serialize};

/// Which implementation trains the critic ensemble and the actor. Both compute the same updates;
/// they differ at rounding level (tested in `fused::tests`, `fused::actor` and below).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Learner {
    /// Hand-written forward/backward, Adam and Polyak on flat buffers ([`crate::advanced::fused`]);
    /// dropout (IBRL's actor) with explicit masks from the run's streams.
    #[default]
    Fused,
    /// burn's autodiff and burn-optim's Adam on the modules: the reference.
    Burn,
}
