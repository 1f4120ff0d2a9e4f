//! `dgn_rs._core`: the Rust side of the `dgn_rs` Python package. The gymnasium classes, spaces
//! and argument checking live in Python (`dgn_rs/`); this module only moves numbers in and out
//! of the same code the `dgn` command line runs.
//!
//! Arrays cross as Python buffers (numpy arrays the Python side allocates): the Rust side reads
//! actions from one and writes observations into another, so no numpy C API is needed and the
//! values arrive bit for bit.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};

use dgn_core::Env as _;
use envs::obs::Obs;
use envs::sim::{Camera, Look};
use envs::{EnvConfig, PhysicsOrder, RobosuiteEnv, TaskKind};
use pyo3::buffer::{Element, PyBuffer};
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;

/// Runs `f`, turning a Rust panic into a `RuntimeError` so that none unwinds into Python (pyo3
/// would raise its `PanicException`, a `BaseException` that `except Exception` misses).
fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        let msg = payload
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "unknown panic".into());
        Err(PyRuntimeError::new_err(format!("dgn_rs internal error: {msg}")))
    })
}

fn value_err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn runtime_err(e: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

/// The task called `name` (robosuite's or dgn's name, any case).
fn parse_task(name: &str) -> PyResult<TaskKind> {
    TaskKind::parse(name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "unknown task {name:?}; expected one of Lift, PickPlaceCan, NutAssemblySquare, \
             ToolHang (or lift, can, square, tool_hang)"
        ))
    })
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panic while locked was already reported as an exception; the state is still usable.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// A contiguous buffer of `T` with exactly `len` items, named `what` in errors.
fn buffer<T: Element>(obj: &Bound<'_, PyAny>, what: &str, len: usize) -> PyResult<PyBuffer<T>> {
    let buf = PyBuffer::<T>::get(obj).map_err(|e| {
        PyValueError::new_err(format!("{what}: expected a contiguous array of {len} items: {e}"))
    })?;
    if buf.item_count() != len || !buf.is_c_contiguous() {
        return Err(PyValueError::new_err(format!(
            "{what}: expected a contiguous array of {len} items, got {} (shape {:?})",
            buf.item_count(),
            buf.shape()
        )));
    }
    Ok(buf)
}

fn read_f64(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str, len: usize) -> PyResult<Vec<f64>> {
    let v = buffer::<f64>(obj, what, len)?.to_vec(py)?;
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}: element {i} is {}; expected finite values",
            v[i]
        )));
    }
    Ok(v)
}

fn write_f64(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str, data: &[f64]) -> PyResult<()> {
    let buf = buffer::<f64>(obj, what, data.len())?;
    if buf.readonly() {
        return Err(PyValueError::new_err(format!("{what}: the array is read-only")));
    }
    buf.copy_from_slice(py, data)
}

/// The observation keys and their lengths, in robosuite's order.
fn layout_of(obs: &Obs) -> Vec<(String, usize)> {
    obs.iter().map(|(k, v)| (k.to_string(), v.len())).collect()
}

/// `obs` flattened in `layout`'s order; an error if the env's keys changed.
fn flatten_into(obs: &Obs, layout: &[(String, usize)], out: &mut Vec<f64>) -> Result<(), String> {
    out.clear();
    for (k, n) in layout {
        match obs.get(k) {
            Some(v) if v.len() == *n => out.extend_from_slice(v),
            _ => return Err(format!("observation {k} changed shape")),
        }
    }
    Ok(())
}

fn env_config(task: TaskKind, horizon: Option<usize>, physics: &str) -> PyResult<EnvConfig> {
    let physics = PhysicsOrder::parse(physics).map_err(value_err)?;
    let mut cfg = EnvConfig { physics, ..EnvConfig::new(task) };
    cfg.terminate_on_success = true;
    if let Some(h) = horizon {
        if h == 0 {
            return Err(PyValueError::new_err("horizon: expected at least 1 step"));
        }
        cfg.horizon = h;
    }
    Ok(cfg)
}

/// What one step did: `(reward, success, done, unstable)`.
type StepFlags = (f64, bool, bool, bool);

struct EnvState {
    env: RobosuiteEnv,
    layout: Vec<(String, usize)>,
    /// No step until a reset: before the first one, and after an episode ended.
    needs_reset: bool,
    flat: Vec<f64>,
    /// Time spent inside `RobosuiteEnv::step`, so that a benchmark can tell the simulation
    /// from the cost of crossing into Rust.
    sim_time: std::time::Duration,
}

