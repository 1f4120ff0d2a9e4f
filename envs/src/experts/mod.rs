//! Scripted expert policies with privileged simulator state, for generating demonstrations.
//!
//! Every expert is a small state machine over waypoints that it computes from the true object
//! poses (`env.data()`), acting through `OSC_POSE` deltas: the position part is a P-controller
//! that puts the controller goal on the waypoint (`(target − eef) / 0.05`), capped to a speed and
//! ramped up by an acceleration limit so motions start smoothly; the rotation part is the
//! world-frame axis-angle from the grip-site orientation to the target (`log(R_t R_cᵀ) / 0.5`),
//! capped likewise. Grasp yaws are chosen among the object's symmetric alternatives.
//!
//! Two styles, after robomimic's datasets:
//! * [`Style::Ph`]: one proficient operator, one consistent smooth strategy, a little
//!   Ornstein–Uhlenbeck noise on the motion.
//! * [`Style::Mh`]: three operators ([`Operator::Better`], [`Operator::Okay`],
//!   [`Operator::Worse`]) that differ in *strategy*, not only in noise: approach height and
//!   side, grasp-yaw choice, speed, pauses, overshoot-and-correct motions and deliberate misses
//!   followed by a re-grasp. Each task's file documents its operators.
//!
//! Everything is deterministic given the RNG handed to [`Expert::reset`]; [`rollout`] derives it
//! from the episode seed.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use crate::math::{self, Mat3, Vec3};
use crate::sim::SimResult;
use crate::{RobosuiteEnv, TaskKind};

pub mod can;
pub mod grasp;
pub mod lift;
pub mod square;
pub mod tool_hang;

/// One of robomimic's "multi-human" operator proficiencies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Operator {
    Better,
    Okay,
    Worse,
}

impl Operator {
    pub const ALL: [Operator; 3] = [Operator::Better, Operator::Okay, Operator::Worse];
}

/// Demonstration style: robomimic's proficient-human (`ph`) or multi-human (`mh`) data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Style {
    Ph,
    Mh(Operator),
}

/// A scripted policy with privileged access to the simulator.
pub trait Expert: Send {
    /// Starts an episode; call right after `env.reset`. All randomness of the episode is drawn
    /// from `rng` (here or into the expert's own generator seeded from it).
    fn reset(&mut self, env: &RobosuiteEnv, rng: &mut StdRng);
    /// The next 7-d action in [-1, 1].
    fn act(&mut self, env: &RobosuiteEnv) -> [f64; 7];
    /// The current phase, for debugging and statistics.
    fn phase(&self) -> &'static str {
        ""
    }
}

/// The expert for `task` in `style`.
pub fn expert(task: TaskKind, style: Style) -> Box<dyn Expert> {
    match task {
        TaskKind::Lift => Box::new(lift::LiftExpert::new(style)),
        TaskKind::Can => Box::new(can::CanExpert::new(style)),
        TaskKind::Square => Box::new(square::SquareExpert::new(style)),
        TaskKind::ToolHang => Box::new(tool_hang::ToolHangExpert::new(style)),
    }
}

/// One expert episode.
#[derive(Debug, Clone)]
pub struct Episode {
    pub seed: u64,
    pub success: bool,
    /// Env steps taken (to the first success when the episode terminates on success).
    pub len: usize,
    pub unstable: bool,
    pub actions: Vec<[f64; 7]>,
    /// The expert's phase at the end of the episode.
    pub last_phase: &'static str,
}

/// The expert RNG [`rollout`] uses for episode `seed`.
pub fn episode_rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed ^ 0x5eed_e4be_27c0_ffee)
}

/// Starts episode `seed` as a recorded demo starts ([`start_recorded_episode`]), runs `expert`
/// until the episode is done (success, horizon or an unstable simulation), and returns what
/// happened. The expert's RNG is [`episode_rng`]`(seed)`, as `dgn demos` seeds it, so the rates
/// measured here are the rates of the demo generator.
///
/// [`start_recorded_episode`]: crate::record::start_recorded_episode
pub fn rollout(env: &mut RobosuiteEnv, expert: &mut dyn Expert, seed: u64) -> SimResult<Episode> {
    crate::record::start_recorded_episode(env, seed)?;
    expert.reset(env, &mut episode_rng(seed));
    let mut actions = Vec::new();
    let (mut success, mut unstable) = (false, false);
    loop {
        let a = expert.act(env);
        actions.push(a);
        let out = env.step(&a)?;
        success |= out.success;
        unstable |= out.unstable;
        if out.done || (success && env.config().terminate_on_success) {
            break;
        }
    }
    Ok(Episode { seed, success, len: actions.len(), unstable, actions, last_phase: expert.phase() })
}

