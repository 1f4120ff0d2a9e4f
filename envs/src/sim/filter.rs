//! MuJoCo's contact filter (`mjcb_contactfilter`), with one exact shortcut for the models that
//! opt in ([`super::Model::skip_separated_box_mesh_pairs`]).
//!
//! For every geom pair that survives the broadphase, `mj_collideGeoms` (engine_collision_driver.c,
//! 2.2 sources: lines 497-590) applies the contact filter, a bounding-sphere test, and then the
//! narrowphase. A box against a mesh goes to `mjc_Convex` (libccd's MPR with support functions),
//! and the bounding-sphere test is weak for a large flat box: the table's radius is 0.57 m, so
//! every robot link near the table is run through MPR every substep, nearly always to find no
//! contact (Lift under random actions: ~20 MPR calls per substep, 38 % of them box–mesh pairs
//! with a centimetre or more of clearance; MPR and its support calls were ~20 % of an env step).
//!
//! The shortcut discards a box–mesh pair when the mesh's bounding sphere (centre `geom_xpos`,
//! radius `geom_rbound`: every vertex of the mesh lies within it) is farther than the contact
//! margin plus 1 mm from the box. The two convex shapes are then disjoint with more than the
//! margin between them, so the narrowphase would return no contact (MPR reports a penetration of
//! the margin-inflated shapes only when the origin lies in their Minkowski difference; 1 mm of
//! clearance is twelve orders of magnitude above its rounding), and a pair without contacts
//! leaves no trace in `mjData`: discarding it changes no bit. `envs/tests/fast_statistics.rs`
//! replays whole episodes of every task against models without the shortcut, bit for bit.
//!
//! The callback is process-wide, so it is installed once, before the first model exists
//! ([`super::handlers`]), and for every other pair and model it is MuJoCo's built-in filter
//! (`mj_contactFilter`, engine_collision_driver.c:763-783, which MuJoCo calls only when no
//! callback is set), transcribed.

use std::cell::Cell;
use std::os::raw::c_int;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use mujoco_sys as sys;

/// Clearance beyond the margin that a discarded pair must have, metres.
const CLEARANCE: f64 = 1e-3;

/// Models (`mjModel` addresses) that opted in, and a generation counter bumped at every change
/// so that the per-thread cache below never answers for a freed and reused address.
static OPTED_IN: Mutex<Vec<usize>> = Mutex::new(Vec::new());
static GENERATION: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// (generation, model address, opted in) of the last lookup on this thread.
    static LAST: Cell<(u64, usize, bool)> = const { Cell::new((u64::MAX, 0, false)) };
}

/// Opts a model in; it must not be simulated yet (called on a `&mut Model`).
pub(super) fn opt_in(m: *const sys::mjModel) {
    let mut v = OPTED_IN.lock().unwrap_or_else(|e| e.into_inner());
    v.push(m as usize);
    GENERATION.fetch_add(1, Ordering::SeqCst);
}

/// Opts a model out before it is freed.
pub(super) fn opt_out(m: *const sys::mjModel) {
    let mut v = OPTED_IN.lock().unwrap_or_else(|e| e.into_inner());
    v.retain(|&p| p != m as usize);
    GENERATION.fetch_add(1, Ordering::SeqCst);
}

fn opted_in(m: *const sys::mjModel) -> bool {
    let gen = GENERATION.load(Ordering::SeqCst);
    LAST.with(|last| {
        let (g, p, answer) = last.get();
        if g == gen && p == m as usize {
            return answer;
        }
        let answer = OPTED_IN.lock().unwrap_or_else(|e| e.into_inner()).contains(&(m as usize));
        last.set((gen, m as usize, answer));
        answer
    })
}

