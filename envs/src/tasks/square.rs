//! NutAssemblySquare (environments/manipulation/nut_assembly.py, `single_object_mode=2`,
//! `nut_type="square"`): put the square nut onto the square peg.

use rand::rngs::StdRng;

use super::can::{gripper_far, push_body_pose_obs, CLEARED_QPOS};
use super::{set_free_joint, Task, TaskKind};
use crate::obs::Obs;
use crate::placement::{ObjectExtent, Placement, Rotation, Sampler};
use crate::robot::{EefPose, Panda};
use crate::sim::{Data, Model, SimResult};

/// `table_offset` (nut_assembly.py:201).
const TABLE_Z: f64 = 0.82;

/// The nuts in robosuite's order, with their class constants (`models/objects/xml_objects.py`,
/// exported in assets/scenes/manifest.json) and default y ranges (nut_assembly.py:406-421).
const NUTS: [(&str, ObjectExtent, [f64; 2]); 2] = [
    (
        "SquareNut",
        ObjectExtent {
            horizontal_radius: 0.11,
            bottom_offset: -0.05,
            top_offset: 0.01,
            init_quat: None,
        },
        [0.11, 0.225],
    ),
    (
        "RoundNut",
        ObjectExtent {
            horizontal_radius: 0.11,
            bottom_offset: -0.05,
            top_offset: 0.025,
            init_quat: None,
        },
        [-0.225, -0.11],
    ),
];
/// `nut_to_id["square"]`.
const NUT_ID: usize = 0;

#[derive(Debug, Clone)]
pub struct Square {
    bodies: [usize; 2],
    qpos: [usize; 2],
    /// peg1 (square) and peg2 (round) bodies: `on_peg` reads their `body_xpos`.
    pegs: [usize; 2],
    samplers: [Sampler; 2],
}

impl Square {
    pub fn bind(model: &Model) -> SimResult<Square> {
        let mut bodies = [0; 2];
        let mut qpos = [0; 2];
        for (i, (name, _, _)) in NUTS.iter().enumerate() {
            bodies[i] = model.body_id(&format!("{name}_main"))?;
            qpos[i] = model.jnt_qposadr(model.joint_id(&format!("{name}_joint0"))?);
        }
        let pegs = [model.body_id("peg1")?, model.body_id("peg2")?];
        let samplers = NUTS.map(|(_, _, y_range)| Sampler {
            x_range: [-0.115, -0.11],
            y_range,
            rotation: Rotation::Full,
            rotation_axis: 2,
            ensure_object_boundary_in_range: false,
            ensure_valid_placement: true,
            reference_pos: [0.0, 0.0, TABLE_Z],
            z_offset: 0.02,
        });
        Ok(Square { bodies, qpos, pegs, samplers })
    }

    /// The square nut's sampler ranges as world coordinates.
    pub fn square_nut_xy_range(&self) -> ([f64; 2], [f64; 2]) {
        let s = &self.samplers[NUT_ID];
        (s.x_range, s.y_range)
    }

    /// `on_peg(obj_pos, peg_id)` (nut_assembly.py:366-379).
    fn on_peg(&self, data: &Data, pos: [f64; 3], peg_id: usize) -> bool {
        let peg = data.body_xpos(self.pegs[peg_id]);
        (pos[0] - peg[0]).abs() < 0.03 && (pos[1] - peg[1]).abs() < 0.03 && pos[2] < TABLE_Z + 0.05
    }
}

impl Task for Square {
    fn kind(&self) -> TaskKind {
        TaskKind::Square
    }

    /// SequentialCompositeSampler: SquareNut, then RoundNut avoiding it; then
    /// `single_object_mode=2` clears the RoundNut to (10, 10, 10) (nut_assembly.py:600-616).
    fn place_objects(&self, data: &mut Data, rng: &mut StdRng) -> bool {
        let mut placed: Vec<Placement> = Vec::with_capacity(2);
        for (sampler, (_, ext, _)) in self.samplers.iter().zip(NUTS) {
            match sampler.sample(ext, &placed, rng) {
                Some(p) => placed.push(p),
                None => return false,
            }
        }
        for (i, p) in placed.iter().enumerate() {
            if i == NUT_ID {
                set_free_joint(data, self.qpos[i], p.pos, p.quat_wxyz);
            } else {
                set_free_joint(data, self.qpos[i], CLEARED_QPOS.0, CLEARED_QPOS.1);
            }
        }
        true
    }

    fn object_obs(&self, data: &Data, eef: &EefPose, obs: &mut Obs) {
        push_body_pose_obs(obs, "SquareNut", data, self.bodies[NUT_ID], eef);
    }

    fn object_keys(&self) -> Vec<String> {
        [
            "SquareNut_pos",
            "SquareNut_quat",
            "SquareNut_to_robot0_eef_pos",
            "SquareNut_to_robot0_eef_quat",
        ]
        .map(String::from)
        .to_vec()
    }

    /// nut_assembly.py:626-646: each nut against its own peg, gripper let go; with one nut in use,
    /// any nut on its peg is a success.
    fn success(&self, data: &Data, robot: &Panda) -> bool {
        (0..2).any(|i| {
            let pos = data.body_xpos(self.bodies[i]);
            self.on_peg(data, pos, i) && gripper_far(data, robot, pos)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{EnvConfig, RobosuiteEnv};

    #[test]
    fn randomised_reset_places_the_square_nut_and_parks_the_round_one() {
        let mut env = RobosuiteEnv::new(EnvConfig::new(TaskKind::Square)).unwrap();
        let sq = Square::bind(env.model()).unwrap();
        let (xr, yr) = sq.square_nut_xy_range();
        assert_eq!((xr, yr), ([-0.115, -0.11], [0.11, 0.225]));
        let mut seen = Vec::new();
        for seed in 0..20 {
            env.reset(seed).unwrap();
            let a = sq.qpos[NUT_ID];
            let q = env.data().qpos()[a..a + 7].to_vec();
            assert!(xr[0] <= q[0] && q[0] < xr[1] && yr[0] <= q[1] && q[1] < yr[1], "{q:?}");
            // z = 0.82 + 0.02 − bottom_offset; rotated about z only.
            assert_eq!(q[2], 0.82 + 0.02 + 0.05);
            assert!(q[4] == 0.0 && q[5] == 0.0 && (q[3] * q[3] + q[6] * q[6] - 1.0).abs() < 1e-12);
            let b = sq.qpos[1];
            assert_eq!(env.data().qpos()[b..b + 7], [10.0, 10.0, 10.0, 1.0, 0.0, 0.0, 0.0]);
            assert!(!env.success(), "seed {seed}");
            let state = env.state();
            env.reset(seed).unwrap();
            assert_eq!(env.state(), state, "seed {seed} not deterministic");
            seen.push(q);
        }
        seen.dedup();
        assert_eq!(seen.len(), 20);
    }
}
