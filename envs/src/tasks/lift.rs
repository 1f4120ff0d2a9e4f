//! Lift (environments/manipulation/lift.py): pick the cube up off the table.

use rand::rngs::StdRng;
use rand::RngExt;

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

    fn resample_model(&self, base: &Model, rng: &mut StdRng) -> Option<SimResult<Model>> {
        let [lo, hi] = CUBE_HALF_SIZE_RANGE;
        let h: [f64; 3] = std::array::from_fn(|_| rng.random_range(lo..hi));
        Some(resize_cube(base, h))
    }

    /// Cube lifted 4 cm above the table (lift.py:417-428).
    fn success(&self, data: &Data, _robot: &Panda) -> bool {
        data.body_xpos(self.cube_body)[2] > TABLE_Z + 0.04
    }
}

/// robosuite draws the cube's half-size per axis from U[0.020, 0.022] each time it rebuilds the
/// model, i.e. at every hard reset (lift.py:297-303, mjcf_utils.get_size).
pub const CUBE_HALF_SIZE_RANGE: [f64; 2] = [0.020, 0.022];
/// BoxObject's default density (kg/m³).
const CUBE_DENSITY: f64 = 1000.0;

/// A copy of a Lift model whose cube has half-size `h`, with what the compiler derives from the
/// size (mass, inertia, bounding radius, then `mj_setConst`) recomputed, so it equals compiling
/// the XML with that size.
pub fn resize_cube(model: &Model, h: [f64; 3]) -> SimResult<Model> {
    let g = model.geom_id("cube_g0")?;
    let b = model.body_id("cube_main")?;
    model.edited(|e| {
        let mass = CUBE_DENSITY * 8.0 * h[0] * h[1] * h[2];
        let (x2, y2, z2) = (h[0] * h[0], h[1] * h[1], h[2] * h[2]);
        e.set_geom_size(g, h)?;
        e.set_geom_rbound(g, (x2 + y2 + z2).sqrt())?;
        e.set_body_mass(b, mass)?;
        e.set_body_inertia(
            b,
            [mass / 3.0 * (y2 + z2), mass / 3.0 * (x2 + z2), mass / 3.0 * (x2 + y2)],
        )
    })
}
