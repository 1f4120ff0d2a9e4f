//! MuJoCo 2.2.2's inertia-box fluid model (`<option density viscosity wind>`), computed here
//! instead of inside `mj_passive`, bit for bit.
//!
//! robosuite's scenes set `density="1.2" viscosity="0.00002"` (air), so every substep MuJoCo runs
//! `mj_inertiaBoxFluidModel` (engine_core_smooth.c:1383-1440 in the 2.2 sources) for each body
//! with mass, which ends in `mj_applyFT` (engine_support.c:979-1005): a dense 3×nv `mj_jac` pair
//! (memset, then the dof chain), two dense `Jᵀf` products over all nv columns and two nv-long
//! additions, also for the world-welded bodies whose Jacobian is zero. That was ~11 % of a Lift
//! env step. [`BoxFluid::apply`] performs the same floating-point operations in the same order on
//! the dofs each force can reach (the body's dof chain), and reproduces the only effect the skipped
//! terms have: adding the `+0.0` that `mju_mulMatTVec` leaves in every other column, which turns a
//! `-0.0` in `qfrc_passive` into `+0.0`. Everything else is a literal transcription (same
//! expressions, same association; MuJoCo's Debian build and Rust both evaluate IEEE doubles
//! without contraction: the library contains no FMA instruction). The table of per-body constants
//! is precomputed with MuJoCo's own expressions, which are left-to-right prefixes of the per-step
//! ones. `envs/tests/fast_statistics.rs` checks whole trajectories bit for bit against MuJoCo's
//! own fluid.
//!
//! [`super::Model::take_over_fluid`] sets the model's density and viscosity to zero (MuJoCo then
//! skips the fluid loop: engine_core_smooth.c:1287) and [`super::Data`]'s `step1`, `forward` and
//! `step` add these forces to `qfrc_passive` right after `mj_fwdVelocity`. In MuJoCo the fluid
//! loop is the last contribution to `qfrc_passive` before the (unset) `mjcb_passive`; what runs
//! after it inside `mj_fwdVelocity` (`mj_referenceConstraint`, `mj_rne` for `qfrc_bias`) does
//! not read `qfrc_passive`, and nothing before `mj_fwdAcceleration` does.

use mujoco_sys as sys;

const MINVAL: f64 = 1e-15; // mjMINVAL
const NFLUID: usize = 12; // mjNFLUID

/// One body's fluid constants and the dofs its force reaches.
#[derive(Debug, Clone)]
struct FluidBody {
    id: usize,
    root: usize,
    /// `-mjPI*diam*diam*diam*viscosity`, `-3.0*mjPI*diam*viscosity`.
    visc_ang: f64,
    visc_lin: f64,
    /// `0.5*density*box[1]*box[2]` etc.: the prefixes of the quadratic drag on lvel[3..6].
    drag_lin: [f64; 3],
    /// `density*box[0]*(box[1]^4+box[2]^4)` etc.: the prefixes of the drag on lvel[0..3].
    drag_ang: [f64; 3],
    /// The dof ancestor chain of the first movable body at or above this one, as `mj_jac`
    /// walks it; empty for a body welded to the world.
    chain: Vec<usize>,
    /// The other dofs: `mj_applyFT` adds `+0.0` to them.
    others: Vec<usize>,
}

/// The fluid parameters a model had, and its per-body table.
#[derive(Debug, Clone)]
pub(super) struct BoxFluid {
    density: f64,
    viscosity: f64,
    wind: [f64; 3],
    bodies: Vec<FluidBody>,
    /// The dofs outside at least one body's chain: those `mj_applyFT` adds `+0.0` to.
    zeroed: Vec<usize>,
}

fn max(a: f64, b: f64) -> f64 {
    // mju_max
    if a >= b {
        a
    } else {
        b
    }
}

