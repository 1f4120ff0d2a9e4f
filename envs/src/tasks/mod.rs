//! The four robosuite tasks: object placement, object observations and `_check_success`.

use rand::rngs::StdRng;

use crate::obs::Obs;
use crate::robot::{EefPose, Panda};
use crate::sim::{Data, Model, SimResult};

mod can;
pub mod lift;
mod square;
mod tool_hang;

pub use can::Can;
pub use lift::Lift;
pub use square::Square;
pub use tool_hang::ToolHang;

/// Which task, with robosuite's and the paper's names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    Lift,
    Can,
    Square,
    ToolHang,
}

impl TaskKind {
    pub const ALL: [TaskKind; 4] =
        [TaskKind::Lift, TaskKind::Can, TaskKind::Square, TaskKind::ToolHang];

    /// Our short name (`lift`, `can`, `square`, `tool_hang`).
    pub fn name(self) -> &'static str {
        match self {
            TaskKind::Lift => "lift",
            TaskKind::Can => "can",
            TaskKind::Square => "square",
            TaskKind::ToolHang => "tool_hang",
        }
    }

    /// robosuite's environment name, as robomimic's `env_args.env_name` stores it.
    pub fn env_name(self) -> &'static str {
        match self {
            TaskKind::Lift => "Lift",
            TaskKind::Can => "PickPlaceCan",
            TaskKind::Square => "NutAssemblySquare",
            TaskKind::ToolHang => "ToolHang",
        }
    }

    /// Accepts either name, case-insensitively.
    pub fn parse(s: &str) -> Option<TaskKind> {
        let l = s.to_ascii_lowercase().replace('-', "_");
        TaskKind::ALL.into_iter().find(|t| t.name() == l || t.env_name().to_ascii_lowercase() == l)
    }

    /// Default episode horizon in env steps (the official DGN configs: 200/200/300/900).
    pub fn default_horizon(self) -> usize {
        match self {
            TaskKind::Lift | TaskKind::Can => 200,
            TaskKind::Square => 300,
            TaskKind::ToolHang => 900,
        }
    }

    /// Bodies robosuite keeps in the scene but parks out of the way at (10, 10, 10): Can's unused
    /// Milk, Bread and Cereal (pick_place.py:720-724) and Square's RoundNut (nut_assembly.py:612-616).
    pub fn parked_bodies(self) -> &'static [&'static str] {
        match self {
            TaskKind::Can => &["Milk_main", "Bread_main", "Cereal_main"],
            TaskKind::Square => &["RoundNut_main"],
            TaskKind::Lift | TaskKind::ToolHang => &[],
        }
    }

    /// Scene file under `assets/`.
    pub fn scene(self) -> String {
        format!("scenes/{}.xml", self.name())
    }

    /// Binds the task's object references to a compiled model.
    pub fn bind(self, model: &Model) -> SimResult<Box<dyn Task>> {
        Ok(match self {
            TaskKind::Lift => Box::new(Lift::bind(model)?),
            TaskKind::Can => Box::new(Can::bind(model)?),
            TaskKind::Square => Box::new(Square::bind(model)?),
            TaskKind::ToolHang => Box::new(ToolHang::bind(model)?),
        })
    }
}

impl std::fmt::Display for TaskKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One task bound to a model.
pub trait Task: Send + std::fmt::Debug {
    fn kind(&self) -> TaskKind;
    /// Samples object poses into `data` for a randomised reset; false if no valid placement.
    fn place_objects(&self, data: &mut Data, rng: &mut StdRng) -> bool;
    /// Appends the task's object observables (robosuite 1.4.1 order) to `obs`.
    fn object_obs(&self, data: &Data, eef: &EefPose, obs: &mut Obs);
    /// The object keys whose concatenation is `object-state`.
    fn object_keys(&self) -> Vec<String>;
    /// robosuite's `_check_success`.
    fn success(&self, data: &Data, robot: &Panda) -> bool;
    /// A model for the next randomised episode, for tasks that re-randomise model parameters at
    /// each hard reset (Lift's cube size). Drawn before the robot noise, as robosuite does.
    fn resample_model(&self, _base: &Model, _rng: &mut StdRng) -> Option<SimResult<Model>> {
        None
    }
}

/// Writes a free joint's pose (position + wxyz quaternion) into qpos.
pub(crate) fn set_free_joint(data: &mut Data, qpos_adr: usize, pos: [f64; 3], quat_wxyz: [f64; 4]) {
    let q = data.qpos_mut();
    q[qpos_adr..qpos_adr + 3].copy_from_slice(&pos);
    q[qpos_adr + 3..qpos_adr + 7].copy_from_slice(&quat_wxyz);
}
