//! ToolHang expert: insert the hook frame into the stand, then hang the wrench on the hook.
//!
//! **Status: partial.** The frame half works (ph: frame assembled on 7 of 10 seeds, at step
//! ~248, and it stays assembled); the wrench half does not yet succeed (no full success
//! measured): turning the grasped wrench from lying flat to hanging (handle down, hole axis along
//! the hook arm) through OSC deltas drives the Panda's wrist into its joint limits (joint 6 at
//! 3.75 rad; staging the turn as yaw-then-pitch put joint 5 at ±2.9 and swung the wrench into the
//! frame), so the hole never reaches the hook. What remains is a joint-limit-aware reorientation
//! (e.g. a frame arm direction that makes the wrench turn a sideways pitch like the frame's, or
//! an intermediate regrasp), then tuning the threading.
//!
//! Strategy (all targets servo the *objects*, read from the simulator, not the gripper):
//! 1. Frame: grasp the frame's grip block from above (it lies flat; fingers across the post),
//!    lift, and turn it upright — the gripper rotates about its finger axis until it points
//!    sideways (−y) and the post is vertical with the tip down and the hook arm pointing −x.
//!    (Pointing the gripper forward instead puts joint 5 on its limit.) The target gripper
//!    orientation is `F* · Fᵀ · R_grip` with `F` the frame's live orientation, so grasp slip is
//!    corrected. The tip is brought over the stand's mount tube (stand + (0, 0.045); 1 cm
//!    opening for the 7.5 mm post), centred to 1.5 mm with the post within ~1° of vertical, and
//!    lowered in until it is within 3.5 cm of the stand base; then release and back off along
//!    the gripper's approach axis.
//! 2. Wrench: turn the gripper back down, grasp the wrench by its grip block (fingers across the
//!    handle; of the two grasp yaws the one whose hanging pose is nearest the Panda's natural
//!    forward pose), lift, and turn it so the handle hangs with hole 1 on top and the hole axis
//!    along the hook arm, at a staging point 10 cm beyond the arm's free end. Then put the hole
//!    just beyond the free end, slightly above the arm line and tilted (top leaning toward the
//!    post) so the ring passes over the 12 mm hook stub, slide it along the arm, straighten,
//!    lower it onto the arm and let go. (The turn is where it currently fails: see above.)
//!
//! * `Ph`: the sequence above, smooth and unhurried.
//! * `Mh(Better)`: faster, higher insertion speed.
//! * `Mh(Okay)`: slower, pauses before each insertion, grasps the frame's grip slightly lower.
//! * `Mh(Worse)`: slower still and noisy; the first frame insertion is aimed 6 mm off the
//!   tube, stalls on the stand and is lifted and corrected.

use rand::rngs::StdRng;

use super::*;
use crate::math::Vec3;

/// Mount tube offset in the stand frame (`mount_location`).
const MOUNT: [f64; 2] = [0.0, 0.045];
/// Top of the stand (tube opening), world z.
const STAND_TOP: f64 = 0.961;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    FApproach,
    FDescend,
    FClose,
    FLift,
    FTurn,
    FAlign,
    FInsert,
    FRelease,
    FBack,
    TApproach,
    TDescend,
    TClose,
    TLift,
    TTurn,
    TPre,
    TThread,
    TLower,
    TRelease,
    TBack,
    Done,
}

#[derive(Debug, Clone)]
struct Plan {
    motion: MotionStyle,
    settle: usize,
    pause: usize,
    /// Grasp height offset on the frame grip, metres.
    grip_dz: f64,
    /// First insertion aimed off the tube by this much.
    jam: [f64; 2],
    insert_speed: f64,
}

pub struct ToolHangExpert {
    style: Style,
    plan: Option<Plan>,
    mover: Option<Mover>,
    phase: Phase,
    t_phase: usize,
    yaw: f64,
    jammed: bool,
    best: f64,
    stall: usize,
    back_from: Vec3,
}

struct Ids {
    stand: usize,
    frame: usize,
    tool: usize,
    grip_geom: usize,
    tip: usize,
    hang: usize,
    inter: usize,
    hole1: usize,
}

fn ids(env: &RobosuiteEnv) -> Ids {
    let m = env.model();
    let b = |n: &str| m.body_id(n).expect("ToolHang body");
    let s = |n: &str| m.site_id(n).expect("ToolHang site");
    Ids {
        stand: b("stand_root"),
        frame: b("frame_root"),
        tool: b("tool_root"),
        grip_geom: m.geom_id("frame_grip_frame").expect("frame grip geom"),
        tip: s("frame_tip_site"),
        hang: s("frame_hang_site"),
        inter: s("frame_intersection_site"),
        hole1: s("tool_hole1_center"),
    }
}

