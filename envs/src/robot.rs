//! The Panda arm with its parallel-jaw gripper, as robosuite 1.4.1 drives it: `OSC_POSE` on the
//! 7 arm joints and the Panda gripper's per-substep ramp on the two finger servos.

use crate::math::{self, Mat3, Vec3};
use crate::osc::{Osc, OscConfig};
use crate::sim::{Data, Model, SimResult};

/// `models/robots/manipulators/panda_robot.py:34-35`: [0, π/16, 0, −π/2−π/3, 0, π−0.2, π/4].
pub const PANDA_INIT_QPOS: [f64; 7] = [
    0.0,
    std::f64::consts::PI / 16.0,
    0.0,
    -std::f64::consts::FRAC_PI_2 - std::f64::consts::FRAC_PI_3,
    0.0,
    std::f64::consts::PI - 0.2,
    std::f64::consts::FRAC_PI_4,
];
/// Finger joints at a noisy reset (`panda_gripper.py:24-26`).
pub const GRIPPER_INIT_QPOS: [f64; 2] = [0.020833, -0.020833];
/// Change of the gripper command per physics substep (`panda_gripper.py:38-66`).
pub const GRIPPER_SPEED: f64 = 0.01;

/// Model indices of the robot's joints, actuators, sites and bodies.
#[derive(Debug, Clone)]
pub struct PandaIds {
    pub arm_qpos: [usize; 7],
    pub arm_dof: [usize; 7],
    pub arm_act: [usize; 7],
    pub finger_qpos: [usize; 2],
    pub finger_dof: [usize; 2],
    pub finger_act: [usize; 2],
    /// `gripper0_grip_site`: the controlled frame and `robot0_eef_pos`.
    pub grip_site: usize,
    /// `robot0_right_hand`: its body quaternion is `robot0_eef_quat`.
    pub hand_body: usize,
    pub torque_lo: [f64; 7],
    pub torque_hi: [f64; 7],
    finger_ctrlrange: [[f64; 2]; 2],
}

impl PandaIds {
    pub fn bind(model: &Model) -> SimResult<PandaIds> {
        let mut ids = PandaIds {
            arm_qpos: [0; 7],
            arm_dof: [0; 7],
            arm_act: [0; 7],
            finger_qpos: [0; 2],
            finger_dof: [0; 2],
            finger_act: [0; 2],
            grip_site: model.site_id("gripper0_grip_site")?,
            hand_body: model.body_id("robot0_right_hand")?,
            torque_lo: [0.0; 7],
            torque_hi: [0.0; 7],
            finger_ctrlrange: [[0.0; 2]; 2],
        };
        for i in 0..7 {
            let j = model.joint_id(&format!("robot0_joint{}", i + 1))?;
            ids.arm_qpos[i] = model.jnt_qposadr(j);
            ids.arm_dof[i] = model.jnt_dofadr(j);
            let a = model.actuator_id(&format!("robot0_torq_j{}", i + 1))?;
            ids.arm_act[i] = a;
            // robots/single_arm.py:130 — torque limits are the actuators' ctrlrange.
            [ids.torque_lo[i], ids.torque_hi[i]] = model.actuator_ctrlrange(a);
        }
        for i in 0..2 {
            let j = model.joint_id(&format!("gripper0_finger_joint{}", i + 1))?;
            ids.finger_qpos[i] = model.jnt_qposadr(j);
            ids.finger_dof[i] = model.jnt_dofadr(j);
            let a = model.actuator_id(&format!("gripper0_gripper_finger_joint{}", i + 1))?;
            ids.finger_act[i] = a;
            ids.finger_ctrlrange[i] = model.actuator_ctrlrange(a);
        }
        Ok(ids)
    }
}

/// End-effector pose as robosuite's observations define it.
#[derive(Debug, Clone, Copy)]
pub struct EefPose {
    /// Grip-site position (`robot0_eef_pos`).
    pub pos: Vec3,
    /// Hand *body* orientation, xyzw (`robot0_eef_quat`); not the grip-site frame.
    pub quat: math::Quat,
}

