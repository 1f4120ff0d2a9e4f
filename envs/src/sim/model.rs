//! `Model`: a compiled, immutable MuJoCo model (`mjModel`).

use std::ffi::{c_char, CStr, CString};
use std::path::Path;
use std::ptr::NonNull;

use mujoco_sys as sys;

use super::error::{SimError, SimResult};
use super::fluid::BoxFluid;
use super::{filter, handlers, xml};

/// Kinds of named objects we look up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjKind {
    Body,
    Joint,
    Geom,
    Site,
    Actuator,
    Mesh,
    Camera,
}

impl ObjKind {
    fn raw(self) -> sys::mjtObj {
        use sys::mjtObj_ as o;
        match self {
            ObjKind::Body => o::mjOBJ_BODY,
            ObjKind::Joint => o::mjOBJ_JOINT,
            ObjKind::Geom => o::mjOBJ_GEOM,
            ObjKind::Site => o::mjOBJ_SITE,
            ObjKind::Actuator => o::mjOBJ_ACTUATOR,
            ObjKind::Mesh => o::mjOBJ_MESH,
            ObjKind::Camera => o::mjOBJ_CAMERA,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            ObjKind::Body => "body",
            ObjKind::Joint => "joint",
            ObjKind::Geom => "geom",
            ObjKind::Site => "site",
            ObjKind::Actuator => "actuator",
            ObjKind::Mesh => "mesh",
            ObjKind::Camera => "camera",
        }
    }
}

/// A compiled MuJoCo model. Immutable once loaded; share it between threads behind an `Arc`
/// and give each thread its own [`Data`](super::Data).
pub struct Model {
    ptr: NonNull<sys::mjModel>,
    origin: String,
    /// The fluid model computed by this layer instead of `mj_passive` ([`Model::take_over_fluid`]).
    fluid: Option<Box<BoxFluid>>,
    /// The mesh boxes of the contact filter's shortcut, once opted in
    /// ([`Model::skip_separated_mesh_pairs`]).
    filtered: Option<Box<filter::MeshBoxes>>,
}

// SAFETY: MuJoCo only reads mjModel during simulation (`const mjModel*` everywhere), and this
// type exposes no way to mutate it after compilation.
unsafe impl Send for Model {}
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        if self.filtered.is_some() {
            filter::opt_out(self.ptr.as_ptr());
        }
        // SAFETY: we own the pointer, allocated by mj_loadXML / mj_copyModel.
        unsafe { sys::mj_deleteModel(self.ptr.as_ptr()) }
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("origin", &self.origin)
            .field("nq", &self.nq())
            .field("nv", &self.nv())
            .field("nu", &self.nu())
            .field("nbody", &self.nbody())
            .finish()
    }
}

const ERR_LEN: usize = 1024;

impl Model {
    /// Loads an MJCF (or URDF) file. Relative asset paths resolve against the file's directory.
    pub fn from_xml_file(path: impl AsRef<Path>) -> SimResult<Model> {
        let path = path.as_ref();
        handlers::init()?;
        // Read it ourselves first: a clear I/O error beats MuJoCo's, and it must be text.
        let text =
            std::fs::read(path).map_err(|source| SimError::Io { path: path.into(), source })?;
        let origin = path.display().to_string();
        if std::str::from_utf8(&text).is_err() {
            return Err(SimError::Xml { origin, message: "file is not UTF-8 text".into() });
        }
        let cpath = CString::new(path.as_os_str().as_encoded_bytes()).map_err(|_| {
            SimError::Xml { origin: origin.clone(), message: "path contains a NUL byte".into() }
        })?;
        // SAFETY: valid C string, no VFS, error buffer of the size we pass.
        unsafe { Self::load(&cpath, std::ptr::null(), origin) }
    }

    /// Loads an MJCF document held in memory. Relative mesh, texture and include paths resolve
    /// against `base_dir`, as if the string were a file there; `origin` names it in errors.
    pub fn from_xml_str(xml: &str, base_dir: impl AsRef<Path>, origin: &str) -> SimResult<Model> {
        handlers::init()?;
        let xml = xml::absolutize_asset_paths(xml, base_dir.as_ref(), origin)
            .map_err(|message| SimError::Xml { origin: origin.to_string(), message })?;
        let vfs = Vfs::with_file(VFS_NAME, xml.as_bytes()).ok_or_else(|| SimError::Xml {
            origin: origin.to_string(),
            message: format!("document of {} bytes does not fit MuJoCo's VFS", xml.len()),
        })?;
        let name = CString::new(VFS_NAME).expect("constant has no NUL");
        // SAFETY: the VFS lives until after the call; MuJoCo copies what it needs.
        unsafe { Self::load(&name, vfs.as_ptr(), origin.to_string()) }
    }

