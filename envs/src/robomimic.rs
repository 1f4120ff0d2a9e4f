//! Reading robosuite/robomimic demonstration files (HDF5): `data/demo_k/{states, actions, obs/*}`
//! and the `model_file` attribute. Every error names the file and the HDF5 path.

use std::path::{Path, PathBuf};

use hdf5::types::{VarLenAscii, VarLenUnicode};

/// An error reading a demonstration file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {path}: {message}", file.display())]
pub struct DemoFileError {
    pub file: PathBuf,
    /// HDF5 path inside the file, e.g. `data/demo_3/actions`.
    pub path: String,
    pub message: String,
}

/// A 2-D f64 dataset, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Array2 {
    pub rows: usize,
    pub cols: usize,
    pub data: Vec<f64>,
}

impl Array2 {
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// The first NaN or infinity, as (row, column, value).
    pub fn first_non_finite(&self) -> Option<(usize, usize, f64)> {
        let cols = self.cols.max(1);
        self.data.iter().position(|v| !v.is_finite()).map(|i| (i / cols, i % cols, self.data[i]))
    }
}

/// An open demonstration file.
pub struct DemoFile {
    path: PathBuf,
    file: hdf5::File,
}

impl DemoFile {
    pub fn open(path: impl AsRef<Path>) -> Result<DemoFile, DemoFileError> {
        let path = path.as_ref().to_path_buf();
        if !path.is_file() {
            let message = if path.is_dir() {
                "is a directory, not an HDF5 demo file"
            } else {
                "no such file"
            };
            return Err(DemoFileError { file: path, path: "/".into(), message: message.into() });
        }
        let file = hdf5::File::open(&path).map_err(|e| DemoFileError {
            file: path.clone(),
            path: "/".into(),
            message: format!("not a readable HDF5 file: {e}"),
        })?;
        close_on_exec(&file);
        Ok(DemoFile { path, file })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn err(&self, at: &str, message: impl Into<String>) -> DemoFileError {
        DemoFileError { file: self.path.clone(), path: at.to_string(), message: message.into() }
    }

    /// Demo group names under `data/`, in index order (`demo_2` before `demo_10`).
    pub fn demos(&self) -> Result<Vec<String>, DemoFileError> {
        let data =
            self.file.group("data").map_err(|e| self.err("data", format!("missing group: {e}")))?;
        let mut names = data.member_names().map_err(|e| self.err("data", e.to_string()))?;
        names.retain(|n| n.starts_with("demo_"));
        let mut keyed = Vec::new();
        for n in names {
            let k: u64 = n["demo_".len()..].parse().map_err(|_| {
                self.err(&format!("data/{n}"), "demo group name is not demo_<integer>")
            })?;
            keyed.push((k, n));
        }
        keyed.sort();
        if let Some(w) = keyed.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(self.err(
                "data",
                format!(
                    "demo index {} is not monotone: both {} and {} claim it",
                    w[0].0, w[0].1, w[1].1
                ),
            ));
        }
        Ok(keyed.into_iter().map(|(_, n)| n).collect())
    }

    /// Whether an object exists at `path`.
    pub fn has(&self, path: &str) -> bool {
        self.file.link_exists(path)
    }

    /// Names of the members of group `path`.
    pub fn members(&self, path: &str) -> Result<Vec<String>, DemoFileError> {
        let g = self.file.group(path).map_err(|e| self.err(path, format!("missing group: {e}")))?;
        g.member_names().map_err(|e| self.err(path, e.to_string()))
    }

    /// A 1-D or 2-D numeric dataset as f64 rows (1-D becomes one column).
    pub fn array(&self, path: &str) -> Result<Array2, DemoFileError> {
        let ds =
            self.file.dataset(path).map_err(|e| self.err(path, format!("missing dataset: {e}")))?;
        let shape = ds.shape();
        let (rows, cols) = match shape.as_slice() {
            [] => (1, 1),
            [n] => (*n, 1),
            [n, m] => (*n, *m),
            other => {
                return Err(
                    self.err(path, format!("expected a 1-D or 2-D dataset, found shape {other:?}"))
                )
            }
        };
        let data: Vec<f64> = ds
            .read_raw::<f64>()
            .map_err(|e| self.err(path, format!("cannot read as numbers: {e}")))?;
        if data.len() != rows * cols {
            return Err(self.err(path, format!("read {} values for shape {shape:?}", data.len())));
        }
        Ok(Array2 { rows, cols, data })
    }

