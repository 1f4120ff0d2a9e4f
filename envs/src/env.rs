//! A robosuite 1.4.1 environment (Panda + `OSC_POSE`, 20 Hz control, 25 physics substeps of
//! 2 ms per env step) on one of the four tasks.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

use crate::obs::{Obs, ObsClock};
use crate::osc::OscConfig;
use crate::robot::{Panda, PandaIds, GRIPPER_INIT_QPOS, PANDA_INIT_QPOS};
use crate::sim::{Data, Model, SimError, SimResult};
use crate::tasks::{Task, TaskKind};

/// Physics substeps per env step: `control_timestep / model_timestep` = 0.05 / 0.002
/// (environments/base.py:391).
pub const SUBSTEPS: usize = 25;

/// The directory holding `scenes/` and the meshes: `$DGN_ASSETS_DIR`, else this repository's
/// `assets/`.
pub fn assets_dir() -> PathBuf {
    std::env::var_os("DGN_ASSETS_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets"))
}

/// How an episode replayed from a recorded state began (what robosuite did before its first step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplayStart {
    /// Where the controller was built: its nullspace target and first-update snapshot.
    pub controller_pose: [f64; 7],
    /// Forced observable updates before the first step (see [`ObsClock`]).
    pub forced_obs_updates: usize,
    /// Whether the simulation was reset (`sim.reset()`, clearing the solver warm start) between
    /// controller construction and setting the state.
    pub sim_reset: bool,
}

impl ReplayStart {
    /// robomimic's `reset_to` (and robosuite's DataCollectionWrapper): `reset_from_xml_string`
    /// builds the controller at the nominal pose and forces one observable update,
    /// `sim.reset()` + `set_state_from_flattened`, then `get_observation()` forces another.
    pub fn robomimic() -> ReplayStart {
        ReplayStart { controller_pose: PANDA_INIT_QPOS, forced_obs_updates: 2, sim_reset: true }
    }

    /// A randomised `env.reset()` whose controller was built at `controller_pose` (robosuite's
    /// `controller.initial_joint`): one forced observable update. robosuite resets no sim there,
    /// but its warm start then comes from forward passes at a construction state we do not know
    /// exactly (objects at qpos0 interpenetrating); a cleared warm start replays it better
    /// (measured: ToolHang 8e-6 vs 3.7 over 60 steps).
    pub fn noisy(controller_pose: [f64; 7]) -> ReplayStart {
        ReplayStart { controller_pose, forced_obs_updates: 1, sim_reset: true }
    }
}

/// How each physics substep is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhysicsOrder {
    /// `mj_step1` → controller → `mj_step2`: one forward pass per substep, and the controller's
    /// operational-space matrices by Cholesky solves instead of numpy's LU inverse and SVD
    /// pseudo-inverses (exact in exact arithmetic: see `Osc::torques`). The same physics as
    /// robosuite's order up to the constraint solver's warm start and the controller's rounding
    /// (≈1e-7 over an episode before any chaotic contact, `envs/tests/parity.rs`; the same task
    /// statistics, `envs/tests/fast_statistics.rs`).
    #[default]
    Fast,
    /// robosuite 1.4.1's own order: `mj_forward` (environments/base.py:392), the controller's
    /// `mj_forward` at each fresh update (base_controller.py:139), then `mj_step`. Each forward
    /// also advances the solver warm start, so only this order, with robosuite's own linear
    /// algebra in the controller, replays robosuite bit for bit (≈1e-13); it costs about twice
    /// as much.
    Robosuite,
}

