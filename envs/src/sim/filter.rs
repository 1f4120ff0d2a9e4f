//! MuJoCo's contact filter (`mjcb_contactfilter`), with one exact shortcut for the models that
//! opt in ([`super::Model::skip_separated_mesh_pairs`]).
//!
//! For every geom pair that survives the broadphase, `mj_collideGeoms` (engine_collision_driver.c,
//! 2.2 sources: lines 497-590) applies the contact filter, a bounding-sphere test, and then the
//! narrowphase. Box–mesh and mesh–mesh pairs go to `mjc_Convex` (libccd's MPR over the meshes'
//! vertices), and the bounding-sphere test is weak for a large flat box (the table's radius is
//! 0.57 m) and for the elongated robot links, so most links near the table or near each other
//! are run through MPR every substep, nearly always to find no contact: Lift under random
//! actions makes ~20 MPR calls per substep (MPR and its support calls were ~20 % of an env step),
//! and in 72 % of them the shapes are more than a millimetre apart by the test below.
//!
//! The shortcut discards a box–mesh or mesh–mesh pair when one mesh's bounding sphere (centre
//! `geom_xpos`, radius `geom_rbound`: every vertex lies within it) is farther than the contact
//! margin plus 1 mm from the other geom's box: the box geom itself, or the box in the other
//! mesh's frame that holds all its vertices (computed once from `mesh_vert`, the float vertices
//! MuJoCo's support function reads). The convex hulls of the two vertex sets (what MPR collides)
//! are then disjoint with more than the margin between them, so the narrowphase would return no
//! contact (MPR reports a penetration of the margin-inflated shapes only when the origin lies in
//! their Minkowski difference; 1 mm of clearance is twelve orders of magnitude above its
//! rounding), and a pair without contacts leaves no trace in `mjData`: discarding it changes no
//! bit. `envs/tests/fast_statistics.rs` replays whole episodes of every task against MuJoCo
//! alone (its own built-in filter), bit for bit.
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

/// Models (`mjModel` address, address of their [`MeshBoxes`]) that opted in, and a generation
/// counter bumped at every change so that the per-thread cache below never answers for a freed
/// and reused address.
static OPTED_IN: Mutex<Vec<(usize, usize)>> = Mutex::new(Vec::new());
static GENERATION: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// (generation, model address, its MeshBoxes address or 0) of the last lookup on this thread.
    static LAST: Cell<(u64, usize, usize)> = const { Cell::new((u64::MAX, 0, 0)) };
}

/// Per geom, the axis-aligned box in the geom's frame that holds all its mesh vertices (centre,
/// half sizes); `None` for other geoms.
pub(super) struct MeshBoxes(Vec<Option<([f64; 3], [f64; 3])>>);

impl MeshBoxes {
    /// # Safety
    /// `m` must be a valid model.
    pub(super) unsafe fn build(m: &sys::mjModel) -> MeshBoxes {
        const MESH: c_int = sys::mjtGeom_::mjGEOM_MESH as c_int;
        // SAFETY: ids and address ranges from the model's own tables.
        let boxes = (0..m.ngeom as usize)
            .map(|g| unsafe {
                if *m.geom_type.add(g) != MESH {
                    return None;
                }
                let id = *m.geom_dataid.add(g) as usize;
                let (adr, n) = (*m.mesh_vertadr.add(id) as usize, *m.mesh_vertnum.add(id) as usize);
                let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
                for i in adr..adr + n {
                    for k in 0..3 {
                        let x = f64::from(*m.mesh_vert.add(3 * i + k));
                        lo[k] = lo[k].min(x);
                        hi[k] = hi[k].max(x);
                    }
                }
                (n > 0).then(|| {
                    let c = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
                    let h = std::array::from_fn(|k| 0.5 * (hi[k] - lo[k]));
                    (c, h)
                })
            })
            .collect();
        MeshBoxes(boxes)
    }
}

/// Opts a model in with its mesh boxes, which must stay alive and unmoved until [`opt_out`];
/// the model must not be simulated yet (called on a `&mut Model`).
pub(super) fn opt_in(m: *const sys::mjModel, boxes: &MeshBoxes) {
    let mut v = OPTED_IN.lock().unwrap_or_else(|e| e.into_inner());
    v.push((m as usize, boxes as *const MeshBoxes as usize));
    GENERATION.fetch_add(1, Ordering::SeqCst);
}