impl EnvState {
    fn flatten(&mut self, obs: &Obs) -> PyResult<()> {
        flatten_into(obs, &self.layout, &mut self.flat).map_err(runtime_err)
    }
}

/// One robosuite task (`envs::RobosuiteEnv`), episodes ending at the first success or the
/// horizon, as the official DGN wrapper runs them.
#[pyclass(module = "dgn_rs._core")]
struct Env {
    inner: Mutex<EnvState>,
    task: TaskKind,
    horizon: usize,
    dim: usize,
}

#[pymethods]
impl Env {
    /// `terminate_on_success = false` runs on past a success, as robosuite itself does (and
    /// `dgn replay`).
    #[new]
    #[pyo3(signature = (task, horizon=None, physics="fast", terminate_on_success=true))]
    fn new(
        py: Python<'_>,
        task: &str,
        horizon: Option<usize>,
        physics: &str,
        terminate_on_success: bool,
    ) -> PyResult<Env> {
        guard(|| {
            let task = parse_task(task)?;
            let mut cfg = env_config(task, horizon, physics)?;
            cfg.terminate_on_success = terminate_on_success;
            let horizon = cfg.horizon;
            let env = py.detach(|| RobosuiteEnv::new(cfg)).map_err(runtime_err)?;
            let layout = layout_of(&env.observe());
            let dim = layout.iter().map(|(_, n)| n).sum();
            let state = EnvState {
                env,
                layout,
                needs_reset: true,
                flat: Vec::new(),
                sim_time: Default::default(),
            };
            Ok(Env { inner: Mutex::new(state), task, horizon, dim })
        })
    }

    /// robosuite's name of the task (`Lift`, `PickPlaceCan`, …).
    #[getter]
    fn task(&self) -> &'static str {
        self.task.env_name()
    }

    #[getter]
    fn horizon(&self) -> usize {
        self.horizon
    }

    /// Length of the flattened observation (all keys).
    #[getter]
    fn obs_dim(&self) -> usize {
        self.dim
    }

    /// `[(key, length), …]` in robosuite's order: how [`step`](Self::step) lays out `out`.
    fn layout(&self) -> Vec<(String, usize)> {
        lock(&self.inner).layout.clone()
    }

    /// A randomised reset from `seed` (as `RobosuiteEnv::reset`); writes the observation to
    /// `out`.
    fn reset(&self, py: Python<'_>, seed: u64, out: &Bound<'_, PyAny>) -> PyResult<()> {
        guard(|| {
            let mut s = lock(&self.inner);
            let env = &mut s.env;
            let obs = py.detach(|| env.reset(seed)).map_err(runtime_err)?;
            s.flatten(&obs)?;
            s.needs_reset = false;
            write_f64(py, out, "observation buffer", &s.flat)
        })
    }

    /// robomimic's `reset_to`: the flattened state `[time, qpos, qvel]`, optionally under a
    /// robosuite `model_file`.
    #[pyo3(signature = (state, out, model_xml=None))]
    fn reset_to(
        &self,
        py: Python<'_>,
        state: Vec<f64>,
        out: &Bound<'_, PyAny>,
        model_xml: Option<String>,
    ) -> PyResult<()> {
        guard(|| {
            let mut s = lock(&self.inner);
            let origin = "the model_xml given to reset_to";
            let xml = model_xml.as_deref().map(|x| (x, origin));
            let env = &mut s.env;
            let obs = py.detach(|| env.reset_to(&state, xml)).map_err(value_err)?;
            s.flatten(&obs)?;
            s.needs_reset = false;
            write_f64(py, out, "observation buffer", &s.flat)
        })
    }

    /// One env step of the 7 floats in `action`; writes the observation to `out`.
    fn step(
        &self,
        py: Python<'_>,
        action: &Bound<'_, PyAny>,
        out: &Bound<'_, PyAny>,
    ) -> PyResult<StepFlags> {
        guard(|| {
            let a = read_f64(py, action, "action", 7)?;
            let mut s = lock(&self.inner);
            if s.needs_reset {
                return Err(PyRuntimeError::new_err(
                    "step() before reset(), or after the episode ended: call reset() first",
                ));
            }
            let env = &mut s.env;
            let (r, took) = py.detach(|| {
                let t0 = std::time::Instant::now();
                let r = env.step(&a);
                (r, t0.elapsed())
            });
            s.sim_time += took;
            let r = r.map_err(|e| {
                s.needs_reset = true;
                runtime_err(e)
            })?;
            s.needs_reset = r.done;
            s.flatten(&r.obs)?;
            write_f64(py, out, "observation buffer", &s.flat)?;
            Ok((r.reward, r.success, r.done, r.unstable))
        })
    }

    /// The flattened simulation state `[time, qpos, qvel]` (a robomimic demo's `states` row).
    fn state(&self) -> Vec<f64> {
        lock(&self.inner).env.state()
    }

    /// The observations robomimic's datasets store (its key set, kinematics recomputed from the
    /// current state), as `dgn demos` writes them and `dgn replay` compares them.
    fn robomimic_obs(&self) -> PyResult<Vec<(String, Vec<f64>)>> {
        guard(|| {
            let mut s = lock(&self.inner);
            let o = s.env.observe_robomimic().map_err(runtime_err)?;
            Ok(o.iter().map(|(k, v)| (k.to_string(), v.to_vec())).collect())
        })
    }

    /// Seconds spent simulating in `step` since the env was made (the rest of a step's wall
    /// time is the Python binding's).
    #[getter]
    fn sim_seconds(&self) -> f64 {
        lock(&self.inner).sim_time.as_secs_f64()
    }

    /// Position coordinates of the current model (`state()` is `[time, qpos(nq), qvel]`).
    fn nq(&self) -> usize {
        lock(&self.inner).env.model().nq()
    }

    /// Whether the current state is a success (without stepping).
    fn success(&self) -> bool {
        lock(&self.inner).env.success()
    }
}

