//! `dgn video`: a run's policy or a demo file's demos, rendered headless (EGL + Mesa's software
//! rasteriser: no display, no GPU) to an animated GIF; and [`EvalVideos`], which films
//! evaluation episodes during `dgn train --video-every N`.
//!
//! Each frame is captioned with the episode, the step and whether the task has succeeded yet;
//! an episode's last frame has a green (success) or red (failure) border. The scenes hold
//! robosuite's collision geometry only (see `envs::sim::Renderer`), which is what is drawn.

use std::io::Write;
use std::path::{Path, PathBuf};

use dgn_core::{Env, Policy};
use envs::robomimic::DemoFile;
use envs::sim::{Camera, Caption, Image, Look, Renderer};
use envs::video::{control_rate_delay, GifWriter, GridComposer, Layout, HOLD_CS};
use envs::{EnvConfig, RobosuiteEnv, TaskKind};

use crate::rl_env::TaskEnv;

/// How frames are taken.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoOptions {
    pub camera: Camera,
    /// Pixels of one episode's frame.
    pub width: usize,
    pub height: usize,
    /// A frame every `stride` env steps (and always the last).
    pub stride: usize,
    pub layout: Layout,
    pub look: Look,
    /// Anti-aliasing samples per pixel (0: none; about 3x faster in Mesa's rasteriser).
    pub multisamples: u32,
}

impl Default for VideoOptions {
    fn default() -> Self {
        VideoOptions {
            camera: Camera::parse("frontview"),
            width: 320,
            height: 240,
            stride: 1,
            layout: Layout::Sequence,
            look: Look::Groups,
            multisamples: envs::sim::DEFAULT_SAMPLES as u32,
        }
    }
}

impl VideoOptions {
    fn renderer(&self) -> Result<Renderer, String> {
        if self.stride == 0 {
            return Err("--stride 0: expected a frame every 1 or more env steps".into());
        }
        Renderer::new(self.width, self.height, self.look)
            .and_then(|r| r.with_multisamples(self.multisamples))
            .map_err(|e| e.to_string())
    }
}

/// One filmed episode.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EpisodeInfo {
    /// `seed 7` for a policy episode, the demo's name for a demo.
    pub name: String,
    /// Env steps (a demo: its samples).
    pub length: usize,
    pub success: bool,
    pub frames: usize,
}

/// What a video holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VideoSummary {
    pub out: String,
    /// Frames of the GIF.
    pub frames: usize,
    pub episodes: Vec<EpisodeInfo>,
}

fn caption(episode: &str, step: usize, of: usize, success: bool) -> Caption {
    Caption {
        labels: "episode\nstep\nsuccess".into(),
        values: format!("{episode}\n{step}/{of}\n{}", if success { "yes" } else { "no" }),
    }
}

/// An episode filmed one frame at a time, so a video holds the frames on screen only.
trait Film {
    /// The next frame, or `None` once the episode is over (and ever after).
    fn next_frame(&mut self, renderer: &mut Renderer) -> Result<Option<Image>, String>;
    /// Whether the task has succeeded so far (the end border's colour).
    fn success(&self) -> bool;
    fn info(&self) -> EpisodeInfo;
}

/// One episode of `policy` from reset seed `seed`: a frame of the reset state, then one every
/// `stride` steps and the last. An env error ends it as a failure.
struct PolicyFilm<'a> {
    env: TaskEnv,
    policy: &'a Policy,
    opts: &'a VideoOptions,
    seed: u64,
    horizon: usize,
    obs: Option<Vec<f32>>,
    t: usize,
    success: bool,
    frames: usize,
    done: bool,
}

impl Film for PolicyFilm<'_> {
    fn next_frame(&mut self, renderer: &mut Renderer) -> Result<Option<Image>, String> {
        if self.done {
            return Ok(None);
        }
        if self.obs.is_none() {
            self.obs = Some(self.env.reset(self.seed).map_err(|e| e.to_string())?);
            return self.shoot(renderer).map(Some);
        }
        while self.t < self.horizon {
            let a = self.policy.try_act(self.obs.as_ref().expect("reset"))?;
            self.t += 1;
            let Ok(step) = self.env.step(&a) else { break };
            self.success |= step.success;
            self.obs = Some(step.obs);
            let end = step.terminated || step.truncated || self.t == self.horizon;
            if end || self.t.is_multiple_of(self.opts.stride) {
                self.done = end;
                return self.shoot(renderer).map(Some);
            }
        }
        self.done = true;
        Ok(None)
    }

    fn success(&self) -> bool {
        self.success
    }

    fn info(&self) -> EpisodeInfo {
        let name = format!("seed {}", self.seed);
        EpisodeInfo { name, length: self.t, success: self.success, frames: self.frames }
    }
}

