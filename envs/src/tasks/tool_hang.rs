//! ToolHang (environments/manipulation/tool_hang.py): insert the hook frame into the stand, then
//! hang the ratcheting wrench on the hook.

use rand::rngs::StdRng;

use super::{set_free_joint, Task, TaskKind};
use crate::math::{self, Vec3};
use crate::obs::Obs;
use crate::placement::{ObjectExtent, Rotation, Sampler};
use crate::robot::{EefPose, Panda};
use crate::sim::{Data, Model, SimResult};

/// `table_offset` (tool_hang.py).
const TABLE_Z: f64 = 0.8;
/// `frame_args["frame_thickness"]`, `tool_args["inner_radius_1"]`, `tool_args["ngeoms"]`.
const FRAME_THICKNESS: f64 = 0.0075;
const INNER_RADIUS_1: f64 = 0.0105;
const NGEOMS: usize = 8;

/// (object, root body, free joint, extent, x range, y range, rotation range, rotation axis,
/// z offset) for stand, frame and tool, as `_get_placement_initializer` (tool_hang.py:341-384)
/// computes them from the 0.8 × 0.8 table; the literals are robosuite's doubles
/// (assets/scenes/manifest.json). Neither sampler checks for overlaps.
struct Spec {
    body: &'static str,
    joint: &'static str,
    extent: ObjectExtent,
    x_range: [f64; 2],
    y_range: [f64; 2],
    rotation: [f64; 2],
    axis: usize,
    z_offset: f64,
}

const SPECS: [Spec; 3] = [
    // StandWithMount: init_quat is the integer identity, so quat_multiply only casts to float32.
    Spec {
        body: "stand_root",
        joint: "stand_joint0",
        extent: ObjectExtent {
            horizontal_radius: 0.09219544457292887,
            bottom_offset: -0.08,
            top_offset: 0.08,
            init_quat: Some([0.0, 0.0, 0.0, 1.0]),
        },
        x_range: [-0.08000000000000002, -0.08000000000000002],
        y_range: [0.0, 0.0],
        rotation: [0.0, 0.0],
        axis: 2,
        z_offset: 0.001,
    },
    // HookFrame, lying on its side: init_quat (xyzw, float32) (-0.5, -0.5, 0.5, 0.5), rotated about y.
    Spec {
        body: "frame_root",
        joint: "frame_joint0",
        extent: ObjectExtent {
            horizontal_radius: 0.04764779638136479,
            bottom_offset: -0.14079999999999998,
            top_offset: 0.14079999999999998,
            init_quat: Some([-0.5, -0.5, 0.5, 0.5]),
        },
        x_range: [-0.06000000000000001, -0.020000000000000007],
        y_range: [-0.26, -0.22],
        rotation: [-1.2217304763960308, -0.8726646259971649],
        axis: 1,
        // (thickness − height)/2 + 0.001 + base_thickness/2 + grip_size[1] − (tip_size[0] + 2 tip_size[3])
        z_offset: -0.09929999999999999,
    },
    // RatchetingWrenchObject: no init_quat.
    Spec {
        body: "tool_root",
        joint: "tool_joint0",
        extent: ObjectExtent {
            horizontal_radius: 0.11409380577303999,
            bottom_offset: -0.04,
            top_offset: 0.04,
            init_quat: None,
        },
        x_range: [0.020000000000000007, 0.06000000000000001],
        y_range: [-0.22, -0.18000000000000002],
        rotation: [-2.0943951023931953, -1.7453292519943295],
        axis: 2,
        z_offset: 0.001,
    },
];

/// The wrench's `contact_geoms` (both hole rings, handle, grip).
const TOOL_CONTACT_GEOMS: [&str; 18] = [
    "tool_hole1_hc_0",
    "tool_hole1_hc_1",
    "tool_hole1_hc_2",
    "tool_hole1_hc_3",
    "tool_hole1_hc_4",
    "tool_hole1_hc_5",
    "tool_hole1_hc_6",
    "tool_hole1_hc_7",
    "tool_hole2_hc_0",
    "tool_hole2_hc_1",
    "tool_hole2_hc_2",
    "tool_hole2_hc_3",
    "tool_hole2_hc_4",
    "tool_hole2_hc_5",
    "tool_hole2_hc_6",
    "tool_hole2_hc_7",
    "tool_handle_g0",
    "tool_grip_g0",
];

