//! Can (PickPlaceCan) expert: move the can from bin 1 into its quarter of bin 2.
//!
//! Strategy: turn the gripper straight down (the can is a cylinder, so any grasp yaw works; the
//! operators differ in which they take), hover above the can, descend to grasp it a little above
//! its centre, close, lift until the can's bottom clears the bin walls, carry it over the
//! target quarter of bin 2 (x ∈ (0.1, 0.295), y ∈ (0.28, 0.525)), lower it, open, and back off
//! upward (success needs the gripper > 4.2 cm from the can). A grasp that is lost on the way
//! (can no longer between the fingers) sends the expert back to re-grasp the can where it lies.
//!
//! The quarter's far half is at the edge of the Panda's reach with a vertical gripper, so every
//! operator aims at the region next to the dividers (x ≈ 0.14–0.17, y ≈ 0.33–0.38).
//!
//! * `Ph`: keeps the wrist yaw, 4–5 cm hover, carries the can 5–7 cm above the walls on a
//!   diagonal arc, lowers it to 2–3 cm above the bin floor near (0.155, 0.345) and opens.
//! * `Mh(Better)`: full speed, low hover, carries just over the walls, drops from 4–6 cm up
//!   on the near (low-y) side of that region.
//! * `Mh(Okay)`: grasps with the wrist turned ±90° (fingers along x), higher hover, lifts
//!   straight up to the carry height before moving across (L-shaped path), aims at the far
//!   (high-y) side and pauses over the target before releasing.
//! * `Mh(Worse)`: noisy, random grasp yaw within ±45°, a deliberate miss (closing beside the
//!   can, then re-grasping) half of the time, overshoots the target in y and comes back,
//!   hesitates before releasing; often too slow for the 200-step horizon.

use rand::rngs::StdRng;

use super::grasp::{self, GraspTol};
use super::*;
use crate::math::Vec3;

/// Top of the bin walls.
const WALL_TOP: f64 = 0.90;
/// Quarter 3 of bin 2 (the can's target), y range; x ∈ (0.1, 0.295).
const TARGET_Y: [f64; 2] = [0.28, 0.525];
/// Grip site above the can's body origin when grasped.
const GRASP_DZ: f64 = 0.012;
/// The grasp phases' thresholds.
const TOL: GraspTol = GraspTol {
    hover_xy: 0.01,
    hover_z: 0.02,
    settle: 0.006,
    rot: 0.15,
    grasp_z: 0.008,
    grasp_xy: 0.008,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Approach,
    Descend,
    Close,
    Lift,
    Carry,
    Lower,
    Release,
    Retreat,
    Recover,
}

#[derive(Debug, Clone)]
struct Plan {
    motion: MotionStyle,
    hover: f64,
    yaw_offset: f64,
    /// Deliberate miss: grasp this far beside the can, perpendicular to the finger axis.
    miss: Option<f64>,
    settle: usize,
    /// Carry height above the wall tops, for the can's bottom.
    clearance: f64,
    /// Lift straight up to the carry height before moving across.
    l_shaped: bool,
    /// Release point (x, y) and the height of the can's bottom above the floor at release.
    drop_xy: [f64; 2],
    drop_height: f64,
    /// Overshoot the drop point by this (y), then come back.
    overshoot: f64,
    pause: usize,
}

pub struct CanExpert {
    style: Style,
    plan: Option<Plan>,
    mover: Option<Mover>,
    phase: Phase,
    t_phase: usize,
    yaw: f64,
    missing: bool,
    overshot: bool,
}

impl CanExpert {
    pub fn new(style: Style) -> CanExpert {
        CanExpert {
            style,
            plan: None,
            mover: None,
            phase: Phase::Approach,
            t_phase: 0,
            yaw: 0.0,
            missing: false,
            overshot: false,
        }
    }

    fn set(&mut self, p: Phase) {
        self.phase = p;
        self.t_phase = 0;
    }
}

fn can_pos(env: &RobosuiteEnv) -> Vec3 {
    env.data().body_xpos(env.model().body_id("Can_main").expect("Can scene has Can_main"))
}

