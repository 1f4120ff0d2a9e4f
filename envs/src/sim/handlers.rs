//! MuJoCo's process-wide error and warning callbacks.
//!
//! By default `mju_error` prints and calls `exit()`, and `mju_warning` appends to `MUJOCO_LOG.TXT`
//! in the working directory. We install handlers once, before the first model load: a fatal error
//! unwinds (through `C-unwind` entry points) back to the safe call that raised it, which turns it
//! into [`SimError::Fatal`](super::SimError::Fatal); a warning is kept in a per-thread buffer that
//! callers can drain with [`take_warnings`]. The contact-filter callback is installed here too
//! (see `sim/filter.rs`).

use std::cell::RefCell;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

use super::error::{SimError, SimResult};

/// Payload of the unwind started by [`on_error`].
struct MujocoFatal(String);

const MAX_WARNINGS: usize = 64;

thread_local! {
    static WARNINGS: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
}

unsafe extern "C-unwind" fn on_error(msg: *const c_char) {
    let text = lossy(msg);
    // resume_unwind skips the panic hook: the caller reports the error, not stderr.
    resume_unwind(Box::new(MujocoFatal(text)));
}

unsafe extern "C-unwind" fn on_warning(msg: *const c_char) {
    let text = lossy(msg);
    WARNINGS.with(|w| {
        let mut w = w.borrow_mut();
        if w.len() == MAX_WARNINGS {
            w.remove(0);
        }
        w.push(text);
    });
}

fn lossy(msg: *const c_char) -> String {
    if msg.is_null() {
        return String::from("(no message)");
    }
    // SAFETY: MuJoCo passes a NUL-terminated message buffer that outlives the callback.
    unsafe { CStr::from_ptr(msg) }.to_string_lossy().into_owned()
}

/// Checks the library version and installs the handlers; runs once per process.
pub(crate) fn init() -> SimResult<()> {
    static INIT: OnceLock<Result<(), (i32, i32)>> = OnceLock::new();
    let r = INIT.get_or_init(|| {
        let (header, library) = (mujoco_sys::header_version(), mujoco_sys::library_version());
        if header != library {
            return Err((header, library));
        }
        // SAFETY: written once, before any model exists, guarded by the OnceLock.
        unsafe {
            mujoco_sys::mju_user_error = Some(on_error);
            mujoco_sys::mju_user_warning = Some(on_warning);
            // MuJoCo's built-in contact filter plus an opt-in exact shortcut (sim/filter.rs).
            mujoco_sys::mjcb_contactfilter = Some(super::filter::contact_filter);
        }
        Ok(())
    });
    r.map_err(|(header, library)| SimError::VersionMismatch { header, library })
}

/// Runs a MuJoCo call, turning a fatal `mju_error` into `Err(message)`.
pub(crate) fn guard<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => Ok(v),
        Err(payload) => match payload.downcast::<MujocoFatal>() {
            Ok(fatal) => Err(fatal.0),
            Err(other) => resume_unwind(other),
        },
    }
}

/// Drains the MuJoCo warning messages raised on this thread since the last call.
pub fn take_warnings() -> Vec<String> {
    WARNINGS.with(|w| std::mem::take(&mut *w.borrow_mut()))
}
