//! ToolHang expert: insert the hook frame into the stand, then hang the wrench on the hook.
//!
//! Measured on fresh resets (seeds 0..20, release build): `Ph` 20/20, mean 673 steps to success
//! (robomimic's ph demos are ~480); on seeds 0..10 `Mh(Better)` 10/10 (626 steps), `Mh(Okay)`
//! 3/10 (720), `Mh(Worse)` 2/10 (880) — the slower operators mostly run out of the 900-step
//! horizon in the wrench half, or knock the frame with their noisier motions.
//!
//! Why this strategy (all targets servo the *objects*, read from the simulator, not the gripper):
//! * The hook arm's direction decides whether the wrench can be hung at all. The frame is grasped
//!   across its post from above, so upright the gripper points perpendicular to the arm; the
//!   wrench is grasped across its handle from above, so hanging it the gripper points *along*
//!   the arm. The Panda reaches horizontal poses pointing sideways (±y) or back toward its base
//!   (−x) with every joint well inside its range, but pointing forward (+x) drives joint 6 to its
//!   3.75 rad limit. So the frame goes in with the arm along −y (the gripper points back along −x
//!   while inserting), and the wrench is hung from beyond the arm's free end with the gripper
//!   pointing +y at the post. Each turn is then one pitch from pointing down; the grasp yaws are
//!   fixed (not chosen modulo π) so that joint 7 stays inside its range.
//! * Frame: lift, turn upright (post vertical, tip down) while carrying the tip over the stand's
//!   mount tube, centre it to 1.5 mm with the post within ~1° of vertical, and insert. The grasp
//!   pivots about the finger axis, so while the tube holds the tip the gripper keeps the post's
//!   *top* over the tube (servoing the tip wedges the post against a wall). It is set down slowly
//!   to 1.6 cm above the base before letting go: a dropped frame's tip cone lands hard and floods
//!   the contact buffer (an unstable episode). Then back off along the approach axis before going
//!   up, or the opening fingers drag the frame out. A frame left high in the tube is pressed
//!   home from above with closed fingers.
//! * Wrench: the 19.4 mm ring does not pass straight over the arm's free end (arm plus the 12 mm
//!   hook stub are 19.5 mm tall), so it is hooked: tilted 1 rad (top leaning toward the post),
//!   the ring's top bar is slid over the stub while its bottom bar is still beyond the arm's end
//!   (both have ~2.5 mm margin at the hooking point), lowered onto the arm, and the handle is
//!   swung under the arm about the top bar until the wrench hangs straight; then let go and back
//!   off along the arm. The hole ends ~1.4 cm in along the arm, resting on it.
//!
//! * `Ph`: the sequence above, smooth and unhurried.
//! * `Mh(Better)`: faster, higher insertion speed, a quicker swing.
//! * `Mh(Okay)`: slower, pauses before each insertion, grasps the frame's grip slightly lower.
//! * `Mh(Worse)`: slower still and noisy; the first frame insertion is aimed 6 mm off the
//!   tube, stalls on the stand and is lifted and corrected.

use rand::rngs::StdRng;

use super::grasp::{self, GraspTol};
use super::*;
use crate::math::Vec3;

/// Mount tube offset in the stand frame (`mount_location`).
const MOUNT: [f64; 2] = [0.0, 0.045];
/// Top of the stand (tube opening), world z.
const STAND_TOP: f64 = 0.961;
/// Wrench ring: radius of its bars' centres.
const RING_R: f64 = 0.01293;
/// Ring tilt while hooking (top toward the post), rad.
const HOOK_TILT: f64 = 1.0;
/// Hole centre while hooking: along the arm from its free end, and above its centre line.
const HOOK_S: f64 = 0.00375;
const HOOK_H: f64 = 0.016;
/// Height of the ring's top bar centre above the arm's centre line once hooked.
const TOP_H: f64 = 0.0095;
/// The grasp phases' thresholds (the frame's post and the tool alike).
const TOL: GraspTol = GraspTol {
    hover_xy: 0.006,
    hover_z: 0.015,
    settle: 0.004,
    rot: 0.08,
    grasp_z: 0.005,
    grasp_xy: 0.005,
};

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
    FPushAbove,
    FPush,
    TApproach,
    TDescend,
    TClose,
    TLift,
    TTurn,
    TPre,
    THook,
    TDrop,
    TSwing,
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
    /// Steps to straighten the hooked wrench.
    swing: usize,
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

