//! Lift expert: pick the cube up.
//!
//! Strategy: turn the gripper straight down with the finger axis on a cube face normal (the cube
//! is symmetric under 90° yaw; the alternative nearest the current wrist yaw is the natural
//! choice), move to a hover point above the cube, descend until the grip site is at the cube's
//! centre, close, wait for the fingers to settle, and lift ~12 cm (success is 4 cm).
//!
//! * `Ph`: one smooth diagonal approach to a 5 cm hover, nearest grasp yaw, no pauses.
//! * `Mh(Better)`: fast, low 3 cm hover (nearly straight-line reach), short settle.
//! * `Mh(Okay)`: slower, high 10 cm hover, takes the *other* 90° grasp yaw half of the time
//!   (more wrist rotation), hesitates above the cube before descending.
//! * `Mh(Worse)`: slow and noisy; first reaches to a point several cm off the cube and corrects
//!   (overshoot-then-correct), and half of the time makes a deliberate miss — closes 4 cm beside
//!   the cube, lifts, reopens and re-grasps.

use rand::rngs::StdRng;

use super::grasp;
use super::*;
use crate::math::Vec3;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Approach,
    Hover,
    Descend,
    Close,
    Lift,
    Release,
}

#[derive(Debug, Clone)]
struct Plan {
    motion: MotionStyle,
    hover: f64,
    yaw_extra: i32,
    /// First approach waypoint offset from the cube (overshoot, then correct).
    detour: Vec3,
    pause: usize,
    /// Grasp offset of a deliberate miss, perpendicular to the finger axis.
    miss: Option<f64>,
    settle: usize,
    descend_speed: f64,
}

pub struct LiftExpert {
    style: Style,
    plan: Plan,
    mover: Option<Mover>,
    phase: Phase,
    t_phase: usize,
    yaw: f64,
    lift_z: f64,
    detoured: bool,
    missing: bool,
}

impl LiftExpert {
    pub fn new(style: Style) -> LiftExpert {
        LiftExpert {
            style,
            plan: Plan {
                motion: MotionStyle::new(0.6, 0.15, 0.0),
                hover: 0.05,
                yaw_extra: 0,
                detour: [0.0; 3],
                pause: 0,
                miss: None,
                settle: 5,
                descend_speed: 0.5,
            },
            mover: None,
            phase: Phase::Approach,
            t_phase: 0,
            yaw: 0.0,
            lift_z: 0.0,
            detoured: true,
            missing: false,
        }
    }

    fn cube(env: &RobosuiteEnv) -> (Vec3, Mat3) {
        let b = env.model().body_id("cube_main").expect("Lift scene has cube_main");
        (env.data().body_xpos(b), env.data().body_xmat(b))
    }

    fn set(&mut self, p: Phase) {
        self.phase = p;
        self.t_phase = 0;
    }
}

fn plan_for(style: Style, rng: &mut StdRng) -> Plan {
    match style {
        Style::Ph => Plan {
            motion: MotionStyle::new(uniform(rng, 0.55, 0.65), 0.12, 0.015),
            hover: uniform(rng, 0.045, 0.06),
            yaw_extra: 0,
            detour: [0.0; 3],
            pause: 0,
            miss: None,
            settle: 5,
            descend_speed: 0.45,
        },
        Style::Mh(Operator::Better) => Plan {
            motion: MotionStyle::new(uniform(rng, 0.8, 0.95), 0.25, 0.02),
            hover: uniform(rng, 0.02, 0.035),
            yaw_extra: 0,
            detour: [0.0; 3],
            pause: 0,
            miss: None,
            settle: 3,
            descend_speed: 0.7,
        },
        Style::Mh(Operator::Okay) => Plan {
            motion: MotionStyle::new(uniform(rng, 0.4, 0.5), 0.08, 0.03),
            hover: uniform(rng, 0.09, 0.12),
            yaw_extra: if coin(rng, 0.5) {
                0
            } else if coin(rng, 0.5) {
                1
            } else {
                -1
            },
            detour: [0.0; 3],
            pause: rng.random_range(4..10),
            miss: None,
            settle: 6,
            descend_speed: 0.35,
        },
        Style::Mh(Operator::Worse) => {
            let ang = uniform(rng, 0.0, std::f64::consts::TAU);
            let r = uniform(rng, 0.03, 0.06);
            Plan {
                motion: MotionStyle::new(uniform(rng, 0.3, 0.4), 0.06, 0.06),
                hover: uniform(rng, 0.06, 0.1),
                yaw_extra: if coin(rng, 0.3) { 1 } else { 0 },
                detour: [r * ang.cos(), r * ang.sin(), 0.02],
                pause: rng.random_range(2..8),
                miss: coin(rng, 0.5).then(|| if coin(rng, 0.5) { 0.045 } else { -0.045 }),
                settle: 8,
                descend_speed: 0.3,
            }
        }
    }
}