    unsafe fn load(name: &CStr, vfs: *const sys::mjVFS, origin: String) -> SimResult<Model> {
        let mut err = [0 as c_char; ERR_LEN];
        let loaded = handlers::guard(|| unsafe {
            sys::mj_loadXML(name.as_ptr(), vfs, err.as_mut_ptr(), ERR_LEN as i32)
        });
        let message = |err: &[c_char]| {
            // SAFETY: MuJoCo NUL-terminates within the buffer size it was given.
            let s = unsafe { CStr::from_ptr(err.as_ptr()) }.to_string_lossy().trim().to_string();
            if s.is_empty() {
                "unknown error".to_string()
            } else {
                s
            }
        };
        match loaded {
            Ok(ptr) => match NonNull::new(ptr) {
                Some(ptr) => Ok(Model { ptr, origin, fluid: None, filtered: None }),
                None => Err(SimError::Load { origin, message: message(&err) }),
            },
            Err(fatal) => Err(SimError::Load { origin, message: fatal }),
        }
    }

    /// Where this model came from (file path or the origin given to `from_xml_str`).
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The raw pointer, for FFI calls the safe layer does not wrap. Must not be mutated.
    pub fn ffi(&self) -> *const sys::mjModel {
        self.ptr.as_ptr()
    }

    fn raw(&self) -> &sys::mjModel {
        // SAFETY: valid for our lifetime, never mutated.
        unsafe { self.ptr.as_ref() }
    }

    pub fn nq(&self) -> usize {
        self.raw().nq as usize
    }
    pub fn nv(&self) -> usize {
        self.raw().nv as usize
    }
    pub fn nu(&self) -> usize {
        self.raw().nu as usize
    }
    pub fn na(&self) -> usize {
        self.raw().na as usize
    }
    pub fn nbody(&self) -> usize {
        self.raw().nbody as usize
    }
    pub fn njnt(&self) -> usize {
        self.raw().njnt as usize
    }
    pub fn ngeom(&self) -> usize {
        self.raw().ngeom as usize
    }
    pub fn nsite(&self) -> usize {
        self.raw().nsite as usize
    }
    pub fn ncam(&self) -> usize {
        self.raw().ncam as usize
    }
    pub fn nmesh(&self) -> usize {
        self.raw().nmesh as usize
    }
    /// Physics timestep in seconds.
    pub fn timestep(&self) -> f64 {
        self.raw().opt.timestep
    }
    /// Length of the flattened state `[time, qpos, qvel]`.
    pub fn state_len(&self) -> usize {
        1 + self.nq() + self.nv()
    }

    /// Id of the named object, or an error naming what is missing.
    pub fn id(&self, kind: ObjKind, name: &str) -> SimResult<usize> {
        let unknown = || SimError::UnknownName {
            model: self.origin.clone(),
            kind: kind.as_str(),
            name: name.to_string(),
        };
        let cname = CString::new(name).map_err(|_| unknown())?;
        // SAFETY: valid model and C string; mj_name2id returns -1 when absent.
        let id = unsafe { sys::mj_name2id(self.ffi(), kind.raw() as i32, cname.as_ptr()) };
        usize::try_from(id).map_err(|_| unknown())
    }
    pub fn body_id(&self, name: &str) -> SimResult<usize> {
        self.id(ObjKind::Body, name)
    }
    pub fn joint_id(&self, name: &str) -> SimResult<usize> {
        self.id(ObjKind::Joint, name)
    }
    pub fn geom_id(&self, name: &str) -> SimResult<usize> {
        self.id(ObjKind::Geom, name)
    }
    pub fn site_id(&self, name: &str) -> SimResult<usize> {
        self.id(ObjKind::Site, name)
    }
    pub fn actuator_id(&self, name: &str) -> SimResult<usize> {
        self.id(ObjKind::Actuator, name)
    }

    /// Name of object `id`, if it has one.
    pub fn name(&self, kind: ObjKind, id: usize) -> Option<&str> {
        // SAFETY: mj_id2name bounds-checks the id and returns NULL for unnamed/out-of-range.
        let p = unsafe { sys::mj_id2name(self.ffi(), kind.raw() as i32, id as i32) };
        if p.is_null() {
            return None;
        }
        // SAFETY: names live in the model's name buffer for the model's lifetime.
        unsafe { CStr::from_ptr(p) }.to_str().ok().filter(|s| !s.is_empty())
    }