fn plan_for(style: Style, rng: &mut StdRng) -> Plan {
    // The quarter's far half is at the edge of the Panda's reach with a vertical gripper (its
    // base is at x = −0.56): everyone aims at the inner corner region, next to the dividers
    // (faces at x = 0.11, y = 0.29; can radius 0.025).
    let (cx, cy) = (0.155, 0.345);
    match style {
        Style::Ph => Plan {
            motion: MotionStyle::new(uniform(rng, 0.95, 1.0), 0.12, 0.015),
            hover: uniform(rng, 0.04, 0.05),
            yaw_offset: 0.0,
            miss: None,
            settle: 4,
            clearance: uniform(rng, 0.05, 0.07),
            l_shaped: false,
            drop_xy: [cx + uniform(rng, -0.01, 0.01), cy + uniform(rng, -0.015, 0.015)],
            drop_height: uniform(rng, 0.02, 0.03),
            overshoot: 0.0,
            pause: 0,
        },
        Style::Mh(Operator::Better) => Plan {
            motion: MotionStyle::new(1.0, 0.25, 0.02),
            hover: uniform(rng, 0.035, 0.05),
            yaw_offset: 0.0,
            miss: None,
            settle: 3,
            clearance: uniform(rng, 0.03, 0.05),
            l_shaped: false,
            drop_xy: [cx + uniform(rng, -0.01, 0.0), cy + uniform(rng, -0.015, -0.005)],
            drop_height: uniform(rng, 0.04, 0.06),
            overshoot: 0.0,
            pause: 0,
        },
        Style::Mh(Operator::Okay) => Plan {
            motion: MotionStyle::new(uniform(rng, 0.9, 1.0), 0.08, 0.03),
            hover: uniform(rng, 0.08, 0.11),
            yaw_offset: std::f64::consts::FRAC_PI_2 * if coin(rng, 0.5) { 1.0 } else { -1.0 },
            miss: None,
            settle: 6,
            clearance: uniform(rng, 0.07, 0.1),
            l_shaped: true,
            drop_xy: [cx + uniform(rng, 0.0, 0.015), cy + uniform(rng, 0.015, 0.035)],
            drop_height: uniform(rng, 0.01, 0.03),
            overshoot: 0.0,
            pause: rng.random_range(3..8),
        },
        Style::Mh(Operator::Worse) => Plan {
            motion: MotionStyle::new(uniform(rng, 0.85, 0.95), 0.06, 0.05),
            hover: uniform(rng, 0.06, 0.1),
            yaw_offset: uniform(rng, -0.8, 0.8),
            miss: coin(rng, 0.5).then(|| if coin(rng, 0.5) { 0.05 } else { -0.05 }),
            settle: 8,
            clearance: uniform(rng, 0.05, 0.1),
            l_shaped: coin(rng, 0.5),
            drop_xy: [cx + uniform(rng, -0.015, 0.02), cy + uniform(rng, -0.02, 0.03)],
            drop_height: uniform(rng, 0.01, 0.04),
            overshoot: uniform(rng, 0.03, 0.05),
            pause: rng.random_range(3..8),
        },
    }
}

impl Expert for CanExpert {
    fn reset(&mut self, env: &RobosuiteEnv, rng: &mut StdRng) {
        let plan = plan_for(self.style, rng);
        self.mover = Some(Mover::new(plan.motion, rng));
        let (_, g) = grip_pose(env);
        // The fingers are symmetric: keep the yaw within ±90° of the start.
        self.yaw =
            nearest_equiv(yaw_of_x(&g) + plan.yaw_offset, yaw_of_x(&g), std::f64::consts::TAU, 0);
        self.missing = plan.miss.is_some();
        self.overshot = plan.overshoot == 0.0;
        self.plan = Some(plan);
        self.set(Phase::Approach);
    }