// ---------------------------------------------------------------------------------------------
// Geometry helpers.

/// Grip-site orientation pointing straight down with the finger (closing) axis — the grip site's
/// x axis — at world yaw `yaw`.
pub fn down_yaw(yaw: f64) -> Mat3 {
    let (s, c) = yaw.sin_cos();
    [c, s, 0.0, s, -c, 0.0, 0.0, 0.0, -1.0]
}

/// World yaw of a frame's x axis (row-major rotation matrix).
pub fn yaw_of_x(m: &Mat3) -> f64 {
    m[3].atan2(m[0])
}

/// Wraps an angle to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let mut x = a % t;
    if x > std::f64::consts::PI {
        x -= t;
    }
    if x <= -std::f64::consts::PI {
        x += t;
    }
    x
}

/// Of `base + k·period`, the angle closest to `reference`, plus `extra` periods.
pub fn nearest_equiv(base: f64, reference: f64, period: f64, extra: i32) -> f64 {
    let k = ((reference - base) / period).round();
    base + (k + extra as f64) * period
}

/// The axis-angle vector of a rotation matrix (log map).
pub fn log_rot(r: &Mat3) -> Vec3 {
    let cos = ((r[0] + r[4] + r[8] - 1.0) / 2.0).clamp(-1.0, 1.0);
    let angle = cos.acos();
    let v = [r[7] - r[5], r[2] - r[6], r[3] - r[1]];
    if angle < 1e-9 {
        return [0.5 * v[0], 0.5 * v[1], 0.5 * v[2]];
    }
    if angle > std::f64::consts::PI - 1e-4 {
        // Axis from the diagonal of (R + I) / 2 = a aᵀ.
        let d = [(r[0] + 1.0) / 2.0, (r[4] + 1.0) / 2.0, (r[8] + 1.0) / 2.0];
        let i = (0..3).max_by(|&a, &b| d[a].total_cmp(&d[b])).unwrap();
        let mut a = [0.0; 3];
        a[i] = d[i].max(0.0).sqrt();
        for j in 0..3 {
            if j != i {
                a[j] = (r[3 * i + j] + r[3 * j + i]) / (4.0 * a[i]);
            }
        }
        let n = math::norm(a);
        return a.map(|x| x / n * angle);
    }
    let k = angle / (2.0 * angle.sin());
    v.map(|x| x * k)
}

/// World-frame axis-angle taking `current` to `target`: log(target · currentᵀ).
pub fn rot_error(target: &Mat3, current: &Mat3) -> Vec3 {
    log_rot(&math::matmul(target, &math::transpose(current)))
}

/// Rotation about a world axis (unit `axis`) by `angle`.
pub fn axis_rot(axis: Vec3, angle: f64) -> Mat3 {
    math::quat2mat(math::axisangle2quat(axis.map(|x| x * angle)))
}

pub fn scale(v: Vec3, s: f64) -> Vec3 {
    v.map(|x| x * s)
}

pub fn clip_norm(v: Vec3, max: f64) -> Vec3 {
    let n = math::norm(v);
    if n > max && n > 0.0 {
        scale(v, max / n)
    } else {
        v
    }
}

pub fn xy_dist(a: Vec3, b: Vec3) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Column `j` of a row-major matrix.
pub fn col(m: &Mat3, j: usize) -> Vec3 {
    [m[j], m[3 + j], m[6 + j]]
}

/// Angle between two rotations.
pub fn rot_dist(a: &Mat3, b: &Mat3) -> f64 {
    math::norm(rot_error(a, b))
}

/// The grip site's position and orientation.
pub fn grip_pose(env: &RobosuiteEnv) -> (Vec3, Mat3) {
    let d = env.data();
    (env.robot().eef(d).pos, env.robot().eef_site_mat(d))
}

/// Finger opening: distance between the two finger joints' positions (0 closed, ~0.08 open).
pub fn finger_gap(env: &RobosuiteEnv) -> f64 {
    let q = env.data().qpos();
    let f = env.robot().ids.finger_qpos;
    q[f[0]] - q[f[1]]
}

pub fn uniform(rng: &mut StdRng, lo: f64, hi: f64) -> f64 {
    if hi <= lo {
        lo
    } else {
        rng.random_range(lo..hi)
    }
}

pub fn coin(rng: &mut StdRng, p: f64) -> bool {
    rng.random::<f64>() < p
}