impl PolicyFilm<'_> {
    fn shoot(&mut self, renderer: &mut Renderer) -> Result<Image, String> {
        let cap = caption(&format!("seed {}", self.seed), self.t, self.horizon, self.success);
        let data = self.env.inner_mut().data_mut();
        let img = renderer.render(data, &self.opts.camera, Some(&cap)).map_err(|e| e.to_string());
        self.frames += 1;
        img
    }
}

/// Films `seeds.len()` episodes of `policy` on `task` into the GIF `out`.
fn film_policy(
    policy: &Policy,
    (task, horizon): (TaskKind, usize),
    seeds: &[u64],
    renderer: &mut Renderer,
    opts: &VideoOptions,
    out: &Path,
) -> Result<VideoSummary, String> {
    let probe = TaskEnv::new(task, horizon)?;
    if probe.obs_dim() != policy.obs_dim() {
        return Err(format!(
            "the policy takes states of {} values, but {task}'s are {}: a policy of another task?",
            policy.obs_dim(),
            probe.obs_dim()
        ));
    }
    let mut spare = Some(probe);
    let make = |k: usize| -> Result<PolicyFilm, String> {
        let env = match spare.take() {
            Some(env) => env,
            None => TaskEnv::new(task, horizon)?,
        };
        let (obs, t, success, frames, done) = (None, 0, false, 0, false);
        Ok(PolicyFilm { env, policy, opts, seed: seeds[k], horizon, obs, t, success, frames, done })
    };
    stream(out, seeds.len(), make, renderer, opts)
}

/// A demo filmed from its recorded states (no physics is run): one frame per state, every
/// `stride`-th and the last, so at stride 1 a demo of T samples gives T frames.
struct DemoFilm<'a> {
    env: RobosuiteEnv,
    states: envs::robomimic::Array2,
    name: String,
    opts: &'a VideoOptions,
    t: usize,
    success: bool,
    frames: usize,
}

impl Film for DemoFilm<'_> {
    fn next_frame(&mut self, renderer: &mut Renderer) -> Result<Option<Image>, String> {
        let last = self.states.rows - 1;
        while self.t <= last {
            let t = self.t;
            self.t += 1;
            let g = format!("data/{}", self.name);
            let data = self.env.data_mut();
            data.set_state(self.states.row(t)).map_err(|e| format!("{g}/states[{t}]: {e}"))?;
            data.forward().map_err(|e| format!("{g}/states[{t}]: {e}"))?;
            self.success |= self.env.success();
            if t.is_multiple_of(self.opts.stride) || t == last {
                let cap = caption(&self.name, t, last, self.success);
                let img = renderer.render(self.env.data_mut(), &self.opts.camera, Some(&cap));
                self.frames += 1;
                return img.map(Some).map_err(|e| e.to_string());
            }
        }
        Ok(None)
    }

    fn success(&self) -> bool {
        self.success
    }

    fn info(&self) -> EpisodeInfo {
        let (name, length) = (self.name.clone(), self.states.rows);
        EpisodeInfo { name, length, success: self.success, frames: self.frames }
    }
}

/// Films demos `names` of `f` into the GIF `out`.
fn film_demos(
    f: &DemoFile,
    task: Option<TaskKind>,
    names: &[String],
    renderer: &mut Renderer,
    opts: &VideoOptions,
    out: &Path,
) -> Result<VideoSummary, String> {
    let file = f.path();
    let check = crate::validate::check(f, task, Some(names));
    check.refuse(file, false)?;
    let task = check
        .task
        .ok_or_else(|| format!("{}: cannot tell the task; name it with --task", file.display()))?;
    let make = |k: usize| -> Result<DemoFilm, String> {
        let mut env = RobosuiteEnv::new(EnvConfig::new(task)).map_err(|e| e.to_string())?;
        let states = crate::replay::start_demo(f, &mut env, &names[k])?;
        let name = names[k].clone();
        Ok(DemoFilm { env, states, name, opts, t: 0, success: false, frames: 0 })
    };
    stream(out, names.len(), make, renderer, opts)
}