/// A headless EGL renderer. It belongs to the thread that made it (its OpenGL context).
#[pyclass(module = "dgn_rs._core", unsendable)]
struct Renderer {
    renderer: envs::sim::Renderer,
}

#[pymethods]
impl Renderer {
    #[new]
    fn new(width: usize, height: usize) -> PyResult<Renderer> {
        guard(|| {
            let renderer =
                envs::sim::Renderer::new(width, height, Look::Groups).map_err(|e| match e {
                    envs::sim::SimError::Render { .. } => value_err(e),
                    _ => runtime_err(e),
                })?;
            Ok(Renderer { renderer })
        })
    }

    /// `env`'s current state from `camera` (a scene camera name, or `free`), as `height × width
    /// × 3` RGB bytes, rows top to bottom.
    fn render(&mut self, env: &Env, camera: &str) -> PyResult<Vec<u8>> {
        guard(|| {
            let mut s = lock(&env.inner);
            let image = self
                .renderer
                .render(s.env.data_mut(), &Camera::parse(camera), None)
                .map_err(value_err)?;
            Ok(image.rgb)
        })
    }
}

struct Slot {
    env: RobosuiteEnv,
    needs_reset: bool,
    /// The seed of this env's next automatic reset.
    next_seed: u64,
}

struct VecState {
    slots: Vec<Slot>,
    layout: Vec<(String, usize)>,
    dim: usize,
    pool: rayon::ThreadPool,
    /// Seeds advance by this much per episode, so the envs never share one.
    stride: u64,
    /// Whether `reset` was called.
    started: bool,
}

/// `n` envs on one compiled model, stepped in parallel on a pool of Rust threads with the GIL
/// released. An env whose episode ended is reset by the next `step` (gymnasium's next-step
/// autoreset), from the seed after its last one.
#[pyclass(module = "dgn_rs._core")]
struct VecEnv {
    inner: Mutex<VecState>,
    task: TaskKind,
    n: usize,
    dim: usize,
}