    fn arr<T>(&self, ptr: *const T, len: usize) -> &[T] {
        if len == 0 || ptr.is_null() {
            return &[];
        }
        // SAFETY: MuJoCo arrays of the documented length, alive as long as the model.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }

    /// Start of joint `j` in qpos.
    pub fn jnt_qposadr(&self, j: usize) -> usize {
        self.arr(self.raw().jnt_qposadr, self.njnt())[j] as usize
    }
    /// Start of joint `j` in qvel.
    pub fn jnt_dofadr(&self, j: usize) -> usize {
        self.arr(self.raw().jnt_dofadr, self.njnt())[j] as usize
    }
    /// `[lo, hi]` control range of actuator `a`.
    pub fn actuator_ctrlrange(&self, a: usize) -> [f64; 2] {
        let r = self.arr(self.raw().actuator_ctrlrange, 2 * self.nu());
        [r[2 * a], r[2 * a + 1]]
    }
    /// Whether actuator `a` clamps its control to `actuator_ctrlrange`.
    pub fn actuator_ctrllimited(&self, a: usize) -> bool {
        self.arr(self.raw().actuator_ctrllimited, self.nu())[a] != 0
    }
    /// Vertical field of view of camera `c`, in degrees.
    pub fn cam_fovy(&self, c: usize) -> f64 {
        self.arr(self.raw().cam_fovy, self.ncam())[c]
    }
    /// Geom size parameters (meaning depends on the geom type).
    pub fn geom_size(&self, g: usize) -> [f64; 3] {
        let s = self.arr(self.raw().geom_size, 3 * self.ngeom());
        [s[3 * g], s[3 * g + 1], s[3 * g + 2]]
    }
    /// Body owning geom `g`.
    pub fn geom_bodyid(&self, g: usize) -> usize {
        self.arr(self.raw().geom_bodyid, self.ngeom())[g] as usize
    }
    /// Mass of body `b`.
    pub fn body_mass(&self, b: usize) -> f64 {
        self.arr(self.raw().body_mass, self.nbody())[b]
    }
    /// Initial (`qpos0`) configuration.
    pub fn qpos0(&self) -> &[f64] {
        self.arr(self.raw().qpos0, self.nq())
    }
    /// Diagonal inertia of body `b` in its inertial frame.
    pub fn body_inertia(&self, b: usize) -> [f64; 3] {
        let s = self.arr(self.raw().body_inertia, 3 * self.nbody());
        [s[3 * b], s[3 * b + 1], s[3 * b + 2]]
    }
    /// Mass of the subtree rooted at body `b` (set by the compiler / `mj_setConst`).
    pub fn body_subtreemass(&self, b: usize) -> f64 {
        self.arr(self.raw().body_subtreemass, self.nbody())[b]
    }
    /// Mean inverse inertia of body `b` at qpos0 (translation, rotation); scales constraints.
    pub fn body_invweight0(&self, b: usize) -> [f64; 2] {
        let s = self.arr(self.raw().body_invweight0, 2 * self.nbody());
        [s[2 * b], s[2 * b + 1]]
    }
    /// Diagonal inverse inertia of every dof at qpos0.
    pub fn dof_invweight0(&self) -> &[f64] {
        self.arr(self.raw().dof_invweight0, self.nv())
    }
    /// Bounding-sphere radius of geom `g`.
    pub fn geom_rbound(&self, g: usize) -> f64 {
        self.arr(self.raw().geom_rbound, self.ngeom())[g]
    }
    /// The model's mean body inertia statistic (solver scaling).
    pub fn stat_meaninertia(&self) -> f64 {
        self.raw().stat.meaninertia
    }

    /// Whether MuJoCo computes sensor data (`mjDSBL_SENSOR` clear).
    pub fn sensors_enabled(&self) -> bool {
        self.raw().opt.disableflags & sys::mjtDisableBit_::mjDSBL_SENSOR as i32 == 0
    }

    /// Turns MuJoCo's sensor stage on or off (`mjDSBL_SENSOR`, new in 2.2.2): `mj_sensorPos`,
    /// `mj_sensorVel` and `mj_sensorAcc` return at once, so `sensordata` stays zero and, for
    /// force/torque sensors, `mj_rnePostConstraint` is skipped (`cacc`, `cfrc_int`, `cfrc_ext`
    /// stay zero). Nothing else in MuJoCo reads those (engine_sensor.c is their only consumer;
    /// engine_core_smooth.c:1771-1936 writes them), so the state evolves bit for bit as with
    /// sensors on. Takes `&mut self`: only a model not yet shared can change.
    pub fn set_sensors_enabled(&mut self, on: bool) {
        let bit = sys::mjtDisableBit_::mjDSBL_SENSOR as i32;
        // SAFETY: &mut self: no Data or other thread can be reading this model.
        let opt = unsafe { &mut self.ptr.as_mut().opt };
        if on {
            opt.disableflags &= !bit;
        } else {
            opt.disableflags |= bit;
        }
    }

    /// Moves the inertia-box fluid forces (`<option density viscosity wind>`) out of MuJoCo's
    /// `mj_passive` into this layer, which computes them bit for bit as MuJoCo 2.2.2 does but
    /// only over the dofs each body's force reaches (see `sim/fluid.rs`). The model's density and
    /// viscosity become zero; [`Data::step1`](super::Data::step1), [`Data::forward`](super::Data::forward)
    /// and [`Data::step`](super::Data::step) add the forces after `mj_fwdVelocity`. Returns
    /// whether it did: not for a model without fluid, with ellipsoid-model geoms, or with the
    /// RK4 integrator (whose `mj_step` runs `mj_forward` internally, out of our reach).
    /// Takes `&mut self`: only a model not yet shared can change.
    pub fn take_over_fluid(&mut self) -> bool {
        let opt = &self.raw().opt;
        let (density, viscosity, wind) = (opt.density, opt.viscosity, opt.wind);
        let euler_or_implicit = opt.integrator != sys::mjtIntegrator_::mjINT_RK4 as i32;
        if self.fluid.is_some() || !(density > 0.0 || viscosity > 0.0) || !euler_or_implicit {
            return false;
        }
        // SAFETY: valid model; the table only reads it.
        let Some(fluid) = (unsafe { BoxFluid::build(self.raw(), density, viscosity, wind) }) else {
            return false;
        };
        // SAFETY: &mut self: no Data or other thread can be reading this model.
        let opt = unsafe { &mut self.ptr.as_mut().opt };
        opt.density = 0.0;
        opt.viscosity = 0.0;
        self.fluid = Some(Box::new(fluid));
        true
    }

    /// Lets the contact filter discard, without running the narrowphase, every box–mesh or
    /// mesh–mesh geom pair with more than the contact margin plus 1 mm between one mesh's
    /// bounding sphere and the other geom's box (a box geom, or the box holding a mesh's
    /// vertices in its frame): MuJoCo would find no contact in such a pair, so nothing changes
    /// but the time (see `sim/filter.rs`). Takes `&mut self`: only a model not yet simulated
    /// can opt in.
    pub fn skip_separated_mesh_pairs(&mut self) {
        if self.filtered.is_none() {
            // SAFETY: valid model; the table only reads it.
            let boxes = Box::new(unsafe { filter::MeshBoxes::build(self.raw()) });
            filter::opt_in(self.ptr.as_ptr(), &boxes);
            self.filtered = Some(boxes);
        }
    }

    /// Whether the model opted in to [`Model::skip_separated_mesh_pairs`].
    pub fn skips_separated_mesh_pairs(&self) -> bool {
        self.filtered.is_some()
    }

    /// Whether this layer computes the model's fluid forces ([`Model::take_over_fluid`]).
    pub fn fluid_taken_over(&self) -> bool {
        self.fluid.is_some()
    }

    /// The fluid model this layer computes, if it took it over.
    pub(super) fn fluid(&self) -> Option<&BoxFluid> {
        self.fluid.as_deref()
    }

    /// A private copy of this model with some physical parameters changed, then
    /// `mj_setConst` to recompute what the compiler derives from them (subtree masses, inverse
    /// weights, statistics). This is how a task re-sizes an object per episode without
    /// recompiling its XML.
    pub fn edited(
        &self,
        f: impl FnOnce(&mut ModelEditor<'_>) -> SimResult<()>,
    ) -> SimResult<Model> {
        // SAFETY: mj_copyModel allocates a deep copy (NULL on failure).
        let copy =
            handlers::guard(|| unsafe { sys::mj_copyModel(std::ptr::null_mut(), self.ffi()) })
                .ok()
                .and_then(NonNull::new)
                .ok_or_else(|| SimError::Alloc { model: self.origin.clone() })?;
        let mut model =
            Model { ptr: copy, origin: self.origin.clone(), fluid: None, filtered: None };
        f(&mut ModelEditor { model: &mut model })?;
        // SAFETY: a scratch mjData for the copy; mj_setConst only reads/writes the pair.
        let m = model.ptr.as_ptr();
        let result = handlers::guard(|| unsafe {
            let d = sys::mj_makeData(m);
            if d.is_null() {
                return false;
            }
            sys::mj_setConst(m, d);
            sys::mj_deleteData(d);
            true
        });
        // The copy inherits the zeroed density/viscosity; rebuild the fluid table from its
        // (possibly edited) masses and inertias.
        if let Some(f) = &self.fluid {
            let (density, viscosity, wind) = f.params();
            // SAFETY: valid model; the table only reads it.
            model.fluid =
                unsafe { BoxFluid::build(model.raw(), density, viscosity, wind) }.map(Box::new);
            assert!(model.fluid.is_some(), "edits cannot introduce ellipsoid fluid geoms");
        }
        if self.filtered.is_some() {
            model.skip_separated_mesh_pairs();
        }
        match result {
            Ok(true) => Ok(model),
            Ok(false) => Err(SimError::Alloc { model: model.origin.clone() }),
            Err(message) => Err(SimError::Fatal { call: "mj_setConst", message }),
        }
    }
}

/// Mutable access to a not-yet-shared model copy, for [`Model::edited`].
pub struct ModelEditor<'a> {
    model: &'a mut Model,
}

impl ModelEditor<'_> {
    fn slot<'s>(
        &'s mut self,
        ptr: *mut f64,
        len: usize,
        i: usize,
        width: usize,
        what: &'static str,
    ) -> SimResult<&'s mut [f64]> {
        if i >= len {
            return Err(SimError::Length { what, expected: len, got: i });
        }
        // SAFETY: MuJoCo array of len*width doubles owned by our private copy.
        Ok(unsafe { std::slice::from_raw_parts_mut(ptr.add(i * width), width) })
    }

    pub fn model(&self) -> &Model {
        self.model
    }
    pub fn set_geom_size(&mut self, g: usize, size: [f64; 3]) -> SimResult<()> {
        let (p, n) = (self.model.raw().geom_size, self.model.ngeom());
        self.slot(p, n, g, 3, "geom index")?.copy_from_slice(&size);
        Ok(())
    }
    pub fn set_geom_rbound(&mut self, g: usize, r: f64) -> SimResult<()> {
        let (p, n) = (self.model.raw().geom_rbound, self.model.ngeom());
        self.slot(p, n, g, 1, "geom index")?[0] = r;
        Ok(())
    }
    pub fn set_body_mass(&mut self, b: usize, mass: f64) -> SimResult<()> {
        let (p, n) = (self.model.raw().body_mass, self.model.nbody());
        self.slot(p, n, b, 1, "body index")?[0] = mass;
        Ok(())
    }
    pub fn set_body_inertia(&mut self, b: usize, inertia: [f64; 3]) -> SimResult<()> {
        let (p, n) = (self.model.raw().body_inertia, self.model.nbody());
        self.slot(p, n, b, 3, "body index")?.copy_from_slice(&inertia);
        Ok(())
    }
}

