//! Without EGL the renderer says which packages to install (its own process: the library is
//! opened once per process).

use envs::sim::{Look, Renderer};

#[test]
fn a_missing_egl_library_names_the_packages_to_install() {
    // SAFETY: the only test of this binary, so no other thread reads the environment.
    unsafe { std::env::set_var("DGN_EGL_LIBRARY", "libEGL-absent-for-test.so.1") };
    let e = Renderer::new(64, 48, Look::Groups).unwrap_err().to_string();
    assert!(e.contains("libEGL-absent-for-test.so.1 cannot be loaded"), "{e}");
    assert!(e.contains("apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"), "{e}");
}