/// x range, y range, rotation range, rotation axis (0, 1, 2 = x, y, z).
pub type PlacementRange = ([f64; 2], [f64; 2], [f64; 2], usize);

#[derive(Debug, Clone)]
pub struct ToolHang {
    qpos: [usize; 3],
    samplers: [Sampler; 3],
    extents: [ObjectExtent; 3],
    tool_body: usize,
    stand_base: usize,
    stand_walls: [usize; 4],
    stand_mount_site: usize,
    frame_hang_site: usize,
    frame_mount_site: usize,
    frame_intersection_site: usize,
    frame_tip_site: usize,
    frame_hook_geom: usize,
    tool_hole1_center: usize,
    tool_hole1: [usize; NGEOMS],
    tool_geoms: Vec<usize>,
    fingerpads: [usize; 2],
}

impl ToolHang {
    pub fn bind(model: &Model) -> SimResult<ToolHang> {
        let mut qpos = [0; 3];
        for (i, s) in SPECS.iter().enumerate() {
            qpos[i] = model.jnt_qposadr(model.joint_id(s.joint)?);
        }
        let samplers = SPECS.each_ref().map(|s| Sampler {
            x_range: s.x_range,
            y_range: s.y_range,
            rotation: Rotation::Range(s.rotation[0], s.rotation[1]),
            rotation_axis: s.axis,
            ensure_object_boundary_in_range: false,
            ensure_valid_placement: false,
            reference_pos: [0.0, 0.0, TABLE_Z],
            z_offset: s.z_offset,
        });
        let mut stand_walls = [0; 4];
        for (i, w) in stand_walls.iter_mut().enumerate() {
            *w = model.geom_id(&format!("stand_wall{i}"))?;
        }
        let mut tool_hole1 = [0; NGEOMS];
        for (i, g) in tool_hole1.iter_mut().enumerate() {
            *g = model.geom_id(&format!("tool_hole1_hc_{i}"))?;
        }
        let tool_geoms =
            TOOL_CONTACT_GEOMS.iter().map(|g| model.geom_id(g)).collect::<SimResult<Vec<_>>>()?;
        Ok(ToolHang {
            qpos,
            samplers,
            extents: SPECS.each_ref().map(|s| s.extent),
            tool_body: model.body_id(SPECS[2].body)?,
            stand_base: model.geom_id("stand_base")?,
            stand_walls,
            stand_mount_site: model.site_id("stand_mount_site")?,
            frame_hang_site: model.site_id("frame_hang_site")?,
            frame_mount_site: model.site_id("frame_mount_site")?,
            frame_intersection_site: model.site_id("frame_intersection_site")?,
            frame_tip_site: model.site_id("frame_tip_site")?,
            frame_hook_geom: model.geom_id("frame_horizontal_frame")?,
            tool_hole1_center: model.site_id("tool_hole1_center")?,
            tool_hole1,
            tool_geoms,
            fingerpads: [
                model.geom_id("gripper0_finger1_pad_collision")?,
                model.geom_id("gripper0_finger2_pad_collision")?,
            ],
        })
    }

    /// Per object (stand, frame, tool): the sampler's world x and y ranges, rotation range and
    /// rotation axis.
    pub fn placement_ranges(&self) -> [PlacementRange; 3] {
        std::array::from_fn(|i| {
            let s = &self.samplers[i];
            let Rotation::Range(lo, hi) = s.rotation else { unreachable!() };
            (s.x_range, s.y_range, [lo, hi], s.rotation_axis)
        })
    }

    /// `_check_frame_assembled` (tool_hang.py:604-657).
    pub fn frame_assembled(&self, data: &Data) -> bool {
        let base_pos = data.geom_xpos(self.stand_base);
        // (1) the stand's shaft within 10° of vertical.
        let shaft = unit(math::sub(data.site_xpos(self.stand_mount_site), base_pos));
        let base_shaft_is_vertical = shaft[2].acos().abs() < std::f64::consts::PI / 18.0;
        // (2) the frame's tip near the stand base.
        let bottom_hook_pos = data.site_xpos(self.frame_tip_site);
        let bottom_is_close_enough = math::norm(math::sub(bottom_hook_pos, base_pos)) < 0.05;
        // (3) the hook rod between opposite stand walls.
        let hook_endpoint = data.site_xpos(self.frame_mount_site);
        let hook_vec = unit(math::sub(data.site_xpos(self.frame_intersection_site), hook_endpoint));
        let g: [Vec3; 4] = self.stand_walls.map(|w| math::sub(data.geom_xpos(w), hook_endpoint));
        let opposite =
            |a: Vec3, b: Vec3| math::dot(math::cross(a, hook_vec), math::cross(b, hook_vec)) < 0.0;
        let rod_is_between_stand_walls = opposite(g[0], g[2]) && opposite(g[1], g[3]);
        base_shaft_is_vertical && (bottom_is_close_enough && rod_is_between_stand_walls)
    }

