//! PickPlaceCan (environments/manipulation/pick_place.py, `single_object_mode=2`, object "can"):
//! move the can from bin 1 into its quarter of bin 2.

use rand::rngs::StdRng;

use super::{set_free_joint, Task, TaskKind};
use crate::math;
use crate::obs::Obs;
use crate::placement::{ObjectExtent, Placement, Rotation, Sampler};
use crate::robot::{EefPose, Panda};
use crate::sim::{Data, Model, SimResult};

/// `bin1_pos`, `bin2_pos` (pick_place.py:174-175) and the bins arena's `table_full_size`
/// (= `bin_size`, 0.39 × 0.49 × 0.82).
const BIN1_POS: [f64; 3] = [0.1, -0.25, 0.8];
const BIN2_POS: [f64; 3] = [0.1, 0.28, 0.8];
const BIN_SIZE: [f64; 3] = [0.39, 0.49, 0.82];

/// The four PickPlace objects in robosuite's order (`self.objects`, pick_place.py:492-500); the
/// object index is also its target bin quarter. Extents are the objects' class constants
/// (`models/objects/xml_objects.py`; exported in assets/scenes/manifest.json).
const OBJECTS: [(&str, ObjectExtent); 4] = [
    ("Milk", extent(0.025, -0.085, 0.075)),
    ("Bread", extent(0.03, -0.045, 0.03)),
    ("Cereal", extent(0.04, -0.1, 0.03)),
    ("Can", extent(0.025, -0.06, 0.04)),
];
/// `object_to_id["can"]`: the object kept by `single_object_mode=2`.
const OBJECT_ID: usize = 3;

const fn extent(horizontal_radius: f64, bottom_offset: f64, top_offset: f64) -> ObjectExtent {
    ObjectExtent { horizontal_radius, bottom_offset, top_offset, init_quat: None }
}

/// `clear_objects` (environments/base.py:477-488): qpos of an object moved out of the scene.
pub(crate) const CLEARED_QPOS: ([f64; 3], [f64; 4]) = ([10.0, 10.0, 10.0], [1.0, 0.0, 0.0, 0.0]);

#[derive(Debug, Clone)]
pub struct Can {
    /// Root bodies and free-joint qpos addresses of Milk, Bread, Cereal, Can.
    bodies: [usize; 4],
    qpos: [usize; 4],
    sampler: Sampler,
}

impl Can {
    pub fn bind(model: &Model) -> SimResult<Can> {
        let mut bodies = [0; 4];
        let mut qpos = [0; 4];
        for (i, (name, _)) in OBJECTS.iter().enumerate() {
            bodies[i] = model.body_id(&format!("{name}_main"))?;
            qpos[i] = model.jnt_qposadr(model.joint_id(&format!("{name}_joint0"))?);
        }
        // "CollisionObjectSampler" (pick_place.py:414-438): anywhere in bin 1 with 5 cm margin.
        let bin_x_half = BIN_SIZE[0] / 2.0 - 0.05;
        let bin_y_half = BIN_SIZE[1] / 2.0 - 0.05;
        let sampler = Sampler {
            x_range: [-bin_x_half, bin_x_half],
            y_range: [-bin_y_half, bin_y_half],
            rotation: Rotation::Full,
            rotation_axis: 2,
            ensure_object_boundary_in_range: true,
            ensure_valid_placement: true,
            reference_pos: BIN1_POS,
            z_offset: 0.0,
        };
        Ok(Can { bodies, qpos, sampler })
    }

    /// The sampler's x/y ranges after shrinking by the can's radius, as world coordinates.
    pub fn can_xy_range(&self) -> ([f64; 2], [f64; 2]) {
        let r = OBJECTS[OBJECT_ID].1.horizontal_radius;
        let s = &self.sampler;
        (
            [s.x_range[0] + r + BIN1_POS[0], s.x_range[1] - r + BIN1_POS[0]],
            [s.y_range[0] + r + BIN1_POS[1], s.y_range[1] - r + BIN1_POS[1]],
        )
    }
}