impl PhysicsOrder {
    /// The name configs, `data@env_args` and the command line use (serde's, too).
    pub fn name(self) -> &'static str {
        match self {
            PhysicsOrder::Fast => "fast",
            PhysicsOrder::Robosuite => "robosuite",
        }
    }

    /// The order called `s`; the error lists the names.
    pub fn parse(s: &str) -> Result<PhysicsOrder, String> {
        [PhysicsOrder::Fast, PhysicsOrder::Robosuite]
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| format!("unknown physics order {s:?}; expected fast or robosuite"))
    }

    /// Sets the controller up for this order: robosuite's extra forward pass at each fresh
    /// update and numpy's linear algebra only for [`PhysicsOrder::Robosuite`].
    fn configure(self, robot: &mut Panda) {
        let robosuite = self == PhysicsOrder::Robosuite;
        robot.osc.forward_in_update = robosuite;
        robot.osc.numpy_linalg = robosuite;
    }
}

/// The top-level `data@env_args` key under which dgn-rs states how its demos were simulated
/// (`{"physics": "fast" | "robosuite"}`). robomimic reads only `env_name`, `type` and
/// `env_kwargs` (utils/env_utils.py `create_env_from_metadata`), so the key costs it nothing.
pub const ENV_ARGS_KEY: &str = "dgn_rs";

/// The physics order a file's parsed `data@env_args` records under [`ENV_ARGS_KEY`]; `Ok(None)`
/// for files dgn-rs did not write (robosuite's and robomimic's own, simulated in
/// [`PhysicsOrder::Robosuite`]'s order). Errors describe the value (the location is the caller's).
pub fn physics_of_env_args(env_args: &serde_json::Value) -> Result<Option<PhysicsOrder>, String> {
    let Some(ours) = env_args.get(ENV_ARGS_KEY) else { return Ok(None) };
    let physics = ours.get("physics").ok_or_else(|| {
        format!("[{ENV_ARGS_KEY:?}] has no \"physics\" key (expected \"fast\" or \"robosuite\")")
    })?;
    let name = physics.as_str().unwrap_or_default();
    PhysicsOrder::parse(name).map(Some).map_err(|_| {
        format!("[{ENV_ARGS_KEY:?}][\"physics\"] is {physics}; expected \"fast\" or \"robosuite\"")
    })
}

/// Everything that defines an environment. Defaults follow robosuite and the official DGN code.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct EnvConfig {
    pub task: TaskKind,
    /// Env steps per episode.
    pub horizon: usize,
    /// End the episode at the first success (the official DGN code does; robosuite does not).
    pub terminate_on_success: bool,
    /// σ of the Gaussian joint noise at a randomised reset, radians (`"default"` = 0.02).
    pub init_noise: f64,
    /// Contact and constraint capacity of the simulation (`<size nconmax njmax>`). robosuite asks
    /// for 5000/5000, which in MuJoCo 2.2.2 makes every `mjData` ~200 MB (the dense `efc_AR` is
    /// njmax²) and every reset a 70 ms memset. Capacity does not change the physics while it is
    /// not exceeded; exceeding it raises MuJoCo's contact/constraint-full warning, which ends
    /// the episode as unstable. The busiest task (Square under random actions) peaks near 60
    /// contacts, ~350 constraint rows.
    pub nconmax: usize,
    pub njmax: usize,
    /// Simulate the contacts of the objects robosuite parks at (10, 10, 10) (Can's unused
    /// Milk/Bread/Cereal, Square's RoundNut), which then fall to the floor and collide there, as in
    /// robosuite. Off: they do not collide with the world or each other and fall freely. They are
    /// in no observation and far from the workspace, so the task is unchanged, but Square's
    /// contacts drop from ~53 to ~20 per step and the env runs ~1.5× faster; their own qpos then
    /// no longer matches robosuite's.
    pub simulate_parked_objects: bool,
    /// Re-draw model parameters robosuite re-randomises at every hard reset (Lift's cube
    /// half-size ~U[0.020, 0.022]³). Off: keep the scene's values.
    pub randomize_model: bool,
    pub osc: OscConfig,
    pub physics: PhysicsOrder,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig::new(TaskKind::Lift)
    }
}

