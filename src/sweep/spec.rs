//! A sweep spec (`experiments/*.toml`) and its expansion into runs.
//!
//! A spec is a grid: tasks × methods × (per-spec and per-method `--set` grids) × seeds. A
//! *method* is an algorithm plus overrides (`[method.dgn_global]`), so an ablation is a method,
//! not a code path. Every run's config is resolved here, once, through the same
//! [`resolve_config`] as `dgn train`, and stored in the manifest: the executors never
//! re-interpret the spec, so a local and a Slurm run of one spec train the same configs.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use dgn_core::Algo;
use envs::TaskKind;
use serde::Deserialize;

use crate::demos::DatasetStyle;
use crate::train::{resolve_config, ConfigRequest, RunConfig};

/// The spec file, as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// The sweep's name: its default directory is `sweeps/<name>`.
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// `paper` or `cpu`: which shipped configs (`configs/<task>_<algo>[_cpu].toml`) are the base.
    #[serde(default = "default_preset")]
    pub preset: String,
    /// Tasks by name (`lift`, `can`, `square`, `tool_hang`).
    pub tasks: Vec<TaskKind>,
    /// Names of `[method.<name>]` tables, or plain algorithms (`dgn`, `rlpd`, …).
    pub methods: Vec<String>,
    pub seeds: Vec<u64>,
    /// Overrides for every run (`steps = 30000`, `"dgn.global" = true` or `[set.dgn]`).
    #[serde(default)]
    pub set: toml::Table,
    /// Overrides to sweep over, for every method: `"demos.num" = [10, 50, 100]`.
    #[serde(default)]
    pub grid: toml::Table,
    /// Curve label template: `{label}` (the method's), `{method}`, `{task}` and each grid key.
    /// Default: the method's label followed by ` key=value` for each grid key.
    #[serde(default)]
    pub label: Option<String>,
    #[serde(default)]
    pub method: BTreeMap<String, MethodSpec>,
    /// Demo files the sweep generates with the scripted experts, per task, before any run.
    #[serde(default)]
    pub datasets: BTreeMap<String, DatasetSpec>,
    #[serde(default)]
    pub slurm: SlurmSpec,
    /// A run store shared by several specs, relative to the sweep directory
    /// (`store = "../store_cpu"`): each run lives at `<store>/<task>/<algo>-<key>/seed<N>`,
    /// `<key>` a hash of its resolved config, so a run two figures share is trained once and
    /// plotted in both. Without it, runs live in the sweep directory.
    #[serde(default)]
    pub store: Option<String>,
    /// The order runs are started in: `"method"` (default: each method's seeds together) or
    /// `"seed"` (seed 1 of every method, then seed 2, …), so a sweep cut short holds a seed
    /// of every curve.
    #[serde(default)]
    pub order: Order,
}

/// The order a sweep starts its runs in (`order`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Order {
    /// Each method's seeds together.
    #[default]
    Method,
    /// Seed 1 of every method, then seed 2, …
    Seed,
}

fn default_preset() -> String {
    "cpu".into()
}

/// `[method.<name>]`: an algorithm with its own overrides.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodSpec {
    pub algo: Algo,
    #[serde(default)]
    pub label: Option<String>,
    /// A config file instead of the shipped one, relative to the spec; `{task}` is substituted.
    #[serde(default)]
    pub config: Option<String>,
    #[serde(default)]
    pub set: toml::Table,
    /// Overrides swept for this method only (Fig. 7's `cov_hidden`).
    #[serde(default)]
    pub grid: toml::Table,
    /// A `[datasets.<name>]` to train on (sets `demos.path`).
    #[serde(default)]
    pub demos: Option<String>,
    /// The figure panel (default `{task}`), for methods that differ by dataset (Fig. 4 right).
    #[serde(default)]
    pub panel: Option<String>,
}

/// `[datasets.<name>]`: `dgn demos --style S --n N --seed SEED` for each task.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetSpec {
    #[serde(default = "default_style")]
    pub style: String,
    pub n: usize,
    #[serde(default)]
    pub seed: u64,
}

fn default_style() -> String {
    "ph".into()
}

