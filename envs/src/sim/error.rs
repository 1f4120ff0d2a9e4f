//! Errors of the safe MuJoCo layer. Every message names the file or object it is about.

use std::path::PathBuf;

/// What can go wrong between us and MuJoCo.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The linked `libmujoco` is not the version the bindings were generated from.
    #[error(
        "MuJoCo version mismatch: bindings generated from header {header} but the linked library \
         is {library}; rebuild mujoco-sys against the installed libmujoco-dev"
    )]
    VersionMismatch { header: i32, library: i32 },

    /// A model file could not be read at all (before MuJoCo sees it).
    #[error("cannot read MuJoCo model {}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// MuJoCo's XML parser or compiler rejected the model.
    #[error("MuJoCo could not load model {origin}: {message}")]
    Load { origin: String, message: String },

    /// The XML was rejected by our own checks before it reached MuJoCo.
    #[error("invalid model XML {origin}: {message}")]
    Xml { origin: String, message: String },

    /// A flattened `[time, qpos, qvel]` state of the wrong length.
    #[error(
        "state of length {got} does not fit model {model}: expected 1 + nq + nv = {expected} \
         (time, qpos[{nq}], qvel[{nv}])"
    )]
    StateLength { model: String, expected: usize, got: usize, nq: usize, nv: usize },

    /// A name look-up that found nothing.
    #[error("model {model} has no {kind} named {name:?}")]
    UnknownName { model: String, kind: &'static str, name: String },

    /// A slice handed to the layer does not have the length the model needs.
    #[error("{what}: expected length {expected}, got {got}")]
    Length { what: &'static str, expected: usize, got: usize },

    /// MuJoCo raised a fatal error (`mju_error`) inside a simulation call. The `Data` has been
    /// reset and must be given a state again before it is used.
    #[error("MuJoCo fatal error in {call}: {message}")]
    Fatal { call: &'static str, message: String },

    /// A camera name the model does not have.
    #[error("model {model} has no camera named {name:?}; it has: {}", available.join(", "))]
    UnknownCamera { model: String, name: String, available: Vec<String> },

    /// Headless rendering is not available or failed (no EGL/GL library, a bad size).
    #[error("rendering: {message}")]
    Render { message: String },

    /// MuJoCo could not allocate `mjData` for a model.
    #[error("MuJoCo could not allocate mjData for model {model}")]
    Alloc { model: String },
}

pub type SimResult<T> = Result<T, SimError>;