    /// A string attribute (`model_file`, `env_args`), whatever string type it was written with.
    pub fn attr_string(&self, obj: &str, name: &str) -> Result<String, DemoFileError> {
        let at = format!("{obj}@{name}");
        let loc = self.file.group(obj).map_err(|e| self.err(obj, format!("missing group: {e}")))?;
        let attr = loc.attr(name).map_err(|e| self.err(&at, format!("missing attribute: {e}")))?;
        if let Ok(s) = attr.read_scalar::<VarLenUnicode>() {
            return Ok(s.as_str().to_string());
        }
        if let Ok(s) = attr.read_scalar::<VarLenAscii>() {
            return Ok(s.as_str().to_string());
        }
        let raw: Vec<u8> = attr
            .read_raw::<u8>()
            .map_err(|e| self.err(&at, format!("not a string attribute: {e}")))?;
        String::from_utf8(raw).map_err(|_| self.err(&at, "attribute is not UTF-8 text"))
    }
}

/// One demonstration, as robomimic stores it under `data/demo_<k>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    pub name: String,
    /// `[time, qpos, qvel]` before each action (T rows).
    pub states: Array2,
    /// T × 7 in [-1, 1].
    pub actions: Array2,
    pub rewards: Vec<f64>,
    pub dones: Vec<f64>,
    /// Observation keys (T rows each), in the order to write them.
    pub obs: Vec<(String, Array2)>,
    /// Observations after each action (T rows each), same keys as `obs`.
    pub next_obs: Vec<(String, Array2)>,
    /// The MJCF the demo was recorded on (robosuite's `model_file`).
    pub model_file: Option<String>,
}

impl Demo {
    pub fn len(&self) -> usize {
        self.actions.rows
    }
    pub fn is_empty(&self) -> bool {
        self.actions.rows == 0
    }
    pub fn obs(&self, key: &str) -> Option<&Array2> {
        self.obs.iter().find(|(k, _)| k == key).map(|(_, a)| a)
    }
}

/// A whole robomimic file: `data@env_args`, the demos and the `mask/<filter>` lists.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoSet {
    /// robomimic's `env_args` JSON (`{"env_name": ..., "type": 1, "env_kwargs": {...}}`).
    pub env_args: Option<String>,
    pub demos: Vec<Demo>,
    pub masks: Vec<(String, Vec<String>)>,
}

impl DemoFile {
    /// `mask/<filter>` lists of demo names.
    pub fn masks(&self) -> Result<Vec<(String, Vec<String>)>, DemoFileError> {
        if !self.has("mask") {
            return Ok(Vec::new());
        }
        let mut out = Vec::new();
        for m in self.members("mask")? {
            let at = format!("mask/{m}");
            let ds =
                self.file.dataset(&at).map_err(|e| self.err(&at, format!("not a dataset: {e}")))?;
            let names: Vec<String> = if let Ok(v) = ds.read_raw::<VarLenAscii>() {
                v.iter().map(|s| s.as_str().to_string()).collect()
            } else if let Ok(v) = ds.read_raw::<VarLenUnicode>() {
                v.iter().map(|s| s.as_str().to_string()).collect()
            } else {
                read_fixed_strings(&ds).map_err(|e| self.err(&at, e))?
            };
            out.push((m, names));
        }
        Ok(out)
    }

    /// Reads one demo, checking its shapes against each other and the action range.
    pub fn read_demo(&self, name: &str) -> Result<Demo, DemoFileError> {
        self.read_demo_with(name, false)
    }