/// `[slurm]`: defaults for `--slurm`, each overridden by the flag of the same name.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmSpec {
    pub partition: Option<String>,
    pub time: Option<String>,
    pub cpus_per_task: Option<usize>,
    pub mem: Option<String>,
    /// At most this many array tasks at once (`--array=…%N`).
    pub throttle: Option<usize>,
    /// More `#SBATCH` options, verbatim (`["--account=rl"]`).
    #[serde(default)]
    pub extra: Vec<String>,
}

/// One run of the expanded grid.
#[derive(Debug, Clone, PartialEq, serde::Serialize, Deserialize)]
pub struct PlannedRun {
    /// Relative to the sweep directory: `<task>/<method>[__k=v…]/seed<N>`.
    pub dir: String,
    pub task: String,
    pub method: String,
    pub label: String,
    pub panel: String,
    pub seed: u64,
    /// The overrides applied to the base config, in order (spec, method, grid, seed).
    pub overrides: Vec<(String, String)>,
    /// The fully resolved config (`threads` is the executor's).
    pub config: String,
    /// The generated dataset this run trains on, if any.
    #[serde(default)]
    pub dataset: Option<DatasetFile>,
    /// Its [`run_key`] (hex) when the spec has a `store`: the runs of several sweeps that share
    /// this key are one run.
    #[serde(default)]
    pub key: Option<String>,
}

/// A demo file a sweep generates.
#[derive(Debug, Clone, PartialEq, serde::Serialize, Deserialize)]
pub struct DatasetFile {
    pub path: String,
    pub task: String,
    pub style: String,
    pub n: usize,
    pub seed: u64,
}

impl Spec {
    /// Reads and checks a spec file. Errors name the file and the key.
    pub fn load(path: &Path) -> Result<Spec, String> {
        if path.is_dir() {
            return Err(format!(
                "{}: is a directory, expected a sweep spec (.toml)",
                path.display()
            ));
        }
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let spec: Spec = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        spec.check().map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(spec)
    }

    fn check(&self) -> Result<(), String> {
        for (key, empty) in [
            ("tasks", self.tasks.is_empty()),
            ("methods", self.methods.is_empty()),
            ("seeds", self.seeds.is_empty()),
        ] {
            if empty {
                return Err(format!("`{key}` is empty: the grid has no runs"));
            }
        }
        if self.name.is_empty() || !self.name.chars().all(safe_char) {
            return Err(format!(
                "`name` = {:?}: expected letters, digits, `_`, `-` or `.`",
                self.name
            ));
        }
        dgn_core::Preset::parse(&self.preset).map_err(|e| format!("`preset`: {e}"))?;
        let mut seen = std::collections::BTreeSet::new();
        for m in &self.methods {
            if !seen.insert(m) {
                return Err(format!("`methods` lists {m:?} twice"));
            }
            self.method_spec(m)?;
        }
        for name in self.method.keys() {
            if !self.methods.contains(name) {
                return Err(format!("[method.{name}] is not listed in `methods`"));
            }
        }
        grid_axes(&self.grid).map_err(|e| format!("[grid]: {e}"))?;
        if let Some(store) = &self.store {
            if store.trim().is_empty() {
                return Err("`store` is empty: give a directory, relative to the sweep's".into());
            }
        }
        for (name, d) in &self.datasets {
            DatasetStyle::parse(&d.style).map_err(|e| format!("[datasets.{name}] style: {e}"))?;
            if d.n == 0 {
                return Err(format!("[datasets.{name}] n must be > 0"));
            }
        }
        Ok(())
    }

    /// The method table for `name`: its own, or the plain algorithm of that name.
    fn method_spec(&self, name: &str) -> Result<MethodSpec, String> {
        let m = match self.method.get(name) {
            Some(m) => m.clone(),
            None => {
                let Ok(algo) = Algo::parse(name) else {
                    return Err(format!(
                        "method {name:?} is not an algorithm ({}) and the spec has no [method.{name}] table",
                        algo_names()
                    ));
                };
                MethodSpec {
                    algo,
                    label: None,
                    config: None,
                    set: Default::default(),
                    grid: Default::default(),
                    demos: None,
                    panel: None,
                }
            }
        };
        grid_axes(&m.grid).map_err(|e| format!("[method.{name}.grid]: {e}"))?;
        if let Some(d) = &m.demos {
            if !self.datasets.contains_key(d) {
                return Err(format!("[method.{name}] demos = {d:?}: no [datasets.{d}] table"));
            }
        }
        Ok(m)
    }