/// What one vector step did, per env: rewards, success, done, unstable, and whether the step
/// was an automatic reset.
type VecFlags = (Vec<f64>, Vec<bool>, Vec<bool>, Vec<bool>, Vec<bool>);

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (task, n, horizon=None, physics="fast", threads=0))]
    fn new(
        py: Python<'_>,
        task: &str,
        n: usize,
        horizon: Option<usize>,
        physics: &str,
        threads: usize,
    ) -> PyResult<VecEnv> {
        guard(|| {
            let task = parse_task(task)?;
            if n == 0 {
                return Err(PyValueError::new_err("n: expected at least 1 env"));
            }
            let cfg = env_config(task, horizon, physics)?;
            let build = || -> envs::sim::SimResult<Vec<RobosuiteEnv>> {
                let model = Arc::new(envs::load_scene(&cfg)?);
                (0..n).map(|_| RobosuiteEnv::with_model(cfg.clone(), model.clone())).collect()
            };
            let envs = py.detach(build).map_err(runtime_err)?;
            let layout = layout_of(&envs[0].observe());
            let dim = layout.iter().map(|(_, n)| n).sum();
            let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
            let threads = if threads == 0 { n.min(cores) } else { threads };
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .thread_name(|i| format!("dgn_rs-vecenv-{i}"))
                .build()
                .map_err(runtime_err)?;
            let slots = envs
                .into_iter()
                .enumerate()
                .map(|(i, env)| Slot { env, needs_reset: true, next_seed: i as u64 })
                .collect();
            let state = VecState { slots, layout, dim, pool, stride: n as u64, started: false };
            Ok(VecEnv { inner: Mutex::new(state), task, n, dim })
        })
    }

    #[getter]
    fn task(&self) -> &'static str {
        self.task.env_name()
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.n
    }

    #[getter]
    fn obs_dim(&self) -> usize {
        self.dim
    }

    fn layout(&self) -> Vec<(String, usize)> {
        lock(&self.inner).layout.clone()
    }

    /// Resets env `i` from `seeds[i]`; writes the `n × obs_dim` observations to `out`.
    fn reset(&self, py: Python<'_>, seeds: Vec<u64>, out: &Bound<'_, PyAny>) -> PyResult<()> {
        guard(|| {
            if seeds.len() != self.n {
                return Err(PyValueError::new_err(format!(
                    "seeds: expected {} (one per env), got {}",
                    self.n,
                    seeds.len()
                )));
            }
            let mut s = lock(&self.inner);
            let VecState { slots, layout, dim, pool, stride, .. } = &mut *s;
            let (layout, stride) = (&*layout, *stride);
            let mut flat = vec![0.0; self.n * *dim];
            let results: Vec<Result<(), String>> = py.detach(|| {
                pool.install(|| {
                    slots
                        .par_iter_mut()
                        .zip(flat.par_chunks_mut(*dim))
                        .zip(seeds.par_iter())
                        .enumerate()
                        .map(|(i, ((slot, row), &seed))| {
                            let obs = slot.env.reset(seed).map_err(|e| format!("env {i}: {e}"))?;
                            slot.needs_reset = false;
                            slot.next_seed = seed.wrapping_add(stride);
                            let mut v = Vec::with_capacity(row.len());
                            flatten_into(&obs, layout, &mut v)?;
                            row.copy_from_slice(&v);
                            Ok(())
                        })
                        .collect()
                })
            });
            results.into_iter().collect::<Result<(), _>>().map_err(runtime_err)?;
            s.started = true;
            write_f64(py, out, "observation buffer", &flat)
        })
    }

    /// Steps env `i` with row `i` of the `n × 7` `actions` (or resets it, if its episode ended
    /// at the previous step); writes the observations to `out`.
    fn step(
        &self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        out: &Bound<'_, PyAny>,
    ) -> PyResult<VecFlags> {
        guard(|| {
            let a = read_f64(py, actions, "actions", self.n * 7)?;
            let mut s = lock(&self.inner);
            if !s.started {
                return Err(PyRuntimeError::new_err("step() before reset(): call reset() first"));
            }
            let VecState { slots, layout, dim, pool, stride, .. } = &mut *s;
            let (layout, stride) = (&*layout, *stride);
            let mut flat = vec![0.0; self.n * *dim];
            type Row = (f64, bool, bool, bool, bool);
            let rows: Vec<Result<Row, String>> = py.detach(|| {
                pool.install(|| {
                    slots
                        .par_iter_mut()
                        .zip(flat.par_chunks_mut(*dim))
                        .zip(a.par_chunks(7))
                        .enumerate()
                        .map(|(i, ((slot, row), action))| {
                            let mut v = Vec::with_capacity(row.len());
                            let flags = if slot.needs_reset {
                                let seed = slot.next_seed;
                                let obs = slot
                                    .env
                                    .reset(seed)
                                    .map_err(|e| format!("env {i}, reset from seed {seed}: {e}"))?;
                                slot.next_seed = seed.wrapping_add(stride);
                                slot.needs_reset = false;
                                flatten_into(&obs, layout, &mut v)?;
                                (0.0, false, false, false, true)
                            } else {
                                let r = slot.env.step(action).map_err(|e| {
                                    slot.needs_reset = true;
                                    format!("env {i}: {e}")
                                })?;
                                slot.needs_reset = r.done;
                                flatten_into(&r.obs, layout, &mut v)?;
                                (r.reward, r.success, r.done, r.unstable, false)
                            };
                            row.copy_from_slice(&v);
                            Ok(flags)
                        })
                        .collect()
                })
            });
            let rows = rows.into_iter().collect::<Result<Vec<_>, _>>().map_err(runtime_err)?;
            write_f64(py, out, "observation buffer", &flat)?;
            let mut f: VecFlags = Default::default();
            for (r, ok, done, unstable, reset) in rows {
                f.0.push(r);
                f.1.push(ok);
                f.2.push(done);
                f.3.push(unstable);
                f.4.push(reset);
            }
            Ok(f)
        })
    }
}