/// `not_in_bin(obj_pos, bin_id)` negated (pick_place.py:393-412): inside quarter `bin_id` of bin 2.
fn in_bin(pos: [f64; 3], bin_id: usize) -> bool {
    let mut bin_x_low = BIN2_POS[0];
    let mut bin_y_low = BIN2_POS[1];
    if bin_id == 0 || bin_id == 2 {
        bin_x_low -= BIN_SIZE[0] / 2.0;
    }
    if bin_id < 2 {
        bin_y_low -= BIN_SIZE[1] / 2.0;
    }
    let bin_x_high = bin_x_low + BIN_SIZE[0] / 2.0;
    let bin_y_high = bin_y_low + BIN_SIZE[1] / 2.0;
    bin_x_low < pos[0]
        && pos[0] < bin_x_high
        && bin_y_low < pos[1]
        && pos[1] < bin_y_high
        && BIN2_POS[2] < pos[2]
        && pos[2] < BIN2_POS[2] + 0.1
}

/// The four object observables robosuite creates per object (pick_place.py:636-669, identical in
/// nut_assembly.py): body position, body quaternion (xyzw, double), and the object pose in the
/// gripper frame built from `robot0_eef_pos` / `robot0_eef_quat` (position double, quat float32).
pub(crate) fn push_body_pose_obs(
    obs: &mut Obs,
    name: &str,
    data: &Data,
    body: usize,
    eef: &EefPose,
) {
    let pos = data.body_xpos(body);
    let quat = math::wxyz_to_xyzw(data.body_xquat(body));
    let (rel_pos, rel_quat) = math::obj_to_eef_pose(pos, quat, eef.pos, eef.quat);
    obs.push(format!("{name}_pos"), pos.to_vec());
    obs.push(format!("{name}_quat"), quat.to_vec());
    obs.push(format!("{name}_to_robot0_eef_pos"), rel_pos.to_vec());
    obs.push(format!("{name}_to_robot0_eef_quat"), rel_quat.to_vec());
}

/// `r_reach = 1 - tanh(10 d) < 0.6` with `d` the grip-site distance: the gripper has let go.
pub(crate) fn gripper_far(data: &Data, robot: &Panda, pos: [f64; 3]) -> bool {
    let dist = math::norm(math::sub(data.site_xpos(robot.ids.grip_site), pos));
    1.0 - (10.0 * dist).tanh() < 0.6
}

impl Task for Can {
    fn kind(&self) -> TaskKind {
        TaskKind::Can
    }

    /// One sampler for Milk, Bread, Cereal and Can in that order, each avoiding those placed
    /// before it; then `single_object_mode=2` clears the three unused objects to (10, 10, 10)
    /// (pick_place.py:699-724). The visual target objects robosuite places by `model.body_pos`
    /// carry no physics and no observable (their positions are fixed anyway), so they are left
    /// where the scene has them.
    fn place_objects(&self, data: &mut Data, rng: &mut StdRng) -> bool {
        let mut placed: Vec<Placement> = Vec::with_capacity(4);
        for (_, ext) in OBJECTS {
            match self.sampler.sample(ext, &placed, rng) {
                Some(p) => placed.push(p),
                None => return false,
            }
        }
        for (i, p) in placed.iter().enumerate() {
            set_free_joint(data, self.qpos[i], p.pos, p.quat_wxyz);
        }
        for i in 0..4 {
            if i != OBJECT_ID {
                set_free_joint(data, self.qpos[i], CLEARED_QPOS.0, CLEARED_QPOS.1);
            }
        }
        true
    }

    fn object_obs(&self, data: &Data, eef: &EefPose, obs: &mut Obs) {
        push_body_pose_obs(obs, "Can", data, self.bodies[OBJECT_ID], eef);
    }

    fn object_keys(&self) -> Vec<String> {
        ["Can_pos", "Can_quat", "Can_to_robot0_eef_pos", "Can_to_robot0_eef_quat"]
            .map(String::from)
            .to_vec()
    }