    /// [`read_demo`](Self::read_demo), optionally clipping actions to [-1, 1] instead of refusing
    /// them. robosuite's raw human demos (and robomimic files converted from them) store the
    /// unclipped teleoperation deltas; the controller clips them (`scale_action`), so clipping is
    /// exactly what the env executed.
    pub fn read_demo_with(&self, name: &str, clip_actions: bool) -> Result<Demo, DemoFileError> {
        let g = format!("data/{name}");
        let finite = |path: &str, a: &Array2| -> Result<(), DemoFileError> {
            match a.first_non_finite() {
                None => Ok(()),
                Some((r, c, v)) => {
                    Err(self.err(path, format!("row {r}, column {c} is {v} (not finite)")))
                }
            }
        };
        let mut actions = self.array(&format!("{g}/actions"))?;
        if clip_actions {
            for v in &mut actions.data {
                *v = v.clamp(-1.0, 1.0);
            }
        }
        let t = actions.rows;
        if t == 0 {
            return Err(self.err(&format!("{g}/actions"), "is empty: a zero-length demo"));
        }
        if actions.cols != 7 {
            return Err(self.err(
                &format!("{g}/actions"),
                format!("expected shape (T, 7), found ({t}, {})", actions.cols),
            ));
        }
        finite(&format!("{g}/actions"), &actions)?;
        if let Some((i, v)) =
            actions.data.iter().enumerate().find(|(_, v)| !(-1.0..=1.0).contains(*v))
        {
            return Err(self.err(
                &format!("{g}/actions"),
                format!("action [{}, {}] = {v} is outside [-1, 1]", i / 7, i % 7),
            ));
        }
        let rows = |path: &str, a: &Array2| -> Result<(), DemoFileError> {
            if a.rows != t {
                return Err(self.err(path, format!("has {} rows but actions has {t}", a.rows)));
            }
            Ok(())
        };
        let states = self.array(&format!("{g}/states"))?;
        rows(&format!("{g}/states"), &states)?;
        finite(&format!("{g}/states"), &states)?;
        let vec1 = |key: &str| -> Result<Vec<f64>, DemoFileError> {
            let path = format!("{g}/{key}");
            if !self.has(&path) {
                return Ok(vec![0.0; t]);
            }
            let a = self.array(&path)?;
            if a.cols != 1 {
                return Err(
                    self.err(&path, format!("expected shape (T,), found ({}, {})", a.rows, a.cols))
                );
            }
            rows(&path, &a)?;
            finite(&path, &a)?;
            Ok(a.data)
        };
        let rewards = vec1("rewards")?;
        let dones = vec1("dones")?;
        let read_obs = |group: &str| -> Result<Vec<(String, Array2)>, DemoFileError> {
            let path = format!("{g}/{group}");
            if !self.has(&path) {
                return Ok(Vec::new());
            }
            let mut keys = self.members(&path)?;
            keys.sort();
            keys.into_iter()
                .map(|k| {
                    let p = format!("{path}/{k}");
                    let a = self.array(&p)?;
                    rows(&p, &a)?;
                    finite(&p, &a)?;
                    Ok((k, a))
                })
                .collect()
        };
        let obs = read_obs("obs")?;
        let next_obs = read_obs("next_obs")?;
        let model_file =
            if self.file.group(&g).map(|grp| grp.attr("model_file").is_ok()).unwrap_or(false) {
                Some(self.attr_string(&g, "model_file")?)
            } else {
                None
            };
        Ok(Demo {
            name: name.to_string(),
            states,
            actions,
            rewards,
            dones,
            obs,
            next_obs,
            model_file,
        })
    }

    /// The demos to learn from: those of `filter` (a `mask/<filter>` name) or all, in index
    /// order, the first `limit` of them (the official DGN code takes the first N).
    pub fn read_set(
        &self,
        filter: Option<&str>,
        limit: Option<usize>,
    ) -> Result<DemoSet, DemoFileError> {
        self.read_set_with(filter, limit, false)
    }