/// A task with the official DGN wrapper's policy state (`dgn_rs::rl_env::TaskEnv`): what a
/// [`Policy`] acts on, exactly as training builds it.
#[pyclass(module = "dgn_rs._core")]
struct TaskEnv {
    inner: Mutex<dgn_rs::rl_env::TaskEnv>,
    obs_dim: usize,
}

#[pymethods]
impl TaskEnv {
    #[new]
    #[pyo3(signature = (task, horizon=None))]
    fn new(task: &str, horizon: Option<usize>) -> PyResult<TaskEnv> {
        guard(|| {
            let task = parse_task(task)?;
            let env = dgn_rs::rl_env::TaskEnv::new(task, horizon.unwrap_or(task.default_horizon()))
                .map_err(runtime_err)?;
            let obs_dim = env.obs_dim();
            Ok(TaskEnv { inner: Mutex::new(env), obs_dim })
        })
    }

    #[getter]
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    fn reset(&self, py: Python<'_>, seed: u64) -> PyResult<Vec<f32>> {
        guard(|| py.detach(|| lock(&self.inner).reset(seed)).map_err(runtime_err))
    }

    /// `(state, reward, terminated, truncated, success)`.
    fn step(
        &self,
        py: Python<'_>,
        action: &Bound<'_, PyAny>,
    ) -> PyResult<(Vec<f32>, f32, bool, bool, bool)> {
        guard(|| {
            let a: Vec<f32> =
                read_f64(py, action, "action", 7)?.iter().map(|x| *x as f32).collect();
            let s = py.detach(|| lock(&self.inner).step(&a)).map_err(runtime_err)?;
            Ok((s.obs, s.reward, s.terminated, s.truncated, s.success))
        })
    }
}

/// The per-frame keys of a task's policy state, in the official wrapper's order.
#[pyfunction]
fn state_keys(task: &str) -> PyResult<Vec<&'static str>> {
    Ok(dgn_rs::rl_env::state_keys(parse_task(task)?).to_vec())
}

/// Frames per policy state.
#[pyfunction]
fn state_stack() -> usize {
    dgn_rs::rl_env::STATE_STACK
}

/// A trained policy (`dgn_core::Policy`).
#[pyclass(module = "dgn_rs._core")]
struct Policy {
    policy: Mutex<dgn_core::Policy>,
    obs_dim: usize,
    action_dim: usize,
}

fn missing(path: &Path, what: &str) -> PyErr {
    PyFileNotFoundError::new_err(format!("{}: no such {what}", path.display()))
}

#[pymethods]
impl Policy {
    /// The newest policy of a run directory, or a policy directory itself.
    #[staticmethod]
    fn load(py: Python<'_>, run_dir: PathBuf) -> PyResult<Policy> {
        guard(|| {
            if !run_dir.exists() {
                return Err(missing(&run_dir, "run directory"));
            }
            let p = py.detach(|| dgn_core::Policy::load(&run_dir)).map_err(|e| {
                let msg = e.to_string();
                if run_dir.join("policy").exists() || run_dir.join("policy.json").exists() {
                    runtime_err(msg)
                } else {
                    PyFileNotFoundError::new_err(msg)
                }
            })?;
            let (obs_dim, action_dim) = (p.obs_dim(), p.action_dim());
            Ok(Policy { policy: Mutex::new(p), obs_dim, action_dim })
        })
    }