impl Expert for LiftExpert {
    fn reset(&mut self, env: &RobosuiteEnv, rng: &mut StdRng) {
        self.plan = plan_for(self.style, rng);
        self.mover = Some(Mover::new(self.plan.motion, rng));
        self.phase = Phase::Approach;
        self.t_phase = 0;
        let (_, m) = Self::cube(env);
        let (_, g) = grip_pose(env);
        // Fingers are symmetric (180°), the cube 90°: any yaw ≡ cube yaw mod 90°.
        self.yaw = nearest_equiv(yaw_of_x(&m), yaw_of_x(&g), std::f64::consts::FRAC_PI_2, 0)
            + self.plan.yaw_extra as f64 * std::f64::consts::FRAC_PI_2;
        // Keep the wrist within ±135° of its start.
        if (self.yaw - yaw_of_x(&g)).abs() > 2.4 {
            self.yaw -= self.plan.yaw_extra as f64 * std::f64::consts::FRAC_PI_2;
        }
        self.detoured = math::norm(self.plan.detour) == 0.0;
        self.missing = self.plan.miss.is_some();
    }

    fn act(&mut self, env: &RobosuiteEnv) -> [f64; 7] {
        let (cube, _) = Self::cube(env);
        let (pos, cur) = grip_pose(env);
        let rot = down_yaw(self.yaw);
        let plan = self.plan.clone();
        let mover = self.mover.as_mut().expect("reset before act");
        self.t_phase += 1;
        // Grasp point: the cube centre, shifted sideways for a deliberate miss.
        let side = col(&rot, 1);
        let off = if self.missing { plan.miss.unwrap_or(0.0) } else { 0.0 };
        let grasp = [cube[0] + off * side[0], cube[1] + off * side[1], cube[2]];
        let hover = [grasp[0], grasp[1], cube[2] + plan.hover];
        match self.phase {
            Phase::Approach => {
                let target = if self.detoured { hover } else { math::add(hover, plan.detour) };
                let a = mover.toward(env, target, Some(&rot), 1.0);
                let close = math::norm(math::sub(target, pos)) < 0.015;
                if close && rot_dist(&rot, &cur) < 0.15 {
                    if self.detoured {
                        self.set(Phase::Hover);
                    } else {
                        self.detoured = true;
                    }
                }
                with_gripper(a, -1.0)
            }
            Phase::Hover => {
                let a = mover.toward(env, hover, Some(&rot), 1.0);
                if self.t_phase >= plan.pause && xy_dist(hover, pos) < 0.008 {
                    self.set(Phase::Descend);
                }
                with_gripper(a, -1.0)
            }
            Phase::Descend => {
                let target = grasp::descend_target(pos, grasp, cube[2], 0.01, 0.03);
                let a =
                    mover.toward(env, target, Some(&rot), plan.descend_speed / plan.motion.speed);
                if (pos[2] - grasp[2]).abs() < 0.006 && xy_dist(grasp, pos) < 0.008 {
                    self.set(Phase::Close);
                }
                with_gripper(a, -1.0)
            }
            Phase::Close => {
                let (a, done) = grasp::close(mover, env, grasp, &rot, (self.t_phase, plan.settle));
                if done {
                    self.lift_z = pos[2] + 0.12;
                    self.set(Phase::Lift);
                }
                a
            }
            Phase::Lift => {
                let target = [pos[0], pos[1], self.lift_z];
                let a = mover.toward(env, target, Some(&rot), 0.8);
                if self.missing && self.t_phase >= 6 {
                    // Nothing in the hand: reopen and try again for real.
                    self.missing = false;
                    self.set(Phase::Release);
                }
                // A lost grasp (cube back on the table): start over.
                if !self.missing && self.t_phase > 12 && cube[2] < 0.83 {
                    self.set(Phase::Release);
                }
                with_gripper(a, 1.0)
            }
            Phase::Release => {
                let a = mover.toward(env, [pos[0], pos[1], cube[2] + plan.hover], Some(&rot), 0.5);
                if self.t_phase >= 5 {
                    self.set(Phase::Approach);
                }
                with_gripper(a, -1.0)
            }
        }
    }

    fn phase(&self) -> &'static str {
        match self.phase {
            Phase::Approach => "approach",
            Phase::Hover => "hover",
            Phase::Descend => "descend",
            Phase::Close => "close",
            Phase::Lift => "lift",
            Phase::Release => "release",
        }
    }
}