impl BoxFluid {
    /// The fluid model of `m` with the given parameters, or `None` where this module does not
    /// reproduce MuJoCo (a geom using the ellipsoid model, `geom_fluid[0] > 0`).
    ///
    /// # Safety
    /// `m` must be a valid model.
    pub(super) unsafe fn build(
        m: &sys::mjModel,
        density: f64,
        viscosity: f64,
        wind: [f64; 3],
    ) -> Option<BoxFluid> {
        let (nbody, nv) = (m.nbody as usize, m.nv as usize);
        let at = |p: *const f64, i: usize| unsafe { *p.add(i) };
        let ati = |p: *const i32, i: usize| unsafe { *p.add(i) } as usize;
        let mut bodies = Vec::new();
        if !(viscosity > 0.0 || density > 0.0) {
            return Some(BoxFluid { density, viscosity, wind, bodies, zeroed: Vec::new() });
        }
        for i in 1..nbody {
            let mass = at(m.body_mass, i);
            if mass < MINVAL {
                continue;
            }
            let (gadr, gnum) = (ati(m.body_geomadr, i), ati(m.body_geomnum, i));
            if (gadr..gadr + gnum).any(|g| at(m.geom_fluid, NFLUID * g) > 0.0) {
                return None;
            }
            let inertia = [
                at(m.body_inertia, 3 * i),
                at(m.body_inertia, 3 * i + 1),
                at(m.body_inertia, 3 * i + 2),
            ];
            let bx = [
                (max(MINVAL, inertia[1] + inertia[2] - inertia[0]) / mass * 6.0).sqrt(),
                (max(MINVAL, inertia[0] + inertia[2] - inertia[1]) / mass * 6.0).sqrt(),
                (max(MINVAL, inertia[0] + inertia[1] - inertia[2]) / mass * 6.0).sqrt(),
            ];
            let diam = (bx[0] + bx[1] + bx[2]) / 3.0;
            let p4 = |b: f64| b * b * b * b;
            let mut chain = Vec::new();
            let mut b = i;
            while b != 0 && ati(m.body_dofnum, b) == 0 {
                b = ati(m.body_parentid, b);
            }
            if b != 0 {
                let mut da = (m.body_dofadr.add(b).read() + m.body_dofnum.add(b).read() - 1) as i64;
                while da >= 0 {
                    chain.push(da as usize);
                    da = m.dof_parentid.add(da as usize).read() as i64;
                }
            }
            let others = (0..nv).filter(|d| !chain.contains(d)).collect();
            bodies.push(FluidBody {
                id: i,
                root: ati(m.body_rootid, i),
                visc_ang: -std::f64::consts::PI * diam * diam * diam * viscosity,
                visc_lin: -3.0 * std::f64::consts::PI * diam * viscosity,
                drag_lin: [
                    0.5 * density * bx[1] * bx[2],
                    0.5 * density * bx[0] * bx[2],
                    0.5 * density * bx[0] * bx[1],
                ],
                drag_ang: [
                    density * bx[0] * (p4(bx[1]) + p4(bx[2])),
                    density * bx[1] * (p4(bx[0]) + p4(bx[2])),
                    density * bx[2] * (p4(bx[0]) + p4(bx[1])),
                ],
                chain,
                others,
            });
        }
        let zeroed = (0..nv).filter(|j| bodies.iter().any(|b| b.others.contains(j))).collect();
        Some(BoxFluid { density, viscosity, wind, bodies, zeroed })
    }

    pub(super) fn params(&self) -> (f64, f64, [f64; 3]) {
        (self.density, self.viscosity, self.wind)
    }

