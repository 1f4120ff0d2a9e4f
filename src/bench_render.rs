//! `dgn bench render`: the headless frame time against the env step it films, and the GIF
//! encoder's time per frame, in one sitting (`tools/bench_robosuite_render.py` is robosuite's
//! twin: `env.sim.render` on the same EGL/Mesa stack).

use std::time::Instant;

use envs::sim::{Camera, Caption, Look, Renderer};
use envs::video::{control_rate_delay, write_gif};
use envs::{EnvConfig, RobosuiteEnv, TaskKind};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

#[derive(Debug, Clone, serde::Serialize)]
pub struct RenderBench {
    pub task: String,
    pub camera: String,
    pub width: usize,
    pub height: usize,
    pub frames: usize,
    pub multisamples: u32,
    /// `envs::sim::egl::describe()`: which EGL rendered.
    pub gl: String,
    /// Mean time of one captioned frame (scene update, render, read-back).
    pub render_ms: f64,
    /// Mean time of the env step between frames (25 physics substeps and the controller).
    pub env_step_ms: f64,
    pub render_per_env_step: f64,
    /// GIF encoding (palette, LZW) per frame of this episode.
    pub gif_ms_per_frame: f64,
    pub gif_bytes_per_frame: f64,
}

/// One episode of `frames` random-action steps on `task`, a frame after each.
pub fn bench_render(
    task: TaskKind,
    camera: &str,
    (width, height): (usize, usize),
    (frames, multisamples): (usize, u32),
    seed: u64,
) -> Result<RenderBench, String> {
    let cfg =
        EnvConfig { horizon: usize::MAX, terminate_on_success: false, ..EnvConfig::new(task) };
    let mut env = RobosuiteEnv::new(cfg).map_err(|e| e.to_string())?;
    env.reset(seed).map_err(|e| e.to_string())?;
    let mut renderer = Renderer::new(width, height, Look::Groups)
        .and_then(|r| r.with_multisamples(multisamples))
        .map_err(|e| e.to_string())?;
    let cam = Camera::parse(camera);
    let mut rng = StdRng::seed_from_u64(seed);
    let warm = 5;
    let (mut t_step, mut t_render, mut shot) = (0.0, 0.0, Vec::with_capacity(frames));
    for i in 0..frames + warm {
        let a: Vec<f64> = (0..7).map(|_| rng.random_range(-1.0..1.0)).collect();
        let t0 = Instant::now();
        env.step(&a).map_err(|e| e.to_string())?;
        let t1 = Instant::now();
        let cap = Caption { labels: "step".into(), values: i.to_string() };
        let img = renderer.render(env.data_mut(), &cam, Some(&cap)).map_err(|e| e.to_string())?;
        if i >= warm {
            t_step += (t1 - t0).as_secs_f64();
            t_render += t1.elapsed().as_secs_f64();
            shot.push((img, control_rate_delay(1)));
        }
    }
    let mut gif = Vec::new();
    let t0 = Instant::now();
    write_gif(&mut gif, &shot).map_err(|e| e.to_string())?;
    let t_gif = t0.elapsed().as_secs_f64();
    let n = frames.max(1) as f64;
    Ok(RenderBench {
        task: task.name().into(),
        camera: camera.into(),
        width,
        height,
        frames,
        multisamples,
        gl: envs::sim::egl::describe()?,
        render_ms: 1e3 * t_render / n,
        env_step_ms: 1e3 * t_step / n,
        render_per_env_step: t_render / t_step,
        gif_ms_per_frame: 1e3 * t_gif / n,
        gif_bytes_per_frame: gif.len() as f64 / n,
    })
}