    /// `_check_tool_on_frame` (tool_hang.py:659-736).
    pub fn tool_on_frame(&self, data: &Data) -> bool {
        // (1) no fingerpad touches the tool.
        let robot_and_tool_contact =
            self.fingerpads.iter().any(|&pad| contact_between(data, &[pad], &self.tool_geoms));
        // (2) a geom of tool hole 1 touches the hook.
        let frame_and_tool_hole_contact =
            contact_between(data, &self.tool_hole1, &[self.frame_hook_geom]);
        // (3) the hole centre close to the hook line.
        let hook_endpoint = data.site_xpos(self.frame_hang_site);
        let hook = math::sub(data.site_xpos(self.frame_intersection_site), hook_endpoint);
        let frame_hook_length = math::norm(hook);
        let hook_vec = hook.map(|x| x / frame_hook_length);
        let tool_hole_vec = math::sub(data.site_xpos(self.tool_hole1_center), hook_endpoint);
        let tool_hole_dot = math::dot(tool_hole_vec, hook_vec);
        let proj = hook_vec.map(|x| tool_hole_dot * x);
        let dist_to_frame_hook_line = math::norm(math::sub(tool_hole_vec, proj));
        let tool_hole_is_close_enough =
            dist_to_frame_hook_line < INNER_RADIUS_1 - FRAME_THICKNESS / 2.0;
        // (4) opposite hole geoms 0 and ngeoms/2 on opposite sides of the hook line.
        let g1 = math::sub(data.geom_xpos(self.tool_hole1[0]), hook_endpoint);
        let g2 = math::sub(data.geom_xpos(self.tool_hole1[NGEOMS / 2]), hook_endpoint);
        let tool_is_between_hook =
            math::dot(math::cross(g1, hook_vec), math::cross(g2, hook_vec)) < 0.0;
        // (5) inserted between 5 % and 100 % along the hook.
        let along = tool_hole_dot / frame_hook_length;
        let tool_is_inserted_far_enough = along > 0.05 && along < 1.0;
        !robot_and_tool_contact
            && frame_and_tool_hole_contact
            && tool_hole_is_close_enough
            && tool_is_between_hook
            && tool_is_inserted_far_enough
    }

    /// The pose observables of one queried frame: `T.mat2quat` of its xmat (float32).
    fn push_pose_obs(obs: &mut Obs, name: &str, pos: Vec3, mat: &math::Mat3, eef: &EefPose) {
        let quat = math::mat2quat_f32(mat);
        let (rel_pos, rel_quat) = math::obj_to_eef_pose(pos, quat, eef.pos, eef.quat);
        obs.push(format!("{name}_pos"), pos.to_vec());
        obs.push(format!("{name}_quat"), quat.to_vec());
        obs.push(format!("{name}_to_robot0_eef_pos"), rel_pos.to_vec());
        obs.push(format!("{name}_to_robot0_eef_quat"), rel_quat.to_vec());
    }
}

fn unit(v: Vec3) -> Vec3 {
    let n = math::norm(v);
    v.map(|x| x / n)
}

/// `check_contact(sim, geoms_1, geoms_2)` (utils/sim_utils.py:8-40): any active contact between
/// the two geom sets, in either order.
fn contact_between(data: &Data, g1: &[usize], g2: &[usize]) -> bool {
    data.contacts().any(|c| {
        (g1.contains(&c.geom1) && g2.contains(&c.geom2))
            || (g2.contains(&c.geom1) && g1.contains(&c.geom2))
    })
}

impl Task for ToolHang {
    fn kind(&self) -> TaskKind {
        TaskKind::ToolHang
    }

    fn place_objects(&self, data: &mut Data, rng: &mut StdRng) -> bool {
        for i in 0..3 {
            match self.samplers[i].sample(self.extents[i], &[], rng) {
                Some(p) => set_free_joint(data, self.qpos[i], p.pos, p.quat_wxyz),
                None => return false,
            }
        }
        true
    }

