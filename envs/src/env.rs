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
    pub osc: OscConfig,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig::new(TaskKind::Lift)
    }
}

impl EnvConfig {
    pub fn new(task: TaskKind) -> EnvConfig {
        EnvConfig {
            task,
            horizon: task.default_horizon(),
            terminate_on_success: true,
            init_noise: 0.02,
            osc: OscConfig::default(),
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
    model: Arc<Model>,
    data: Data,
    task: Box<dyn Task>,
    robot: Panda,
    rng: StdRng,
    clock: ObsClock,
    t: usize,
    done: bool,
}

impl RobosuiteEnv {
    /// Loads the task's scene from [`assets_dir`].
    pub fn new(cfg: EnvConfig) -> SimResult<RobosuiteEnv> {
        let model = Arc::new(Model::from_xml_file(assets_dir().join(cfg.task.scene()))?);
        RobosuiteEnv::with_model(cfg, model)
    }

    /// An env on an already-loaded model (e.g. shared by several envs).
    pub fn with_model(cfg: EnvConfig, model: Arc<Model>) -> SimResult<RobosuiteEnv> {
        let task = cfg.task.bind(&model)?;
        let ids = PandaIds::bind(&model)?;
        let mut data = Data::new(model.clone())?;
        let robot = Panda::build(ids, cfg.osc.clone(), &mut data, PANDA_INIT_QPOS)?;
        let clock = ObsClock::new(model.timestep(), SUBSTEPS as f64 * model.timestep());
        let rng = StdRng::seed_from_u64(0);
        let mut env = RobosuiteEnv { cfg, model, data, task, robot, rng, clock, t: 0, done: true };
        env.reset(0)?;
        Ok(env)
    }

    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }
    pub fn model(&self) -> &Arc<Model> {
        &self.model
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
        let mut arm = PANDA_INIT_QPOS;
        for q in &mut arm {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            *q += self.cfg.init_noise * z;
        }
        self.robot =
            Panda::build(self.robot.ids.clone(), self.cfg.osc.clone(), &mut self.data, arm)?;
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
        // reset_from_xml_string's reset() and robomimic's get_observation() each force one
        // observable update.
        self.reset_to_with(state, model_xml, PANDA_INIT_QPOS, 2)
    }

    /// [`reset_to`](Self::reset_to) with the controller built at `controller_pose` and the
    /// observable clock after `forced_obs_updates` forced updates. Replays an episode that started
    /// from a randomised `env.reset()` with `(robosuite's controller.initial_joint, 1)`.
    pub fn reset_to_with(
        &mut self,
        state: &[f64],
        model_xml: Option<(&str, &str)>,
        controller_pose: [f64; 7],
        forced_obs_updates: usize,
    ) -> SimResult<Obs> {
        if let Some((xml, origin)) = model_xml {
            let model = Arc::new(crate::foreign::load_model_file(xml, &assets_dir(), origin)?);
            self.task = self.cfg.task.bind(&model)?;
            let ids = PandaIds::bind(&model)?;
            self.data = Data::new(model.clone())?;
            self.robot = Panda::build(ids, self.cfg.osc.clone(), &mut self.data, controller_pose)?;
            self.model = model;
        } else {
            self.robot = Panda::build(
                self.robot.ids.clone(),
                self.cfg.osc.clone(),
                &mut self.data,
                controller_pose,
            )?;
        }
        self.data.reset();
        self.data.set_state(state)?;
        self.data.forward()?;
        self.clock.reset(forced_obs_updates);
        self.t = 0;
        self.done = false;
        Ok(self.observe())
    }

    /// One env step of a 7-d action in [-1, 1]: 6 OSC deltas and the gripper command.
    pub fn step(&mut self, action: &[f64]) -> SimResult<StepOutput> {
        if action.len() != 7 {
            return Err(SimError::Length { what: "action", expected: 7, got: action.len() });
        }
        let mut unstable = false;
        let mut sampled = None;
        for i in 0..SUBSTEPS {
            // mj_step1 → controller → mj_step2 equals robosuite's forward, control, mj_step.
            self.data.step1()?;
            self.robot.control(&mut self.data, action, i == 0)?;
            self.data.step2()?;
            if self.data.is_unstable() {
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
    pub fn observe_fresh(&mut self) -> SimResult<Obs> {
        self.data.forward()?;
        Ok(self.observe())
    }

    /// Task success of an arbitrary flattened state; the env's own state is restored after.
    pub fn success_of_state(&mut self, state: &[f64]) -> SimResult<bool> {
        let saved = self.data.state();
        self.data.set_state(state)?;
        self.data.forward()?;
        let ok = self.success();
        self.data.set_state(&saved)?;
        self.data.forward()?;
        Ok(ok)
    }

    /// Mutable simulation access for tools (benchmarks, scripted experts with privileged state).
    pub fn data_mut(&mut self) -> &mut Data {
        &mut self.data
    }

    /// All robosuite observation keys, in robosuite 1.4.1's order.
    pub fn observe(&self) -> Obs {
        let mut obs = Obs::default();
        let proprio = self.robot.proprio(&self.data);
        for (k, v) in &proprio {
            obs.push(*k, v.clone());
        }
        let eef = self.robot.eef(&self.data);
        self.task.object_obs(&self.data, &eef, &mut obs);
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

/// N environments on one shared `Model`, stepped in parallel, one thread per env (evaluation).
pub struct VecEnv {
    envs: Vec<RobosuiteEnv>,
}

impl VecEnv {
    /// `n` envs sharing one compiled model of `cfg.task`.
    pub fn new(cfg: EnvConfig, n: usize) -> SimResult<VecEnv> {
        let model = Arc::new(Model::from_xml_file(assets_dir().join(cfg.task.scene()))?);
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
        assert_eq!(seeds.len(), self.envs.len(), "one seed per env");
        std::thread::scope(|s| {
            let handles: Vec<_> = self
                .envs
                .iter_mut()
                .zip(seeds)
                .map(|(e, &seed)| s.spawn(move || e.reset(seed)))
                .collect();
            handles.into_iter().map(|h| h.join().expect("env thread panicked")).collect()
        })
    }

    /// Steps env `i` with `actions[i]`, in parallel.
    pub fn step(&mut self, actions: &[Vec<f64>]) -> SimResult<Vec<StepOutput>> {
        assert_eq!(actions.len(), self.envs.len(), "one action per env");
        std::thread::scope(|s| {
            let handles: Vec<_> = self
                .envs
                .iter_mut()
                .zip(actions)
                .map(|(e, a)| s.spawn(move || e.step(a)))
                .collect();
            handles.into_iter().map(|h| h.join().expect("env thread panicked")).collect()
        })
    }
}