/// Opts a model out before it (and its mesh boxes) are freed.
pub(super) fn opt_out(m: *const sys::mjModel) {
    let mut v = OPTED_IN.lock().unwrap_or_else(|e| e.into_inner());
    v.retain(|&(p, _)| p != m as usize);
    GENERATION.fetch_add(1, Ordering::SeqCst);
}

/// The mesh boxes of an opted-in model.
fn opted_in(m: *const sys::mjModel) -> Option<&'static MeshBoxes> {
    let gen = GENERATION.load(Ordering::SeqCst);
    let table = LAST.with(|last| {
        let (g, p, table) = last.get();
        if g == gen && p == m as usize {
            return table;
        }
        let v = OPTED_IN.lock().unwrap_or_else(|e| e.into_inner());
        let table = v.iter().find(|e| e.0 == m as usize).map_or(0, |e| e.1);
        last.set((gen, m as usize, table));
        table
    });
    // SAFETY: registered tables live until their model opts out, which happens only once no
    // Data of it exists, i.e. after any call of MuJoCo's on it (and so of this callback) ended.
    (table != 0).then(|| unsafe { &*(table as *const MeshBoxes) })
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
        c_int::from(separated(mr, &*d, g1, g2))
    }
}

/// Whether `g1`, `g2` are a box and a mesh, or two meshes, of an opted-in model, with more than
/// the margin plus [`CLEARANCE`] between the (second) mesh's bounding sphere and the box or the
/// (first) mesh's vertex box, in either order.
unsafe fn separated(m: &sys::mjModel, d: &sys::mjData, g1: usize, g2: usize) -> bool {
    const BOX: c_int = sys::mjtGeom_::mjGEOM_BOX as c_int;
    const MESH: c_int = sys::mjtGeom_::mjGEOM_MESH as c_int;
    // SAFETY: geom ids in range of the model's arrays.
    unsafe {
        let (t1, t2) = (*m.geom_type.add(g1), *m.geom_type.add(g2));
        if !matches!((t1, t2), (BOX, MESH) | (MESH, BOX) | (MESH, MESH)) {
            return false;
        }
        // With mjENBL_OVERRIDE the margin is o_margin (mj_assignMargin); keep MuJoCo's path.
        if m.opt.enableflags & sys::mjtEnableBit_::mjENBL_OVERRIDE as i32 != 0 {
            return false;
        }
        let Some(boxes) = opted_in(m) else {
            return false;
        };
        let bound = (*m.geom_margin.add(g1)).max(*m.geom_margin.add(g2)) + CLEARANCE;
        let v3 = |p: *const f64, i: usize| [*p.add(3 * i), *p.add(3 * i + 1), *p.add(3 * i + 2)];
        // Distance from the bounding sphere of `g` to the box of `b` (half sizes `half` about
        // the point `centre` of b's frame), beyond `bound`.
        let clear = |b: usize, centre: [f64; 3], half: [f64; 3], g: usize| -> bool {
            let r = *m.geom_rbound.add(g);
            if r.is_nan() || r <= 0.0 {
                return false;
            }
            let rot = d.geom_xmat.add(9 * b);
            let (pb, pg) = (v3(d.geom_xpos, b), v3(d.geom_xpos, g));
            let mut dist2 = 0.0;
            for (k, h) in half.iter().enumerate() {
                // Frame coordinate k of pg − pb (column k of the row-major rotation), less the
                // box centre's.
                let local = *rot.add(k) * (pg[0] - pb[0])
                    + *rot.add(3 + k) * (pg[1] - pb[1])
                    + *rot.add(6 + k) * (pg[2] - pb[2])
                    - centre[k];
                let out = local.abs() - h;
                if out > 0.0 {
                    dist2 += out * out;
                }
            }
            // NaN (a diverging state) compares false: MuJoCo's own path.
            dist2.sqrt() - r > bound
        };
        let geom_box = |g: usize| (t1 == BOX && g == g1) || (t2 == BOX && g == g2);
        let shape = |g: usize| {
            if geom_box(g) {
                Some(([0.0; 3], v3(m.geom_size, g)))
            } else {
                boxes.0.get(g).copied().flatten()
            }
        };
        let test = |b: usize, g: usize| {
            // A box geom is only tested against the other's sphere, never the reverse.
            !geom_box(g) && shape(b).is_some_and(|(c, h)| clear(b, c, h, g))
        };
        test(g1, g2) || test(g2, g1)
    }
}