impl EnvConfig {
    /// robomimic's `data@env_args` for this config: what `robosuite.make` would need to build
    /// the same environment (robomimic's `EnvRobosuite` passes `env_kwargs` straight to it).
    pub fn robomimic_env_args(&self) -> String {
        let o = &self.osc;
        let pos = [o.max_dpos; 3];
        let rot = [o.max_drot; 3];
        let out_max: Vec<f64> = pos.iter().chain(&rot).copied().collect();
        let out_min: Vec<f64> = out_max.iter().map(|x| -x).collect();
        serde_json::json!({
            "env_name": self.task.env_name(),
            "type": 1,
            "env_kwargs": {
                "robots": ["Panda"],
                "has_renderer": false,
                "has_offscreen_renderer": false,
                "use_camera_obs": false,
                "reward_shaping": false,
                "control_freq": 20,
                "controller_configs": {
                    "type": "OSC_POSE", "input_max": 1, "input_min": -1,
                    "output_max": out_max, "output_min": out_min,
                    "kp": o.kp[0], "damping_ratio": o.damping_ratio, "impedance_mode": "fixed",
                    "kp_limits": [0, 300], "damping_ratio_limits": [0, 10],
                    "position_limits": null, "orientation_limits": null,
                    "uncouple_pos_ori": true, "control_delta": true, "interpolation": null,
                    "ramp_ratio": 0.2
                },
                "horizon": self.horizon,
                "ignore_done": !self.terminate_on_success,
                "hard_reset": true,
                "use_object_obs": true,
                "initialization_noise": {"type": "gaussian", "magnitude": self.init_noise}
            },
            ENV_ARGS_KEY: {"physics": self.physics}
        })
        .to_string()
    }

    pub fn new(task: TaskKind) -> EnvConfig {
        EnvConfig {
            task,
            horizon: task.default_horizon(),
            terminate_on_success: true,
            init_noise: 0.02,
            randomize_model: true,
            simulate_parked_objects: true,
            nconmax: 500,
            njmax: 1000,
            osc: OscConfig::default(),
            physics: PhysicsOrder::Fast,
        }
    }
}

/// What one env step returns.
#[derive(Debug, Clone)]
pub struct StepOutput {
    pub obs: Obs,
    /// Sparse: 1 on success, else 0.
    pub reward: f64,
    pub success: bool,
    /// The episode is over (horizon, success with termination on, or an unstable simulation).
    pub done: bool,
    /// MuJoCo flagged the simulation as diverging during this step; the episode ends.
    pub unstable: bool,
}

/// One robosuite task instance. Owns its simulation and its RNG; shares the compiled model.
#[derive(Debug)]
pub struct RobosuiteEnv {
    cfg: EnvConfig,
    /// The scene as loaded; per-episode models are derived from it.
    base_model: Arc<Model>,
    model: Arc<Model>,
    data: Data,
    task: Box<dyn Task>,
    robot: Panda,
    rng: StdRng,
    clock: ObsClock,
    /// Simulation scratch space for [`observe_fresh`](Self::observe_fresh) and state queries.
    scratch: Option<Data>,
    t: usize,
    done: bool,
}

impl RobosuiteEnv {
    /// Loads the task's scene from [`assets_dir`].
    pub fn new(cfg: EnvConfig) -> SimResult<RobosuiteEnv> {
        let model = Arc::new(load_scene(&cfg)?);
        RobosuiteEnv::with_model(cfg, model)
    }