    #[getter]
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    #[getter]
    fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// Actions for the `rows × obs_dim` float32 states in `obs`, written to the `rows ×
    /// action_dim` float32 `out`.
    fn act(
        &self,
        py: Python<'_>,
        obs: &Bound<'_, PyAny>,
        rows: usize,
        out: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        guard(|| {
            let x = buffer::<f32>(obs, "obs", rows * self.obs_dim)?.to_vec(py)?;
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "obs: element {i} is {}; expected finite values",
                    x[i]
                )));
            }
            let p = lock(&self.policy).clone();
            let y: Result<Vec<f32>, String> = py.detach(|| {
                let mut y = Vec::with_capacity(rows * self.action_dim);
                for r in x.chunks(self.obs_dim) {
                    y.extend(p.try_act(r)?);
                }
                Ok(y)
            });
            let y = y.map_err(value_err)?;
            let buf = buffer::<f32>(out, "action buffer", y.len())?;
            buf.copy_from_slice(py, &y)
        })
    }
}

/// `dgn demos`: writes `n` successful scripted-expert demos as robomimic HDF5; returns the
/// generation statistics as JSON.
#[pyfunction]
#[pyo3(signature = (task, n, style, seed, path, physics="fast"))]
fn generate_demos(
    py: Python<'_>,
    task: &str,
    n: usize,
    style: &str,
    seed: u64,
    path: PathBuf,
    physics: &str,
) -> PyResult<String> {
    guard(|| {
        let task = parse_task(task)?;
        let style = dgn_rs::demos::DatasetStyle::parse(style).map_err(value_err)?;
        let physics = PhysicsOrder::parse(physics).map_err(value_err)?;
        if n == 0 {
            return Err(PyValueError::new_err("n: expected at least 1 demo"));
        }
        let spec = dgn_rs::demos::DemoSpec { task, n, style, seed, physics };
        let stats = py.detach(|| dgn_rs::demos::generate(&spec, &path, true));
        serde_json::to_string(&stats.map_err(runtime_err)?).map_err(runtime_err)
    })
}

/// `dgn replay --json`: the replay report of a demo file, as JSON.
#[pyfunction]
#[pyo3(signature = (path, task=None, physics=None))]
fn replay(
    py: Python<'_>,
    path: PathBuf,
    task: Option<&str>,
    physics: Option<&str>,
) -> PyResult<String> {
    guard(|| {
        if !path.is_file() {
            return Err(missing(&path, "file"));
        }
        let task = task.map(parse_task).transpose()?;
        let physics = physics.map(PhysicsOrder::parse).transpose().map_err(value_err)?;
        let r = py.detach(|| dgn_rs::replay::replay_file(&path, task, physics));
        serde_json::to_string(&r.map_err(runtime_err)?).map_err(runtime_err)
    })
}

/// `dgn train`: resolves the config as the command line does (`config` file, else the shipped
/// one for task/algo/preset; then `overrides` as `--set KEY=VALUE`), runs it into `out`, and
/// returns the text success curve the command line prints. Progress goes to stderr.
/// `dgn train`'s progress observer, which also stops the run when Python has a signal to
/// deliver (Ctrl-C): dgn-core asks [`dgn_core::Observer::should_stop`] at each episode's end
/// (and in pretraining and warm-up), stops there after a checkpoint, and `resume=True` goes on
/// from it exactly.
struct Interruptible<'a, O> {
    inner: O,
    interrupt: &'a Mutex<Option<PyErr>>,
}

impl<O: dgn_core::Observer> dgn_core::Observer for Interruptible<'_, O> {
    fn started(&mut self, cfg: &dgn_core::TrainConfig, from_step: u64) {
        self.inner.started(cfg, from_step);
    }
    fn pretrain(&mut self, phase: &str, done: usize, total: usize) {
        self.inner.pretrain(phase, done, total);
    }
    fn pretrain_eval(&mut self, phase: &str, row: &dgn_core::report::EvalRow) {
        self.inner.pretrain_eval(phase, row);
    }
    fn warmup(&mut self, done: usize, total: usize) {
        self.inner.warmup(done, total);
    }
    fn episode(&mut self, row: &dgn_core::report::EpisodeRow) {
        self.inner.episode(row);
    }
    fn eval(&mut self, row: &dgn_core::report::EvalRow) {
        self.inner.eval(row);
    }
    fn eval_policy(&mut self, step: u64, policy: &dgn_core::Policy, seeds: &[u64]) {
        self.inner.eval_policy(step, policy, seeds);
    }
    fn refit(&mut self, step: u64, stats: &dgn_core::report::RefitStats) {
        self.inner.refit(step, stats);
    }
    fn checkpoint(&mut self, step: u64, dir: &Path) {
        self.inner.checkpoint(step, dir);
    }
    fn env_error(&mut self, during: &str, error: &dgn_core::EnvError) {
        self.inner.env_error(during, error);
    }
    fn note(&mut self, msg: &str) {
        self.inner.note(msg);
    }
    fn should_stop(&mut self) -> bool {
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => self.inner.should_stop(),
            Err(e) => {
                *lock(self.interrupt) = Some(e);
                true
            }
        }
    }
}

