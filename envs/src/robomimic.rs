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
            return Err(DemoFileError {
                file: path,
                path: "/".into(),
                message: "no such file".into(),
            });
        }
        let file = hdf5::File::open(&path).map_err(|e| DemoFileError {
            file: path.clone(),
            path: "/".into(),
            message: format!("not a readable HDF5 file: {e}"),
        })?;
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
