//! Square (NutAssemblySquare) expert: put the square nut onto the square peg.
//!
//! Strategy: grasp the nut by its handle (`SquareNut_handle_site`) with the finger axis across
//! the handle (the nut's local y; the fingers are symmetric, so the alternative nearest the
//! current wrist yaw is taken), lift it until its underside clears the peg top (z 0.95), and
//! carry it over peg 1 while turning the wrist so the nut ends at a yaw whose handle does not
//! point away from the robot (the far side of the peg is at the edge of the Panda's reach) and
//! whose square hole is aligned with the peg. The nut itself, not the gripper, is servoed onto
//! the peg axis: the grip-site target is the peg position minus the live nut-to-gripper offset,
//! with a slow integral term to cancel the sag of the held nut. Once centred within a few
//! millimetres it is lowered down the peg (hole half-width 22.75 mm, peg 16 mm), released low
//! and the gripper backs off upward. A nut that jams on the peg top (no progress) is lifted and
//! re-centred; a lost grasp restarts from the nut where it lies.
//!
//! * `Ph`: smooth and direct; the nut yaw needing the least wrist rotation; centres to 3 mm.
//! * `Mh(Better)`: faster, grasps the handle nearer the nut, lowers with a looser 4 mm centring.
//! * `Mh(Okay)`: slower, grasps the handle's outer end, carries higher, takes the nut yaw
//!   needing the *most* allowed rotation (the other side of the peg), pauses above the peg.
//! * `Mh(Worse)`: slow and noisy; half of the time a deliberate miss beside the handle and a
//!   re-grasp; its first lowering is aimed ~1 cm off the peg, jams on the peg top, and is
//!   lifted and corrected.

use rand::rngs::StdRng;

use super::grasp::{self, GraspTol};
use super::*;
use crate::math::Vec3;

/// Peg 1 (the square one) and its top.
const PEG: [f64; 2] = [0.23, 0.10];
const PEG_TOP: f64 = 0.95;
/// Half-thickness of the nut.
const NUT_HALF: f64 = 0.01;
/// The grasp phases' thresholds.
const TOL: GraspTol = GraspTol {
    hover_xy: 0.008,
    hover_z: 0.02,
    settle: 0.005,
    rot: 0.1,
    grasp_z: 0.006,
    grasp_xy: 0.006,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Approach,
    Descend,
    Close,
    Lift,
    Carry,
    Insert,
    Release,
    Retreat,
    Recover,
}

#[derive(Debug, Clone)]
struct Plan {
    motion: MotionStyle,
    hover: f64,
    /// Grasp point along the handle from the handle site, metres (+ outward).
    along: f64,
    miss: Option<f64>,
    settle: usize,
    /// Height of the nut's underside above the peg top while carrying.
    clearance: f64,
    /// Pick the nut yaw needing the most (true) or least wrist rotation.
    far_yaw: bool,
    /// Centring tolerance before lowering onto the peg.
    centre_tol: f64,
    /// First lowering aimed this far off the peg axis (a jam, then a correction).
    jam: Vec3,
    pause: usize,
}

pub struct SquareExpert {
    style: Style,
    plan: Option<Plan>,
    mover: Option<Mover>,
    phase: Phase,
    t_phase: usize,
    yaw: f64,
    /// Desired nut yaw over the peg.
    nut_yaw: f64,
    missing: bool,
    jammed: bool,
    best_z: f64,
    stall: usize,
}

impl SquareExpert {
    pub fn new(style: Style) -> SquareExpert {
        SquareExpert {
            style,
            plan: None,
            mover: None,
            phase: Phase::Approach,
            t_phase: 0,
            yaw: 0.0,
            nut_yaw: 0.0,
            missing: false,
            jammed: true,
            best_z: 0.0,
            stall: 0,
        }
    }

    fn set(&mut self, p: Phase) {
        self.phase = p;
        self.t_phase = 0;
    }
}

struct Nut {
    centre: Vec3,
    mat: Mat3,
    handle: Vec3,
}

fn nut(env: &RobosuiteEnv) -> Nut {
    let m = env.model();
    let b = m.body_id("SquareNut_main").expect("Square scene has SquareNut_main");
    let s = m.site_id("SquareNut_handle_site").expect("Square scene has the handle site");
    let d = env.data();
    Nut { centre: d.body_xpos(b), mat: d.body_xmat(b), handle: d.site_xpos(s) }
}