const VFS_NAME: &str = "__dgn_inline_model__.xml";

/// A heap-allocated MuJoCo virtual file system (the struct is ~2 MB: never on the stack).
struct Vfs(Box<std::mem::MaybeUninit<sys::mjVFS>>);

impl Vfs {
    fn with_file(name: &str, content: &[u8]) -> Option<Vfs> {
        let mut vfs = Vfs(Box::new_uninit());
        let cname = CString::new(name).ok()?;
        let size = i32::try_from(content.len()).ok()?;
        // SAFETY: mj_defaultVFS initialises the whole struct; mj_makeEmptyFileVFS allocates a
        // buffer of `size` bytes that we fill.
        unsafe {
            sys::mj_defaultVFS(vfs.0.as_mut_ptr());
            let raw = vfs.0.assume_init_mut();
            if sys::mj_makeEmptyFileVFS(raw, cname.as_ptr(), size) != 0 {
                return None; // Drop frees whatever was allocated
            }
            let idx = (raw.nfile - 1) as usize;
            std::ptr::copy_nonoverlapping(
                content.as_ptr(),
                raw.filedata[idx] as *mut u8,
                content.len(),
            );
        }
        Some(vfs)
    }

    fn as_ptr(&self) -> *const sys::mjVFS {
        self.0.as_ptr()
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        // SAFETY: initialised in with_file; frees the file buffers.
        unsafe { sys::mj_deleteVFS(self.0.assume_init_mut()) }
    }
}
