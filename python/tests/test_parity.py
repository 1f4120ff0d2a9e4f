"""The Python envs give the same numbers as the `dgn` command line and the Rust code, bit for bit."""

import json

import h5py
import numpy as np
import pytest

import dgn_rs
from conftest import FIXTURES, dgn


def _replay_like_dgn(path):
    """`dgn replay`'s report, computed with the Python env: reset_to each demo's first state
    under its model_file, step the recorded actions, compare states and robomimic observations."""
    report = json.loads(dgn("replay", "--json", path).stdout)
    env = dgn_rs.make("Lift", physics=report["physics"], horizon=2**62, terminate_on_success=False)
    demos = []
    with h5py.File(path) as f:
        for name in f["data"]:
            g = f["data"][name]
            states, actions = g["states"][()], g["actions"][()]
            env.reset_to(states[0], g.attrs["model_file"])
            ours = env.robomimic_obs()
            rec = {k: g["obs"][k][()] for k in g.get("obs", {}) if k in ours}
            err = {k: 0.0 for k in rec}

            def compare(t):
                o = env.robomimic_obs()
                for k, r in rec.items():
                    if t < len(r):
                        err[k] = max(err[k], float(np.max(np.abs(o[k] - r[t]))))

            compare(0)
            nq, qerr, replayed = env.nq, 0.0, False
            steps = max(min(len(actions), len(states) - 1), 1)
            for t in range(steps):
                _, _, _, _, info = env.step(actions[t])
                replayed |= info["success"]
                if t + 1 < len(states):
                    d = np.abs(env.get_state()[1 : 1 + nq] - states[t + 1][1 : 1 + nq])
                    qerr = max(qerr, float(d.max()))
                    compare(t + 1)
            demos.append(dict(name=name, steps=steps, max_qpos_err=qerr, max_obs_err=err, replayed_success=replayed))
    return report, demos


@pytest.mark.parametrize(
    "fixture", ["robomimic/lift_human_low_dim.hdf5", "robosuite_lift_demo.hdf5"]
)
def test_replaying_a_committed_file_through_python_matches_dgn_replay(fixture):
    report, ours = _replay_like_dgn(FIXTURES / fixture)
    assert report["physics"] == "robosuite"
    assert len(ours) == len(report["demos"]) == 3
    for mine, theirs in zip(ours, report["demos"]):
        assert mine["name"] == theirs["name"] and mine["steps"] == theirs["steps"]
        # Exact: the same floats, not merely close ones (JSON carries f64 round trip).
        assert mine["max_qpos_err"] == theirs["max_qpos_err"]
        assert mine["max_obs_err"] == theirs["max_obs_err"]
        assert mine["replayed_success"] == theirs["replayed_success"]
    assert max(d["max_qpos_err"] for d in ours) < 1e-3, "and the replay is faithful"
    # The package's own replay is the command line's.
    assert dgn_rs.demos.replay(FIXTURES / fixture) == report


@pytest.fixture(scope="module")
def cli_demos(tmp_path_factory):
    d = tmp_path_factory.mktemp("demos")
    dgn("demos", "--task", "lift", "--n", "2", "--seed", "3", "--json", "-o", d / "cli.hdf5")
    return d / "cli.hdf5"


def _datasets(path):
    out = {}
    with h5py.File(path) as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
            for k, v in obj.attrs.items():
                out[f"{name}@{k}"] = v
        f.visititems(visit)
        for k, v in f.attrs.items():
            out[f"@{k}"] = v
    return out


def test_demos_generate_writes_the_same_file_as_dgn_demos(cli_demos, tmp_path):
    stats = dgn_rs.demos.generate("Lift", 2, style="ph", seed=3, path=tmp_path / "py.hdf5")
    assert stats["demos"] == 2 and stats["task"] == "lift" and stats["attempts"] >= 2
    cli, py = _datasets(cli_demos), _datasets(tmp_path / "py.hdf5")
    assert sorted(cli) == sorted(py)
    assert "data/demo_1/obs/object" in cli and "data/demo_0@model_file" in cli
    for k in cli:
        a, b = cli[k], py[k]
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), k
        else:
            assert a == b, k


def test_reset_seed_gives_dgn_demos_first_state_bit_for_bit(cli_demos):
    """`dgn demos` starts attempt k of seed S from `RobosuiteEnv::reset(S * 1_000_003 + k)`."""
    env = dgn_rs.make("Lift")
    with h5py.File(cli_demos) as f:
        first = f["data/demo_0/states"][0]
    found = []
    for k in range(10):
        env.reset(seed=3 * 1_000_003 + k)
        if env.get_state().tobytes() == first.tobytes():
            found.append(k)
    assert found, "no reset seed reproduces demo_0's first state"


def test_stepping_a_dgn_demo_in_python_reproduces_its_states_and_obs_bit_for_bit(cli_demos):
    env = dgn_rs.make("Lift", horizon=2**62, terminate_on_success=False)
    with h5py.File(cli_demos) as f:
        for name in f["data"]:
            g = f["data"][name]
            states, actions = g["states"][()], g["actions"][()]
            obs = {k: g["obs"][k][()] for k in g["obs"]}
            next_obs = {k: g["next_obs"][k][()] for k in g["next_obs"]}
            env.reset_to(states[0], g.attrs["model_file"])
            for t in range(len(actions)):
                ours = env.robomimic_obs()
                assert ours.keys() == obs.keys()
                for k in obs:
                    assert ours[k].tobytes() == obs[k][t].tobytes(), (name, t, k)
                if t > 0:
                    assert env.get_state().tobytes() == states[t].tobytes(), (name, t)
                _, reward, _, _, info = env.step(actions[t])
                assert reward == g["rewards"][t] and info["success"] == bool(reward)
                for k in next_obs:
                    assert env.robomimic_obs()[k].tobytes() == next_obs[k][t].tobytes(), (name, t, k)


@pytest.mark.parametrize("task", dgn_rs.TASKS)
def test_python_rollout_gives_dgns_training_states_bit_for_bit(task):
    """A fixed action sequence from the same seed: the gym env's observations, stacked by
    PolicyState, are the states dgn's training env (`rl_env::TaskEnv`) builds in Rust."""
    rng = np.random.default_rng(7)
    actions = rng.uniform(-1, 1, (40, 7)).astype(np.float32)  # what TaskEnv takes
    rust = dgn_rs._core.TaskEnv(task, 1000)
    env = dgn_rs.make(task, horizon=1000)
    stack = dgn_rs.PolicyState(task)
    obs, _ = env.reset(seed=21)
    s_py, s_rs = stack.reset(obs), np.array(rust.reset(21), np.float32)
    assert s_py.shape == (rust.obs_dim,) and s_py.tobytes() == s_rs.tobytes()
    for t, a in enumerate(actions):
        obs, reward, terminated, truncated, info = env.step(a)
        state, r, term, trunc, success = rust.step(a.astype(np.float64))
        assert stack.push(obs).tobytes() == np.array(state, np.float32).tobytes(), t
        assert (reward, terminated, truncated, info["success"]) == (r, term, trunc, success)
