//! Offscreen rendering of a simulation into RGB images, headless: MuJoCo's own renderer
//! (`mjv_updateScene`, `mjr_render`, `mjr_readPixels`) in an EGL context of Mesa's software
//! rasteriser ([`super::egl`]). No display and no GPU are needed.
//!
//! What the picture shows: the scenes under `assets/` keep only robosuite's *collision* geoms
//! (the visual meshes and textures are not shipped), so the robot is drawn as its collision
//! meshes and the objects as their collision boxes, cylinders and meshes. [`Look::Groups`]
//! recolours them by role (arm, gripper, table, floor) so a frame reads at a glance; the object
//! colours are the models' own.
//!
//! ```
//! use envs::sim::{Camera, Look, Renderer};
//! use envs::{EnvConfig, RobosuiteEnv, TaskKind};
//!
//! let mut env = RobosuiteEnv::new(EnvConfig::new(TaskKind::Lift))?;
//! let mut renderer = Renderer::new(160, 120, Look::Groups)?;
//! let frame = renderer.render(env.data_mut(), &Camera::parse("agentview"), None)?;
//! assert_eq!(frame.rgb.len(), 160 * 120 * 3);
//! # Ok::<(), envs::sim::SimError>(())
//! ```

use std::sync::Arc;

use mujoco_sys as sys;

use super::egl::GlContext;
use super::error::{SimError, SimResult};
use super::handlers;
use super::model::{Model, ObjKind};
use super::Data;

/// Where the picture is taken from.
#[derive(Debug, Clone, PartialEq)]
pub enum Camera {
    /// A camera of the model by name: robosuite's `frontview`, `agentview`, `birdview`,
    /// `sideview`, `robot0_robotview`, `robot0_eye_in_hand`.
    Named(String),
    /// A free camera orbiting `lookat` (degrees, metres), as MuJoCo's viewer has it.
    Free { lookat: [f64; 3], distance: f64, azimuth: f64, elevation: f64 },
}

impl Camera {
    /// `free` for [`Camera::Free`]'s default view of the table, else a camera name.
    pub fn parse(s: &str) -> Camera {
        if s == "free" {
            Camera::Free {
                lookat: [0.0, 0.0, 0.9],
                distance: 1.8,
                azimuth: 150.0,
                elevation: -25.0,
            }
        } else {
            Camera::Named(s.to_string())
        }
    }
}

/// How geoms are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Look {
    /// The models' own `rgba` (robosuite's collision colours: a green arm, a blue gripper).
    Plain,
    /// By role: a white arm, a dark grey gripper, a black mount, a wooden table, a grey floor
    /// and a pale sky behind (where nothing was drawn); objects keep their own colours, and an
    /// object's untextured visual twin (`<name>_vis`, in a file's full model) is hidden. Sites
    /// are hidden, as robosuite's renders hide them (its grippers' `visualize` off).
    #[default]
    Groups,
}

const ARM: [f32; 4] = [0.88, 0.88, 0.90, 1.0];
const GRIPPER: [f32; 4] = [0.20, 0.20, 0.23, 1.0];
const MOUNT: [f32; 4] = [0.12, 0.12, 0.14, 1.0];
const TABLE: [f32; 4] = [0.62, 0.47, 0.32, 1.0];
const FLOOR: [f32; 4] = [0.40, 0.42, 0.45, 1.0];

/// How one geom is drawn under a [`Look`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Paint {
    Own,
    Colour([f32; 4]),
    Hidden,
}

impl Look {
    /// How each geom of `model` is drawn.
    fn paints(self, model: &Model) -> Vec<Paint> {
        let named = |n: &str| model.id(ObjKind::Geom, n).is_ok();
        (0..model.ngeom())
            .map(|g| {
                let name = model.name(ObjKind::Geom, g).unwrap_or("");
                match self {
                    Look::Plain => Paint::Own,
                    Look::Groups if name.starts_with("robot0_") => Paint::Colour(ARM),
                    Look::Groups if name.starts_with("gripper0_") => Paint::Colour(GRIPPER),
                    Look::Groups if name.starts_with("mount0_") => Paint::Colour(MOUNT),
                    Look::Groups if name.starts_with("table") => Paint::Colour(TABLE),
                    Look::Groups if name == "floor" => Paint::Colour(FLOOR),
                    // A file's full model (a demo's model_file) keeps an object's visual twin,
                    // whose texture is not shipped: it would hide the coloured collision geom.
                    Look::Groups if name.strip_suffix("_vis").is_some_and(&named) => Paint::Hidden,
                    Look::Groups => Paint::Own,
                }
            })
            .collect()
    }
}

/// An RGB image, rows top to bottom, 3 bytes per pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
}

impl Image {
    /// A `width × height` image of one colour.
    pub fn filled(width: usize, height: usize, colour: [u8; 3]) -> Image {
        Image { width, height, rgb: colour.repeat(width * height) }
    }