    /// Every run, in a stable order: task, method, grid point, seed (or seed first, with
    /// `order = "seed"`). `extra` are command-line `--set` overrides, applied last but for the
    /// seed. `spec_dir` anchors relative config paths; generated datasets go to `data/` in the
    /// sweep directory (or in the store), named relative to it so the sweep can be moved.
    pub fn expand(
        &self,
        spec_dir: &Path,
        extra: &[(String, String)],
    ) -> Result<Vec<PlannedRun>, String> {
        let mut runs = Vec::new();
        for &kind in &self.tasks {
            let task = kind.name();
            for name in &self.methods {
                let m = self.method_spec(name)?;
                let algo = m.algo;
                let mut axes = grid_axes(&self.grid)?;
                axes.extend(grid_axes(&m.grid)?);
                for point in grid_points(&axes) {
                    for &seed in &self.seeds {
                        let run = self
                            .plan(kind, name, &m, algo, &point, seed, spec_dir, extra)
                            .map_err(|e| format!("run {task}/{name} seed {seed}: {e}"))?;
                        runs.push(run);
                    }
                }
            }
        }
        if self.order == Order::Seed {
            // Stable: within a seed, the task, method and grid order stays.
            runs.sort_by_key(|r| self.seeds.iter().position(|&s| s == r.seed));
        }
        let mut dirs = std::collections::BTreeSet::new();
        for r in &runs {
            if !dirs.insert(&r.dir) {
                return Err(format!(
                    "two runs map to the directory {}: make the grid keys distinct",
                    r.dir
                ));
            }
        }
        Ok(runs)
    }

    #[allow(clippy::too_many_arguments)]
    fn plan(
        &self,
        task: TaskKind,
        name: &str,
        m: &MethodSpec,
        algo: Algo,
        point: &[(String, String)],
        seed: u64,
        spec_dir: &Path,
        extra: &[(String, String)],
    ) -> Result<PlannedRun, String> {
        let mut overrides = flatten(&self.set);
        overrides.extend(flatten(&m.set));
        let dataset = m.demos.as_ref().map(|d| self.dataset_file(d, task));
        if let Some(d) = &dataset {
            overrides.push(("demos.path".into(), toml::Value::String(d.path.clone()).to_string()));
        }
        overrides.extend(point.iter().cloned());
        overrides.extend(extra.iter().cloned());
        overrides.push(("seed".into(), seed.to_string()));
        let file = m.config.as_ref().map(|c| spec_dir.join(c.replace("{task}", task.name())));
        if let Some(f) = &file {
            if !f.is_file() {
                return Err(format!("config = {}: no such file", f.display()));
            }
        }
        let req = ConfigRequest {
            file: file.clone(),
            task: Some(task),
            algo: Some(algo),
            preset: Some(self.preset.clone()),
            flags: Default::default(),
            overrides: overrides.clone(),
        };
        let cfg = resolve_config(&req)?;
        let key = self.store.as_ref().map(|_| format!("{:016x}", run_key(&cfg, dataset.as_ref())));
        let dir = match (&self.store, &key) {
            (Some(store), Some(key)) => {
                format!("{}/{}/{}-{key}", store.trim_end_matches('/'), task.name(), m.algo.name())
            }
            _ => {
                let mut dir = format!("{}/{name}", task.name());
                for (k, v) in point {
                    dir += &format!("__{}={}", k, v.trim_matches('"'));
                }
                dir.chars()
                    .map(|c| if safe_char(c) || c == '/' || c == '=' { c } else { '_' })
                    .collect()
            }
        };
        Ok(PlannedRun {
            dir: format!("{dir}/seed{seed}"),
            task: task.name().into(),
            method: name.into(),
            label: self.label_for(name, m, task, point)?,
            panel: m.panel.as_deref().unwrap_or("{task}").replace("{task}", task.name()),
            seed,
            overrides,
            config: cfg.to_toml(),
            dataset,
            key,
        })
    }

