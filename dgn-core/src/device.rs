//! Where the learner's tensors live: the CPU (burn's Flex backend, always built) or an NVIDIA GPU
//! (burn's CUDA backend, behind the `cuda` feature). burn 0.22's [`Device`] is a run-time value,
//! so one binary offers both; [`Compute`] is the choice as a config or command line names it.
//!
//! Only the learner moves: the replay stays in host memory (each update's batch is copied to the
//! device), and acting, evaluation, DGN's covariance model and behaviour cloning stay on the CPU
//! ([`host_device`]), where a batch-1 forward costs less than a round trip to the GPU.
//!
//! A GPU is checked before burn's CUDA runtime is touched ([`Compute::device`]): cubecl panics
//! deep inside its first kernel launch when the driver or NVRTC is missing, so the probe opens
//! `libcuda.so.1` and `libnvrtc` itself and returns an error that names the missing library.

use burn::tensor::Device;
use serde::{Deserialize, Serialize};

/// The device a run's learner trains on: `cpu` or `cuda[:N]` (GPU `N`, default 0).
///
/// Not part of a run's recorded config (a run trained on a GPU resumes on the CPU and the
/// reverse), so [`crate::TrainConfig::device`] is never written to `config.toml`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Compute {
    /// burn's Flex backend on the host's cores.
    #[default]
    Cpu,
    /// burn's CUDA backend on GPU `N` (needs the `cuda` feature).
    Cuda(usize),
}

impl Compute {
    /// `cpu`, `cuda` (GPU 0) or `cuda:N`; the error says what is accepted.
    pub fn parse(s: &str) -> Result<Compute, String> {
        let bad = || format!("unknown device {s:?}; expected cpu, cuda or cuda:N (N a GPU index)");
        match s.trim() {
            "cpu" => Ok(Compute::Cpu),
            "cuda" => Ok(Compute::Cuda(0)),
            t => match t.strip_prefix("cuda:") {
                Some(n) => n.parse().map(Compute::Cuda).map_err(|_| bad()),
                None => Err(bad()),
            },
        }
    }

    /// The name [`parse`](Self::parse) reads back: `cpu` or `cuda:N`.
    pub fn name(self) -> String {
        match self {
            Compute::Cpu => "cpu".into(),
            Compute::Cuda(n) => format!("cuda:{n}"),
        }
    }

    /// Whether this is a GPU.
    pub fn is_gpu(self) -> bool {
        matches!(self, Compute::Cuda(_))
    }

    /// The plain (non-autodiff) burn device, after checking that it can run: on a GPU, the
    /// driver, the GPU index and NVRTC are probed and one small kernel is run, so that what is
    /// missing comes back as an error instead of a panic inside burn's CUDA runtime.
    pub fn device(self) -> Result<Device, DeviceError> {
        self.probe().map(|(device, _)| device)
    }

    /// [`device`](Self::device), with what the probe found (the GPU's name; `None` on the CPU).
    pub fn probe(self) -> Result<(Device, Option<GpuInfo>), DeviceError> {
        match self {
            Compute::Cpu => Ok((host_device(), None)),
            Compute::Cuda(index) => cuda::open(index).map(|(d, info)| (d, Some(info))),
        }
    }
}

impl std::fmt::Display for Compute {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl std::str::FromStr for Compute {
    type Err = String;
    fn from_str(s: &str) -> Result<Compute, String> {
        Compute::parse(s)
    }
}

impl TryFrom<String> for Compute {
    type Error = String;
    fn try_from(s: String) -> Result<Compute, String> {
        Compute::parse(&s)
    }
}

impl From<Compute> for String {
    fn from(c: Compute) -> String {
        c.name()
    }
}

/// What the GPU probe found.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct GpuInfo {
    /// The GPU index.
    pub index: usize,
    /// `cuDeviceGetName`, e.g. `NVIDIA H100 80GB HBM3`.
    pub name: String,
    /// GPUs the driver sees.
    pub count: usize,
    /// `cuDriverGetVersion`, e.g. 12040 for CUDA 12.4.
    pub driver_version: i32,
    /// The NVRTC library that was found, with its version (`libnvrtc.so.12 (12.4)`).
    pub nvrtc: String,
}