#[pyfunction]
#[pyo3(signature = (out, config=None, task=None, algo=None, preset=None, overrides=Vec::new(), resume=false, quiet=false))]
#[allow(clippy::too_many_arguments)]
fn train(
    py: Python<'_>,
    out: PathBuf,
    config: Option<PathBuf>,
    task: Option<&str>,
    algo: Option<&str>,
    preset: Option<String>,
    overrides: Vec<(String, String)>,
    resume: bool,
    quiet: bool,
) -> PyResult<String> {
    use dgn_rs::train::{resolve_config, ConfigRequest};
    guard(|| {
        let req = if resume {
            let file = out.join("config.toml");
            if !file.is_file() {
                return Err(PyFileNotFoundError::new_err(format!(
                    "resume {}: no config.toml there",
                    out.display()
                )));
            }
            ConfigRequest { file: Some(file), overrides, ..Default::default() }
        } else {
            if let Some(f) = config.as_ref().filter(|f| !f.is_file()) {
                return Err(missing(f, "config file"));
            }
            let task = task.map(parse_task).transpose()?;
            let algo = algo.map(dgn_core::Algo::parse).transpose().map_err(value_err)?;
            ConfigRequest { file: config, task, algo, preset, overrides, ..Default::default() }
        };
        let cfg = resolve_config(&req).map_err(value_err)?;
        if !cfg.demos.path.is_empty() && !Path::new(&cfg.demos.path).is_file() {
            return Err(missing(Path::new(&cfg.demos.path), "demo file (demos.path)"));
        }
        if !resume && (out.join("checkpoints").exists() || out.join("eval.csv").exists()) {
            return Err(PyValueError::new_err(format!(
                "{} already holds a run; continue it with resume=True or pick another out",
                out.display()
            )));
        }
        eprintln!("run directory {}", out.display());
        let interrupt = Mutex::new(None);
        let summary = py.detach(|| {
            let progress = dgn_rs::train::ProgressObserver::new(!quiet).with_task(cfg.task);
            let mut obs = Interruptible { inner: progress, interrupt: &interrupt };
            dgn_core::tune_allocator();
            dgn_rs::train::run(&cfg, &out, resume, &mut obs)
        });
        if let Some(e) = lock(&interrupt).take() {
            return Err(e);
        }
        let summary = summary.map_err(runtime_err)?;
        Ok(dgn_rs::train::success_curve(&summary.evals))
    })
}

/// Panics with `msg` on one of `threads` Rust threads (0: this one) under the same guard as
/// every entry point, so the tests can see what reaches Python.
#[pyfunction]
fn _panic_for_tests(py: Python<'_>, msg: String, threads: usize) -> PyResult<()> {
    guard(|| {
        py.detach(|| match threads {
            0 => panic!("{msg}"),
            n => {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().expect("pool");
                pool.install(|| (0..n).into_par_iter().for_each(|i| assert!(i + 1 < n, "{msg}")));
            }
        });
        Ok(())
    })
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Env>()?;
    m.add_class::<VecEnv>()?;
    m.add_class::<Renderer>()?;
    m.add_class::<TaskEnv>()?;
    m.add_class::<Policy>()?;
    m.add_function(wrap_pyfunction!(state_keys, m)?)?;
    m.add_function(wrap_pyfunction!(state_stack, m)?)?;
    m.add_function(wrap_pyfunction!(generate_demos, m)?)?;
    m.add_function(wrap_pyfunction!(replay, m)?)?;
    m.add_function(wrap_pyfunction!(train, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add("BUILD_COMMIT", dgn_rs::BUILD_COMMIT)?;
    Ok(())
}
