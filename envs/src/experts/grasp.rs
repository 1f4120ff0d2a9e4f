//! The grasp phases the experts share: settle over a hover point, descend to the grasp point
//! (aligning in xy before the fingers reach the object), close, watch the lift for a lost grasp,
//! release, and back off after a miss. Each task gives its own thresholds as a [`GraspTol`];
//! the moves are the same everywhere.

use super::*;

/// One task's thresholds for its grasp phases (metres, radians).
#[derive(Debug, Clone, Copy)]
pub struct GraspTol {
    /// Approach ends within `hover_xy` of the hover point in xy and `hover_z` in z, …
    pub hover_xy: f64,
    pub hover_z: f64,
    /// … the grip site moving less than `settle` per step, …
    pub settle: f64,
    /// … and within `rot` of the grasp orientation.
    pub rot: f64,
    /// Descend ends within `grasp_z` of the grasp point in z and `grasp_xy` in xy.
    pub grasp_z: f64,
    pub grasp_xy: f64,
}

impl GraspTol {
    /// The end of Approach: settled at `hover` in orientation `rot` (`step_dist`: the grip
    /// site's last displacement, [`Mover::step_dist`]).
    pub fn settled_over(
        &self,
        (pos, cur): (Vec3, &Mat3),
        hover: Vec3,
        rot: &Mat3,
        step_dist: f64,
    ) -> bool {
        xy_dist(hover, pos) < self.hover_xy
            && (hover[2] - pos[2]).abs() < self.hover_z
            && step_dist < self.settle
            && rot_dist(rot, cur) < self.rot
    }

    /// The end of Descend: at the grasp point in xy, and in z unless `stuck` on the object.
    pub fn at_grasp(&self, pos: Vec3, grasp: Vec3, stuck: bool) -> bool {
        ((pos[2] - grasp[2]).abs() < self.grasp_z || stuck) && xy_dist(grasp, pos) < self.grasp_xy
    }
}

/// Descend has stopped moving (< 1 mm per step after 30 steps): the fingers rest on the object.
pub fn stuck(t_phase: usize, step_dist: f64) -> bool {
    t_phase > 30 && step_dist < 0.001
}

/// Descend's waypoint: over the grasp point, no lower than `clear` above the object's height
/// `object_z` while farther than `align` from it in xy, so the xy alignment finishes before the
/// fingers reach the object; then the grasp point itself.
pub fn descend_target(pos: Vec3, grasp: Vec3, object_z: f64, align: f64, clear: f64) -> Vec3 {
    let z = if xy_dist(grasp, pos) > align { pos[2].max(object_z + clear) } else { grasp[2] };
    [grasp[0], grasp[1], z]
}

/// Close: hold the grasp point while the fingers close. Done after `settle + 4` steps.
pub fn close(
    mover: &mut Mover,
    env: &RobosuiteEnv,
    grasp: Vec3,
    rot: &Mat3,
    (t_phase, settle): (usize, usize),
) -> ([f64; 7], bool) {
    let a = mover.toward(env, grasp, Some(rot), 0.3);
    (with_gripper(a, 1.0), t_phase >= settle + 4)
}

/// During the lift: a deliberate miss shows itself after 5 steps (and is then over), a lost
/// grasp (`held` false) after 4. Either sends the expert to [`recover`].
pub fn grasp_lost(missing: &mut bool, t_phase: usize, held: bool) -> bool {
    if *missing && t_phase >= 5 {
        *missing = false;
        return true;
    }
    t_phase > 4 && !held
}

/// Release: open in place (in orientation `rot`, if given). Done after 4 steps.
pub fn release(
    mover: &mut Mover,
    env: &RobosuiteEnv,
    pos: Vec3,
    rot: Option<&Mat3>,
    t_phase: usize,
) -> ([f64; 7], bool) {
    let a = mover.toward(env, pos, rot, 0.3);
    (with_gripper(a, -1.0), t_phase >= 4)
}

/// Recover after a miss or a lost grasp: 3 cm up with the fingers open. Done after 4 steps.
pub fn recover(
    mover: &mut Mover,
    env: &RobosuiteEnv,
    pos: Vec3,
    rot: &Mat3,
    t_phase: usize,
) -> ([f64; 7], bool) {
    let a = mover.toward(env, [pos[0], pos[1], pos[2] + 0.03], Some(rot), 0.5);
    (with_gripper(a, -1.0), t_phase >= 4)
}