/// A rotation from its three columns.
fn from_cols(x: Vec3, y: Vec3, z: Vec3) -> Mat3 {
    [x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2]]
}

fn unit(v: Vec3) -> Vec3 {
    let n = math::norm(v);
    v.map(|x| x / n)
}

/// The frame upright: post (local z) up, local y (the grasp's approach) along −y, hook arm
/// (local x) along −x.
fn frame_upright() -> Mat3 {
    from_cols([-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0])
}

/// The wrench hanging: handle (local x) down, hole axis (local z) along `arm` (unit, horizontal),
/// tilted by `tilt` about the horizontal axis perpendicular to the arm.
fn tool_hanging(arm: Vec3, tilt: f64) -> Mat3 {
    let x = [0.0, 0.0, -1.0];
    let z = arm;
    let y = math::cross(z, x);
    let r = from_cols(x, y, z);
    let axis = unit(math::cross(arm, [0.0, 0.0, 1.0]));
    math::matmul(&axis_rot(axis, tilt), &r)
}

/// Grasp yaw on the wrench (fingers across the handle, its local y): of the two alternatives,
/// the one whose hanging pose (hole axis along the arm, either sign) is closest to the Panda's
/// natural forward pose — approach +x, hand "up" (grip-site y) toward +z.
fn tool_grasp_yaw(env: &RobosuiteEnv, id: &Ids) -> f64 {
    let d = env.data();
    let t0 = d.body_xmat(id.tool);
    let arm = unit(math::sub(d.site_xpos(id.hang), d.site_xpos(id.inter)));
    let base = yaw_of_x(&t0) + std::f64::consts::FRAC_PI_2;
    let score = |yaw: f64| {
        let g = math::matmul(&math::transpose(&t0), &down_yaw(yaw));
        [1.0, -1.0]
            .iter()
            .map(|&s| {
                let r = math::matmul(&tool_hanging([s * arm[0], s * arm[1], 0.0], 0.0), &g);
                r[2] + r[7]
            })
            .fold(f64::MIN, f64::max)
    };
    let (_, g) = grip_pose(env);
    let a = nearest_equiv(base, yaw_of_x(&g), std::f64::consts::PI, 0);
    let b = a - std::f64::consts::PI * (a - yaw_of_x(&g)).signum();
    if score(a) >= score(b) {
        a
    } else {
        b
    }
}

fn plan_for(style: Style, rng: &mut StdRng) -> Plan {
    match style {
        Style::Ph => Plan {
            motion: MotionStyle::new(uniform(rng, 0.7, 0.8), 0.1, 0.01),
            settle: 5,
            pause: 0,
            grip_dz: 0.0,
            jam: [0.0; 2],
            insert_speed: 0.25,
        },
        Style::Mh(Operator::Better) => Plan {
            motion: MotionStyle::new(uniform(rng, 0.85, 0.95), 0.15, 0.01),
            settle: 4,
            pause: 0,
            grip_dz: 0.0,
            jam: [0.0; 2],
            insert_speed: 0.3,
        },
        Style::Mh(Operator::Okay) => Plan {
            motion: MotionStyle::new(uniform(rng, 0.6, 0.7), 0.08, 0.02),
            settle: 6,
            pause: rng.random_range(5..12),
            grip_dz: -0.002,
            jam: [0.0; 2],
            insert_speed: 0.2,
        },
        Style::Mh(Operator::Worse) => {
            let a = uniform(rng, 0.0, std::f64::consts::TAU);
            Plan {
                motion: MotionStyle::new(uniform(rng, 0.5, 0.6), 0.06, 0.03),
                settle: 8,
                pause: rng.random_range(3..8),
                grip_dz: 0.0,
                jam: [0.006 * a.cos(), 0.006 * a.sin()],
                insert_speed: 0.2,
            }
        }
    }
}

impl ToolHangExpert {
    pub fn new(style: Style) -> ToolHangExpert {
        ToolHangExpert {
            style,
            plan: None,
            mover: None,
            phase: Phase::FApproach,
            t_phase: 0,
            yaw: 0.0,
            jammed: true,
            best: 0.0,
            stall: 0,
            back_from: [0.0; 3],
        }
    }

    fn set(&mut self, p: Phase) {
        self.phase = p;
        self.t_phase = 0;
    }
}

