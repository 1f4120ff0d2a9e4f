//! RobosuiteEnv behaviour that parity fixtures do not cover: seeded determinism, the randomised
//! reset, bad input, instability handling and parallel envs on one model.

use envs::sim::SimError;
use envs::{EnvConfig, RobosuiteEnv, TaskKind, VecEnv};

fn lift() -> RobosuiteEnv {
    RobosuiteEnv::new(EnvConfig::new(TaskKind::Lift)).unwrap()
}

fn rollout(env: &mut RobosuiteEnv, seed: u64, n: usize) -> Vec<Vec<f64>> {
    env.reset(seed).unwrap();
    (0..n)
        .map(|t| {
            let a = [
                0.3 * (t as f64 * 0.4).sin(),
                -0.2,
                0.1,
                0.0,
                0.05,
                0.0,
                if t < 5 { -1.0 } else { 1.0 },
            ];
            env.step(&a).unwrap();
            env.state()
        })
        .collect()
}

#[test]
fn same_seed_same_episode_different_seed_different_episode() {
    let (mut a, mut b) = (lift(), lift());
    let ra = rollout(&mut a, 7, 15);
    assert_eq!(ra, rollout(&mut b, 7, 15));
    assert_eq!(ra, rollout(&mut a, 7, 15), "reset(seed) reseeds: no hidden RNG state");
    assert_ne!(ra, rollout(&mut b, 8, 15));
}

#[test]
fn randomised_reset_matches_robosuite_distributions() {
    let mut env = lift();
    let nominal = envs::robot::PANDA_INIT_QPOS;
    let mut max_dev: f64 = 0.0;
    for seed in 0..50 {
        env.reset(seed).unwrap();
        let q = env.data().qpos();
        // Cube: x, y within ±3 cm of the table centre, resting 1 cm above the table top.
        assert!(q[9].abs() <= 0.03 && q[10].abs() <= 0.03, "cube xy {:?}", &q[9..11]);
        assert!((0.81 + 0.020..0.81 + 0.022).contains(&q[11]), "cube z {}", q[11]);
        // Rotation only about z: the wxyz quaternion has zero x and y.
        assert!(q[13].abs() < 1e-12 && q[14].abs() < 1e-12);
        assert_eq!(&q[7..9], &envs::robot::GRIPPER_INIT_QPOS);
        for i in 0..7 {
            max_dev = max_dev.max((q[i] - nominal[i]).abs());
        }
        assert!(!env.success());
        // The controller's nullspace target is the noisy pose, as robosuite builds it there.
        assert_eq!(env.robot().osc.initial_joint(), <[f64; 7]>::try_from(&q[..7]).unwrap());
    }
    // σ = 0.02 rad per joint: 350 draws fill ~±3σ but no more than ~5σ.
    assert!(max_dev > 0.04 && max_dev < 0.1, "{max_dev}");
}

#[test]
fn lift_cube_size_is_redrawn_per_reset_like_robosuite() {
    let mut env = lift();
    let mut sizes = Vec::new();
    for seed in 0..20 {
        env.reset(seed).unwrap();
        let m = env.model();
        let g = m.geom_id("cube_g0").unwrap();
        let h = m.geom_size(g);
        assert!(h.iter().all(|&x| (0.020..0.022).contains(&x)), "{h:?}");
        // Mass follows the size at density 1000, and the cube rests on the table.
        let mass = m.body_mass(m.body_id("cube_main").unwrap());
        assert!((mass - 8000.0 * h[0] * h[1] * h[2]).abs() < 1e-12);
        assert!((env.data().qpos()[11] - (0.81 + h[2])).abs() < 1e-12);
        sizes.push(h);
    }
    assert!(sizes.windows(2).all(|w| w[0] != w[1]));
    // The base scene is never modified, and the same seed gives the same cube.
    env.reset(3).unwrap();
    let g = env.model().geom_id("cube_g0").unwrap();
    assert_eq!(env.model().geom_size(g), sizes[3]);
    assert_ne!(env.base_model().geom_size(g), sizes[3]);
    let fixed =
        RobosuiteEnv::new(EnvConfig { randomize_model: false, ..EnvConfig::new(TaskKind::Lift) })
            .unwrap();
    assert_eq!(fixed.model().geom_size(g), env.base_model().geom_size(g));
}

#[test]
fn bad_action_and_state_lengths_are_errors() {
    let mut env = lift();
    let err = env.step(&[0.0; 6]).unwrap_err();
    assert!(matches!(err, SimError::Length { expected: 7, got: 6, .. }), "{err}");
    let err = env.reset_to(&[0.0; 31], None).unwrap_err().to_string();
    assert!(err.contains("length 31") && err.contains("32"), "{err}");
}