/// The `mjcb_contactfilter` callback: 1 discards the pair, 0 lets MuJoCo collide it.
///
/// # Safety
/// Called by MuJoCo with a valid model, data and geom ids.
pub(super) unsafe extern "C-unwind" fn contact_filter(
    m: *const sys::mjModel,
    d: *mut sys::mjData,
    g1: c_int,
    g2: c_int,
) -> c_int {
    // SAFETY: MuJoCo passes its own valid pair and geom ids in range.
    unsafe {
        let mr = &*m;
        let (g1, g2) = (g1 as usize, g2 as usize);
        let int = |p: *const c_int, i: usize| *p.add(i);
        // mj_collideGeoms's call of mj_contactFilter.
        let (b1, b2) = (int(mr.geom_bodyid, g1) as usize, int(mr.geom_bodyid, g2) as usize);
        let (weld1, weld2) = (int(mr.body_weldid, b1), int(mr.body_weldid, b2));
        let parent = |w: c_int| int(mr.body_weldid, int(mr.body_parentid, w as usize) as usize);
        let filterparent = mr.opt.disableflags & sys::mjtDisableBit_::mjDSBL_FILTERPARENT as i32
            == 0
            && weld1 != 0
            && weld2 != 0;
        let (contype1, conaffinity1) = (int(mr.geom_contype, g1), int(mr.geom_conaffinity, g1));
        let (contype2, conaffinity2) = (int(mr.geom_contype, g2), int(mr.geom_conaffinity, g2));
        if contype1 & conaffinity2 == 0 && contype2 & conaffinity1 == 0 {
            return 1;
        }
        if weld1 == weld2 {
            return 1;
        }
        if filterparent && (weld1 == parent(weld2) || weld2 == parent(weld1)) {
            return 1;
        }
        c_int::from(separated_box_mesh(mr, &*d, g1, g2) && opted_in(m))
    }
}

/// Whether `g1`, `g2` are a box and a mesh with the mesh's bounding sphere more than the margin
/// plus [`CLEARANCE`] away from the box.
unsafe fn separated_box_mesh(m: &sys::mjModel, d: &sys::mjData, g1: usize, g2: usize) -> bool {
    const BOX: c_int = sys::mjtGeom_::mjGEOM_BOX as c_int;
    const MESH: c_int = sys::mjtGeom_::mjGEOM_MESH as c_int;
    // SAFETY: geom ids in range of the model's arrays.
    unsafe {
        let (t1, t2) = (*m.geom_type.add(g1), *m.geom_type.add(g2));
        let (b, g) = match (t1, t2) {
            (BOX, MESH) => (g1, g2),
            (MESH, BOX) => (g2, g1),
            _ => return false,
        };
        // With mjENBL_OVERRIDE the margin is o_margin (mj_assignMargin); keep MuJoCo's path.
        if m.opt.enableflags & sys::mjtEnableBit_::mjENBL_OVERRIDE as i32 != 0 {
            return false;
        }
        let margin = (*m.geom_margin.add(b)).max(*m.geom_margin.add(g));
        let r = *m.geom_rbound.add(g);
        if r.is_nan() || r <= 0.0 {
            return false;
        }
        let v3 = |p: *const f64, i: usize| [*p.add(3 * i), *p.add(3 * i + 1), *p.add(3 * i + 2)];
        let (c, p, size) = (v3(d.geom_xpos, b), v3(d.geom_xpos, g), v3(m.geom_size, b));
        let rot = d.geom_xmat.add(9 * b);
        let q = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        let mut dist2 = 0.0;
        for (k, half) in size.iter().enumerate() {
            // Box-frame coordinate k: column k of the row-major rotation.
            let local = *rot.add(k) * q[0] + *rot.add(3 + k) * q[1] + *rot.add(6 + k) * q[2];
            let out = local.abs() - half;
            if out > 0.0 {
                dist2 += out * out;
            }
        }
        // dist2.is_finite() also rejects NaN: a diverging state keeps MuJoCo's own path.
        dist2.is_finite() && dist2.sqrt() - r > margin + CLEARANCE
    }
}