/// Writes `n` films (made by `make`) to the GIF `out` as their frames come: a sequence films
/// one at a time, a grid all of them in step.
fn stream<F: Film>(
    out: &Path,
    n: usize,
    mut make: impl FnMut(usize) -> Result<F, String>,
    renderer: &mut Renderer,
    opts: &VideoOptions,
) -> Result<VideoSummary, String> {
    if n == 0 {
        return Err(format!("{}: no episodes to film", out.display()));
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let err = |e: String| format!("{}: {e}", out.display());
    let delay = control_rate_delay(opts.stride);
    let cell = (opts.width, opts.height);
    let hold = |last: bool| if last { HOLD_CS } else { delay };
    let mut episodes = Vec::with_capacity(n);
    let gif = match opts.layout {
        Layout::Sequence => {
            let mut gif = GifWriter::create(out, cell)?;
            for k in 0..n {
                let mut film = make(k)?;
                let mut grid = GridComposer::new(1, 1, cell);
                loop {
                    let next = film.next_frame(renderer)?;
                    let done = next.is_none();
                    if let Some((canvas, last)) = grid.step(vec![next], &[film.success()])? {
                        gif.push(canvas, hold(last)).map_err(err)?;
                    }
                    if done {
                        break;
                    }
                }
                episodes.push(film.info());
            }
            gif
        }
        Layout::Grid { columns } => {
            let mut films = (0..n).map(&mut make).collect::<Result<Vec<F>, String>>()?;
            let mut grid = GridComposer::new(n, columns, cell);
            let mut gif = GifWriter::create(out, grid.size())?;
            loop {
                let next =
                    films.iter_mut().map(|f| f.next_frame(renderer)).collect::<Result<_, _>>()?;
                let success: Vec<bool> = films.iter().map(Film::success).collect();
                match grid.step(next, &success)? {
                    Some((canvas, last)) => {
                        gif.push(canvas, hold(last)).map_err(err)?;
                        if last {
                            break;
                        }
                    }
                    None if films.iter().all(|f| f.info().frames == 0) => break,
                    None => {}
                }
            }
            episodes.extend(films.iter().map(Film::info));
            gif
        }
    };
    let frames = gif.frames();
    if frames == 0 {
        return Err(format!("{}: no frames to write", out.display()));
    }
    gif.finish().map_err(err)?.flush().map_err(|e| format!("{}: {e}", out.display()))?;
    Ok(VideoSummary { out: out.display().to_string(), frames, episodes })
}

/// `dgn video RUN`: `episodes` episodes of the newest policy of run directory `run` (or of a
/// policy directory), from reset seeds `seed`, `seed + 1`, …, on the run's task and horizon.
pub fn video_of_run(
    run: &Path,
    (episodes, seed): (usize, u64),
    opts: &VideoOptions,
    out: &Path,
) -> Result<VideoSummary, String> {
    let policy = Policy::load(run).map_err(|e| e.to_string())?;
    let cfg = run_config(run)?;
    let mut renderer = opts.renderer()?;
    let seeds: Vec<u64> = (0..episodes as u64).map(|i| seed + i).collect();
    film_policy(&policy, (cfg.task, cfg.horizon), &seeds, &mut renderer, opts, out)
}

/// The policy to film in `run`: the newest (`run` itself, a run or a policy directory), or the
/// one the checkpoint at env step `step` kept (`--keep-policies`), with an error listing the
/// kept steps.
pub fn policy_dir(run: &Path, step: Option<u64>) -> Result<PathBuf, String> {
    let Some(step) = step else { return Ok(run.to_path_buf()) };
    let dir = crate::run_dir::kept_policy_dir(run, step);
    if dir.join("policy.json").is_file() {
        return Ok(dir);
    }
    let mut kept: Vec<String> = std::fs::read_dir(run.join("policies"))
        .map(|d| {
            d.flatten()
                .filter_map(|e| e.file_name().to_str()?.strip_prefix("step-").map(str::to_string))
                .filter_map(|s| s.parse::<u64>().ok().map(|n| n.to_string()))
                .collect()
        })
        .unwrap_or_default();
    kept.sort_by_key(|s| s.parse::<u64>().unwrap_or(0));
    let hint = if kept.is_empty() {
        "train with --keep-policies to keep one per checkpoint".to_string()
    } else {
        format!("kept: {}", kept.join(", "))
    };
    Err(format!("{}: no policy kept for checkpoint {step} ({hint})", run.display()))
}

/// The config of the run `path` belongs to: `path/config.toml`, or for a policy directory
/// `path/../config.toml` (a run's `policy/`) or `path/../../config.toml` (a kept one).
fn run_config(path: &Path) -> Result<crate::run_dir::RunConfig, String> {
    let candidates =
        [path.join("config.toml"), path.join("../config.toml"), path.join("../../config.toml")];
    let file = candidates.iter().find(|f| f.is_file()).ok_or_else(|| {
        format!(
            "{}: no config.toml there or up to two levels up: not a run directory?",
            path.display()
        )
    })?;
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    crate::run_dir::RunConfig::from_toml(&text).map_err(|e| format!("{}: {e}", file.display()))
}

/// `dgn video --demos FILE`: demos `names` of `file` (default: its first `episodes`).
pub fn video_of_demos(
    file: &Path,
    task: Option<TaskKind>,
    (names, episodes): (&[String], usize),
    opts: &VideoOptions,
    out: &Path,
) -> Result<VideoSummary, String> {
    if names.iter().any(|n| n.trim().is_empty()) {
        return Err(format!(
            "--demo {:?}: an empty demo name (give names such as demo_0,demo_3)",
            names.join(",")
        ));
    }
    let f = DemoFile::open(file).map_err(|e| e.to_string())?;
    let names: Vec<String> = if names.is_empty() {
        f.demos().map_err(|e| e.to_string())?.into_iter().take(episodes).collect()
    } else {
        names.to_vec()
    };
    let mut renderer = opts.renderer()?;
    film_demos(&f, task, &names, &mut renderer, opts, out)
}

/// `dgn train --video-every N`: at the first evaluation at or past each multiple of `every`
/// env steps (step 0 included), and at the run's last, films its first `episodes` episodes
/// (the same reset seeds, so the same episodes: see [`dgn_core::Observer::eval_policy`]) side
/// by side into `<run>/videos/eval-step-<S>.gif`, with `eval-step-<S>.json` (each episode's
/// seed, length and success) beside it and `videos/README.md` listing them all.
pub struct EvalVideos {
    every: u64,
    episodes: usize,
    dir: PathBuf,
    task: TaskKind,
    horizon: usize,
    opts: VideoOptions,
    renderer: Renderer,
    next: u64,
    last_step: u64,
}

impl EvalVideos {
    /// Fails at once if headless rendering is unavailable, before any training.
    pub fn new(
        run: &Path,
        cfg: &crate::run_dir::RunConfig,
        every: u64,
        episodes: usize,
    ) -> Result<EvalVideos, String> {
        if every == 0 {
            return Err("--video-every 0: expected a number of env steps".into());
        }
        let opts =
            VideoOptions { stride: 2, layout: Layout::Grid { columns: 0 }, ..Default::default() };
        Ok(EvalVideos {
            every,
            episodes: episodes.clamp(1, cfg.eval_episodes.max(1)),
            dir: run.join("videos"),
            task: cfg.task,
            horizon: cfg.horizon,
            renderer: opts.renderer()?,
            opts,
            next: 0,
            last_step: cfg.steps,
        })
    }

    /// Whether the evaluation at `step` is filmed.
    pub fn due(&self, step: u64) -> bool {
        step >= self.next || step >= self.last_step
    }

    /// Films the evaluation at `step`; returns the GIF's path and its episodes.
    pub fn record(
        &mut self,
        step: u64,
        policy: &Policy,
        seeds: &[u64],
    ) -> Result<(PathBuf, Vec<EpisodeInfo>), String> {
        self.next = (step / self.every + 1) * self.every;
        let seeds = &seeds[..self.episodes.min(seeds.len())];
        std::fs::create_dir_all(&self.dir).map_err(|e| format!("{}: {e}", self.dir.display()))?;
        let gif = self.dir.join(format!("eval-step-{step:09}.gif"));
        let task = (self.task, self.horizon);
        let summary = film_policy(policy, task, seeds, &mut self.renderer, &self.opts, &gif)?;
        let json =
            serde_json::json!({ "step": step, "seeds": seeds, "episodes": summary.episodes });
        let side = gif.with_extension("json");
        std::fs::write(&side, json.to_string()).map_err(|e| format!("{}: {e}", side.display()))?;
        self.write_index()?;
        Ok((gif, summary.episodes))
    }

    /// `videos/README.md`: one line per filmed evaluation, from the JSON files.
    fn write_index(&self) -> Result<(), String> {
        let mut entries: Vec<(u64, String)> = Vec::new();
        for e in std::fs::read_dir(&self.dir)
            .map_err(|e| format!("{}: {e}", self.dir.display()))?
            .flatten()
        {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "json") {
                let Ok(text) = std::fs::read_to_string(&p) else { continue };
                let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else { continue };
                let (Some(step), Some(eps)) = (v["step"].as_u64(), v["episodes"].as_array()) else {
                    continue;
                };
                let wins = eps.iter().filter(|e| e["success"] == true).count();
                let gif = p.with_extension("gif");
                let name =
                    gif.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                entries
                    .push((step, format!("| {step} | {wins}/{} | [{name}]({name}) |", eps.len())));
            }
        }
        entries.sort();
        let mut md = String::from(
            "# Evaluation videos\n\nThe first evaluation episodes at each filmed evaluation (same reset seeds as `eval.csv`'s).\n\n| step | successes | video |\n|---|---|---|\n",
        );
        for (_, line) in entries {
            md += &line;
            md.push('\n');
        }
        let file = self.dir.join("README.md");
        std::fs::write(&file, md).map_err(|e| format!("{}: {e}", file.display()))
    }
}
