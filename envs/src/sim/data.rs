//! `Data`: the simulation state of one [`Model`] (`mjData`).

use std::ptr::NonNull;
use std::sync::Arc;

use mujoco_sys as sys;

use super::error::{SimError, SimResult};
use super::handlers;
use super::model::Model;

/// MuJoCo's warning counters (`mjtWarning`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Warning {
    Inertia,
    ContactFull,
    ConstraintFull,
    VGeomFull,
    BadQpos,
    BadQvel,
    BadQacc,
    BadCtrl,
}

impl Warning {
    pub const ALL: [Warning; 8] = [
        Warning::Inertia,
        Warning::ContactFull,
        Warning::ConstraintFull,
        Warning::VGeomFull,
        Warning::BadQpos,
        Warning::BadQvel,
        Warning::BadQacc,
        Warning::BadCtrl,
    ];

    fn index(self) -> usize {
        use sys::mjtWarning_ as w;
        (match self {
            Warning::Inertia => w::mjWARN_INERTIA,
            Warning::ContactFull => w::mjWARN_CONTACTFULL,
            Warning::ConstraintFull => w::mjWARN_CNSTRFULL,
            Warning::VGeomFull => w::mjWARN_VGEOMFULL,
            Warning::BadQpos => w::mjWARN_BADQPOS,
            Warning::BadQvel => w::mjWARN_BADQVEL,
            Warning::BadQacc => w::mjWARN_BADQACC,
            Warning::BadCtrl => w::mjWARN_BADCTRL,
        }) as usize
    }
}

/// One active contact, as far as task code needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    pub geom1: usize,
    pub geom2: usize,
    pub dist: f64,
    pub pos: [f64; 3],
}

/// Simulation state for one model. Owns its `mjData`, keeps the model alive, and may move
/// between threads but not be shared by them.
pub struct Data {
    ptr: NonNull<sys::mjData>,
    model: Arc<Model>,
}

// SAFETY: mjData is plain memory owned by this value; MuJoCo keeps no thread affinity. It is not
// Sync: every simulation call mutates it.
unsafe impl Send for Data {}

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: allocated by mj_makeData, owned by us.
        unsafe { sys::mj_deleteData(self.ptr.as_ptr()) }
    }
}

impl std::fmt::Debug for Data {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Data")
            .field("model", &self.model.origin())
            .field("time", &self.time())
            .finish()
    }
}