    /// An env on an already-loaded model (e.g. shared by several envs).
    pub fn with_model(cfg: EnvConfig, model: Arc<Model>) -> SimResult<RobosuiteEnv> {
        let task = cfg.task.bind(&model)?;
        let ids = PandaIds::bind(&model)?;
        let mut data = Data::new(model.clone())?;
        let mut robot = Panda::build(ids, cfg.osc.clone(), &mut data, PANDA_INIT_QPOS)?;
        cfg.physics.configure(&mut robot);
        let clock = ObsClock::new(model.timestep(), SUBSTEPS as f64 * model.timestep());
        let rng = StdRng::seed_from_u64(0);
        let base_model = model.clone();
        let mut env = RobosuiteEnv {
            cfg,
            base_model,
            model,
            data,
            task,
            robot,
            rng,
            clock,
            scratch: None,
            t: 0,
            done: true,
        };
        env.reset(0)?;
        Ok(env)
    }

    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }
    /// The model of the current episode.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }
    /// The scene as loaded, shared by envs built on it; episode models derive from it.
    pub fn base_model(&self) -> &Arc<Model> {
        &self.base_model
    }
    pub fn data(&self) -> &Data {
        &self.data
    }
    pub fn robot(&self) -> &Panda {
        &self.robot
    }
    /// Env steps taken in this episode.
    pub fn t(&self) -> usize {
        self.t
    }

    /// A randomised reset, as robosuite's `env.reset()` with its default hard reset: the arm at
    /// the nominal pose plus N(0, σ²) joint noise with the controller built there, the fingers at
    /// their init pose, and the objects re-sampled. The same seed gives the same episode.
    pub fn reset(&mut self, seed: u64) -> SimResult<Obs> {
        self.rng = StdRng::seed_from_u64(seed);
        if self.cfg.randomize_model {
            if let Some(model) = self.task.resample_model(&self.base_model, &mut self.rng) {
                self.install_model(Arc::new(model?))?;
            }
        } else if !Arc::ptr_eq(&self.model, &self.base_model) {
            self.install_model(self.base_model.clone())?;
        }
        let mut arm = PANDA_INIT_QPOS;
        for q in &mut arm {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            *q += self.cfg.init_noise * z;
        }
        self.build_robot(arm)?;
        self.data.reset();
        for (i, &a) in self.robot.ids.arm_qpos.iter().enumerate() {
            self.data.qpos_mut()[a] = arm[i];
        }
        for (i, &f) in self.robot.ids.finger_qpos.iter().enumerate() {
            self.data.qpos_mut()[f] = GRIPPER_INIT_QPOS[i];
        }
        if !self.task.place_objects(&mut self.data, &mut self.rng) {
            return Err(SimError::Fatal {
                call: "reset",
                message: "no valid object placement after 5000 tries".into(),
            });
        }
        self.data.forward()?;
        // env.reset() ends with one forced observable update.
        self.clock.reset(1);
        self.t = 0;
        self.done = false;
        Ok(self.observe())
    }

    /// robomimic's deterministic `reset_to({"model": xml, "states": state})`: optionally reload
    /// from `model_xml` (a robosuite `model_file`, remapped onto our assets), build the controller
    /// at the *nominal* init pose, then set the flattened state `[time, qpos, qvel]`.
    pub fn reset_to(&mut self, state: &[f64], model_xml: Option<(&str, &str)>) -> SimResult<Obs> {
        self.reset_to_with(state, model_xml, ReplayStart::robomimic())
    }

    /// [`reset_to`](Self::reset_to) with explicit start semantics, e.g. [`ReplayStart::noisy`] to
    /// replay an episode that began with a randomised `env.reset()`.
    pub fn reset_to_with(
        &mut self,
        state: &[f64],
        model_xml: Option<(&str, &str)>,
        start: ReplayStart,
    ) -> SimResult<Obs> {
        if let Some((xml, origin)) = model_xml {
            let parked = self.cfg.task.parked_bodies();
            let adapted = crate::foreign::adapt(xml, &assets_dir(), origin)
                .and_then(|x| cap_sizes(&x, origin, &self.cfg))
                .and_then(|x| match self.cfg.simulate_parked_objects {
                    true => Ok(x),
                    false => exclude_parked_contacts(&x, parked)
                        .ok_or_else(|| "no closing </mujoco> tag".to_string()),
                })
                .map_err(|message| SimError::Xml { origin: origin.to_string(), message })?;
            let model = Arc::new(compile_scene(&adapted, &assets_dir(), origin)?);
            self.install_model(model)?;
        }
        self.build_robot(start.controller_pose)?;
        if start.sim_reset {
            self.data.reset();
        }
        self.data.set_state(state)?;
        self.data.forward()?;
        self.clock.reset(start.forced_obs_updates);
        self.t = 0;
        self.done = false;
        Ok(self.observe())
    }

    fn build_robot(&mut self, pose: [f64; 7]) -> SimResult<()> {
        self.robot =
            Panda::build(self.robot.ids.clone(), self.cfg.osc.clone(), &mut self.data, pose)?;
        self.cfg.physics.configure(&mut self.robot);
        Ok(())
    }

    /// Switches to another model of the same task: new data, task and robot bindings.
    fn install_model(&mut self, model: Arc<Model>) -> SimResult<()> {
        self.task = self.cfg.task.bind(&model)?;
        self.robot.ids = PandaIds::bind(&model)?;
        self.data = Data::new(model.clone())?;
        self.model = model;
        Ok(())
    }

    /// One env step of a 7-d action in [-1, 1]: 6 OSC deltas and the gripper command.
    pub fn step(&mut self, action: &[f64]) -> SimResult<StepOutput> {
        if action.len() != 7 {
            return Err(SimError::Length { what: "action", expected: 7, got: action.len() });
        }
        let mut unstable = false;
        let mut sampled = None;
        for i in 0..SUBSTEPS {
            match self.cfg.physics {
                PhysicsOrder::Fast => {
                    self.data.step1()?;
                    self.robot.control(&mut self.data, action, i == 0)?;
                    self.data.step2()?;
                }
                PhysicsOrder::Robosuite => {
                    self.data.forward()?;
                    self.robot.control(&mut self.data, action, i == 0)?;
                    self.data.step()?;
                }
            }
            if self.data.is_unstable() || self.data.capacity_exceeded() {
                unstable = true;
                break;
            }
            // Observables read the data right after mj_step: qpos/qvel advanced, kinematics from
            // the start of the substep.
            if self.clock.update(false) {
                sampled = Some(self.observe());
            }
        }
        self.t += 1;
        // Success reads the data after the last mj_step, as robosuite's _check_success does.
        let success = !unstable && self.task.success(&self.data, &self.robot);
        let done =
            unstable || self.t >= self.cfg.horizon || (success && self.cfg.terminate_on_success);
        self.done = done;
        let obs = sampled.unwrap_or_else(|| self.observe());
        Ok(StepOutput { obs, reward: if success { 1.0 } else { 0.0 }, success, done, unstable })
    }

    /// Current success without stepping.
    pub fn success(&self) -> bool {
        self.task.success(&self.data, &self.robot)
    }

    /// Observations with kinematics recomputed for the current state, as robomimic's
    /// `get_observation` after `reset_to` gives them (what `dataset_states_to_obs.py` stores).
    /// They are computed on a scratch copy of the state, so recording them leaves the episode
    /// bit-for-bit as it would have been (a forward pass on the live data would not: it rewrites
    /// solver state the next step reads).
    pub fn observe_fresh(&mut self) -> SimResult<Obs> {
        let state = self.data.state();
        let scratch = self.scratch_at(&state)?;
        let obs = self.observe_data(&scratch);
        self.scratch = Some(scratch);
        Ok(obs)
    }

    /// The observation dictionary robomimic's `EnvRobosuite.get_observation` builds (what its
    /// datasets store): `object` (= `object-state`) and every `robot0_*` observable robosuite
    /// defines, active or not (env_robosuite.py:177-212), computed like
    /// [`observe_fresh`](Self::observe_fresh) on scratch data.
    pub fn observe_robomimic(&mut self) -> SimResult<Obs> {
        let state = self.data.state();
        let mut scratch = self.scratch_at(&state)?;
        let o = self.observe_data(&scratch);
        let ids = &self.robot.ids;
        let nv = self.model.nv();
        let (mut jp, mut jr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
        // robot0_eef_vel_lin/ang: get_body_xvelp/xvelr of the hand body (single_arm.py:314-319).
        scratch.jac_body(ids.hand_body, &mut jp, &mut jr)?;
        let qvel = scratch.qvel().to_vec();
        let mul = |j: &[f64]| -> Vec<f64> {
            (0..3).map(|r| (0..nv).map(|c| j[r * nv + c] * qvel[c]).sum()).collect()
        };
        let joint_pos: Vec<f64> = ids.arm_qpos.iter().map(|&i| scratch.qpos()[i]).collect();
        let mut out = Obs::default();
        out.push("object", o.get("object-state").expect("observe pushes object-state").to_vec());
        out.push("robot0_joint_pos", joint_pos);
        for k in [
            "robot0_joint_pos_cos",
            "robot0_joint_pos_sin",
            "robot0_joint_vel",
            "robot0_eef_pos",
            "robot0_eef_quat",
        ] {
            out.push(k, o.get(k).expect("proprio key").to_vec());
        }
        out.push("robot0_eef_vel_lin", mul(&jp));
        out.push("robot0_eef_vel_ang", mul(&jr));
        for k in ["robot0_gripper_qpos", "robot0_gripper_qvel"] {
            out.push(k, o.get(k).expect("proprio key").to_vec());
        }
        self.scratch = Some(scratch);
        Ok(out)
    }

    /// The current episode's model as a robosuite `model_file`: robosuite's full scene XML
    /// (`assets/scenes/<task>_full.xml`, visual geoms included, from tools/export_full_scenes.py)
    /// with this episode's randomised values and asset paths `/robosuite/models/assets/<rel>`,
    /// which robosuite's `edit_model_xml` and our own loader both remap. robomimic can therefore
    /// reload and re-render our episodes.
    pub fn model_file(&self) -> SimResult<String> {
        let path = assets_dir().join(format!("scenes/{}_full.xml", self.cfg.task.name()));
        let xml = std::fs::read_to_string(&path)
            .map_err(|source| SimError::Io { path: path.clone(), source })?;
        let origin = path.display().to_string();
        let cube = if self.cfg.task == TaskKind::Lift {
            let g = self.model.geom_id("cube_g0")?;
            Some(self.model.geom_size(g))
        } else {
            None
        };
        crate::sim::xml::rewrite(&xml, &origin, |el| {
            let is_cube = matches!(el.get("name"), Some("cube_g0") | Some("cube_g0_vis"));
            if let (Some(h), true) = (cube, el.name == "geom" && is_cube) {
                el.set("size", format!("{:?} {:?} {:?}", h[0], h[1], h[2]));
            }
            Ok(crate::sim::xml::Action::Keep)
        })
        .map_err(|message| SimError::Xml { origin, message })
    }

    /// Task success of an arbitrary flattened state, evaluated on scratch data (the episode is
    /// not touched).
    pub fn success_of_state(&mut self, state: &[f64]) -> SimResult<bool> {
        let scratch = self.scratch_at(state)?;
        let ok = self.task.success(&scratch, &self.robot);
        self.scratch = Some(scratch);
        Ok(ok)
    }

    /// The scratch `Data` (reused while the model stays the same) at `state`, kinematics computed.
    /// Callers put it back into `self.scratch` when done.
    fn scratch_at(&mut self, state: &[f64]) -> SimResult<Data> {
        let mut scratch = match self.scratch.take() {
            Some(d) if Arc::ptr_eq(d.model(), &self.model) => d,
            _ => Data::new(self.model.clone())?,
        };
        scratch.set_state(state)?;
        scratch.forward()?;
        Ok(scratch)
    }

    /// Mutable simulation access for tools (benchmarks, scripted experts with privileged state).
    pub fn data_mut(&mut self) -> &mut Data {
        &mut self.data
    }

    /// All robosuite observation keys, in robosuite 1.4.1's order.
    pub fn observe(&self) -> Obs {
        self.observe_data(&self.data)
    }

    fn observe_data(&self, data: &Data) -> Obs {
        let mut obs = Obs::default();
        let proprio = self.robot.proprio(data);
        for (k, v) in &proprio {
            obs.push(*k, v.clone());
        }
        let eef = self.robot.eef(data);
        self.task.object_obs(data, &eef, &mut obs);
        let proprio_state: Vec<f64> = proprio.iter().flat_map(|(_, v)| v.iter().copied()).collect();
        let object_keys = self.task.object_keys();
        let keys: Vec<&str> = object_keys.iter().map(String::as_str).collect();
        let object_state = obs.concat(&keys).expect("task pushed its object keys");
        obs.push("robot0_proprio-state", proprio_state);
        obs.push("object-state", object_state);
        obs
    }

    /// The flattened `[time, qpos, qvel]` state.
    pub fn state(&self) -> Vec<f64> {
        self.data.state()
    }
}

