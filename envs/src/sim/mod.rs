//! A safe layer over MuJoCo: [`Model`] (immutable, shareable) and [`Data`] (one simulation),
//! after mujoco-rs's ownership split. Every user-reachable failure is a [`SimError`]; MuJoCo's
//! `exit()`-on-error default is replaced before the first load (see [`handlers`]).

mod data;
pub mod egl;
mod error;
mod filter;
mod fluid;
pub mod handlers;
mod model;
mod render;
pub mod xml;

pub use data::{Contact, Data, Warning};
pub use error::{SimError, SimResult};
pub use handlers::take_warnings;
pub use model::{Model, ModelEditor, ObjKind};
pub use render::{Camera, Caption, Image, Look, Renderer, DEFAULT_SAMPLES, SIDE_PIXELS};

/// The MuJoCo version the safe layer runs on, after checking header and library agree.
pub fn mujoco_version() -> SimResult<i32> {
    handlers::init()?;
    Ok(mujoco_sys::library_version())
}