    /// pick_place.py:734-755: every object is tested against its own bin quarter (the cleared
    /// ones never are in it); with one object in use, success is any object in its bin with the
    /// gripper more than ~4.2 cm away.
    fn success(&self, data: &Data, robot: &Panda) -> bool {
        (0..4).any(|i| {
            let pos = data.body_xpos(self.bodies[i]);
            in_bin(pos, i) && gripper_far(data, robot, pos)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bin_quarters_follow_robosuite() {
        // Quarter 3 is x ∈ (0.1, 0.295), y ∈ (0.28, 0.525), z ∈ (0.8, 0.9).
        assert!(in_bin([0.2, 0.4, 0.85], 3));
        assert!(!in_bin([0.05, 0.4, 0.85], 3));
        assert!(in_bin([0.05, 0.4, 0.85], 2));
        assert!(in_bin([0.2, 0.2, 0.85], 1));
        assert!(in_bin([0.05, 0.2, 0.85], 0));
        assert!(!in_bin([0.2, 0.4, 0.95], 3));
        assert!(!in_bin([10.0, 10.0, 10.0], 0));
    }

    #[test]
    fn randomised_reset_places_the_can_in_bin1_and_parks_the_rest() {
        use crate::env::{EnvConfig, RobosuiteEnv};
        let mut env = RobosuiteEnv::new(EnvConfig::new(TaskKind::Can)).unwrap();
        let can = Can::bind(env.model()).unwrap();
        let (xr, yr) = can.can_xy_range();
        // x ∈ 0.1 ± (0.145 − 0.025), y ∈ −0.25 ± (0.195 − 0.025)
        assert!((xr[0] + 0.02).abs() < 1e-12 && (xr[1] - 0.22).abs() < 1e-12, "{xr:?}");
        assert!((yr[0] + 0.42).abs() < 1e-12 && (yr[1] + 0.08).abs() < 1e-12, "{yr:?}");
        let mut seen = Vec::new();
        for seed in 0..20 {
            env.reset(seed).unwrap();
            let q = env.data().qpos()[can.qpos[OBJECT_ID]..can.qpos[OBJECT_ID] + 7].to_vec();
            assert!(xr[0] <= q[0] && q[0] < xr[1] && yr[0] <= q[1] && q[1] < yr[1], "{q:?}");
            // Resting on the bin floor: z = 0.8 + 0 − bottom_offset; rotated about z only.
            assert_eq!(q[2], 0.8 + 0.06);
            assert!(q[4] == 0.0 && q[5] == 0.0 && (q[3] * q[3] + q[6] * q[6] - 1.0).abs() < 1e-12);
            for i in 0..3 {
                let parked = &env.data().qpos()[can.qpos[i]..can.qpos[i] + 7];
                assert_eq!(parked, [10.0, 10.0, 10.0, 1.0, 0.0, 0.0, 0.0]);
            }
            assert!(!env.success(), "seed {seed}");
            let state = env.state();
            env.reset(seed).unwrap();
            assert_eq!(env.state(), state, "seed {seed} not deterministic");
            seen.push(q);
        }
        seen.dedup();
        assert_eq!(seen.len(), 20);
    }

    #[test]
    fn sequential_placement_keeps_the_four_objects_apart() {
        use rand::SeedableRng;
        let env = crate::env::RobosuiteEnv::new(crate::env::EnvConfig::new(TaskKind::Can)).unwrap();
        let can = Can::bind(env.model()).unwrap();
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..200 {
            let mut placed: Vec<Placement> = Vec::new();
            for (_, ext) in OBJECTS {
                placed.push(can.sampler.sample(ext, &placed, &mut rng).unwrap());
            }
            for (i, a) in placed.iter().enumerate() {
                for b in &placed[..i] {
                    let d = ((a.pos[0] - b.pos[0]).powi(2) + (a.pos[1] - b.pos[1]).powi(2)).sqrt();
                    assert!(d > a.extent.horizontal_radius + b.extent.horizontal_radius);
                }
            }
        }
    }
}