/// Loads `cfg.task`'s scene with the configured contact capacity.
pub fn load_scene(cfg: &EnvConfig) -> SimResult<Model> {
    let (xml, path) = scene_xml(cfg)?;
    let dir = path.parent().expect("scene path has a directory");
    compile_scene(&xml, dir, &path.display().to_string())
}

/// The scene [`load_scene`] builds, compiled as MuJoCo runs it unaided: with its own fluid model
/// and sensor stage (see [`compile_scene`]). The same physics, bit for bit, only slower: a
/// reference for benchmarks and tests.
pub fn load_scene_unaided(cfg: &EnvConfig) -> SimResult<Model> {
    let (xml, path) = scene_xml(cfg)?;
    let dir = path.parent().expect("scene path has a directory");
    Model::from_xml_str(&xml, dir, &path.display().to_string())
}

/// `cfg.task`'s scene XML with the configured capacity and parked-object contacts, and its path.
fn scene_xml(cfg: &EnvConfig) -> SimResult<(String, PathBuf)> {
    let path = assets_dir().join(cfg.task.scene());
    let xml = std::fs::read_to_string(&path)
        .map_err(|source| SimError::Io { path: path.clone(), source })?;
    let origin = path.display().to_string();
    let mut xml = cap_sizes(&xml, &origin, cfg)
        .map_err(|message| SimError::Xml { origin: origin.clone(), message })?;
    if !cfg.simulate_parked_objects {
        xml = exclude_parked_contacts(&xml, cfg.task.parked_bodies()).ok_or_else(|| {
            SimError::Xml { origin: origin.clone(), message: "no closing </mujoco> tag".into() }
        })?;
    }
    Ok((xml, path))
}

