//! `--device` on `dgn train` and `dgn bench learner`: its syntax, and the errors of a device
//! that cannot run, which must name what is missing and fail before any work.

mod common;
use common::dgn;

#[test]
fn a_bad_device_name_says_what_is_accepted() {
    for cmd in [&["train", "--task", "lift"][..], &["bench", "learner"][..]] {
        let args: Vec<&str> = cmd.iter().copied().chain(["--device", "cuda:x"]).collect();
        let (code, _, err) = dgn(&args);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("expected cpu, cuda or cuda:N"), "{err}");
    }
}

/// Without the feature, the GPU's error names the feature and how to build with it.
#[cfg(not(feature = "cuda"))]
#[test]
fn a_gpu_without_the_cuda_feature_names_the_feature() {
    let out = common::tmp("device", "run");
    let out = out.to_str().unwrap();
    for args in [
        &["train", "--task", "lift", "--steps", "10", "--device", "cuda", "--out", out][..],
        &["bench", "learner", "--device", "cuda:1"][..],
    ] {
        let (code, _, err) = dgn(args);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains("`cuda` feature") && err.contains("--features cuda"), "{err}");
    }
    assert!(!std::path::Path::new(out).join("config.toml").exists());
}

/// With the feature on a machine without the NVIDIA driver (CI's, this project's build
/// machine), the error names libcuda.so.1 instead of a panic inside burn's CUDA runtime.
#[cfg(feature = "cuda")]
#[test]
fn a_gpu_without_the_driver_names_libcuda() {
    if std::path::Path::new("/proc/driver/nvidia").exists() {
        return; // a GPU machine: scripts/gpu-check covers it
    }
    let (code, _, err) = dgn(&["bench", "learner", "--device", "cuda"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("libcuda.so.1") && !err.contains("panicked"), "{err}");
}