    /// The pixel at column `x`, row `y` (from the top).
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * self.width + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Copies `src` in with its top-left corner at (`x`, `y`), clipped to this image.
    pub fn blit(&mut self, src: &Image, x: usize, y: usize) {
        let w = src.width.min(self.width.saturating_sub(x));
        for row in 0..src.height.min(self.height.saturating_sub(y)) {
            let d = 3 * ((y + row) * self.width + x);
            let s = 3 * row * src.width;
            self.rgb[d..d + 3 * w].copy_from_slice(&src.rgb[s..s + 3 * w]);
        }
    }

    /// Paints a frame `thickness` pixels wide along the edges.
    pub fn frame(&mut self, thickness: usize, colour: [u8; 3]) {
        for y in 0..self.height {
            for x in 0..self.width {
                let edge = x < thickness
                    || y < thickness
                    || x + thickness >= self.width
                    || y + thickness >= self.height;
                if edge {
                    let i = 3 * (y * self.width + x);
                    self.rgb[i..i + 3].copy_from_slice(&colour);
                }
            }
        }
    }
}

/// Text drawn in the top-left corner: two columns, lines separated by `\n` (MuJoCo's own
/// font, so no system fonts are needed).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Caption {
    pub labels: String,
    pub values: String,
}

/// What a MuJoCo render context was built from: its meshes, textures, heightfields and skins
/// are uploaded once, so another model with the same ones (Lift's per-episode cube size)
/// reuses it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Assets {
    nmesh: i32,
    nmeshvert: i32,
    ntex: i32,
    ntexdata: i32,
    nhfield: i32,
    nskin: i32,
}

impl Assets {
    fn of(m: &sys::mjModel) -> Assets {
        Assets {
            nmesh: m.nmesh,
            nmeshvert: m.nmeshvert,
            ntex: m.ntex,
            ntexdata: m.ntexdata,
            nhfield: m.nhfield,
            nskin: m.nskin,
        }
    }
}

/// The model the render context's assets came from, the model last drawn (which may differ
/// in anything but its assets) and its geoms' colours under the look.
struct Prepared {
    assets: Assets,
    model: Arc<Model>,
    paints: Vec<Paint>,
}

/// Renders a [`Data`] into [`Image`]s of one size. Owns an OpenGL context, MuJoCo's abstract
/// scene (`mjvScene`) and its GPU-side context (`mjrContext`). Not `Send`: the GL context
/// belongs to the thread that made it.
pub struct Renderer {
    width: usize,
    height: usize,
    look: Look,
    /// Multisamples per pixel of the offscreen buffer (anti-aliasing).
    samples: i32,
    scene: Box<sys::mjvScene>,
    context: Box<sys::mjrContext>,
    option: sys::mjvOption,
    /// What the scene and render context were last built for.
    made_for: Option<Prepared>,
    pixels: Vec<u8>,
    depth: Vec<f32>,
    gl: GlContext,
}

/// The image sides a [`Renderer`] takes, in pixels.
pub const SIDE_PIXELS: std::ops::RangeInclusive<usize> = 16..=4096;

/// MuJoCo's default `offsamples`. Mesa's software rasteriser pays for it: a 320x240 Lift
/// frame takes ~3x as long as without (`dgn bench render --msaa`).
pub const DEFAULT_SAMPLES: i32 = 4;

/// Geoms in the abstract scene: the tasks have at most ~100, plus decor.
const MAX_GEOM: i32 = 2000;

impl Renderer {
    /// A renderer of `width × height` images (each side in [`SIDE_PIXELS`]).
    pub fn new(width: usize, height: usize, look: Look) -> SimResult<Renderer> {
        handlers::init()?;
        if !SIDE_PIXELS.contains(&width) || !SIDE_PIXELS.contains(&height) {
            let (lo, hi) = (SIDE_PIXELS.start(), SIDE_PIXELS.end());
            return Err(SimError::Render {
                message: format!("image size {width}x{height}: each side must be {lo} to {hi}"),
            });
        }
        let gl = GlContext::new().map_err(|message| SimError::Render { message })?;
        // SAFETY: the mjv/mjr default initialisers fill plain structs.
        let (scene, context, option) = unsafe {
            let mut scene: Box<sys::mjvScene> = Box::default();
            sys::mjv_defaultScene(&mut *scene);
            let mut context: Box<sys::mjrContext> = Box::default();
            sys::mjr_defaultContext(&mut *context);
            let mut option = sys::mjvOption::default();
            sys::mjv_defaultOption(&mut option);
            if look == Look::Groups {
                option.sitegroup = [0; 6];
            }
            (scene, context, option)
        };
        Ok(Renderer {
            width,
            height,
            look,
            samples: DEFAULT_SAMPLES,
            scene,
            context,
            option,
            made_for: None,
            pixels: vec![0; 3 * width * height],
            depth: vec![0.0; width * height],
            gl,
        })
    }