/// Compiles a scene for simulation. Three changes to how MuJoCo computes it, none of which
/// changes a bit of the state (`envs/tests/fast_statistics.rs` replays episodes against MuJoCo
/// alone, in both physics orders, on every task):
///
/// - The inertia-box fluid forces of the scenes' `<option density="1.2" viscosity="0.00002">`
///   are computed by the sim layer instead of `mj_passive` ([`Model::take_over_fluid`]), bit for
///   bit and ~3× cheaper (MuJoCo's `mj_applyFT` works on dense 3×nv Jacobians for every body
///   with mass): ~8 % of a Lift env step saved.
/// - MuJoCo's sensor stage is off ([`Model::set_sensors_enabled`]). The scenes' only sensors
///   are the Panda gripper's `gripper0_force_ee`/`gripper0_torque_ee` (a `<force>` and a
///   `<torque>` on the wrist F/T site, e.g. assets/scenes/lift.xml:149-152): robosuite 1.4.1
///   reads them only into `SingleArm.recent_ee_forcetorques` (robots/single_arm.py:269,
///   383-392), which only the Wipe task uses (wipe.py:332); no observation, reward or success
///   of Lift/Can/Square/ToolHang reads them. Computing them costs an `mj_rnePostConstraint` per
///   substep (~5 % of a Lift env step).
/// - The contact filter skips the narrowphase of box–mesh and mesh–mesh geom pairs that are more
///   than the margin plus 1 mm apart ([`Model::skip_separated_mesh_pairs`]), which MuJoCo runs
///   through libccd's MPR only to find no contact (the table and the robot links near it or near
///   each other): ~11 % of a Lift env step.
fn compile_scene(xml: &str, dir: &Path, origin: &str) -> SimResult<Model> {
    let mut model = Model::from_xml_str(xml, dir, origin)?;
    model.take_over_fluid();
    model.set_sensors_enabled(false);
    model.skip_separated_mesh_pairs();
    Ok(model)
}

