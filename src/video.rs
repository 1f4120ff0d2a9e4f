//! `dgn video`: a run's policy or a demo file's demos, rendered headless (EGL + Mesa's software
//! rasteriser: no display, no GPU) to an animated GIF; and [`EvalVideos`], which films
//! evaluation episodes during `dgn train --video-every N`.
//!
//! Each frame is captioned with the episode, the step and whether the task has succeeded yet;
//! an episode's last frame has a green (success) or red (failure) border. The scenes hold
//! robosuite's collision geometry only (see `envs::sim::Renderer`), which is what is drawn.

use std::path::{Path, PathBuf};

use dgn_core::{Env, Policy};
use envs::robomimic::DemoFile;
use envs::sim::{Camera, Caption, Look, Renderer};
use envs::video::{control_rate_delay, write_clips, Clip, Layout};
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

/// One episode of `policy` from reset seed `seed`, filmed: a frame of the reset state, then one
/// every `stride` steps and the last. An env error ends it as a failure.
fn film_policy_episode(
    env: &mut TaskEnv,
    policy: &Policy,
    (seed, horizon): (u64, usize),
    renderer: &mut Renderer,
    opts: &VideoOptions,
) -> Result<(Clip, EpisodeInfo), String> {
    let name = format!("seed {seed}");
    let mut frames = Vec::new();
    let mut shoot = |env: &mut TaskEnv, t: usize, success: bool| -> Result<(), String> {
        let cap = caption(&name, t, horizon, success);
        let data = env.inner_mut().data_mut();
        frames.push(renderer.render(data, &opts.camera, Some(&cap)).map_err(|e| e.to_string())?);
        Ok(())
    };
    let mut obs = env.reset(seed).map_err(|e| e.to_string())?;
    shoot(env, 0, false)?;
    let (mut success, mut t) = (false, 0);
    while t < horizon {
        let a = policy.try_act(&obs)?;
        t += 1;
        let Ok(step) = env.step(&a) else { break };
        success |= step.success;
        obs = step.obs;
        let end = step.terminated || step.truncated || t == horizon;
        if end || t % opts.stride == 0 {
            shoot(env, t, success)?;
        }
        if end {
            break;
        }
    }
    let info = EpisodeInfo { name, length: t, success, frames: frames.len() };
    Ok((Clip { frames, success }, info))
}

/// Films `seeds.len()` episodes of `policy` on `task`.
pub fn policy_clips(
    policy: &Policy,
    task: TaskKind,
    horizon: usize,
    seeds: &[u64],
    renderer: &mut Renderer,
    opts: &VideoOptions,
) -> Result<Vec<(Clip, EpisodeInfo)>, String> {
    let mut env = TaskEnv::new(task, horizon)?;
    if env.obs_dim() != policy.obs_dim() {
        return Err(format!(
            "the policy takes states of {} values, but {task}'s are {}: a policy of another task?",
            policy.obs_dim(),
            env.obs_dim()
        ));
    }
    seeds
        .iter()
        .map(|&s| film_policy_episode(&mut env, policy, (s, horizon), renderer, opts))
        .collect()
}

/// Films demos `names` of `f` from their recorded states (no physics is run): one frame per
/// state, every `stride`-th and the last, so at stride 1 a demo of T samples gives T frames.
pub fn demo_clips(
    f: &DemoFile,
    task: Option<TaskKind>,
    names: &[String],
    renderer: &mut Renderer,
    opts: &VideoOptions,
) -> Result<Vec<(Clip, EpisodeInfo)>, String> {
    let file = f.path();
    let check = crate::validate::check(f, task, Some(names));
    check.refuse(file, false)?;
    let task = check
        .task
        .ok_or_else(|| format!("{}: cannot tell the task; name it with --task", file.display()))?;
    let mut env = RobosuiteEnv::new(EnvConfig::new(task)).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for name in names {
        let g = format!("data/{name}");
        let states = crate::replay::start_demo(f, &mut env, name)?;
        let (mut frames, mut success) = (Vec::new(), false);
        let last = states.rows - 1;
        for t in 0..states.rows {
            let data = env.data_mut();
            data.set_state(states.row(t)).map_err(|e| format!("{g}/states[{t}]: {e}"))?;
            data.forward().map_err(|e| format!("{g}/states[{t}]: {e}"))?;
            success |= env.success();
            if t % opts.stride == 0 || t == last {
                let cap = caption(name, t, last, success);
                let img = renderer.render(env.data_mut(), &opts.camera, Some(&cap));
                frames.push(img.map_err(|e| e.to_string())?);
            }
        }
        let info =
            EpisodeInfo { name: name.clone(), length: states.rows, success, frames: frames.len() };
        out.push((Clip { frames, success }, info));
    }
    Ok(out)
}

fn write(
    out: &Path,
    clips: Vec<(Clip, EpisodeInfo)>,
    opts: &VideoOptions,
) -> Result<VideoSummary, String> {
    let (clips, episodes): (Vec<Clip>, Vec<EpisodeInfo>) = clips.into_iter().unzip();
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let frames = write_clips(out, &clips, opts.layout, control_rate_delay(opts.stride))?;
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
    let clips = policy_clips(&policy, cfg.task, cfg.horizon, &seeds, &mut renderer, opts)?;
    write(out, clips, opts)
}

/// The policy to film in `run`: the newest (`run` itself, a run or a policy directory), or the
/// one the checkpoint at env step `step` kept (`--keep-policies`), with an error listing the
/// kept steps.
pub fn policy_dir(run: &Path, step: Option<u64>) -> Result<PathBuf, String> {
    let Some(step) = step else { return Ok(run.to_path_buf()) };
    let dir = crate::train::kept_policy_dir(run, step);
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
fn run_config(path: &Path) -> Result<crate::train::RunConfig, String> {
    let candidates =
        [path.join("config.toml"), path.join("../config.toml"), path.join("../../config.toml")];
    let file = candidates.iter().find(|f| f.is_file()).ok_or_else(|| {
        format!(
            "{}: no config.toml there or up to two levels up: not a run directory?",
            path.display()
        )
    })?;
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    crate::train::RunConfig::from_toml(&text).map_err(|e| format!("{}: {e}", file.display()))
}

/// `dgn video --demos FILE`: demos `names` of `file` (default: its first `episodes`).
pub fn video_of_demos(
    file: &Path,
    task: Option<TaskKind>,
    (names, episodes): (&[String], usize),
    opts: &VideoOptions,
    out: &Path,
) -> Result<VideoSummary, String> {
    let f = DemoFile::open(file).map_err(|e| e.to_string())?;
    let names: Vec<String> = if names.is_empty() {
        f.demos().map_err(|e| e.to_string())?.into_iter().take(episodes).collect()
    } else {
        names.to_vec()
    };
    let mut renderer = opts.renderer()?;
    let clips = demo_clips(&f, task, &names, &mut renderer, opts)?;
    write(out, clips, opts)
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
        cfg: &crate::train::RunConfig,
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
        let clips =
            policy_clips(policy, self.task, self.horizon, seeds, &mut self.renderer, &self.opts)?;
        std::fs::create_dir_all(&self.dir).map_err(|e| format!("{}: {e}", self.dir.display()))?;
        let gif = self.dir.join(format!("eval-step-{step:09}.gif"));
        let summary = write(&gif, clips, &self.opts)?;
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
