//! A headless OpenGL context from EGL's surfaceless platform (Mesa), for [`super::Renderer`].
//!
//! libEGL is opened at run time, not linked, so a build without GL packages still trains and a
//! missing library is an error that names the Debian package instead of a loader failure at
//! start-up. It is opened `RTLD_GLOBAL`: MuJoCo's GL loader (`mjr_makeContext`) looks for
//! `eglGetProcAddress` among the process's global symbols. One display serves the process and
//! is never terminated (a second renderer would lose its context); each renderer owns a context,
//! which is current on one thread at a time.

use std::ffi::{c_char, c_void, CStr};
use std::sync::OnceLock;

use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW};

type EglDisplay = *mut c_void;
type EglConfig = *mut c_void;
type EglContext = *mut c_void;
type EglInt = i32;
type EglBool = u32;

const EGL_NONE: EglInt = 0x3038;
const EGL_EXTENSIONS: EglInt = 0x3055;
const EGL_SURFACE_TYPE: EglInt = 0x3033;
const EGL_PBUFFER_BIT: EglInt = 0x0001;
const EGL_RENDERABLE_TYPE: EglInt = 0x3040;
const EGL_OPENGL_BIT: EglInt = 0x0008;
const EGL_RED_SIZE: EglInt = 0x3024;
const EGL_GREEN_SIZE: EglInt = 0x3023;
const EGL_BLUE_SIZE: EglInt = 0x3022;
const EGL_DEPTH_SIZE: EglInt = 0x3025;
const EGL_OPENGL_API: u32 = 0x30A2;
const EGL_PLATFORM_SURFACELESS_MESA: u32 = 0x31DD;
const EGL_VENDOR: EglInt = 0x3053;
const EGL_VERSION: EglInt = 0x3054;

/// The library opened when `DGN_EGL_LIBRARY` does not name another.
pub const DEFAULT_LIBRARY: &str = "libEGL.so.1";

/// What a fresh Debian 12 machine needs for headless rendering.
pub const PACKAGES: &str = "libegl1 libegl-mesa0 libgl1-mesa-dri";

struct Api {
    get_proc_address: unsafe extern "C" fn(*const c_char) -> *mut c_void,
    query_string: unsafe extern "C" fn(EglDisplay, EglInt) -> *const c_char,
    initialize: unsafe extern "C" fn(EglDisplay, *mut EglInt, *mut EglInt) -> EglBool,
    choose_config: unsafe extern "C" fn(
        EglDisplay,
        *const EglInt,
        *mut EglConfig,
        EglInt,
        *mut EglInt,
    ) -> EglBool,
    bind_api: unsafe extern "C" fn(u32) -> EglBool,
    create_context:
        unsafe extern "C" fn(EglDisplay, EglConfig, EglContext, *const EglInt) -> EglContext,
    make_current: unsafe extern "C" fn(EglDisplay, *mut c_void, *mut c_void, EglContext) -> EglBool,
    destroy_context: unsafe extern "C" fn(EglDisplay, EglContext) -> EglBool,
    get_error: unsafe extern "C" fn() -> EglInt,
}

/// The process's EGL: the library, its entry points and the initialised surfaceless display.
struct Egl {
    api: Api,
    display: EglDisplay,
    config: EglConfig,
    /// `EGL_VENDOR` and `EGL_VERSION`, for [`describe`].
    description: String,
    _lib: Library,
}

// SAFETY: the display and config are process-wide EGL handles, valid on any thread; the
// function pointers are plain code addresses.
unsafe impl Send for Egl {}
unsafe impl Sync for Egl {}

fn hint() -> String {
    format!("install them with `apt-get install {PACKAGES}` (scripts/install-deps does)")
}

fn egl() -> Result<&'static Egl, String> {
    static EGL: OnceLock<Result<Egl, String>> = OnceLock::new();
    EGL.get_or_init(|| {
        let name = std::env::var("DGN_EGL_LIBRARY").unwrap_or_else(|_| DEFAULT_LIBRARY.into());
        // SAFETY: libEGL's initialisers are safe to run; the library stays loaded for good.
        unsafe { Egl::open(&name) }
    })
    .as_ref()
    .map_err(Clone::clone)
}