/// Adds `<contact><exclude>` pairs so the parked bodies touch neither the world nor each other.
fn exclude_parked_contacts(xml: &str, parked: &[&str]) -> Option<String> {
    if parked.is_empty() {
        return Some(xml.to_string());
    }
    let mut pairs = String::from("  <contact>\n");
    for (i, a) in parked.iter().enumerate() {
        pairs += &format!("    <exclude body1=\"{a}\" body2=\"world\"/>\n");
        for b in &parked[i + 1..] {
            pairs += &format!("    <exclude body1=\"{a}\" body2=\"{b}\"/>\n");
        }
    }
    pairs += "  </contact>\n";
    let end = xml.rfind("</mujoco>")?;
    Some(format!("{}{pairs}{}", &xml[..end], &xml[end..]))
}

/// Sets `<size nconmax njmax>` to the configured capacity.
fn cap_sizes(xml: &str, origin: &str, cfg: &EnvConfig) -> Result<String, String> {
    crate::sim::xml::rewrite(xml, origin, |el| {
        if el.name == "size" {
            el.set("nconmax", cfg.nconmax.to_string());
            el.set("njmax", cfg.njmax.to_string());
        }
        Ok(crate::sim::xml::Action::Keep)
    })
}

/// N environments on one shared `Model`, stepped in parallel, one thread per env (evaluation).
pub struct VecEnv {
    envs: Vec<RobosuiteEnv>,
}