/// Why a device cannot be used; each names what is missing.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DeviceError {
    /// A GPU was asked of a build without the `cuda` feature.
    #[error(
        "--device {0} needs a build with the `cuda` feature: cargo build --release --features \
         cuda (as a library: dgn-core's `cuda` feature)"
    )]
    NoCudaFeature(Compute),
    /// `libcuda.so.1` (the NVIDIA driver's library) could not be opened.
    #[error(
        "--device {device}: libcuda.so.1 (the NVIDIA driver) could not be loaded: {detail}. \
         Install the NVIDIA driver, or add the directory that holds libcuda.so.1 to \
         LD_LIBRARY_PATH"
    )]
    NoDriver {
        /// The device asked for.
        device: Compute,
        /// The loader's message.
        detail: String,
    },
    /// A driver call failed (no GPU, a driver too old for the GPU, …).
    #[error("--device {device}: {call} failed with CUDA error {code}{hint}")]
    Driver {
        /// The device asked for.
        device: Compute,
        /// The driver function.
        call: &'static str,
        /// Its `CUresult`.
        code: i32,
        /// What the code usually means.
        hint: &'static str,
    },
    /// The index is past the GPUs the driver sees.
    #[error("--device {device}: the NVIDIA driver sees {count} GPU(s) (indices 0..{count})")]
    NoSuchGpu {
        /// The device asked for.
        device: Compute,
        /// GPUs present.
        count: usize,
    },
    /// No NVRTC library, which burn's CUDA backend needs to compile its kernels at run time.
    #[error(
        "--device {device}: libnvrtc (the CUDA toolkit's NVRTC, which compiles burn's kernels at \
         run time) could not be loaded; tried {tried}. Install the CUDA toolkit (or the \
         nvidia-cuda-nvrtc package) and add its lib directory, which must also hold \
         libnvrtc-builtins.so.*, to LD_LIBRARY_PATH"
    )]
    NoNvrtc {
        /// The device asked for.
        device: Compute,
        /// The names tried.
        tried: String,
    },
    /// The libraries were found but burn's CUDA runtime failed on a first small kernel.
    #[error("--device {device}: burn's CUDA backend failed on a first kernel: {detail}")]
    Runtime {
        /// The device asked for.
        device: Compute,
        /// The panic message.
        detail: String,
    },
}

/// The CPU device everything but the learner runs on (acting, evaluation, DGN, BC).
pub fn host_device() -> Device {
    Device::flex()
}

/// Makes burn's `Device::default()` the host, once, unless `BURN_DEVICE` is set. burn-optim
/// 0.22.1's `ModuleOptimizer::load_record` builds a loaded optimiser state on
/// `Device::default()`, which a build with the `cuda` feature makes the GPU (burn-dispatch's
/// order puts CUDA first); the state moves to its parameter's device at the next step anyway.
/// Loading on the host is right for either device and never touches a GPU that is absent (a
/// CPU resume with a cuda build on a machine without one). Called before every optimiser
/// load; a no-op without the feature. It sets an environment variable, so it runs on the
/// thread that restores a checkpoint, before the run's worker threads start.
pub(crate) fn load_optimizers_on_host() {
    #[cfg(feature = "cuda")]
    {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            if std::env::var_os("BURN_DEVICE").is_none() {
                std::env::set_var("BURN_DEVICE", "flex");
            }
        });
    }
}

#[cfg(not(feature = "cuda"))]
mod cuda {
    use super::{Compute, DeviceError, GpuInfo};
    use burn::tensor::Device;

    pub(super) fn open(index: usize) -> Result<(Device, GpuInfo), DeviceError> {
        Err(DeviceError::NoCudaFeature(Compute::Cuda(index)))
    }
}

#[cfg(feature = "cuda")]
mod cuda {
    //! The probe: the driver API and NVRTC through `dlopen`, as cudarc itself loads them.

    use std::ffi::{c_char, c_int, c_uint};

    use burn::tensor::{Device, Tensor, TensorData};
    use libloading::{Library, Symbol};

    use super::{Compute, DeviceError, GpuInfo};

    /// NVRTC's names, newest first; cudarc tries these among others.
    const NVRTC: [&str; 6] = [
        "libnvrtc.so",
        "libnvrtc.so.13",
        "libnvrtc.so.12",
        "libnvrtc.so.11.2",
        "libnvrtc.so.11",
        "libnvrtc.so.1",
    ];