    /// [`read_set`](Self::read_set) with [`read_demo_with`](Self::read_demo_with)'s clipping.
    pub fn read_set_with(
        &self,
        filter: Option<&str>,
        limit: Option<usize>,
        clip_actions: bool,
    ) -> Result<DemoSet, DemoFileError> {
        let mut names = self.demos()?;
        let masks = self.masks()?;
        for (m, list) in &masks {
            if let Some(missing) = list.iter().find(|n| !names.contains(n)) {
                return Err(self
                    .err(&format!("mask/{m}"), format!("lists {missing}, which is not in data/")));
            }
        }
        if let Some(f) = filter {
            let list = masks.iter().find(|(m, _)| m == f).map(|(_, l)| l).ok_or_else(|| {
                let have: Vec<&str> = masks.iter().map(|(m, _)| m.as_str()).collect();
                self.err(&format!("mask/{f}"), format!("no such filter (the file has {have:?})"))
            })?;
            names.retain(|n| list.contains(n));
        }
        if let Some(n) = limit {
            if n > names.len() {
                return Err(self.err(
                    "data",
                    format!("asked for {n} demos but the selection has {}", names.len()),
                ));
            }
            names.truncate(n);
        }
        let env_args = self.attr_string("data", "env_args").ok();
        let demos =
            names.iter().map(|n| self.read_demo_with(n, clip_actions)).collect::<Result<_, _>>()?;
        Ok(DemoSet { env_args, demos, masks })
    }
}

/// Fixed-length byte strings (numpy `S` dtype, as robomimic writes masks), via HDF5's string
/// conversion to a wider fixed type.
fn read_fixed_strings(ds: &hdf5::Dataset) -> Result<Vec<String>, String> {
    let v = ds
        .read_raw::<hdf5::types::FixedAscii<256>>()
        .map_err(|e| format!("not a list of strings: {e}"))?;
    Ok(v.iter().map(|s| s.as_str().trim_end_matches('\0').to_string()).collect())
}

/// Marks an open HDF5 file's descriptor close-on-exec. HDF5 opens files without `O_CLOEXEC`, so
/// a process spawned while one is open (a test's `dgn` child, a sweep's run) inherits the
/// descriptor and with it HDF5's `flock`: the file stays locked for as long as that child runs,
/// and the next open of it fails with "unable to lock file, errno = 11" (the flake of
/// `tests/train.rs::demo_states_match_the_env_states_they_were_recorded_from`). This closes the
/// window to the instructions between HDF5's `open()` and this call. Drivers without a file
/// descriptor are left alone.
fn close_on_exec(file: &hdf5::File) {
    hdf5::sync::sync(|| {
        let mut handle: *mut std::ffi::c_void = std::ptr::null_mut();
        // SAFETY: `file` is an open file id; for the default (sec2) driver the handle points at
        // its `int` descriptor, which fcntl only flags. Under hdf5's global lock, as every call.
        unsafe {
            let ok = hdf5_sys::h5f::H5Fget_vfd_handle(
                file.id(),
                hdf5_sys::h5p::H5P_DEFAULT,
                &mut handle,
            ) >= 0;
            if ok && !handle.is_null() {
                let fd = *(handle as *const std::ffi::c_int);
                let flags = libc::fcntl(fd, libc::F_GETFD);
                if flags >= 0 {
                    libc::fcntl(fd, libc::F_SETFD, flags | libc::FD_CLOEXEC);
                }
            }
        }
    })
}