fn plan_for(style: Style, rng: &mut StdRng) -> Plan {
    match style {
        Style::Ph => Plan {
            motion: MotionStyle::new(uniform(rng, 0.85, 0.95), 0.12, 0.012),
            hover: uniform(rng, 0.04, 0.06),
            along: uniform(rng, 0.004, 0.008),
            miss: None,
            settle: 4,
            clearance: uniform(rng, 0.03, 0.045),
            far_yaw: false,
            centre_tol: 0.003,
            jam: [0.0; 3],
            pause: 0,
        },
        Style::Mh(Operator::Better) => Plan {
            motion: MotionStyle::new(1.0, 0.2, 0.015),
            hover: uniform(rng, 0.03, 0.04),
            along: uniform(rng, 0.002, 0.005),
            miss: None,
            settle: 3,
            clearance: uniform(rng, 0.02, 0.035),
            far_yaw: false,
            centre_tol: 0.004,
            jam: [0.0; 3],
            pause: 0,
        },
        Style::Mh(Operator::Okay) => Plan {
            motion: MotionStyle::new(uniform(rng, 0.7, 0.8), 0.08, 0.025),
            hover: uniform(rng, 0.07, 0.1),
            along: uniform(rng, 0.01, 0.014),
            miss: None,
            settle: 6,
            clearance: uniform(rng, 0.06, 0.08),
            far_yaw: true,
            centre_tol: 0.003,
            jam: [0.0; 3],
            pause: rng.random_range(4..10),
        },
        Style::Mh(Operator::Worse) => {
            let a = uniform(rng, 0.0, std::f64::consts::TAU);
            Plan {
                motion: MotionStyle::new(uniform(rng, 0.6, 0.7), 0.06, 0.04),
                hover: uniform(rng, 0.05, 0.09),
                along: uniform(rng, 0.0, 0.012),
                miss: coin(rng, 0.5).then(|| if coin(rng, 0.5) { 0.045 } else { -0.045 }),
                settle: 8,
                clearance: uniform(rng, 0.03, 0.07),
                far_yaw: coin(rng, 0.5),
                centre_tol: 0.003,
                jam: [0.012 * a.cos(), 0.012 * a.sin(), 0.0],
                pause: rng.random_range(3..8),
            }
        }
    }
}

impl SquareExpert {
    /// The nut yaw to carry toward: handle pointing toward the robot or sideways (never +x,
    /// out of reach), reachable with the least (or most) wrist rotation from `nut_yaw`.
    fn choose_nut_yaw(&self, env: &RobosuiteEnv, nut_yaw: f64, far: bool) -> f64 {
        use std::f64::consts::{FRAC_PI_2, PI};
        let q7 = env.data().qpos()[env.robot().ids.arm_qpos[6]];
        let mut c: Vec<(f64, f64)> = [FRAC_PI_2, PI, -FRAC_PI_2]
            .iter()
            .map(|&y| (y, wrap(y - nut_yaw)))
            // Gripper yaw and joint 7 turn in opposite senses with the hand pointing down.
            .filter(|&(_, d)| (q7 - d).abs() < 2.75)
            .collect();
        c.sort_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
        if c.is_empty() {
            return nut_yaw;
        }
        if far {
            c[c.len() - 1].0
        } else {
            c[0].0
        }
    }
}

impl Expert for SquareExpert {
    fn reset(&mut self, env: &RobosuiteEnv, rng: &mut StdRng) {
        let plan = plan_for(self.style, rng);
        self.mover = Some(Mover::new(plan.motion, rng));
        self.missing = plan.miss.is_some();
        self.jammed = math::norm(plan.jam) == 0.0;
        self.plan = Some(plan);
        self.choose_grasp(env);
        self.set(Phase::Approach);
    }