    fn label_for(
        &self,
        name: &str,
        m: &MethodSpec,
        task: TaskKind,
        point: &[(String, String)],
    ) -> Result<String, String> {
        let fill = |t: &str| {
            let mut s = t.replace("{method}", name).replace("{task}", task.name());
            for (k, v) in point {
                s = s.replace(&format!("{{{k}}}"), v.trim_matches('"'));
            }
            s
        };
        // A method's own label is a template too; one that names no grid key of this method
        // is an error, not a curve labelled `{cov_hidden}`.
        let templated = m.label.as_deref().is_some_and(|l| l.contains('{'));
        let base = match &m.label {
            Some(l) => {
                let s = fill(l);
                if let Some(at) = s.find('{') {
                    let key = s[at..].split('}').next().unwrap_or("").trim_start_matches('{');
                    let keys: Vec<&str> = point.iter().map(|(k, _)| k.as_str()).collect();
                    return Err(format!(
                        "[method.{name}] label = {l:?}: {{{key}}} is not {{task}}, {{method}} or \
                         one of this method's grid keys ({})",
                        if keys.is_empty() { "it has none".to_string() } else { keys.join(", ") }
                    ));
                }
                s
            }
            None => default_label(name),
        };
        Ok(match &self.label {
            Some(t) => {
                let s = fill(&t.replace("{label}", &base));
                // A method without the template's grid keys (Fig. 7's RLPD) keeps its own label.
                if s.contains('{') {
                    base
                } else {
                    s
                }
            }
            None if templated => base,
            None => point.iter().fold(base, |s, (k, v)| format!("{s} {k}={}", v.trim_matches('"'))),
        })
    }

    /// Relative to the sweep directory, so a moved sweep (or a store beside it) still finds it.
    fn dataset_file(&self, name: &str, task: TaskKind) -> DatasetFile {
        let d = &self.datasets[name];
        // In a store, a dataset is named by what it holds, so specs that ask for the same one
        // share its file.
        let path = match &self.store {
            Some(store) => format!(
                "{}/data/{}_{}{}_seed{}.hdf5",
                store.trim_end_matches('/'),
                task.name(),
                d.style,
                d.n,
                d.seed
            ),
            None => format!("data/{}_{name}.hdf5", task.name()),
        };
        DatasetFile { path, task: task.name().into(), style: d.style.clone(), n: d.n, seed: d.seed }
    }
}

/// The store key of a run: a hash of its resolved config without `seed` (the run directory's
/// last component) and `threads` (the executor's), with `demos.path` replaced by what the file
/// holds. Scripted `ph` datasets are prefix-consistent (demo `k` of a generated file is the
/// `k`-th successful episode of the same seeds whatever the file's size; `tests/train.rs`
/// checks it), so the default 50-demo set and a generated 100-demo set with the same seed give
/// the same key at `demos.num = 50`; an `mh` set's order depends on its size, so its size counts.
/// The widths a config's nets get (`hidden = 0` and `cov_hidden = 0` are the preset's): what
/// [`run_key`] keys, and what a store run's existing config is compared by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NetWidths {
    pub actor: usize,
    pub critic: usize,
    pub bc: usize,
    pub cov: usize,
}

pub fn net_widths(cfg: &RunConfig) -> NetWidths {
    let n = cfg.train.nets(1, 1);
    NetWidths { actor: n.actor.hidden, critic: n.critic.hidden, bc: n.bc.hidden, cov: n.cov.hidden }
}

