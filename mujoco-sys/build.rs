//! Generates the raw MuJoCo bindings at build time from the system header.
//!
//! `MUJOCO_INCLUDE_DIR` (the directory that contains `mujoco/mujoco.h`) and `MUJOCO_LIB_DIR`
//! (the directory that contains `libmujoco.so`) override the Debian default locations.

use std::env;
use std::path::{Path, PathBuf};

const HEADER_HINT: &str = "install Debian's MuJoCo headers with `apt-get install libmujoco-dev` \
     (or point MUJOCO_INCLUDE_DIR at the directory that contains mujoco/mujoco.h)";
const CLANG_HINT: &str = "bindgen needs libclang: install it with `apt-get install libclang-dev` \
     (or set LIBCLANG_PATH to the directory that contains libclang.so)";

fn main() {
    println!("cargo:rerun-if-changed=wrapper.h");
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=MUJOCO_LIB_DIR");
    println!("cargo:rerun-if-env-changed=LIBCLANG_PATH");

    let include_dir = find_include_dir();
    if let Ok(lib_dir) = env::var("MUJOCO_LIB_DIR") {
        let lib_dir = PathBuf::from(lib_dir);
        if !lib_dir.join("libmujoco.so").exists() && !lib_dir.join("libmujoco.a").exists() {
            fail(&format!(
                "MUJOCO_LIB_DIR={} does not contain libmujoco.so; {HEADER_HINT}",
                lib_dir.display()
            ));
        }
        println!("cargo:rustc-link-search=native={}", lib_dir.display());
    }
    // Debian ships no pkg-config file for MuJoCo; the library sits on the default linker path.
    println!("cargo:rustc-link-lib=dylib=mujoco");

    let header = include_dir.join("mujoco").join("mujoco.h");
    println!("cargo:rerun-if-changed={}", header.display());
    println!("cargo:include={}", include_dir.display());

    let builder = bindgen::Builder::default()
        .header("wrapper.h")
        .clang_arg(format!("-I{}", include_dir.display()))
        .allowlist_function("mj_.*|mju_.*|mjv_.*|mjr_.*")
        .allowlist_type("mj.*")
        .allowlist_var("mj.*|mju_.*")
        // MuJoCo's error callback may unwind (our safe layer turns fatal errors into panics that
        // it catches), so every entry point must be declared unwind-capable.
        .override_abi(bindgen::Abi::CUnwind, "mj.*")
        .default_enum_style(bindgen::EnumVariation::ModuleConsts)
        .derive_default(true)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()));

    // bindgen panics when it cannot load libclang; turn that into an actionable message.
    let generated =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || builder.generate()));
    let bindings = match generated {
        Ok(Ok(b)) => b,
        Ok(Err(e)) => fail(&format!("bindgen failed on {}: {e}; {CLANG_HINT}", header.display())),
        Err(_) => fail(CLANG_HINT),
    };
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("bindings.rs");
    if let Err(e) = bindings.write_to_file(&out) {
        fail(&format!("cannot write {}: {e}", out.display()));
    }
}

fn find_include_dir() -> PathBuf {
    if let Ok(dir) = env::var("MUJOCO_INCLUDE_DIR") {
        let dir = PathBuf::from(dir);
        if !dir.join("mujoco/mujoco.h").exists() {
            fail(&format!(
                "MUJOCO_INCLUDE_DIR={} does not contain mujoco/mujoco.h; {HEADER_HINT}",
                dir.display()
            ));
        }
        return dir;
    }
    for dir in ["/usr/include", "/usr/local/include"] {
        if Path::new(dir).join("mujoco/mujoco.h").exists() {
            return PathBuf::from(dir);
        }
    }
    fail(&format!("MuJoCo header <mujoco/mujoco.h> not found; {HEADER_HINT}"))
}

fn fail(msg: &str) -> ! {
    eprintln!("error: mujoco-sys: {msg}");
    println!("cargo:warning=mujoco-sys: {msg}");
    std::process::exit(1);
}