    fn act(&mut self, env: &RobosuiteEnv) -> [f64; 7] {
        let plan = self.plan.clone().expect("reset before act");
        let n = nut(env);
        let (pos, cur) = grip_pose(env);
        self.t_phase += 1;
        let rot = down_yaw(self.yaw);
        let ax = col(&n.mat, 0);
        let side = col(&rot, 1);
        let off = if self.missing { plan.miss.unwrap_or(0.0) } else { 0.0 };
        let grasp = [
            n.handle[0] + plan.along * ax[0] + off * side[0],
            n.handle[1] + plan.along * ax[1] + off * side[1],
            // Fingertips reach ~1.6 cm below the grip site: stay clear of the table (0.82).
            (n.handle[2] + 0.003).max(0.835),
        ];
        let hover = [grasp[0], grasp[1], grasp[2] + plan.hover];
        // Nut relative to the grip site, and whether it is still in the hand.
        let rel = math::sub(n.centre, pos);
        let held = math::norm(math::sub(n.handle, pos)) < 0.035;
        let carry_nut_z = PEG_TOP + NUT_HALF + plan.clearance;
        let mover = self.mover.as_mut().expect("reset before act");
        match self.phase {
            Phase::Approach => {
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
                let target = grasp::descend_target(pos, grasp, n.centre[2], 0.01, 0.04);
                let a = mover.toward(env, target, Some(&rot), 0.7);
                let stuck = grasp::stuck(self.t_phase, mover.step_dist);
                if TOL.at_grasp(pos, grasp, stuck) {
                    self.set(Phase::Close);
                } else if stuck && self.t_phase > 45 {
                    self.set(Phase::Recover);
                }
                with_gripper(a, -1.0)
            }
            Phase::Close => {
                let (a, done) = grasp::close(mover, env, grasp, &rot, (self.t_phase, plan.settle));
                if done {
                    let nut_yaw = yaw_of_x(&n.mat);
                    self.nut_yaw = self.choose_nut_yaw(env, nut_yaw, plan.far_yaw);
                    self.set(Phase::Lift);
                }
                a
            }
            Phase::Lift => {
                let target = [pos[0], pos[1], carry_nut_z - rel[2] + 0.01];
                let a = mover.toward(env, target, Some(&rot), 0.8);
                if grasp::grasp_lost(&mut self.missing, self.t_phase, held) {
                    self.set(Phase::Recover);
                } else if n.centre[2] > carry_nut_z - 0.015 {
                    mover.reset_integral();
                    self.set(Phase::Carry);
                }
                with_gripper(a, 1.0)
            }
            Phase::Carry | Phase::Insert => {
                if !held {
                    self.set(Phase::Recover);
                    return with_gripper([0.0; 6], 1.0);
                }
                // Wrist: turn the nut toward its carry yaw (feedback on the nut's own yaw; the
                // hole is square, so only the handle direction needs the full turn).
                let yaw_err = wrap(self.nut_yaw - yaw_of_x(&n.mat));
                let r = down_yaw(yaw_of_x(&cur) + yaw_err.clamp(-0.6, 0.6));
                let aim = if self.jammed { [0.0; 3] } else { plan.jam };
                let peg = [PEG[0] + aim[0], PEG[1] + aim[1]];
                let nut_xy_err =
                    ((peg[0] - n.centre[0]).powi(2) + (peg[1] - n.centre[1]).powi(2)).sqrt();
                if self.phase == Phase::Carry {
                    let target = [peg[0] - rel[0], peg[1] - rel[1], carry_nut_z - rel[2]];
                    let ki = if nut_xy_err < 0.03 { 0.15 } else { 0.0 };
                    let a = mover.toward_i(env, target, Some(&r), 1.0, ki);
                    if nut_xy_err < plan.centre_tol
                        && yaw_err.abs() < 0.12
                        && mover.step_dist < 0.004
                        && self.t_phase >= plan.pause
                    {
                        self.best_z = n.centre[2];
                        self.stall = 0;
                        self.set(Phase::Insert);
                    }
                    with_gripper(a, 1.0)
                } else {
                    // Lower the nut down the peg, keeping it centred.
                    let z = n.centre[2] - 0.03;
                    let target = [peg[0] - rel[0], peg[1] - rel[1], z - rel[2]];
                    let a = mover.toward_i(env, target, Some(&r), 0.5, 0.15);
                    if n.centre[2] < self.best_z - 0.002 {
                        self.best_z = n.centre[2];
                        self.stall = 0;
                    } else {
                        self.stall += 1;
                    }
                    if n.centre[2] < 0.835 + 0.015 {
                        self.set(Phase::Release);
                    } else if self.stall > 8 {
                        // Jammed: back up and centre again (correcting an aimed-off first try).
                        self.jammed = true;
                        self.set(Phase::Carry);
                    }
                    with_gripper(a, 1.0)
                }
            }
            Phase::Release => {
                let (a, done) = grasp::release(mover, env, pos, None, self.t_phase);
                if done {
                    self.set(Phase::Retreat);
                }
                a
            }
            Phase::Retreat => {
                let a = mover.toward(env, [pos[0], pos[1], pos[2] + 0.05], None, 0.6);
                if self.t_phase > 20 && n.centre[2] > 0.9 {
                    self.choose_grasp(env);
                    self.set(Phase::Approach);
                }
                with_gripper(a, -1.0)
            }
            Phase::Recover => {
                let (a, done) = grasp::recover(mover, env, pos, &rot, self.t_phase);
                if done {
                    self.choose_grasp(env);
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
            Phase::Insert => "insert",
            Phase::Release => "release",
            Phase::Retreat => "retreat",
            Phase::Recover => "recover",
        }
    }
}

impl SquareExpert {
    /// Grasp yaw: finger axis along the nut's local y, the alternative nearest the wrist yaw.
    fn choose_grasp(&mut self, env: &RobosuiteEnv) {
        let n = nut(env);
        let (_, g) = grip_pose(env);
        self.yaw = nearest_equiv(
            yaw_of_x(&n.mat) + std::f64::consts::FRAC_PI_2,
            yaw_of_x(&g),
            std::f64::consts::PI,
            0,
        );
    }
}