impl Egl {
    unsafe fn open(name: &str) -> Result<Egl, String> {
        let lib = unsafe { Library::open(Some(name), RTLD_NOW | RTLD_GLOBAL) }.map_err(|e| {
            format!("headless rendering needs EGL, but {name} cannot be loaded ({e}); {}", hint())
        })?;
        macro_rules! sym {
            ($name:literal) => {
                *unsafe { lib.get(concat!($name, "\0").as_bytes()) }
                    .map_err(|e| format!("{name} lacks {}: {e}", $name))?
            };
        }
        let api = Api {
            get_proc_address: sym!("eglGetProcAddress"),
            query_string: sym!("eglQueryString"),
            initialize: sym!("eglInitialize"),
            choose_config: sym!("eglChooseConfig"),
            bind_api: sym!("eglBindAPI"),
            create_context: sym!("eglCreateContext"),
            make_current: sym!("eglMakeCurrent"),
            destroy_context: sym!("eglDestroyContext"),
            get_error: sym!("eglGetError"),
        };
        // SAFETY: EGL entry points called with arguments of the types the spec gives.
        unsafe {
            let client = cstr((api.query_string)(std::ptr::null_mut(), EGL_EXTENSIONS));
            if !client.split(' ').any(|e| e == "EGL_MESA_platform_surfaceless") {
                return Err(format!(
                    "{name} offers no EGL_MESA_platform_surfaceless (client extensions: \
                     {client:?}): Mesa's EGL vendor library is missing; {}",
                    hint()
                ));
            }
            let get_display = (api.get_proc_address)(c"eglGetPlatformDisplayEXT".as_ptr());
            if get_display.is_null() {
                return Err(format!("{name} has no eglGetPlatformDisplayEXT; {}", hint()));
            }
            let get_display: unsafe extern "C" fn(u32, *mut c_void, *const isize) -> EglDisplay =
                std::mem::transmute(get_display);
            let display =
                get_display(EGL_PLATFORM_SURFACELESS_MESA, std::ptr::null_mut(), std::ptr::null());
            let (mut major, mut minor) = (0, 0);
            if display.is_null() || (api.initialize)(display, &mut major, &mut minor) == 0 {
                return Err(format!(
                    "EGL could not initialise the surfaceless display ({}): Mesa's drivers \
                     (the software rasteriser) are missing; {}",
                    error_name((api.get_error)()),
                    hint()
                ));
            }
            let attribs = [
                EGL_SURFACE_TYPE,
                EGL_PBUFFER_BIT,
                EGL_RENDERABLE_TYPE,
                EGL_OPENGL_BIT,
                EGL_RED_SIZE,
                8,
                EGL_GREEN_SIZE,
                8,
                EGL_BLUE_SIZE,
                8,
                EGL_DEPTH_SIZE,
                24,
                EGL_NONE,
            ];
            let (mut config, mut n) = (std::ptr::null_mut(), 0);
            if (api.choose_config)(display, attribs.as_ptr(), &mut config, 1, &mut n) == 0 || n < 1
            {
                return Err(format!(
                    "EGL offers no desktop-OpenGL config with 8-bit RGB and a depth buffer ({}); {}",
                    error_name((api.get_error)()),
                    hint()
                ));
            }
            let description = format!(
                "EGL {major}.{minor} ({}, {}) surfaceless",
                cstr((api.query_string)(display, EGL_VENDOR)),
                cstr((api.query_string)(display, EGL_VERSION))
            );
            Ok(Egl { api, display, config, description, _lib: lib })
        }
    }
}

unsafe fn cstr(p: *const c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: EGL returns NUL-terminated static strings.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

fn error_name(code: EglInt) -> String {
    let name = match code {
        0x3000 => "EGL_SUCCESS",
        0x3001 => "EGL_NOT_INITIALIZED",
        0x3002 => "EGL_BAD_ACCESS",
        0x3003 => "EGL_BAD_ALLOC",
        0x3004 => "EGL_BAD_ATTRIBUTE",
        0x3005 => "EGL_BAD_CONFIG",
        0x3006 => "EGL_BAD_CONTEXT",
        0x3008 => "EGL_BAD_DISPLAY",
        0x3009 => "EGL_BAD_MATCH",
        0x300C => "EGL_BAD_PARAMETER",
        0x300E => "EGL_CONTEXT_LOST",
        _ => return format!("EGL error {code:#x}"),
    };
    name.to_string()
}

/// Which EGL the renderers run on, e.g. `EGL 1.5 (Mesa Project, 1.5) surfaceless`.
pub fn describe() -> Result<String, String> {
    egl().map(|e| e.description.clone())
}

/// A desktop-OpenGL context with no surface (MuJoCo renders into its own offscreen
/// framebuffer). Not `Send`: a context is current on one thread at a time.
pub struct GlContext {
    egl: &'static Egl,
    context: EglContext,
}

impl GlContext {
    /// A new context, made current on this thread.
    pub fn new() -> Result<GlContext, String> {
        let egl = egl()?;
        // SAFETY: EGL calls on the initialised display with its chosen config.
        let context = unsafe {
            if (egl.api.bind_api)(EGL_OPENGL_API) == 0 {
                return Err(format!(
                    "EGL cannot bind desktop OpenGL ({})",
                    error_name((egl.api.get_error)())
                ));
            }
            let none = [EGL_NONE];
            (egl.api.create_context)(egl.display, egl.config, std::ptr::null_mut(), none.as_ptr())
        };
        if context.is_null() {
            // SAFETY: plain EGL query.
            let code = unsafe { (egl.api.get_error)() };
            return Err(format!("EGL could not create an OpenGL context ({})", error_name(code)));
        }
        let gl = GlContext { egl, context };
        gl.make_current()?;
        Ok(gl)
    }

    /// Makes this context current on the calling thread (cheap when it already is).
    pub fn make_current(&self) -> Result<(), String> {
        let none = std::ptr::null_mut();
        // SAFETY: our live context on the process display, with no surfaces.
        let ok = unsafe { (self.egl.api.make_current)(self.egl.display, none, none, self.context) };
        if ok == 0 {
            // SAFETY: plain EGL query.
            let code = unsafe { (self.egl.api.get_error)() };
            return Err(format!(
                "eglMakeCurrent failed ({}): is the renderer used from two threads?",
                error_name(code)
            ));
        }
        Ok(())
    }
}

impl Drop for GlContext {
    fn drop(&mut self) {
        let none = std::ptr::null_mut();
        // SAFETY: release it from this thread, then destroy our own context.
        unsafe {
            (self.egl.api.make_current)(self.egl.display, none, none, std::ptr::null_mut());
            (self.egl.api.destroy_context)(self.egl.display, self.context);
        }
    }
}