impl VecEnv {
    /// `n` envs sharing one compiled model of `cfg.task`.
    pub fn new(cfg: EnvConfig, n: usize) -> SimResult<VecEnv> {
        let model = Arc::new(load_scene(&cfg)?);
        let envs = (0..n)
            .map(|_| RobosuiteEnv::with_model(cfg.clone(), model.clone()))
            .collect::<SimResult<_>>()?;
        Ok(VecEnv { envs })
    }

    pub fn len(&self) -> usize {
        self.envs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    pub fn envs(&mut self) -> &mut [RobosuiteEnv] {
        &mut self.envs
    }

    /// Resets env `i` with seed `seeds[i]`, in parallel.
    pub fn reset(&mut self, seeds: &[u64]) -> SimResult<Vec<Obs>> {
        self.check_count("seeds (one per env)", seeds.len())?;
        parallel(&mut self.envs, seeds, |e, &seed| e.reset(seed))
    }

    /// Steps env `i` with `actions[i]`, in parallel.
    pub fn step(&mut self, actions: &[Vec<f64>]) -> SimResult<Vec<StepOutput>> {
        self.check_count("actions (one per env)", actions.len())?;
        parallel(&mut self.envs, actions, |e, a| e.step(a))
    }

    fn check_count(&self, what: &'static str, got: usize) -> SimResult<()> {
        match got == self.envs.len() {
            true => Ok(()),
            false => Err(SimError::Length { what, expected: self.envs.len(), got }),
        }
    }
}

/// `f(envs[i], inputs[i])` on one scoped thread per env, results in env order. A panic in an
/// env thread is re-raised here (it is a bug in this crate, not bad input).
fn parallel<I: Sync, T: Send>(
    envs: &mut [RobosuiteEnv],
    inputs: &[I],
    f: impl Fn(&mut RobosuiteEnv, &I) -> SimResult<T> + Sync,
) -> SimResult<Vec<T>> {
    std::thread::scope(|s| {
        let f = &f;
        let handles: Vec<_> =
            envs.iter_mut().zip(inputs).map(|(e, x)| s.spawn(move || f(e, x))).collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    })
}