macro_rules! view {
    ($(#[$doc:meta])* $get:ident, $get_mut:ident, $field:ident, $len:expr) => {
        $(#[$doc])*
        pub fn $get(&self) -> &[f64] {
            let n = $len(&*self.model);
            // SAFETY: MuJoCo array of n doubles inside our mjData.
            unsafe { std::slice::from_raw_parts(self.raw().$field, n) }
        }
        $(#[$doc])*
        pub fn $get_mut(&mut self) -> &mut [f64] {
            let n = $len(&*self.model);
            // SAFETY: as above, and &mut self guarantees exclusive access.
            unsafe { std::slice::from_raw_parts_mut(self.raw_mut().$field, n) }
        }
    };
}

impl Data {
    /// Allocates fresh data for `model`, at `qpos0` with zero velocity.
    pub fn new(model: Arc<Model>) -> SimResult<Data> {
        // SAFETY: valid model; NULL on allocation failure.
        let ptr = handlers::guard(|| unsafe { sys::mj_makeData(model.ffi()) })
            .ok()
            .and_then(NonNull::new)
            .ok_or_else(|| SimError::Alloc { model: model.origin().to_string() })?;
        Ok(Data { ptr, model })
    }

    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Raw pointer for FFI calls the safe layer does not wrap.
    pub fn ffi(&mut self) -> *mut sys::mjData {
        self.ptr.as_ptr()
    }

    fn raw(&self) -> &sys::mjData {
        // SAFETY: valid for our lifetime.
        unsafe { self.ptr.as_ref() }
    }

    fn raw_mut(&mut self) -> &mut sys::mjData {
        // SAFETY: valid for our lifetime; &mut self is exclusive.
        unsafe { self.ptr.as_mut() }
    }

    /// Runs `f` on this model and data (they belong together: Data::new), turning a fatal MuJoCo
    /// error into `Err`. `f` must only make MuJoCo calls on the pair it is given.
    fn call(
        &mut self,
        name: &'static str,
        f: unsafe fn(&Model, *mut sys::mjData),
    ) -> SimResult<()> {
        let (model, d) = (&*self.model, self.ptr.as_ptr());
        // SAFETY: model and data belong together (Data::new) and are valid.
        match handlers::guard(|| unsafe { f(model, d) }) {
            Ok(()) => Ok(()),
            Err(message) => {
                // The unwind skipped MuJoCo's stack bookkeeping: reset to a consistent state.
                self.reset();
                Err(SimError::Fatal { call: name, message })
            }
        }
    }

    /// One full physics step (`mj_step`). With the fluid taken over
    /// ([`Model::take_over_fluid`], which only does so for the Euler and implicit integrators)
    /// it is `step1` + `step2`, which is what `mj_step` computes for those integrators
    /// (engine_forward.c:742-823: the same stages in the same order; `mj_step1` also evaluates
    /// the energy, which clears it when disabled).
    pub fn step(&mut self) -> SimResult<()> {
        if self.model.fluid().is_none() {
            return self.call("mj_step", |m, d| unsafe { sys::mj_step(m.ffi(), d) });
        }
        self.step1()?;
        self.step2()
    }
    /// First half of a step: position and velocity dependent computations (`mj_step1`).
    pub fn step1(&mut self) -> SimResult<()> {
        if self.model.fluid().is_none() {
            return self.call("mj_step1", |m, d| unsafe { sys::mj_step1(m.ffi(), d) });
        }
        self.call("mj_step1", step1_with_fluid)
    }
    /// Second half of a step: forces, acceleration and integration (`mj_step2`).
    pub fn step2(&mut self) -> SimResult<()> {
        self.call("mj_step2", |m, d| unsafe { sys::mj_step2(m.ffi(), d) })
    }
    /// Forward dynamics without integration (`mj_forward`).
    pub fn forward(&mut self) -> SimResult<()> {
        if self.model.fluid().is_none() {
            return self.call("mj_forward", |m, d| unsafe { sys::mj_forward(m.ffi(), d) });
        }
        self.call("mj_forward", forward_with_fluid)
    }

    /// Back to `qpos0`, zero velocity, time 0, warning counters cleared (`mj_resetData`).
    pub fn reset(&mut self) {
        // SAFETY: valid pair; mj_resetData only writes memory.
        unsafe { sys::mj_resetData(self.model.ffi(), self.ptr.as_ptr()) }
    }

    pub fn time(&self) -> f64 {
        self.raw().time
    }
    pub fn set_time(&mut self, t: f64) {
        self.raw_mut().time = t;
    }

    view!(
        /// Joint positions (nq).
        qpos, qpos_mut, qpos, Model::nq);
    view!(
        /// Joint velocities (nv).
        qvel, qvel_mut, qvel, Model::nv);
    view!(
        /// Actuator controls (nu).
        ctrl, ctrl_mut, ctrl, Model::nu);
    view!(
        /// Joint accelerations (nv).
        qacc, qacc_mut, qacc, Model::nv);
    view!(
        /// Gravity, Coriolis and centrifugal forces (nv), valid after `forward`/`step1`.
        qfrc_bias, qfrc_bias_mut, qfrc_bias, Model::nv);
    view!(
        /// The constraint solver's warm start (nv): the previous accelerations, which every
        /// forward pass both reads and overwrites.
        qacc_warmstart, qacc_warmstart_mut, qacc_warmstart, Model::nv);
    view!(
        /// Applied generalised forces (nv).
        qfrc_applied, qfrc_applied_mut, qfrc_applied, Model::nv);

    /// The robosuite/robomimic flattened state `[time, qpos, qvel]`. Activations, controls and
    /// warm-start are not part of it, exactly as robosuite's `get_state().flatten()`.
    pub fn state(&self) -> Vec<f64> {
        let mut s = Vec::with_capacity(self.model.state_len());
        s.push(self.time());
        s.extend_from_slice(self.qpos());
        s.extend_from_slice(self.qvel());
        s
    }

    /// Sets `[time, qpos, qvel]`; a slice of the wrong length is an error and changes nothing.
    pub fn set_state(&mut self, state: &[f64]) -> SimResult<()> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        if state.len() != 1 + nq + nv {
            return Err(SimError::StateLength {
                model: self.model.origin().to_string(),
                expected: 1 + nq + nv,
                got: state.len(),
                nq,
                nv,
            });
        }
        self.set_time(state[0]);
        self.qpos_mut().copy_from_slice(&state[1..1 + nq]);
        self.qvel_mut().copy_from_slice(&state[1 + nq..]);
        Ok(())
    }

    fn vec3(&self, p: *const f64, i: usize, n: usize) -> [f64; 3] {
        assert!(i < n, "index {i} out of range (0..{n})");
        // SAFETY: bounds checked against the model's count.
        unsafe { [*p.add(3 * i), *p.add(3 * i + 1), *p.add(3 * i + 2)] }
    }

    fn mat9(&self, p: *const f64, i: usize, n: usize) -> [f64; 9] {
        assert!(i < n, "index {i} out of range (0..{n})");
        let mut m = [0.0; 9];
        // SAFETY: bounds checked against the model's count.
        unsafe { std::ptr::copy_nonoverlapping(p.add(9 * i), m.as_mut_ptr(), 9) };
        m
    }

    /// World position of site `i` (after kinematics).
    pub fn site_xpos(&self, i: usize) -> [f64; 3] {
        self.vec3(self.raw().site_xpos, i, self.model.nsite())
    }
    /// World orientation of site `i`, row-major 3×3.
    pub fn site_xmat(&self, i: usize) -> [f64; 9] {
        self.mat9(self.raw().site_xmat, i, self.model.nsite())
    }
    /// World position of body `i`'s frame.
    pub fn body_xpos(&self, i: usize) -> [f64; 3] {
        self.vec3(self.raw().xpos, i, self.model.nbody())
    }
    /// World orientation of body `i`'s frame, row-major 3×3.
    pub fn body_xmat(&self, i: usize) -> [f64; 9] {
        self.mat9(self.raw().xmat, i, self.model.nbody())
    }
    /// World orientation of body `i`'s frame as a quaternion, MuJoCo's `wxyz` order.
    pub fn body_xquat(&self, i: usize) -> [f64; 4] {
        assert!(i < self.model.nbody(), "body {i} out of range");
        // SAFETY: bounds checked.
        let p = unsafe { self.raw().xquat.add(4 * i) };
        unsafe { [*p, *p.add(1), *p.add(2), *p.add(3)] }
    }
    /// World position of geom `i`.
    pub fn geom_xpos(&self, i: usize) -> [f64; 3] {
        self.vec3(self.raw().geom_xpos, i, self.model.ngeom())
    }
    /// World orientation of geom `i`, row-major 3×3.
    pub fn geom_xmat(&self, i: usize) -> [f64; 9] {
        self.mat9(self.raw().geom_xmat, i, self.model.ngeom())
    }

    /// World position of camera `i`.
    pub fn cam_xpos(&self, i: usize) -> [f64; 3] {
        self.vec3(self.raw().cam_xpos, i, self.model.ncam())
    }
    /// World orientation of camera `i`, row-major 3×3: it looks along −z with +y up.
    pub fn cam_xmat(&self, i: usize) -> [f64; 9] {
        self.mat9(self.raw().cam_xmat, i, self.model.ncam())
    }

    /// Site Jacobians (`mj_jacSite`): translational and rotational, each 3×nv row-major.
    pub fn jac_site(&mut self, site: usize, jacp: &mut [f64], jacr: &mut [f64]) -> SimResult<()> {
        let nv = self.model.nv();
        assert!(site < self.model.nsite(), "site {site} out of range");
        for (what, s) in [("jacp", &*jacp), ("jacr", &*jacr)] {
            if s.len() != 3 * nv {
                return Err(SimError::Length {
                    what: if what == "jacp" { "mj_jacSite jacp" } else { "mj_jacSite jacr" },
                    expected: 3 * nv,
                    got: s.len(),
                });
            }
        }
        let (m, d) = (self.model.ffi(), self.ptr.as_ptr());
        // SAFETY: buffers have 3*nv doubles, site id checked.
        unsafe { sys::mj_jacSite(m, d, jacp.as_mut_ptr(), jacr.as_mut_ptr(), site as i32) };
        Ok(())
    }

    /// Body-origin Jacobians (`mj_jacBody`): translational and rotational, each 3×nv row-major.
    pub fn jac_body(&mut self, body: usize, jacp: &mut [f64], jacr: &mut [f64]) -> SimResult<()> {
        let nv = self.model.nv();
        assert!(body < self.model.nbody(), "body {body} out of range");
        if jacp.len() != 3 * nv || jacr.len() != 3 * nv {
            return Err(SimError::Length {
                what: "mj_jacBody output",
                expected: 3 * nv,
                got: jacp.len().min(jacr.len()),
            });
        }
        let (m, d) = (self.model.ffi(), self.ptr.as_ptr());
        // SAFETY: buffers have 3*nv doubles, body id checked.
        unsafe { sys::mj_jacBody(m, d, jacp.as_mut_ptr(), jacr.as_mut_ptr(), body as i32) };
        Ok(())
    }

    /// Dense joint-space inertia matrix (`mj_fullM` of `qM`), nv×nv row-major.
    pub fn full_mass_matrix(&self, out: &mut [f64]) -> SimResult<()> {
        let nv = self.model.nv();
        if out.len() != nv * nv {
            return Err(SimError::Length {
                what: "mj_fullM output",
                expected: nv * nv,
                got: out.len(),
            });
        }
        // SAFETY: out holds nv*nv doubles; qM is valid after forward/step1.
        unsafe { sys::mj_fullM(self.model.ffi(), out.as_mut_ptr(), self.raw().qM) };
        Ok(())
    }

    /// How often MuJoCo raised `w` since the last reset.
    pub fn warning_count(&self, w: Warning) -> i32 {
        self.raw().warning[w.index()].number
    }

    /// True once MuJoCo has detected a diverging simulation (bad qpos, qvel or qacc: it resets
    /// the state itself when that happens, so the trajectory is no longer physical).
    pub fn is_unstable(&self) -> bool {
        [Warning::BadQpos, Warning::BadQvel, Warning::BadQacc]
            .iter()
            .any(|&w| self.warning_count(w) > 0)
    }

    /// True once the contact or constraint buffers overflowed (`nconmax`/`njmax` too small):
    /// MuJoCo then silently drops contacts, so the result is no longer the full physics.
    pub fn capacity_exceeded(&self) -> bool {
        self.warning_count(Warning::ContactFull) > 0
            || self.warning_count(Warning::ConstraintFull) > 0
    }

    /// Number of active contacts.
    pub fn ncon(&self) -> usize {
        self.raw().ncon as usize
    }

    /// The active contacts.
    pub fn contacts(&self) -> impl Iterator<Item = Contact> + '_ {
        let n = self.ncon();
        let base = self.raw().contact;
        (0..n).map(move |i| {
            // SAFETY: i < ncon ≤ allocated contacts.
            let c = unsafe { &*base.add(i) };
            Contact { geom1: c.geom1 as usize, geom2: c.geom2 as usize, dist: c.dist, pos: c.pos }
        })
    }
}

/// `mj_step1` (engine_forward.c:780-796) with the fluid forces this layer computes added right
/// after `mj_fwdVelocity`, where `mj_passive` would have added them (see `sim/fluid.rs`).
///
/// # Safety
/// `d` belongs to `model`, which has taken over its fluid.
unsafe fn step1_with_fluid(model: &Model, d: *mut sys::mjData) {
    let m = model.ffi();
    unsafe {
        sys::mj_checkPos(m, d);
        sys::mj_checkVel(m, d);
        sys::mj_fwdPosition(m, d);
        sys::mj_sensorPos(m, d);
        sys::mj_energyPos(m, d);
        velocity_with_fluid(model, d);
        sys::mj_sensorVel(m, d);
        sys::mj_energyVel(m, d);
        if let Some(cb) = *std::ptr::addr_of!(sys::mjcb_control) {
            cb(m, d);
        }
    }
}

/// `mj_forward` = `mj_forwardSkip(mjSTAGE_NONE, 0)` (engine_forward.c:693-731) with the fluid
/// forces added after `mj_fwdVelocity`: the position and velocity stages here, then
/// `mj_forwardSkip(mjSTAGE_VEL, 0)` for the rest (control callback, actuation, acceleration,
/// constraint solve, acceleration sensors).
///
/// # Safety
/// As [`step1_with_fluid`].
unsafe fn forward_with_fluid(model: &Model, d: *mut sys::mjData) {
    let m = model.ffi();
    unsafe {
        let energy = (*m).opt.enableflags & sys::mjtEnableBit_::mjENBL_ENERGY as i32 != 0;
        sys::mj_fwdPosition(m, d);
        sys::mj_sensorPos(m, d);
        if energy {
            sys::mj_energyPos(m, d);
        }
        velocity_with_fluid(model, d);
        sys::mj_sensorVel(m, d);
        if energy {
            sys::mj_energyVel(m, d);
        }
        sys::mj_forwardSkip(m, d, sys::mjtStage_::mjSTAGE_VEL as i32, 0);
    }
}

/// `mj_fwdVelocity`, then the fluid forces into `qfrc_passive`.
unsafe fn velocity_with_fluid(model: &Model, d: *mut sys::mjData) {
    unsafe {
        sys::mj_fwdVelocity(model.ffi(), d);
        if let Some(f) = model.fluid() {
            f.apply(&mut *d);
        }
    }
}