    /// Adds the fluid forces to `qfrc_passive`, as `mj_passive`'s fluid loop does. Reads the
    /// position stage (`xipos`, `ximat`, `subtree_com`, `cdof`) and `cvel` (`mj_comVel`).
    ///
    /// # Safety
    /// `d` must belong to `m`, with `mj_fwdVelocity` (or at least `mj_comVel`) done.
    pub(super) unsafe fn apply(&self, d: &mut sys::mjData) {
        let (xipos, ximat, com, cvel, cdof) = (d.xipos, d.ximat, d.subtree_com, d.cvel, d.cdof);
        let qfrc = d.qfrc_passive;
        let v3 = |p: *const f64, i: usize| unsafe {
            [*p.add(3 * i), *p.add(3 * i + 1), *p.add(3 * i + 2)]
        };
        for b in &self.bodies {
            let pos = v3(xipos, b.id);
            let c = v3(com, b.root);
            let rot: [f64; 9] = std::array::from_fn(|k| unsafe { *ximat.add(9 * b.id + k) });
            let vel: [f64; 6] = std::array::from_fn(|k| unsafe { *cvel.add(6 * b.id + k) });
            // mj_objectVelocity(mjOBJ_BODY, flg_local=1) = mju_transformSpatial(cvel, motion).
            let dif = sub3(pos, c);
            let mut lvel = transform_motion(&vel, dif, &rot);
            // Wind in local coordinates, subtracted from the translational velocity.
            let lwind = transform_motion(
                &[0.0, 0.0, 0.0, self.wind[0], self.wind[1], self.wind[2]],
                dif,
                &rot,
            );
            for k in 3..6 {
                lvel[k] -= lwind[k];
            }
            let mut lfrc = [0.0; 6];
            if self.viscosity > 0.0 {
                for k in 0..3 {
                    lfrc[k] = lvel[k] * b.visc_ang;
                    lfrc[3 + k] = lvel[3 + k] * b.visc_lin;
                }
            }
            if self.density > 0.0 {
                for k in 0..3 {
                    lfrc[3 + k] -= b.drag_lin[k] * lvel[3 + k].abs() * lvel[3 + k];
                }
                for k in 0..3 {
                    lfrc[k] -= b.drag_ang[k] * lvel[k].abs() * lvel[k] / 64.0;
                }
            }
            // Rotate to world: bfrc = [torque; force].
            let torque = rot_vec_mat([lfrc[0], lfrc[1], lfrc[2]], &rot);
            let force = rot_vec_mat([lfrc[3], lfrc[4], lfrc[5]], &rot);
            // mj_applyFT(force, torque, xipos, body): point-com offset as mj_jac computes it.
            let offset = sub3(pos, c);
            for &da in &b.chain {
                let cd: [f64; 6] = std::array::from_fn(|k| unsafe { *cdof.add(6 * da + k) });
                let t = cross([cd[0], cd[1], cd[2]], offset);
                let jp = [cd[3] + t[0], cd[4] + t[1], cd[5] + t[2]];
                let jr = [cd[0], cd[1], cd[2]];
                let (qf, qt) = (mul_mat_t_vec(&jp, &force), mul_mat_t_vec(&jr, &torque));
                let q = &mut *qfrc.add(da);
                *q += qf;
                *q += qt;
            }
            // The columns outside the chain: mju_mulMatTVec over mj_jac's zeros gives +0.0 for a
            // finite force, whose addition is deferred (below); NaN otherwise, added here.
            if !force.iter().chain(&torque).all(|x| x.is_finite()) {
                let (mut zf, mut zt) = (0.0, 0.0);
                for &f in force.iter().filter(|&&f| f != 0.0) {
                    zf += 0.0 * f;
                }
                for &t in torque.iter().filter(|&&t| t != 0.0) {
                    zt += 0.0 * t;
                }
                for &j in &b.others {
                    let q = &mut *qfrc.add(j);
                    *q += zf;
                    *q += zt;
                }
            }
        }
        // The deferred `+= +0.0`s. Adding +0.0 commutes with any other addition in IEEE
        // arithmetic ((x + 0) + q = (x + q) + 0 for every x, q, signed zeros, infinities and NaNs
        // included) and is idempotent, so one per dof that received any equals them all in
        // MuJoCo's order: its only effect is turning a -0.0 into +0.0.
        for &j in &self.zeroed {
            *qfrc.add(j) += 0.0;
        }
    }
}

/// One column of mju_mulMatTVec(3 rows): zero, then `+= mat[r] * vec[r]` for the rows with a
/// nonzero multiplier, in order.
#[inline(always)]
fn mul_mat_t_vec(col: &[f64; 3], vec: &[f64; 3]) -> f64 {
    if vec[0] != 0.0 && vec[1] != 0.0 && vec[2] != 0.0 {
        return 0.0 + col[0] * vec[0] + col[1] * vec[1] + col[2] * vec[2];
    }
    let mut q = 0.0;
    for r in 0..3 {
        if vec[r] != 0.0 {
            q += col[r] * vec[r];
        }
    }
    q
}

fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// mju_cross.
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// mju_rotVecMat: mat · vec.
fn rot_vec_mat(v: [f64; 3], m: &[f64; 9]) -> [f64; 3] {
    [
        m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
        m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
        m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
    ]
}

/// mju_rotVecMatT: matᵀ · vec.
fn rot_vec_mat_t(v: [f64; 3], m: &[f64; 9]) -> [f64; 3] {
    [
        m[0] * v[0] + m[3] * v[1] + m[6] * v[2],
        m[1] * v[0] + m[4] * v[1] + m[7] * v[2],
        m[2] * v[0] + m[5] * v[1] + m[8] * v[2],
    ]
}

/// mju_transformSpatial(res, vec, flg_force=0, newpos, oldpos, rot) with dif = newpos − oldpos.
fn transform_motion(vec: &[f64; 6], dif: [f64; 3], rot: &[f64; 9]) -> [f64; 6] {
    let cros = cross(dif, [vec[0], vec[1], vec[2]]);
    let lin = sub3([vec[3], vec[4], vec[5]], cros);
    let a = rot_vec_mat_t([vec[0], vec[1], vec[2]], rot);
    let l = rot_vec_mat_t(lin, rot);
    [a[0], a[1], a[2], l[0], l[1], l[2]]
}
