//! robosuite 1.4.1 manipulation tasks (Lift, Can, Square, ToolHang) re-implemented in Rust over
//! MuJoCo, for a Panda arm under `OSC_POSE` control.
//!
//! [`sim`] is the safe MuJoCo layer the tasks are built on; [`RobosuiteEnv`] is the environment.

pub mod env;
pub mod experts;
pub mod foreign;
pub mod math;
pub mod obs;
pub mod osc;
pub mod placement;
pub mod record;
pub mod robomimic;
pub mod robot;
pub mod sim;
pub mod tasks;
pub mod video;

pub use env::{
    assets_dir, load_scene, EnvConfig, PhysicsOrder, ReplayStart, RobosuiteEnv, StepOutput, VecEnv,
};
pub use obs::Obs;
pub use tasks::TaskKind;