/// The frame upright: post (local z) up, hook arm (hang site − intersection, local −x) along −y,
/// so local x along +y and the grasp's approach (local y) along −x.
fn frame_upright() -> Mat3 {
    from_cols([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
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

/// Grasp yaw on the wrench: fingers across the handle with the finger axis along the wrench's
/// local +y, so that hanging it (hole axis along the arm, toward −y) turns the gripper to point
/// along +y with its finger axis along +x — a single sideways pitch.
fn tool_grasp_yaw(env: &RobosuiteEnv, id: &Ids) -> f64 {
    let t0 = env.data().body_xmat(id.tool);
    let (_, g) = grip_pose(env);
    nearest_equiv(
        yaw_of_x(&t0) + std::f64::consts::FRAC_PI_2,
        yaw_of_x(&g),
        std::f64::consts::TAU,
        0,
    )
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
            swing: 40,
        },
        Style::Mh(Operator::Better) => Plan {
            motion: MotionStyle::new(uniform(rng, 0.85, 0.95), 0.15, 0.01),
            settle: 4,
            pause: 0,
            grip_dz: 0.0,
            jam: [0.0; 2],
            insert_speed: 0.3,
            swing: 30,
        },
        Style::Mh(Operator::Okay) => Plan {
            motion: MotionStyle::new(uniform(rng, 0.6, 0.7), 0.08, 0.02),
            settle: 6,
            pause: rng.random_range(5..12),
            grip_dz: -0.002,
            jam: [0.0; 2],
            insert_speed: 0.2,
            swing: 50,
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
                swing: 60,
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
        // Fingers across the post, finger axis along the frame's local +x: upright, the gripper
        // then points back along −x with its finger axis along +y.
        self.yaw = nearest_equiv(yaw_of_x(&f), yaw_of_x(&g), std::f64::consts::TAU, 0);
        self.set(Phase::FApproach);
    }

    fn act(&mut self, env: &RobosuiteEnv) -> [f64; 7] {
        self.t_phase += 1;
        let s = Scene::of(self.plan.clone().expect("reset before act"), env, self.yaw);
        match self.phase {
            Phase::FApproach
            | Phase::FDescend
            | Phase::FClose
            | Phase::FLift
            | Phase::FTurn
            | Phase::FAlign
            | Phase::FInsert
            | Phase::FRelease
            | Phase::FBack
            | Phase::FPushAbove
            | Phase::FPush => self.frame(env, &s),
            Phase::TApproach | Phase::TDescend | Phase::TClose | Phase::TLift => self.tool(env, &s),
            _ => self.hang(env, &s),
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
            Phase::FPushAbove => "f-push-above",
            Phase::FPush => "f-push",
            Phase::TApproach => "t-approach",
            Phase::TDescend => "t-descend",
            Phase::TClose => "t-close",
            Phase::TLift => "t-lift",
            Phase::TTurn => "t-turn",
            Phase::TPre => "t-pre",
            Phase::THook => "t-hook",
            Phase::TDrop => "t-drop",
            Phase::TSwing => "t-swing",
            Phase::TRelease => "t-release",
            Phase::TBack => "t-back",
            Phase::Done => "done",
        }
    }
}

/// What every stage of [`ToolHangExpert::act`] reads of the scene at a step.
struct Scene {
    plan: Plan,
    id: Ids,
    /// The grip site.
    pos: Vec3,
    cur: Mat3,
    fmat: Mat3,
    tmat: Mat3,
    /// The frame's tip.
    tip: Vec3,
    stand: Vec3,
    /// The stand's tube, in the plane.
    tube: [f64; 2],
    /// Straight down at the expert's grasp yaw.
    down: Mat3,
}

impl Scene {
    fn of(plan: Plan, env: &RobosuiteEnv, yaw: f64) -> Scene {
        let id = ids(env);
        let d = env.data();
        let (pos, cur) = grip_pose(env);
        let stand = d.body_xpos(id.stand);
        Scene {
            plan,
            fmat: d.body_xmat(id.frame),
            tmat: d.body_xmat(id.tool),
            tip: d.site_xpos(id.tip),
            tube: [stand[0] + MOUNT[0], stand[1] + MOUNT[1]],
            down: down_yaw(yaw),
            id,
            pos,
            cur,
            stand,
        }
    }

    /// Gripper orientation that brings an object from `now` to `goal`.
    fn carry(&self, goal: &Mat3, now: &Mat3) -> Mat3 {
        math::matmul(&math::matmul(goal, &math::transpose(now)), &self.cur)
    }
}

/// The three stages of the task: the frame into the stand, the tool picked up, the tool hung.
impl ToolHangExpert {
    /// Stage 1: grasp the frame, turn it upright, insert its tip into the stand's tube (pressing it home from above if it sticks high).
    fn frame(&mut self, env: &RobosuiteEnv, s: &Scene) -> [f64; 7] {
        let Scene { plan, id, pos, cur, fmat, tip, stand, tube, down, .. } = s;
        let (pos, cur, fmat, tip, stand, tube, down) =
            (*pos, *cur, *fmat, *tip, *stand, *tube, *down);
        let d = env.data();
        let mover = self.mover.as_mut().expect("reset before act");
        let carry = |goal: &Mat3, now: &Mat3| s.carry(goal, now);
        match self.phase {
            Phase::FApproach | Phase::FDescend | Phase::FClose => {
                let g = d.geom_xpos(id.grip_geom);
                let grasp = [g[0], g[1], (g[2] + plan.grip_dz).max(0.817)];
                let hover = [grasp[0], grasp[1], grasp[2] + 0.06];
                match self.phase {
                    Phase::FApproach => {
                        let a = mover.toward(env, hover, Some(&down), 1.0);
                        if TOL.settled_over((pos, &cur), hover, &down, mover.step_dist) {
                            self.set(Phase::FDescend);
                        }
                        with_gripper(a, -1.0)
                    }
                    Phase::FDescend => {
                        let a = mover.toward(env, grasp, Some(&down), 0.5);
                        let stuck = grasp::stuck(self.t_phase, mover.step_dist);
                        if TOL.at_grasp(pos, grasp, stuck) {
                            self.set(Phase::FClose);
                        }
                        with_gripper(a, -1.0)
                    }
                    _ => {
                        let t = (self.t_phase, plan.settle);
                        let (a, done) = grasp::close(mover, env, grasp, &down, t);
                        if done {
                            self.set(Phase::FLift);
                        }
                        a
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
                        // The tube holds the tip; keep the post's top over it, so the post stays
                        // upright even where the grasp pivots about the finger axis.
                        let top = d.site_xpos(id.inter);
                        let target =
                            [pos[0] + tx[0] - top[0], pos[1] + tx[1] - top[1], pos[2] - 0.02];
                        // Slower near the bottom: the frame is set down, not dropped (a hard
                        // landing of the tip's cone floods the contact buffer).
                        let base_z = stand[2] - 0.075;
                        let speed =
                            if tip[2] < base_z + 0.06 { 0.5 } else { 1.0 } * plan.insert_speed;
                        let a = mover.toward_i(env, target, Some(&r), speed, 0.1);
                        if tip[2] < self.best - 0.002 {
                            self.best = tip[2];
                            self.stall = 0;
                        } else {
                            self.stall += 1;
                        }
                        if tip[2] < base_z + 0.016 {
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
                // Back off along the gripper's approach axis and up (the arm is stretched out
                // over the stand: coming back up keeps the elbow off its limit).
                let z_axis = col(&cur, 2);
                let back = math::sub(self.back_from, scale(z_axis, 0.06));
                let clear = math::norm(math::sub(pos, self.back_from)) > 0.05;
                let back = [back[0], back[1], back[2] + if clear { 0.1 } else { 0.0 }];
                let a = mover.toward(env, back, None, 0.5);
                if (clear && math::norm(math::sub(back, pos)) < 0.02) || self.t_phase > 40 {
                    self.yaw = tool_grasp_yaw(env, id);
                    // A frame left wedged high in the tube is pressed home from above.
                    let home = tip[2] < stand[2] - 0.075 + 0.04;
                    self.set(if home { Phase::TApproach } else { Phase::FPushAbove });
                }
                with_gripper(a, -1.0)
            }
            Phase::FPushAbove | Phase::FPush => {
                let top = d.site_xpos(id.inter);
                let base_z = stand[2] - 0.075;
                // Pointing down with the finger axis along the arm (+y): a plain pitch from the
                // insertion pose, with joint 7 well inside its range.
                let down = down_yaw(std::f64::consts::FRAC_PI_2);
                if self.phase == Phase::FPushAbove {
                    let above = [top[0], top[1], top[2] + 0.05];
                    let a = mover.toward(env, above, Some(&down), 0.8);
                    if xy_dist(above, pos) < 0.004
                        && (above[2] - pos[2]).abs() < 0.01
                        && rot_dist(&down, &cur) < 0.08
                        && mover.step_dist < 0.003
                    {
                        self.best = tip[2];
                        self.stall = 0;
                        self.set(Phase::FPush);
                    }
                    return with_gripper(a, 1.0);
                }
                // Closed fingers on the top of the post, pressing down.
                let target = [top[0], top[1], pos[2] - 0.025];
                let a = mover.toward(env, target, Some(&down), 0.4);
                if tip[2] < self.best - 0.001 {
                    self.best = tip[2];
                    self.stall = 0;
                } else {
                    self.stall += 1;
                }
                if tip[2] < base_z + 0.03 || self.stall > 20 || self.t_phase > 80 {
                    self.set(Phase::TApproach);
                }
                with_gripper(a, 1.0)
            }
            _ => unreachable!("frame stage in phase {:?}", self.phase),
        }
    }

    /// Stage 2: grasp the tool lying on the table and lift it.
    fn tool(&mut self, env: &RobosuiteEnv, s: &Scene) -> [f64; 7] {
        let Scene { plan, id, pos, cur, down, .. } = s;
        let (pos, cur, down) = (*pos, *cur, *down);
        let d = env.data();
        let mover = self.mover.as_mut().expect("reset before act");
        match self.phase {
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
                        if TOL.settled_over((pos, &cur), hover, &down, mover.step_dist) {
                            self.set(Phase::TDescend);
                        }
                        with_gripper(a, -1.0)
                    }
                    Phase::TDescend => {
                        let a = mover.toward(env, grasp, Some(&down), 0.5);
                        let stuck = grasp::stuck(self.t_phase, mover.step_dist);
                        if TOL.at_grasp(pos, grasp, stuck) {
                            self.set(Phase::TClose);
                        }
                        with_gripper(a, -1.0)
                    }
                    _ => {
                        let t = (self.t_phase, plan.settle);
                        let (a, done) = grasp::close(mover, env, grasp, &down, t);
                        if done {
                            self.set(Phase::TLift);
                        }
                        a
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
            _ => unreachable!("tool stage in phase {:?}", self.phase),
        }
    }

    /// Stage 3: turn the tool, hook its ring over the frame's arm, swing it down, let go.
    fn hang(&mut self, env: &RobosuiteEnv, s: &Scene) -> [f64; 7] {
        let Scene { plan, id, pos, cur, tmat, .. } = s;
        let (pos, cur, tmat) = (*pos, *cur, *tmat);
        let d = env.data();
        let mover = self.mover.as_mut().expect("reset before act");
        let carry = |goal: &Mat3, now: &Mat3| s.carry(goal, now);
        match self.phase {
            Phase::TTurn | Phase::TPre | Phase::THook | Phase::TDrop | Phase::TSwing => {
                let hang = d.site_xpos(id.hang);
                let inter = d.site_xpos(id.inter);
                let arm_vec = math::sub(hang, inter);
                let out = unit([arm_vec[0], arm_vec[1], 0.0]);
                let hole = d.site_xpos(id.hole1);
                // Ring tilt: top leaning toward the post while hooking, straightened in TSwing.
                let tilt = match self.phase {
                    Phase::TSwing => {
                        HOOK_TILT * (1.0 - self.t_phase as f64 / plan.swing as f64).max(0.0)
                    }
                    _ => HOOK_TILT,
                };
                let goal = tool_hanging(out, tilt);
                let r = carry(&goal, &tmat);
                let rerr = rot_dist(&goal, &tmat);
                // A hole-centre goal `s` along the arm from its free end toward the post and `h`
                // above its centre line.
                let at = |s: f64, h: f64| {
                    let p = math::sub(hang, scale(out, s));
                    [p[0], p[1], p[2] + h]
                };
                // Centre of the ring's top bar pivot: past the stub, just above the arm.
                let (st, ct) = tilt.sin_cos();
                let top_s = HOOK_S + RING_R * HOOK_TILT.sin();
                let (hole_goal, speed, ki) = match self.phase {
                    Phase::TTurn => (at(-0.08, 0.05), 0.6, 0.0),
                    Phase::TPre => (at(-0.02, HOOK_H), 0.4, 0.1),
                    Phase::THook => (at(HOOK_S, HOOK_H), 0.15, 0.1),
                    // Top bar onto the arm, then swing the handle under it about the top bar.
                    _ => (at(top_s - RING_R * st, TOP_H - RING_R * ct), 0.15, 0.1),
                };
                let target = math::add(pos, math::sub(hole_goal, hole));
                let target = if self.phase == Phase::TTurn {
                    [target[0], target[1], target[2].max(1.02)]
                } else {
                    target
                };
                let mut m = MotionStyle { rot_speed: 0.3, ..plan.motion };
                std::mem::swap(&mut mover.style, &mut m);
                let a = mover.toward_i(env, target, Some(&r), speed, ki);
                mover.style = m;
                let err = math::norm(math::sub(hole_goal, hole));
                let settled = mover.step_dist < 0.002;
                match self.phase {
                    Phase::TTurn if rerr < 0.1 => {
                        mover.reset_integral();
                        self.set(Phase::TPre);
                    }
                    Phase::TPre
                        if err < 0.002 && rerr < 0.05 && settled && self.t_phase >= plan.pause =>
                    {
                        self.set(Phase::THook)
                    }
                    // Top bar past the stub (the hole at least ~3 mm in), bottom bar still clear of
                    // the arm's end.
                    Phase::THook
                        if (err < 0.0025 && settled)
                            || (self.t_phase > 80
                                && math::dot(math::sub(hole, hang), out) < -0.0025) =>
                    {
                        self.set(Phase::TDrop)
                    }
                    Phase::TDrop if (err < 0.002 && settled) || self.t_phase > 30 => {
                        self.set(Phase::TSwing)
                    }
                    Phase::TSwing
                        if self.t_phase > plan.swing
                            && ((err < 0.003 && rerr < 0.08) || self.t_phase > plan.swing + 30) =>
                    {
                        self.back_from = pos;
                        self.set(Phase::TRelease);
                    }
                    _ => {}
                }
                with_gripper(a, 1.0)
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
            _ => unreachable!("hang stage in phase {:?}", self.phase),
        }
    }
}