#[test]
fn foreign_model_file_errors_name_the_origin() {
    let mut env = lift();
    let state = env.state();
    let err = env
        .reset_to(&state, Some(("<mujoco><worldbody>", "demo.hdf5:data/demo_1@model_file")))
        .unwrap_err();
    assert!(err.to_string().contains("demo.hdf5:data/demo_1@model_file"), "{err}");
}

#[test]
fn unstable_simulation_ends_the_episode_with_a_flag() {
    let mut env = lift();
    env.reset(0).unwrap();
    // Make the next integration blow up: absurd joint velocities.
    env.data_mut().qvel_mut()[0] = 1e12;
    let out = env.step(&[0.0; 7]).unwrap();
    assert!(out.unstable && out.done && !out.success, "{out:?}");
}

#[test]
fn episodes_end_at_the_horizon_or_on_success() {
    let mut env =
        RobosuiteEnv::new(EnvConfig { horizon: 3, ..EnvConfig::new(TaskKind::Lift) }).unwrap();
    env.reset(1).unwrap();
    let dones: Vec<bool> = (0..3).map(|_| env.step(&[0.0; 7]).unwrap().done).collect();
    assert_eq!(dones, [false, false, true]);
}

#[test]
fn vec_env_shares_one_model_and_matches_single_envs() {
    // Without per-episode model randomisation the envs run on the one shared model.
    let cfg = EnvConfig { randomize_model: false, ..EnvConfig::new(TaskKind::Lift) };
    let mut v = VecEnv::new(cfg.clone(), 3).unwrap();
    let model = v.envs()[0].model().clone();
    assert!(v.envs().iter().all(|e| std::sync::Arc::ptr_eq(e.model(), &model)));
    assert!(v.envs().iter().all(|e| std::sync::Arc::ptr_eq(e.base_model(), &model)));
    v.reset(&[1, 2, 3]).unwrap();
    let actions = vec![vec![0.2, 0.0, -0.1, 0.0, 0.0, 0.1, 1.0]; 3];
    for _ in 0..5 {
        v.step(&actions).unwrap();
    }
    let mut single = RobosuiteEnv::new(cfg).unwrap();
    single.reset(2).unwrap();
    for _ in 0..5 {
        single.step(&actions[0]).unwrap();
    }
    assert_eq!(v.envs()[1].state(), single.state());
    assert_ne!(v.envs()[0].state(), single.state());
    // A count that is not one per env is an error naming both counts, not a panic.
    let e = v.step(&actions[..2]).unwrap_err().to_string();
    assert_eq!(e, "actions (one per env): expected length 3, got 2");
    let e = v.reset(&[1, 2, 3, 4]).unwrap_err().to_string();
    assert_eq!(e, "seeds (one per env): expected length 3, got 4");
}

#[test]
fn parked_objects_can_be_taken_out_of_the_contact_solve() {
    for task in [TaskKind::Can, TaskKind::Square] {
        let run = |simulate: bool| {
            let cfg = EnvConfig { simulate_parked_objects: simulate, ..EnvConfig::new(task) };
            let mut env = RobosuiteEnv::new(cfg).unwrap();
            env.reset(5).unwrap();
            let mut contacts = 0;
            // Dropped from 10 m through air (density 1.2, viscosity 2e-5), they land at step ~48.
            for _ in 0..60 {
                env.step(&[0.0, 0.0, -0.2, 0.0, 0.0, 0.0, -1.0]).unwrap();
                contacts += env.data().ncon();
            }
            (contacts, env.data().qpos().to_vec(), env.model().clone())
        };
        let (with, q_with, model) = run(true);
        let (without, q_without, _) = run(false);
        assert!(without < with, "{task}: {without} vs {with} contacts");
        // The parked bodies fall through the floor instead of resting on it.
        let name = task.parked_bodies()[0].trim_end_matches("_main");
        let z = model.jnt_qposadr(model.joint_id(&format!("{name}_joint0")).unwrap()) + 2;
        assert!(
            q_with[z] > -0.5 && q_without[z] < q_with[z] - 1.0,
            "{task} {name}: z {} vs {}",
            q_without[z],
            q_with[z]
        );
        // The robot does not notice (to the solver coupling through shared islands: ≤ 1e-6).
        let robot_diff = (0..9).map(|i| (q_with[i] - q_without[i]).abs()).fold(0.0, f64::max);
        assert!(robot_diff < 1e-6, "{task}: robot moved by {robot_diff:.3e}");
    }
}
