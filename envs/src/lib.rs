//! robosuite 1.4.1 manipulation tasks re-implemented in Rust over MuJoCo.
//!
//! [`sim`] is the safe MuJoCo layer the tasks are built on.

pub mod sim;