    /// tool_hang.py:432-562: base = geom `stand_base`, frame = site `frame_intersection_site`,
    /// tool = body `tool_root`; then the two boolean checks, evaluated at sampling time.
    fn object_obs(&self, data: &Data, eef: &EefPose, obs: &mut Obs) {
        let base = self.stand_base;
        Self::push_pose_obs(obs, "base", data.geom_xpos(base), &data.geom_xmat(base), eef);
        let frame = self.frame_intersection_site;
        Self::push_pose_obs(obs, "frame", data.site_xpos(frame), &data.site_xmat(frame), eef);
        let tool = self.tool_body;
        Self::push_pose_obs(obs, "tool", data.body_xpos(tool), &data.body_xmat(tool), eef);
        obs.push("frame_is_assembled", vec![if self.frame_assembled(data) { 1.0 } else { 0.0 }]);
        obs.push("tool_on_frame", vec![if self.tool_on_frame(data) { 1.0 } else { 0.0 }]);
    }

    fn object_keys(&self) -> Vec<String> {
        let mut keys = Vec::new();
        for o in ["base", "frame", "tool"] {
            for k in ["pos", "quat", "to_robot0_eef_pos", "to_robot0_eef_quat"] {
                keys.push(format!("{o}_{k}"));
            }
        }
        keys.push("frame_is_assembled".into());
        keys.push("tool_on_frame".into());
        keys
    }

    fn success(&self, data: &Data, _robot: &Panda) -> bool {
        self.frame_assembled(data) && self.tool_on_frame(data)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{EnvConfig, RobosuiteEnv};
    use crate::placement::quat_multiply_f32;

    /// The sampler's angle behind a placed quaternion `q = quat_multiply(rot(a), init)` (the
    /// product is linear in (cos a/2, sin a/2)), and the reconstruction error.
    fn recover_angle(q: [f64; 4], axis: usize, init: Option<[f64; 4]>) -> (f64, f64) {
        let mut e1 = [0.0; 4];
        e1[1 + axis] = 1.0;
        let (a, b) = match init {
            Some(i) => (quat_multiply_f32([1.0, 0.0, 0.0, 0.0], i), quat_multiply_f32(e1, i)),
            None => ([1.0, 0.0, 0.0, 0.0], e1),
        };
        let dot = |x: [f64; 4], y: [f64; 4]| (0..4).map(|k| x[k] * y[k]).sum::<f64>();
        let (c, s) = (dot(q, a) / dot(a, a), dot(q, b) / dot(b, b));
        let err = (0..4).map(|k| (c * a[k] + s * b[k] - q[k]).abs()).fold(0.0, f64::max);
        (2.0 * s.atan2(c), err)
    }

    #[test]
    fn randomised_reset_places_stand_frame_and_tool_in_their_ranges() {
        let mut env = RobosuiteEnv::new(EnvConfig::new(TaskKind::ToolHang)).unwrap();
        let th = ToolHang::bind(env.model()).unwrap();
        let ranges = th.placement_ranges();
        let mut seen = Vec::new();
        for seed in 0..20 {
            env.reset(seed).unwrap();
            for (i, spec) in SPECS.iter().enumerate() {
                let a = th.qpos[i];
                let q = env.data().qpos()[a..a + 7].to_vec();
                let (xr, yr, rot, axis) = ranges[i];
                let inside = |v: f64, r: [f64; 2]| r[0] <= v && (v < r[1] || r[0] == r[1]);
                assert!(inside(q[0], xr) && inside(q[1], yr), "{} {q:?}", spec.body);
                assert_eq!(q[2], spec.z_offset + TABLE_Z - spec.extent.bottom_offset);
                let (angle, err) =
                    recover_angle([q[3], q[4], q[5], q[6]], axis, spec.extent.init_quat);
                // (quat_multiply's float32 result, renormalised by MuJoCo 2.2.2's mj_forward.)
                assert!(err < 1e-6, "{} quat {q:?} is not a rotation about axis {axis}", spec.body);
                assert!(
                    rot[0] - 1e-6 <= angle && angle <= rot[1] + 1e-6,
                    "{} angle {angle}",
                    spec.body
                );
            }
            assert!(!env.success(), "seed {seed}");
            assert!(!th.frame_assembled(env.data()) && !th.tool_on_frame(env.data()));
            let state = env.state();
            env.reset(seed).unwrap();
            assert_eq!(env.state(), state, "seed {seed} not deterministic");
            seen.push(state);
        }
        seen.dedup();
        assert_eq!(seen.len(), 20);
    }
}
