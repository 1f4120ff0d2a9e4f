//! The policy state of the official RL wrapper (`env/robosuite_wrapper.py:24-58`): which
//! robomimic keys make a frame, and how many frames are stacked. Both the env and the demo
//! checks read it.

use envs::TaskKind;

/// Frames per policy state.
pub const STATE_STACK: usize = 3;

/// The per-frame keys, as robomimic names them.
pub fn state_keys(task: TaskKind) -> [&'static str; 4] {
    const ROBOT: [&str; 3] = ["robot0_eef_pos", "robot0_eef_quat", "robot0_gripper_qpos"];
    match task {
        TaskKind::ToolHang => ["object", ROBOT[0], ROBOT[1], ROBOT[2]],
        _ => [ROBOT[0], ROBOT[1], ROBOT[2], "object"],
    }
}
