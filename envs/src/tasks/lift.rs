//! Lift (environments/manipulation/lift.py): pick the cube up off the table.

use rand::rngs::StdRng;

use super::{set_free_joint, Task, TaskKind};
use crate::math;
use crate::obs::Obs;
use crate::placement::{ObjectExtent, Rotation, Sampler};
use crate::robot::{EefPose, Panda};
use crate::sim::{Data, Model, SimResult};

/// Table top height (`table_offset`, lift.py:171).
const TABLE_Z: f64 = 0.8;

#[derive(Debug, Clone)]
pub struct Lift {
    cube_body: usize,
    cube_qpos: usize,
    extent: ObjectExtent,
    sampler: Sampler,
}

impl Lift {
    pub fn bind(model: &Model) -> SimResult<Lift> {
        let cube_body = model.body_id("cube_main")?;
        let cube_qpos = model.jnt_qposadr(model.joint_id("cube_joint0")?);
        // BoxObject: bottom/top offsets are the half-size in z, radius the xy half-diagonal.
        let h = model.geom_size(model.geom_id("cube_g0")?);
        let extent = ObjectExtent {
            horizontal_radius: (h[0] * h[0] + h[1] * h[1]).sqrt(),
            bottom_offset: -h[2],
            top_offset: h[2],
            init_quat: None,
        };
        let sampler = Sampler {
            x_range: [-0.03, 0.03],
            y_range: [-0.03, 0.03],
            rotation: Rotation::Full,
            rotation_axis: 2,
            ensure_object_boundary_in_range: false,
            ensure_valid_placement: true,
            reference_pos: [0.0, 0.0, TABLE_Z],
            z_offset: 0.01,
        };
        Ok(Lift { cube_body, cube_qpos, extent, sampler })
    }
}

impl Task for Lift {
    fn kind(&self) -> TaskKind {
        TaskKind::Lift
    }

    fn place_objects(&self, data: &mut Data, rng: &mut StdRng) -> bool {
        match self.sampler.sample(self.extent, &[], rng) {
            Some(p) => {
                set_free_joint(data, self.cube_qpos, p.pos, p.quat_wxyz);
                true
            }
            None => false,
        }
    }

    fn object_obs(&self, data: &Data, eef: &EefPose, obs: &mut Obs) {
        let pos = data.body_xpos(self.cube_body);
        obs.push("cube_pos", pos.to_vec());
        obs.push("cube_quat", math::wxyz_to_xyzw(data.body_xquat(self.cube_body)).to_vec());
        obs.push("gripper_to_cube_pos", math::sub(eef.pos, pos).to_vec());
    }

    fn object_keys(&self) -> Vec<String> {
        ["cube_pos", "cube_quat", "gripper_to_cube_pos"].map(String::from).to_vec()
    }

    /// Cube lifted 4 cm above the table (lift.py:417-428).
    fn success(&self, data: &Data, _robot: &Panda) -> bool {
        data.body_xpos(self.cube_body)[2] > TABLE_Z + 0.04
    }
}