    /// Anti-aliasing: `samples` per pixel (0 or 1: none; at most 16).
    pub fn with_multisamples(mut self, samples: u32) -> SimResult<Renderer> {
        if samples > 16 {
            return Err(SimError::Render {
                message: format!("{samples} multisamples: expected 0 to 16"),
            });
        }
        self.gl.make_current().map_err(|message| SimError::Render { message })?;
        self.free();
        self.samples = samples as i32;
        Ok(self)
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }

    /// (Re)builds the scene and render context for `model` unless it has the same assets as
    /// the one they were built for.
    fn prepare(&mut self, model: &Arc<Model>) -> SimResult<()> {
        // SAFETY: a live model, only read.
        let assets = Assets::of(unsafe { &*model.ffi() });
        if let Some(p) = self.made_for.as_mut().filter(|p| p.assets == assets) {
            if !Arc::ptr_eq(&p.model, model) {
                p.model = model.clone();
                p.paints = self.look.paints(model);
            }
            return Ok(());
        }
        self.free();
        // The offscreen buffer's size comes from the model (`<visual><global offwidth>`, 640x480
        // by default): build the context from a copy that asks for this renderer's size.
        let font = if self.height >= 400 { 150 } else { 100 };
        let (w, h) = (self.width as i32, self.height as i32);
        let (scene, context, samples) = (&mut *self.scene, &mut *self.context, self.samples);
        let built = handlers::guard(|| unsafe {
            // SAFETY: deep copy of a live model, freed below; mjv/mjr calls on our own structs
            // with our GL context current.
            let copy = sys::mj_copyModel(std::ptr::null_mut(), model.ffi());
            if copy.is_null() {
                return false;
            }
            (*copy).vis.global.offwidth = w.max((*copy).vis.global.offwidth);
            (*copy).vis.global.offheight = h.max((*copy).vis.global.offheight);
            (*copy).vis.quality.offsamples = samples;
            sys::mjv_makeScene(copy, scene, MAX_GEOM);
            sys::mjr_makeContext(copy, context, font);
            sys::mj_deleteModel(copy);
            true
        });
        match built {
            Ok(true) => {}
            Ok(false) => return Err(SimError::Alloc { model: model.origin().to_string() }),
            Err(message) => {
                return Err(SimError::Render {
                    message: format!("mjr_makeContext for {}: {message}", model.origin()),
                })
            }
        }
        if self.context.offWidth < w || self.context.offHeight < h {
            return Err(SimError::Render {
                message: format!(
                    "the OpenGL offscreen buffer is {}x{}, smaller than the {w}x{h} asked for",
                    self.context.offWidth, self.context.offHeight
                ),
            });
        }
        // SAFETY: our context, current on this thread.
        unsafe {
            sys::mjr_setBuffer(sys::mjtFramebuffer_::mjFB_OFFSCREEN as i32, &mut *self.context)
        };
        let paints = self.look.paints(model);
        self.made_for = Some(Prepared { assets, model: model.clone(), paints });
        Ok(())
    }

    /// The camera struct for `camera` in `model`, or an error listing the model's cameras.
    fn camera(model: &Model, camera: &Camera) -> SimResult<sys::mjvCamera> {
        let mut cam = sys::mjvCamera::default();
        // SAFETY: fills a plain struct.
        unsafe { sys::mjv_defaultCamera(&mut cam) };
        match camera {
            Camera::Named(name) => {
                let id = model.id(ObjKind::Camera, name).map_err(|_| SimError::UnknownCamera {
                    model: model.origin().to_string(),
                    name: name.clone(),
                    available: (0..model.ncam())
                        .filter_map(|c| model.name(ObjKind::Camera, c).map(str::to_string))
                        .collect(),
                })?;
                cam.type_ = sys::mjtCamera_::mjCAMERA_FIXED as i32;
                cam.fixedcamid = id as i32;
            }
            Camera::Free { lookat, distance, azimuth, elevation } => {
                cam.type_ = sys::mjtCamera_::mjCAMERA_FREE as i32;
                cam.lookat = *lookat;
                cam.distance = *distance;
                cam.azimuth = *azimuth;
                cam.elevation = *elevation;
            }
        }
        Ok(cam)
    }

