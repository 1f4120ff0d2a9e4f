"""gymnasium's own checker on every task, dict and flat observations, and rendering."""

import threading
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import dgn_rs

# Observations are unbounded, as robosuite's GymWrapper declares them; the checker says so.
UNBOUNDED = {
    "A Box observation space minimum value is -infinity. This is probably too low.",
    "A Box observation space maximum value is infinity. This is probably too high.",
}


def _warnings(caught):
    return {str(w.message).replace("\x1b[33mWARN: ", "").replace("\x1b[0m", "") for w in caught}


@pytest.mark.parametrize("flat", [False, True], ids=["dict", "flat"])
@pytest.mark.parametrize("task", dgn_rs.TASKS)
def test_check_env_passes_with_no_warning_but_unbounded_obs(task, flat):
    env = dgn_rs.make(task, flat=flat)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    assert _warnings(caught) - UNBOUNDED == set()
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space and info["success"] is False
    if flat:
        assert obs.dtype == np.float64 and obs.ndim == 1
    else:
        assert all(v.dtype == np.float64 for v in obs.values())
        assert "robot0_eef_pos" in obs and "object-state" in obs
        assert np.array_equal(
            np.concatenate([obs["robot0_proprio-state"], obs["object-state"]]),
            dgn_rs.make(task, flat=True).reset(seed=0)[0],
        )


def test_observation_keys_are_robosuites_in_its_order():
    obs, _ = dgn_rs.make("Lift").reset(seed=1)
    assert list(obs) == [
        "robot0_joint_pos_cos", "robot0_joint_pos_sin", "robot0_joint_vel", "robot0_eef_pos",
        "robot0_eef_quat", "robot0_gripper_qpos", "robot0_gripper_qvel", "cube_pos", "cube_quat",
        "gripper_to_cube_pos", "robot0_proprio-state", "object-state",
    ]
    assert obs["robot0_proprio-state"].shape == (32,) and obs["object-state"].shape == (10,)


def test_gym_make_reaches_the_registered_env():
    env = gym.make("dgn_rs/NutAssemblySquare-v0", flat=True)
    assert isinstance(env.unwrapped, dgn_rs.DgnEnv) and env.unwrapped.task == "NutAssemblySquare"
    obs, _ = env.reset(seed=2)
    assert obs.shape == env.observation_space.shape


def test_render_is_an_rgb_array_of_the_state_and_passes_the_checker():
    env = dgn_rs.make("Lift", render_mode="rgb_array", width=96, height=64)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert _warnings(caught) - UNBOUNDED == set()
    env.reset(seed=0)
    a = env.render()
    assert a.shape == (64, 96, 3) and a.dtype == np.uint8
    assert len(np.unique(a.reshape(-1, 3), axis=0)) > 10, "a picture, not a blank frame"
    assert np.array_equal(a, env.render()), "the same state renders the same image"
    for _ in range(10):
        env.step(np.array([0, 0, 1, 0, 0, 0, -1], np.float32))
    assert not np.array_equal(a, env.render()), "the arm moved"
    # From another thread (an OpenGL context is per thread): the same picture.
    out = []
    th = threading.Thread(target=lambda: out.append(env.render()))
    th.start()
    th.join()
    assert out and np.array_equal(out[0], env.render())
    assert dgn_rs.make("Lift").render() is None


def test_episodes_end_at_success_or_horizon():
    env = dgn_rs.make("Lift", horizon=5)
    env.reset(seed=3)
    flags = [env.step(np.zeros(7))[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(7))


def test_reset_seed_is_deterministic_and_seeds_differ():
    env = dgn_rs.make("PickPlaceCan", flat=True)
    a, _ = env.reset(seed=11)
    b, _ = env.reset(seed=12)
    c, _ = env.reset(seed=11)
    assert np.array_equal(a, c) and not np.array_equal(a, b)
    # make's seed is the first reset's.
    d, info = dgn_rs.make("PickPlaceCan", flat=True, seed=11).reset()
    assert np.array_equal(a, d) and info["seed"] == 11
