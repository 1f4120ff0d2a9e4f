//! The choice between the two implementations of every learner (TD3's critic ensemble and
//! actor, IQL's nets, BC).

named_enum! {
    "learner";
    /// Which implementation trains the critic ensemble and the actor. Both compute the same
    /// updates; they differ at rounding level (tested in `fused::tests` and `fused::actor`).
    #[derive(Default)]
    pub enum Learner {
        /// Hand-written forward/backward, Adam and Polyak on flat buffers
        /// ([`crate::advanced::fused`]); dropout (IBRL's actor) with explicit masks from the
        /// run's streams.
        #[default]
        Fused = "fused",
        /// burn's autodiff and burn-optim's Adam on the modules: the reference.
        Burn = "burn",
    }
}