pub fn gauss(rng: &mut StdRng) -> f64 {
    use rand_distr::{Distribution, StandardNormal};
    StandardNormal.sample(rng)
}

// ---------------------------------------------------------------------------------------------
// Motion generation.

/// How a motion is executed: speeds in action units (1 = the controller's full 5 cm / 0.5 rad
/// goal offset per step), the ramp-up limit per step, and OU noise on the position command.
#[derive(Debug, Clone, Copy)]
pub struct MotionStyle {
    pub speed: f64,
    pub rot_speed: f64,
    pub accel: f64,
    pub noise: f64,
    /// Proportional gain: 1 puts the controller goal on the waypoint; a little more leads it
    /// (the controller is critically damped, so 1.5 only just overshoots and settles faster).
    pub gain: f64,
}

impl MotionStyle {
    pub fn new(speed: f64, accel: f64, noise: f64) -> MotionStyle {
        MotionStyle { speed, rot_speed: 0.5, accel, noise, gain: 1.5 }
    }
}

/// Turns waypoints into smooth OSC deltas.
#[derive(Debug)]
pub struct Mover {
    pub style: MotionStyle,
    prev: Vec3,
    ou: Vec3,
    pub rng: StdRng,
    /// Integral of the position error (slow offset correction for precise placing).
    integral: Vec3,
    last_pos: Option<Vec3>,
    /// Grip-site displacement over the last step, metres.
    pub step_dist: f64,
}

impl Mover {
    pub fn new(style: MotionStyle, rng: &mut StdRng) -> Mover {
        Mover {
            style,
            prev: [0.0; 3],
            ou: [0.0; 3],
            rng: StdRng::seed_from_u64(rng.random()),
            integral: [0.0; 3],
            last_pos: None,
            step_dist: 0.0,
        }
    }

    pub fn reset_integral(&mut self) {
        self.integral = [0.0; 3];
    }

    /// The 6 OSC deltas that move the grip site toward `target` (and `rot`, when given) at
    /// `speed_scale` × the style's speed.
    pub fn toward(
        &mut self,
        env: &RobosuiteEnv,
        target: Vec3,
        rot: Option<&Mat3>,
        speed_scale: f64,
    ) -> [f64; 6] {
        self.toward_i(env, target, rot, speed_scale, 0.0)
    }

    /// [`toward`](Self::toward) with an integral term of gain `ki` (per step); a call with
    /// `ki = 0` clears the integral.
    pub fn toward_i(
        &mut self,
        env: &RobosuiteEnv,
        target: Vec3,
        rot: Option<&Mat3>,
        speed_scale: f64,
        ki: f64,
    ) -> [f64; 6] {
        let (pos, cur) = grip_pose(env);
        self.step_dist = self.last_pos.map_or(0.0, |p| math::norm(math::sub(pos, p)));
        self.last_pos = Some(pos);
        let s = self.style;
        let err = math::sub(target, pos);
        if ki > 0.0 {
            for (i, e) in self.integral.iter_mut().zip(err) {
                *i = (*i + ki * e).clamp(-0.02, 0.02);
            }
        } else {
            self.integral = [0.0; 3];
        }
        let e = math::add(err, self.integral);
        let mut a = clip_norm(scale(e, s.gain / 0.05), s.speed * speed_scale);
        // Ramp up: the command's magnitude grows by at most `accel` per step.
        let (n, np) = (math::norm(a), math::norm(self.prev));
        if n > np + s.accel {
            a = scale(a, (np + s.accel) / n);
        }
        self.prev = a;
        // OU noise, fading out near the waypoint so fine motions stay precise.
        let fade = (math::norm(err) / 0.05).min(1.0);
        for (ou, ak) in self.ou.iter_mut().zip(a.iter_mut()) {
            *ou = 0.8 * *ou + s.noise * gauss(&mut self.rng);
            *ak += fade * *ou;
        }
        let mut out = [a[0], a[1], a[2], 0.0, 0.0, 0.0];
        if let Some(r) = rot {
            let w = clip_norm(scale(rot_error(r, &cur), 1.0 / 0.5), s.rot_speed * speed_scale);
            out[3..6].copy_from_slice(&w);
        }
        out.map(|x| x.clamp(-1.0, 1.0))
    }
}

/// A 7-d action from 6 OSC deltas and a gripper command (+1 close, −1 open).
pub fn with_gripper(a: [f64; 6], grip: f64) -> [f64; 7] {
    [a[0], a[1], a[2], a[3], a[4], a[5], grip]
}