/// Writes `set` in robomimic's layout (what `dataset_states_to_obs.py` writes and its
/// `SequenceDataset` reads), gzip-compressed when `compress`, atomically (temp file + rename).
pub fn write_set(
    path: impl AsRef<Path>,
    set: &DemoSet,
    compress: bool,
) -> Result<(), DemoFileError> {
    let path = path.as_ref();
    let tmp = path.with_extension("hdf5.tmp");
    let err = |at: &str, e: hdf5::Error| DemoFileError {
        file: path.to_path_buf(),
        path: at.to_string(),
        message: e.to_string(),
    };
    {
        let f = hdf5::File::create(&tmp).map_err(|e| err("/", e))?;
        close_on_exec(&f);
        let data = f.create_group("data").map_err(|e| err("data", e))?;
        let total: i64 = set.demos.iter().map(|d| d.len() as i64).sum();
        write_attr_i64(&data, "total", total).map_err(|e| err("data@total", e))?;
        if let Some(args) = &set.env_args {
            write_attr_str(&data, "env_args", args).map_err(|e| err("data@env_args", e))?;
        }
        for d in &set.demos {
            let g = format!("data/{}", d.name);
            let grp = data.create_group(&d.name).map_err(|e| err(&g, e))?;
            write_attr_i64(&grp, "num_samples", d.len() as i64).map_err(|e| err(&g, e))?;
            if let Some(m) = &d.model_file {
                write_attr_str(&grp, "model_file", m)
                    .map_err(|e| err(&format!("{g}@model_file"), e))?;
            }
            let w = |parent: &hdf5::Group,
                     name: &str,
                     a: &Array2,
                     shape_1d: bool|
             -> Result<(), DemoFileError> {
                write_array(parent, name, a, shape_1d, compress)
                    .map_err(|e| err(&format!("{g}/{name}"), e))
            };
            w(&grp, "states", &d.states, false)?;
            w(&grp, "actions", &d.actions, false)?;
            w(
                &grp,
                "rewards",
                &Array2 { rows: d.rewards.len(), cols: 1, data: d.rewards.clone() },
                true,
            )?;
            w(
                &grp,
                "dones",
                &Array2 { rows: d.dones.len(), cols: 1, data: d.dones.clone() },
                true,
            )?;
            for (group, entries) in [("obs", &d.obs), ("next_obs", &d.next_obs)] {
                if entries.is_empty() {
                    continue;
                }
                let og = grp.create_group(group).map_err(|e| err(&format!("{g}/{group}"), e))?;
                for (k, a) in entries.iter() {
                    write_array(&og, k, a, false, compress)
                        .map_err(|e| err(&format!("{g}/{group}/{k}"), e))?;
                }
            }
        }
        if !set.masks.is_empty() {
            let mg = f.create_group("mask").map_err(|e| err("mask", e))?;
            for (m, names) in &set.masks {
                let v: Vec<hdf5::types::FixedAscii<64>> = names
                    .iter()
                    .map(|n| hdf5::types::FixedAscii::from_ascii(n.as_bytes()))
                    .collect::<Result<_, _>>()
                    .map_err(|e| DemoFileError {
                        file: path.to_path_buf(),
                        path: format!("mask/{m}"),
                        message: e.to_string(),
                    })?;
                let ds = mg
                    .new_dataset::<hdf5::types::FixedAscii<64>>()
                    .shape([v.len()])
                    .create(m.as_str())
                    .map_err(|e| err(&format!("mask/{m}"), e))?;
                ds.write_raw(&v).map_err(|e| err(&format!("mask/{m}"), e))?;
            }
        }
    }
    std::fs::rename(&tmp, path).map_err(|e| DemoFileError {
        file: path.to_path_buf(),
        path: "/".into(),
        message: format!("cannot move {} into place: {e}", tmp.display()),
    })
}

fn write_attr_i64(loc: &hdf5::Group, name: &str, v: i64) -> hdf5::Result<()> {
    loc.new_attr::<i64>().create(name)?.write_scalar(&v)
}

fn write_attr_str(loc: &hdf5::Group, name: &str, v: &str) -> hdf5::Result<()> {
    let s: VarLenUnicode = v
        .parse()
        .map_err(|e: hdf5::types::StringError| hdf5::Error::from(e.to_string().as_str()))?;
    loc.new_attr::<VarLenUnicode>().create(name)?.write_scalar(&s)
}

fn write_array(
    parent: &hdf5::Group,
    name: &str,
    a: &Array2,
    shape_1d: bool,
    compress: bool,
) -> hdf5::Result<()> {
    let b = parent.new_dataset::<f64>();
    let ds = match (shape_1d, compress) {
        (true, true) => b.shape([a.rows]).deflate(4).chunk([a.rows.max(1)]).create(name)?,
        (true, false) => b.shape([a.rows]).create(name)?,
        (false, true) => b
            .shape([a.rows, a.cols])
            .deflate(4)
            .chunk([a.rows.max(1), a.cols.max(1)])
            .create(name)?,
        (false, false) => b.shape([a.rows, a.cols]).create(name)?,
    };
    ds.write_raw(&a.data)
}