/// A Panda with its controller and gripper state for one episode.
#[derive(Debug, Clone)]
pub struct Panda {
    pub ids: PandaIds,
    pub osc: Osc,
    /// The Panda gripper's `current_action`, ramped toward ±1 by the sign of the command.
    gripper: [f64; 2],
}

impl Panda {
    /// Builds the controller the way `robot.reset()` does: from a snapshot with the arm at
    /// `arm_qpos`, the fingers and every other joint at `qpos0`, and zero velocity. The snapshot
    /// becomes the nullspace target and the stale state of the first update. `data`'s previous
    /// state is overwritten; callers set the real episode state afterwards.
    pub fn build(
        ids: PandaIds,
        cfg: OscConfig,
        data: &mut Data,
        arm_qpos: [f64; 7],
    ) -> SimResult<Panda> {
        data.reset();
        for (i, &a) in ids.arm_qpos.iter().enumerate() {
            data.qpos_mut()[a] = arm_qpos[i];
        }
        data.forward()?;
        let osc = Osc::new(cfg, data, ids.grip_site, ids.arm_qpos, ids.arm_dof)?;
        Ok(Panda { ids, osc, gripper: [0.0; 2] })
    }

    /// One substep of `robot.control(action, policy_step)` (single_arm.py:235-265): goal on the
    /// policy step, torques every substep, clipped to the actuator ranges, then the gripper ramp.
    pub fn control(&mut self, data: &mut Data, action: &[f64], policy_step: bool) -> SimResult<()> {
        if policy_step {
            self.osc.set_goal(data, &action[..6])?;
        }
        let tau = self.osc.torques(data)?;
        let g = action[6];
        let sign = if g > 0.0 {
            1.0
        } else if g < 0.0 {
            -1.0
        } else {
            0.0
        };
        self.gripper[0] = (self.gripper[0] - GRIPPER_SPEED * sign).clamp(-1.0, 1.0);
        self.gripper[1] = (self.gripper[1] + GRIPPER_SPEED * sign).clamp(-1.0, 1.0);
        let ctrl = data.ctrl_mut();
        for i in 0..2 {
            let [lo, hi] = self.ids.finger_ctrlrange[i];
            ctrl[self.ids.finger_act[i]] = 0.5 * (hi + lo) + 0.5 * (hi - lo) * self.gripper[i];
        }
        for i in 0..7 {
            ctrl[self.ids.arm_act[i]] = tau[i].clamp(self.ids.torque_lo[i], self.ids.torque_hi[i]);
        }
        Ok(())
    }

    pub fn eef(&self, data: &Data) -> EefPose {
        EefPose {
            pos: data.site_xpos(self.ids.grip_site),
            quat: math::wxyz_to_xyzw(data.body_xquat(self.ids.hand_body)),
        }
    }

    /// Grip-site orientation (the controlled frame).
    pub fn eef_site_mat(&self, data: &Data) -> Mat3 {
        data.site_xmat(self.ids.grip_site)
    }

    /// The 7 proprioceptive keys in robosuite 1.4.1 order (robots/single_arm.py:290-350).
    pub fn proprio(&self, data: &Data) -> [(&'static str, Vec<f64>); 7] {
        let q: Vec<f64> = self.ids.arm_qpos.iter().map(|&i| data.qpos()[i]).collect();
        let eef = self.eef(data);
        [
            ("robot0_joint_pos_cos", q.iter().map(|x| x.cos()).collect()),
            ("robot0_joint_pos_sin", q.iter().map(|x| x.sin()).collect()),
            ("robot0_joint_vel", self.ids.arm_dof.iter().map(|&i| data.qvel()[i]).collect()),
            ("robot0_eef_pos", eef.pos.to_vec()),
            ("robot0_eef_quat", eef.quat.to_vec()),
            ("robot0_gripper_qpos", self.ids.finger_qpos.iter().map(|&i| data.qpos()[i]).collect()),
            ("robot0_gripper_qvel", self.ids.finger_dof.iter().map(|&i| data.qvel()[i]).collect()),
        ]
    }
}