    pub(super) fn open(index: usize) -> Result<(Device, GpuInfo), DeviceError> {
        let device = Compute::Cuda(index);
        let mut info = driver(index, device)?;
        info.nvrtc = nvrtc(device)?;
        let dev = Device::cuda(index);
        smoke_test(&dev, device)?;
        Ok((dev, info))
    }

    fn hint(code: i32) -> &'static str {
        match code {
            100 => " (CUDA_ERROR_NO_DEVICE: no GPU is visible; check nvidia-smi and CUDA_VISIBLE_DEVICES)",
            35 => " (CUDA_ERROR_INSUFFICIENT_DRIVER: the driver is older than the GPU needs)",
            999 => " (CUDA_ERROR_UNKNOWN: often a driver/kernel-module mismatch)",
            3 => " (CUDA_ERROR_NOT_INITIALIZED)",
            _ => "",
        }
    }

    /// Opens the driver, initialises it and reads the GPU's name. The library stays loaded.
    fn driver(index: usize, device: Compute) -> Result<GpuInfo, DeviceError> {
        let lib = ["libcuda.so.1", "libcuda.so"]
            .iter()
            // SAFETY: loading the NVIDIA driver library runs only its own initialisers.
            .map(|n| unsafe { Library::new(n) })
            .find_map(Result::ok);
        let lib = match lib {
            Some(l) => l,
            // SAFETY: as above; only to get the loader's message.
            None => {
                let e = unsafe { Library::new("libcuda.so.1") }.err();
                let detail = e.map(|e| e.to_string()).unwrap_or_default();
                return Err(DeviceError::NoDriver { device, detail });
            }
        };
        let err = |call, code| DeviceError::Driver { device, call, code, hint: hint(code) };
        let missing = |e: libloading::Error| DeviceError::NoDriver {
            device,
            detail: format!("libcuda.so.1 lacks a driver API function: {e}"),
        };
        // SAFETY: the signatures are the CUDA driver API's (cuda.h); every pointer passed is
        // valid for the call, and the name buffer's length is given.
        let info = unsafe {
            let init: Symbol<unsafe extern "C" fn(c_uint) -> c_int> =
                lib.get(b"cuInit\0").map_err(missing)?;
            let count_fn: Symbol<unsafe extern "C" fn(*mut c_int) -> c_int> =
                lib.get(b"cuDeviceGetCount\0").map_err(missing)?;
            let get: Symbol<unsafe extern "C" fn(*mut c_int, c_int) -> c_int> =
                lib.get(b"cuDeviceGet\0").map_err(missing)?;
            let name_fn: Symbol<unsafe extern "C" fn(*mut c_char, c_int, c_int) -> c_int> =
                lib.get(b"cuDeviceGetName\0").map_err(missing)?;
            let version_fn: Symbol<unsafe extern "C" fn(*mut c_int) -> c_int> =
                lib.get(b"cuDriverGetVersion\0").map_err(missing)?;
            let check = |call, code: c_int| if code == 0 { Ok(()) } else { Err(err(call, code)) };
            check("cuInit", init(0))?;
            let mut count = 0;
            check("cuDeviceGetCount", count_fn(&mut count))?;
            let count = count.max(0) as usize;
            if index >= count {
                return Err(DeviceError::NoSuchGpu { device, count });
            }
            let mut dev = 0;
            check("cuDeviceGet", get(&mut dev, index as c_int))?;
            let mut buf = [0 as c_char; 256];
            check("cuDeviceGetName", name_fn(buf.as_mut_ptr(), buf.len() as c_int, dev))?;
            let name = std::ffi::CStr::from_ptr(buf.as_ptr()).to_string_lossy().into_owned();
            let mut driver_version = 0;
            check("cuDriverGetVersion", version_fn(&mut driver_version))?;
            GpuInfo { index, name, count, driver_version, nvrtc: String::new() }
        };
        // cudarc opens the driver again; keeping this handle keeps its state alive between.
        std::mem::forget(lib);
        Ok(info)
    }

    /// The first NVRTC library that opens, with its version.
    fn nvrtc(device: Compute) -> Result<String, DeviceError> {
        for name in NVRTC {
            // SAFETY: loading NVRTC runs only its own initialisers.
            let Ok(lib) = (unsafe { Library::new(name) }) else { continue };
            // SAFETY: `nvrtcVersion(int*, int*)` from nvrtc.h, with valid pointers.
            let version = unsafe {
                lib.get::<unsafe extern "C" fn(*mut c_int, *mut c_int) -> c_int>(b"nvrtcVersion\0")
                    .ok()
                    .and_then(|f| {
                        let (mut major, mut minor) = (0, 0);
                        (f(&mut major, &mut minor) == 0).then(|| format!(" ({major}.{minor})"))
                    })
                    .unwrap_or_default()
            };
            std::mem::forget(lib);
            return Ok(format!("{name}{version}"));
        }
        Err(DeviceError::NoNvrtc { device, tried: NVRTC.join(", ") })
    }

    /// One tiny computation on `dev`, its panic (if any) turned into an error.
    fn smoke_test(dev: &Device, device: Compute) -> Result<(), DeviceError> {
        let dev = dev.clone();
        let run = move || {
            let x = Tensor::<1>::from_data(TensorData::new(vec![1f32, 2.0], [2]), &dev);
            x.clone().add(x).into_data().try_into_vec::<f32>().ok()
        };
        // The device is not touched again after a panic: only its error is kept.
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
            Ok(Some(v)) if v == [2.0, 4.0] => Ok(()),
            Ok(v) => Err(DeviceError::Runtime { device, detail: format!("1+1, 2+2 gave {v:?}") }),
            Err(p) => {
                let detail = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "a panic".into());
                Err(DeviceError::Runtime { device, detail })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn device_names_parse_and_round_trip() {
        assert_eq!(Compute::parse("cpu"), Ok(Compute::Cpu));
        assert_eq!(Compute::parse("cuda"), Ok(Compute::Cuda(0)));
        assert_eq!(Compute::parse("cuda:3"), Ok(Compute::Cuda(3)));
        for c in [Compute::Cpu, Compute::Cuda(0), Compute::Cuda(7)] {
            assert_eq!(Compute::parse(&c.name()), Ok(c));
            let json = serde_json::to_string(&c).unwrap();
            assert_eq!(serde_json::from_str::<Compute>(&json).unwrap(), c);
        }
        assert_eq!(Compute::default(), Compute::Cpu);
        assert!(Compute::Cuda(1).is_gpu() && !Compute::Cpu.is_gpu());
    }

    #[test]
    fn bad_device_names_say_what_is_accepted() {
        for bad in ["cuda:x", "cuda:", "gpu", "cuda:-1", "CPU", ""] {
            let e = Compute::parse(bad).unwrap_err();
            assert!(e.contains("expected cpu, cuda or cuda:N"), "{bad}: {e}");
        }
        assert!(serde_json::from_str::<Compute>("\"tpu\"").is_err());
    }

    #[test]
    fn the_cpu_is_always_there() {
        let (d, info) = Compute::Cpu.probe().unwrap();
        assert_eq!(d, host_device());
        assert!(info.is_none());
    }

    #[cfg(not(feature = "cuda"))]
    #[test]
    fn a_gpu_without_the_feature_names_the_feature() {
        let e = Compute::Cuda(0).device().unwrap_err();
        assert_eq!(e, DeviceError::NoCudaFeature(Compute::Cuda(0)));
        let msg = e.to_string();
        assert!(msg.contains("`cuda` feature") && msg.contains("--features cuda"), "{msg}");
    }

    /// On a machine without the NVIDIA driver (CI, this project's build machine) the probe
    /// returns an error naming libcuda.so.1 instead of panicking in cubecl; with a GPU it
    /// finds it and names it.
    #[cfg(feature = "cuda")]
    #[test]
    fn the_gpu_probe_names_what_is_missing_or_the_gpu() {
        let present = ["libcuda.so.1", "libcuda.so"]
            .iter()
            .any(|n| unsafe { libloading::Library::new(n) }.is_ok());
        match Compute::Cuda(0).probe() {
            Ok((_, info)) => {
                assert!(present);
                let info = info.unwrap();
                assert!(!info.name.is_empty() && info.count >= 1, "{info:?}");
            }
            Err(e) if !present => {
                assert!(matches!(e, DeviceError::NoDriver { .. }), "{e:?}");
                assert!(e.to_string().contains("libcuda.so.1"), "{e}");
            }
            Err(e) => eprintln!("driver present, GPU unusable: {e}"),
        }
        let far = Compute::Cuda(10_000).device();
        assert!(far.is_err(), "GPU 10000 is never there");
    }
}