pub fn run_key(cfg: &RunConfig, dataset: Option<&DatasetFile>) -> u64 {
    let mut table: toml::Table = toml::from_str(&cfg.to_toml()).expect("a config is TOML");
    table.remove("seed");
    table.remove("threads");
    // `hidden = 0` and `cov_hidden = 0` mean the preset's widths: key the widths the nets get,
    // so Fig. 7's explicit `cov_hidden = 128` is Fig. 3's default run.
    let w = net_widths(cfg);
    let widths = format!("actor {} critic {} bc {}", w.actor, w.critic, w.bc);
    table.insert("hidden".into(), toml::Value::String(widths));
    table.insert("cov_hidden".into(), toml::Value::Integer(w.cov as i64));
    let data = match dataset {
        Some(d) if d.style == "ph" => format!("scripted-v{V}:ph:seed{}", d.seed),
        Some(d) => format!("scripted-v{V}:{}:n{}:seed{}", d.style, d.n, d.seed),
        None if cfg.demos.path.is_empty() => format!("scripted-v{V}:ph:seed0"),
        None => cfg.demos.path.clone(),
    };
    if let Some(toml::Value::Table(demos)) = table.get_mut("demos") {
        demos.insert("path".into(), toml::Value::String(data));
    }
    let mut leaves = flatten(&table);
    leaves.sort();
    let text: String = leaves.iter().map(|(k, v)| format!("{k}={v}\n")).collect();
    fnv1a(text.as_bytes())
}

const V: u32 = crate::demos::DEFAULT_DATASET_VERSION;

/// FNV-1a, 64 bits: a stable hash (std's `DefaultHasher` may change between Rust releases).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// The run's config as it trains from `sweep_dir`: a generated dataset's path is relative to
/// the sweep directory in the manifest (older manifests hold absolute ones, which stay as
/// they are).
pub fn run_config_in(sweep_dir: &Path, run: &PlannedRun) -> Result<RunConfig, String> {
    let mut cfg = run_config(run)?;
    if let Some(d) = &run.dataset {
        cfg.train.demos.path = sweep_dir.join(&d.path).display().to_string();
    }
    Ok(cfg)
}

/// The run's config, parsed back (a generated dataset's path as the manifest holds it: see
/// [`run_config_in`]).
pub fn run_config(run: &PlannedRun) -> Result<RunConfig, String> {
    let err = |e: String| format!("manifest entry {}: config: {e}", run.dir);
    RunConfig::from_table(toml::from_str(&run.config).map_err(|e| err(e.to_string()))?).map_err(err)
}

fn safe_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')
}

fn algo_names() -> String {
    Algo::ALL.iter().map(|a| a.name()).collect::<Vec<_>>().join(", ")
}

/// The curve label of a plain method: the algorithm's usual spelling.
fn default_label(method: &str) -> String {
    match Algo::parse(method) {
        Ok(_) => method.to_uppercase(),
        Err(_) => method.to_string(),
    }
}

/// `[grid]` as `(key, [values as TOML text])`, each key's array non-empty.
fn grid_axes(grid: &toml::Table) -> Result<Vec<(String, Vec<String>)>, String> {
    let mut axes = Vec::new();
    for (key, v) in flatten_values(grid) {
        let arr =
            v.as_array().ok_or_else(|| format!("`{key}` must be an array of values to sweep"))?;
        if arr.is_empty() {
            return Err(format!("`{key}` is empty: the grid has no runs"));
        }
        axes.push((key, arr.iter().map(|x| x.to_string()).collect()));
    }
    Ok(axes)
}

/// The cartesian product of the axes, in order (one empty point when there are none).
fn grid_points(axes: &[(String, Vec<String>)]) -> Vec<Vec<(String, String)>> {
    axes.iter().fold(vec![Vec::new()], |points, (key, values)| {
        points
            .iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push((key.clone(), v.clone()));
                    q
                })
            })
            .collect()
    })
}

/// A table's leaves as `(dotted key, TOML text)`.
fn flatten(t: &toml::Table) -> Vec<(String, String)> {
    flatten_values(t).into_iter().map(|(k, v)| (k, v.to_string())).collect()
}

pub(super) fn flatten_values(t: &toml::Table) -> Vec<(String, toml::Value)> {
    let mut out = Vec::new();
    for (k, v) in t {
        match v {
            toml::Value::Table(sub) => out
                .extend(flatten_values(sub).into_iter().map(|(k2, v2)| (format!("{k}.{k2}"), v2))),
            _ => out.push((k.clone(), v.clone())),
        }
    }
    out
}

/// The spec's directory, for relative `config` paths.
pub fn spec_dir(path: &Path) -> PathBuf {
    path.parent().map(Path::to_path_buf).unwrap_or_default()
}