impl Expert for ToolHangExpert {
    fn reset(&mut self, env: &RobosuiteEnv, rng: &mut StdRng) {
        let plan = plan_for(self.style, rng);
        self.mover = Some(Mover::new(plan.motion, rng));
        self.jammed = plan.jam == [0.0; 2];
        self.plan = Some(plan);
        let id = ids(env);
        let f = env.data().body_xmat(id.frame);
        let (_, g) = grip_pose(env);
        // Fingers across the post: finger axis along the frame's local x (horizontal).
        self.yaw = nearest_equiv(yaw_of_x(&f), yaw_of_x(&g), std::f64::consts::PI, 0);
        self.set(Phase::FApproach);
    }

    fn act(&mut self, env: &RobosuiteEnv) -> [f64; 7] {
        let plan = self.plan.clone().expect("reset before act");
        let id = ids(env);
        let d = env.data();
        let (pos, cur) = grip_pose(env);
        self.t_phase += 1;
        let fmat = d.body_xmat(id.frame);
        let tmat = d.body_xmat(id.tool);
        let tip = d.site_xpos(id.tip);
        let stand = d.body_xpos(id.stand);
        let tube = [stand[0] + MOUNT[0], stand[1] + MOUNT[1]];
        let down = down_yaw(self.yaw);
        let mover = self.mover.as_mut().expect("reset before act");
        // Gripper orientation that brings an object from `now` to `goal`.
        let carry = |goal: &Mat3, now: &Mat3| {
            math::matmul(&math::matmul(goal, &math::transpose(now)), &cur)
        };
        match self.phase {
            Phase::FApproach | Phase::FDescend | Phase::FClose => {
                let g = d.geom_xpos(id.grip_geom);
                let grasp = [g[0], g[1], (g[2] + plan.grip_dz).max(0.817)];
                let hover = [grasp[0], grasp[1], grasp[2] + 0.06];
                match self.phase {
                    Phase::FApproach => {
                        let a = mover.toward(env, hover, Some(&down), 1.0);
                        if xy_dist(hover, pos) < 0.006
                            && (hover[2] - pos[2]).abs() < 0.015
                            && mover.step_dist < 0.004
                            && rot_dist(&down, &cur) < 0.08
                        {
                            self.set(Phase::FDescend);
                        }
                        with_gripper(a, -1.0)
                    }
                    Phase::FDescend => {
                        let a = mover.toward(env, grasp, Some(&down), 0.5);
                        let stuck = self.t_phase > 30 && mover.step_dist < 0.001;
                        if ((pos[2] - grasp[2]).abs() < 0.005 || stuck)
                            && xy_dist(grasp, pos) < 0.005
                        {
                            self.set(Phase::FClose);
                        }
                        with_gripper(a, -1.0)
                    }
                    _ => {
                        let a = mover.toward(env, grasp, Some(&down), 0.3);
                        if self.t_phase >= plan.settle + 4 {
                            self.set(Phase::FLift);
                        }
                        with_gripper(a, 1.0)
                    }
                }
            }
            Phase::FLift => {
                let a = mover.toward(env, [pos[0], pos[1], 1.0], Some(&down), 0.8);
                if pos[2] > 0.97 {
                    self.set(Phase::FTurn);
                }
                with_gripper(a, 1.0)
            }
            Phase::FTurn | Phase::FAlign | Phase::FInsert => {
                let goal = frame_upright();
                let r = carry(&goal, &fmat);
                // Post tilt from vertical (the arm's yaw needs no precision).
                let tilt = col(&fmat, 2)[2].clamp(-1.0, 1.0).acos();
                let aim = if self.jammed { [0.0; 2] } else { plan.jam };
                let tx = [tube[0] + aim[0], tube[1] + aim[1]];
                let xy_err = ((tx[0] - tip[0]).powi(2) + (tx[1] - tip[1]).powi(2)).sqrt();
                match self.phase {
                    Phase::FTurn => {
                        // Turn while carrying the tip toward a point above the tube.
                        let tip_goal = [tx[0], tx[1], STAND_TOP + 0.04];
                        let target = math::add(pos, math::sub(tip_goal, tip));
                        let target = [target[0], target[1], target[2].max(1.0)];
                        let mut m = MotionStyle { rot_speed: 0.3, ..plan.motion };
                        std::mem::swap(&mut mover.style, &mut m);
                        let a = mover.toward(env, target, Some(&r), 0.6);
                        mover.style = m;
                        if tilt < 0.08 {
                            self.set(Phase::FAlign);
                        }
                        with_gripper(a, 1.0)
                    }
                    Phase::FAlign => {
                        let tip_goal = [tx[0], tx[1], STAND_TOP + 0.015];
                        let target = math::add(pos, math::sub(tip_goal, tip));
                        let a = mover.toward_i(env, target, Some(&r), 0.6, 0.1);
                        if xy_err < 0.0015
                            && tilt < 0.02
                            && mover.step_dist < 0.002
                            && self.t_phase >= plan.pause
                        {
                            self.best = tip[2];
                            self.stall = 0;
                            self.set(Phase::FInsert);
                        }
                        with_gripper(a, 1.0)
                    }
                    _ => {
                        let tip_goal = [tx[0], tx[1], tip[2] - 0.02];
                        let target = math::add(pos, math::sub(tip_goal, tip));
                        let a = mover.toward_i(env, target, Some(&r), plan.insert_speed, 0.1);
                        if tip[2] < self.best - 0.002 {
                            self.best = tip[2];
                            self.stall = 0;
                        } else {
                            self.stall += 1;
                        }
                        let base_z = stand[2] - 0.075;
                        if tip[2] < base_z + 0.035 {
                            self.back_from = pos;
                            self.set(Phase::FRelease);
                        } else if self.stall > 10 {
                            self.jammed = true;
                            if tip[2] > STAND_TOP - 0.03 {
                                self.set(Phase::FAlign);
                            } else {
                                // Deep enough to stand on its own: let go.
                                self.back_from = pos;
                                self.set(Phase::FRelease);
                            }
                        }
                        with_gripper(a, 1.0)
                    }
                }
            }
            Phase::FRelease => {
                let a = mover.toward(env, self.back_from, None, 0.3);
                if self.t_phase >= 6 {
                    self.set(Phase::FBack);
                }
                with_gripper(a, -1.0)
            }
            Phase::FBack => {
                // Back off along the gripper's approach axis, then up.
                let z_axis = col(&cur, 2);
                let back = math::sub(self.back_from, scale(z_axis, 0.08));
                let a = mover.toward(env, back, None, 0.5);
                if math::norm(math::sub(back, pos)) < 0.02 || self.t_phase > 30 {
                    self.yaw = tool_grasp_yaw(env, &id);
                    self.set(Phase::TApproach);
                }
                with_gripper(a, -1.0)
            }
            Phase::TApproach | Phase::TDescend | Phase::TClose => {
                let t = d.body_xpos(id.tool);
                let grasp = [t[0], t[1], t[2].max(0.818)];
                let hover = [grasp[0], grasp[1], grasp[2] + 0.08];
                match self.phase {
                    Phase::TApproach => {
                        let target = if pos[2] < hover[2] - 0.03 {
                            [pos[0], pos[1], hover[2] + 0.05]
                        } else {
                            hover
                        };
                        let a = mover.toward(env, target, Some(&down), 1.0);
                        if xy_dist(hover, pos) < 0.006
                            && (hover[2] - pos[2]).abs() < 0.015
                            && mover.step_dist < 0.004
                            && rot_dist(&down, &cur) < 0.08
                        {
                            self.set(Phase::TDescend);
                        }
                        with_gripper(a, -1.0)
                    }
                    Phase::TDescend => {
                        let a = mover.toward(env, grasp, Some(&down), 0.5);
                        let stuck = self.t_phase > 30 && mover.step_dist < 0.001;
                        if ((pos[2] - grasp[2]).abs() < 0.005 || stuck)
                            && xy_dist(grasp, pos) < 0.005
                        {
                            self.set(Phase::TClose);
                        }
                        with_gripper(a, -1.0)
                    }
                    _ => {
                        let a = mover.toward(env, grasp, Some(&down), 0.3);
                        if self.t_phase >= plan.settle + 4 {
                            self.set(Phase::TLift);
                        }
                        with_gripper(a, 1.0)
                    }
                }
            }
            Phase::TLift => {
                let a = mover.toward(env, [pos[0], pos[1], 1.05], Some(&down), 0.8);
                if pos[2] > 1.02 {
                    self.set(Phase::TTurn);
                }
                with_gripper(a, 1.0)
            }
            Phase::TTurn | Phase::TPre | Phase::TThread | Phase::TLower => {
                let hang = d.site_xpos(id.hang);
                let inter = d.site_xpos(id.inter);
                let arm_vec = math::sub(hang, inter);
                let len = math::norm(arm_vec);
                let out = [arm_vec[0] / len, arm_vec[1] / len, 0.0];
                let out = unit(out);
                let hole = d.site_xpos(id.hole1);
                let tilt = match self.phase {
                    Phase::TTurn | Phase::TPre => 0.45,
                    Phase::TThread => 0.45 * (1.0 - (self.t_phase as f64 / 25.0)).max(0.0),
                    _ => 0.0,
                };
                // Hole axis along the arm, with the sign that has the gripper point forward.
                let ga = tool_hanging(out, tilt);
                let gb = tool_hanging(scale(out, -1.0), tilt);
                let (ra, rb) = (carry(&ga, &tmat), carry(&gb, &tmat));
                let (goal, r) = if ra[2] + ra[7] >= rb[2] + rb[7] { (ga, ra) } else { (gb, rb) };
                let rerr = rot_dist(&goal, &tmat);
                match self.phase {
                    Phase::TTurn | Phase::TPre => {
                        // Turn at a staging point well clear of the frame, then come in.
                        let (reach, up) =
                            if self.phase == Phase::TTurn { (0.1, 0.04) } else { (0.035, 0.007) };
                        let p0 = math::add(hang, scale(out, reach));
                        let hole_goal = [p0[0], p0[1], hang[2] + up];
                        let target = math::add(pos, math::sub(hole_goal, hole));
                        let target = if self.phase == Phase::TTurn {
                            [target[0], target[1], target[2].max(1.02)]
                        } else {
                            target
                        };
                        let mut m = MotionStyle { rot_speed: 0.3, ..plan.motion };
                        std::mem::swap(&mut mover.style, &mut m);
                        let a = mover.toward_i(
                            env,
                            target,
                            Some(&r),
                            0.6,
                            if self.phase == Phase::TPre { 0.1 } else { 0.0 },
                        );
                        mover.style = m;
                        let err = math::norm(math::sub(hole_goal, hole));
                        if self.phase == Phase::TTurn && rerr < 0.1 {
                            mover.reset_integral();
                            self.set(Phase::TPre);
                        } else if self.phase == Phase::TPre
                            && err < 0.002
                            && rerr < 0.05
                            && mover.step_dist < 0.002
                            && self.t_phase >= plan.pause
                        {
                            self.set(Phase::TThread);
                        }
                        with_gripper(a, 1.0)
                    }
                    Phase::TThread => {
                        // Slide along the arm toward the post, ~half-way in.
                        let p = math::sub(hang, scale(out, 0.045));
                        let hole_goal = [p[0], p[1], hang[2] + 0.004];
                        let target = math::add(pos, math::sub(hole_goal, hole));
                        let a = mover.toward_i(env, target, Some(&r), 0.2, 0.1);
                        if math::norm(math::sub(hole_goal, hole)) < 0.004 && self.t_phase > 25 {
                            self.set(Phase::TLower);
                        } else if self.t_phase > 80 {
                            self.set(Phase::TPre);
                        }
                        with_gripper(a, 1.0)
                    }
                    _ => {
                        let p = math::sub(hang, scale(out, 0.045));
                        let hole_goal = [p[0], p[1], hang[2] - 0.004];
                        let target = math::add(pos, math::sub(hole_goal, hole));
                        let a = mover.toward(env, target, Some(&r), 0.2);
                        if self.t_phase > 10 {
                            self.back_from = pos;
                            self.set(Phase::TRelease);
                        }
                        with_gripper(a, 1.0)
                    }
                }
            }
            Phase::TRelease => {
                let a = mover.toward(env, self.back_from, None, 0.3);
                if self.t_phase >= 6 {
                    self.set(Phase::TBack);
                }
                with_gripper(a, -1.0)
            }
            Phase::TBack | Phase::Done => {
                let z_axis = col(&cur, 2);
                let back = math::sub(self.back_from, scale(z_axis, 0.06));
                let a = mover.toward(env, back, None, 0.4);
                if self.t_phase > 40 {
                    self.set(Phase::Done);
                }
                with_gripper(a, -1.0)
            }
        }
    }

    fn phase(&self) -> &'static str {
        match self.phase {
            Phase::FApproach => "f-approach",
            Phase::FDescend => "f-descend",
            Phase::FClose => "f-close",
            Phase::FLift => "f-lift",
            Phase::FTurn => "f-turn",
            Phase::FAlign => "f-align",
            Phase::FInsert => "f-insert",
            Phase::FRelease => "f-release",
            Phase::FBack => "f-back",
            Phase::TApproach => "t-approach",
            Phase::TDescend => "t-descend",
            Phase::TClose => "t-close",
            Phase::TLift => "t-lift",
            Phase::TTurn => "t-turn",
            Phase::TPre => "t-pre",
            Phase::TThread => "t-thread",
            Phase::TLower => "t-lower",
            Phase::TRelease => "t-release",
            Phase::TBack => "t-back",
            Phase::Done => "done",
        }
    }
}