    fn act(&mut self, env: &RobosuiteEnv) -> [f64; 7] {
        let plan = self.plan.clone().expect("reset before act");
        let can = can_pos(env);
        let (pos, cur) = grip_pose(env);
        let rot = down_yaw(self.yaw);
        let mover = self.mover.as_mut().expect("reset before act");
        self.t_phase += 1;
        let side = col(&rot, 1);
        let off = if self.missing { plan.miss.unwrap_or(0.0) } else { 0.0 };
        let grasp = [can[0] + off * side[0], can[1] + off * side[1], can[2] + GRASP_DZ];
        let hover = [grasp[0], grasp[1], grasp[2] + plan.hover];
        // Height of the grip site that puts the held can's bottom `h` above the wall tops.
        let bottom_to_grip = 0.041 + GRASP_DZ;
        let carry_z = WALL_TOP + plan.clearance + bottom_to_grip;
        let held = math::norm(math::sub(can, math::sub(pos, [0.0, 0.0, GRASP_DZ]))) < 0.03;
        match self.phase {
            Phase::Approach => {
                // Rise first when starting low (after a miss or a dropped can).
                let target = if pos[2] < hover[2] - 0.03 && xy_dist(pos, hover) > 0.03 {
                    [pos[0], pos[1], hover[2]]
                } else {
                    hover
                };
                let a = mover.toward(env, target, Some(&rot), 1.0);
                if TOL.settled_over((pos, &cur), hover, &rot, mover.step_dist) {
                    self.set(Phase::Descend);
                }
                with_gripper(a, -1.0)
            }
            Phase::Descend => {
                let target = grasp::descend_target(pos, grasp, can[2], 0.012, 0.05);
                let a = mover.toward(env, target, Some(&rot), 0.7);
                if TOL.at_grasp(pos, grasp, false) {
                    self.set(Phase::Close);
                }
                with_gripper(a, -1.0)
            }
            Phase::Close => {
                let (a, done) = grasp::close(mover, env, grasp, &rot, (self.t_phase, plan.settle));
                if done {
                    self.set(Phase::Lift);
                }
                a
            }
            Phase::Lift => {
                let target = [pos[0], pos[1], carry_z];
                let a = mover.toward(env, target, Some(&rot), 0.8);
                if grasp::grasp_lost(&mut self.missing, self.t_phase, held) {
                    self.set(Phase::Recover);
                } else if pos[2] > WALL_TOP + bottom_to_grip + 0.01
                    && (!plan.l_shaped || pos[2] > carry_z - 0.02)
                {
                    self.set(Phase::Carry);
                }
                with_gripper(a, 1.0)
            }
            Phase::Carry => {
                let dy = if self.overshot { 0.0 } else { plan.overshoot };
                let target = [plan.drop_xy[0], plan.drop_xy[1] + dy, carry_z];
                let a = mover.toward(env, target, Some(&rot), 1.0);
                if !held {
                    self.set(Phase::Recover);
                } else if xy_dist(target, pos) < 0.025
                    || (self.t_phase > 80 && xy_dist(target, pos) < 0.04)
                {
                    if self.overshot {
                        self.set(Phase::Lower);
                    } else {
                        self.overshot = true;
                    }
                }
                with_gripper(a, 1.0)
            }
            Phase::Lower => {
                let z = 0.82 + plan.drop_height + bottom_to_grip;
                let target = [plan.drop_xy[0], plan.drop_xy[1], z];
                let a = mover.toward(env, target, Some(&rot), 1.0);
                if (pos[2] - z).abs() < 0.015 && self.t_phase >= plan.pause {
                    self.set(Phase::Release);
                }
                with_gripper(a, 1.0)
            }
            Phase::Release => {
                let (a, done) = grasp::release(mover, env, pos, Some(&rot), self.t_phase);
                if done {
                    self.set(Phase::Retreat);
                }
                a
            }
            Phase::Retreat => {
                let a = mover.toward(env, [pos[0], pos[1], carry_z], Some(&rot), 0.8);
                // Can fell outside the target: go get it again.
                if self.t_phase > 15 && can[1] < TARGET_Y[0] {
                    self.set(Phase::Approach);
                }
                with_gripper(a, -1.0)
            }
            Phase::Recover => {
                let (a, done) = grasp::recover(mover, env, pos, &rot, self.t_phase);
                if done {
                    self.set(Phase::Approach);
                }
                a
            }
        }
    }

    fn phase(&self) -> &'static str {
        match self.phase {
            Phase::Approach => "approach",
            Phase::Descend => "descend",
            Phase::Close => "close",
            Phase::Lift => "lift",
            Phase::Carry => "carry",
            Phase::Lower => "lower",
            Phase::Release => "release",
            Phase::Retreat => "retreat",
            Phase::Recover => "recover",
        }
    }
}