    /// Renders `data`'s current state (its positions, as the last forward pass left them) from
    /// `camera`, with an optional caption. The same state renders to the same image.
    pub fn render(
        &mut self,
        data: &mut Data,
        camera: &Camera,
        caption: Option<&Caption>,
    ) -> SimResult<Image> {
        let model = data.model().clone();
        let mut cam = Self::camera(&model, camera)?;
        self.gl.make_current().map_err(|message| SimError::Render { message })?;
        self.prepare(&model)?;
        let text = caption
            .map(|c| {
                let cs = |s: &str| std::ffi::CString::new(s.replace('\0', " ")).expect("no NUL");
                (cs(&c.labels), cs(&c.values))
            })
            .filter(|(l, v)| !l.is_empty() || !v.is_empty());
        let (w, h) = (self.width as i32, self.height as i32);
        let viewport = sys::mjrRect { left: 0, bottom: 0, width: w, height: h };
        let paints = &self.made_for.as_ref().expect("prepared").paints;
        let d = data.ffi();
        let (scene, context, option) = (&mut *self.scene, &*self.context, &self.option);
        let (pixels, depth) = (&mut self.pixels, &mut self.depth);
        let (sky, width) = (self.look == Look::Groups, self.width);
        handlers::guard(|| unsafe {
            // SAFETY: live model and data of that model; our scene and context, built for a
            // model with these assets, with the GL context current.
            sys::mjv_updateScene(
                model.ffi(),
                d,
                option,
                std::ptr::null(),
                &mut cam,
                sys::mjtCatBit_::mjCAT_ALL as i32,
                scene,
            );
            repaint(scene, paints);
            sys::mjr_render(viewport, scene, context);
            if sky {
                // The sky goes under the caption: paint it, and write the frame back.
                sys::mjr_readPixels(pixels.as_mut_ptr(), depth.as_mut_ptr(), viewport, context);
                paint_sky(pixels, depth, width);
                if text.is_some() {
                    sys::mjr_drawPixels(pixels.as_ptr(), std::ptr::null(), viewport, context);
                }
            }
            if let Some((labels, values)) = &text {
                sys::mjr_overlay(
                    sys::mjtFont_::mjFONT_NORMAL as i32,
                    sys::mjtGridPos_::mjGRID_TOPLEFT as i32,
                    viewport,
                    labels.as_ptr(),
                    values.as_ptr(),
                    context,
                );
            }
            if !sky || text.is_some() {
                sys::mjr_readPixels(pixels.as_mut_ptr(), std::ptr::null_mut(), viewport, context);
            }
        })
        .map_err(|message| SimError::Fatal { call: "mjr_render", message })?;
        // OpenGL's rows run bottom-up.
        let row = 3 * self.width;
        let rgb = self.pixels.chunks_exact(row).rev().flatten().copied().collect();
        Ok(Image { width: self.width, height: self.height, rgb })
    }

    fn free(&mut self) {
        if self.made_for.take().is_some() {
            // SAFETY: frees what prepare allocated, with our GL context current.
            unsafe {
                sys::mjr_freeContext(&mut *self.context);
                sys::mjv_freeScene(&mut *self.scene);
            }
        }
    }
}

/// Fills the pixels nothing was drawn at (depth still at the far plane) with a vertical
/// gradient; `pixels` and `depth` run bottom-up, as OpenGL reads them.
fn paint_sky(pixels: &mut [u8], depth: &[f32], width: usize) {
    let height = depth.len() / width;
    for (row, (px, d)) in
        pixels.chunks_exact_mut(3 * width).zip(depth.chunks_exact(width)).enumerate()
    {
        let up = row as f32 / height.max(1) as f32;
        let sky = [185.0 - 60.0 * up, 200.0 - 45.0 * up, 215.0 - 20.0 * up].map(|c| c as u8);
        for (p, &z) in px.chunks_exact_mut(3).zip(d) {
            if z >= 1.0 {
                p.copy_from_slice(&sky);
            }
        }
    }
}

/// Applies a [`Look`]'s paints to the model geoms of the abstract scene, dropping the hidden.
///
/// # Safety
/// `scene` must come from `mjv_updateScene`.
unsafe fn repaint(scene: &mut sys::mjvScene, paints: &[Paint]) {
    if scene.geoms.is_null() {
        return;
    }
    // SAFETY: mjv_updateScene filled `ngeom` entries of `geoms`.
    let geoms = unsafe { std::slice::from_raw_parts_mut(scene.geoms, scene.ngeom as usize) };
    let mut kept = 0;
    for i in 0..geoms.len() {
        let g = &mut geoms[i];
        let is_geom = g.objtype == sys::mjtObj_::mjOBJ_GEOM as i32;
        let paint = usize::try_from(g.objid).ok().and_then(|k| paints.get(k)).filter(|_| is_geom);
        match paint {
            Some(Paint::Hidden) => continue,
            Some(Paint::Colour(c)) => g.rgba = *c,
            _ => {}
        }
        geoms.swap(kept, i);
        kept += 1;
    }
    scene.ngeom = kept as i32;
}

impl Drop for Renderer {
    fn drop(&mut self) {
        if self.gl.make_current().is_ok() {
            self.free();
        }
    }
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("look", &self.look)
            .finish()
    }
}
