"""Bad input raises a Python exception naming what was expected; nothing panics across FFI."""

import numpy as np
import pytest

import dgn_rs


def test_unknown_task():
    with pytest.raises(ValueError, match=r'unknown task "Stack"; expected one of Lift, PickPlaceCan'):
        dgn_rs.make("Stack")
    with pytest.raises(ValueError, match="unknown task"):
        dgn_rs.make_vec("Stack", 2)
    with pytest.raises(ValueError, match="task name"):
        dgn_rs.make(3)


@pytest.mark.parametrize(
    "action, match",
    [
        (np.zeros(6), r"expected shape \(7,\), got \(6,\)"),
        (np.zeros((1, 7)), r"expected shape \(7,\), got \(1, 7\)"),
        (np.array(["a"] * 7), "expected real numbers"),
        (np.zeros(7, complex), "expected real numbers"),
        (np.array([0, 0, np.nan, 0, 0, 0, 0]), "expected finite values"),
        (np.array([0, 0, 0, np.inf, 0, 0, 0]), "expected finite values"),
        ([0.0] * 8, r"expected shape \(7,\)"),
    ],
)
def test_bad_actions(action, match):
    env = dgn_rs.make("Lift")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)
    # The env is still usable.
    env.step(np.zeros(7, np.float32))


def test_rust_side_checks_too():
    core = dgn_rs._core.Env("Lift")
    out = np.empty(core.obs_dim)
    with pytest.raises(RuntimeError, match="before reset"):
        core.step(np.zeros(7), out)
    core.reset(0, out)
    with pytest.raises(ValueError, match="action: expected a contiguous array of 7 items"):
        core.step(np.zeros(5), out)
    with pytest.raises(ValueError, match="action"):
        core.step(np.zeros(7, np.float32), out)  # the Python layer converts; the core insists
    with pytest.raises(ValueError, match="element 2 is NaN; expected finite"):
        core.step(np.array([0, 0, np.nan, 0, 0, 0, 0.0]), out)
    with pytest.raises(ValueError, match="observation buffer"):
        core.step(np.zeros(7), np.empty(3))
    ro = np.empty(core.obs_dim)
    ro.flags.writeable = False
    with pytest.raises(ValueError):
        core.reset(0, ro)
    with pytest.raises(ValueError, match="expected fast or robosuite"):
        dgn_rs._core.Env("Lift", None, "exact")


def test_vector_env_bad_input():
    venv = dgn_rs.make_vec("Lift", 2)
    with pytest.raises(RuntimeError, match="before reset"):
        venv._core.step(np.zeros(14), np.empty((2, venv._core.obs_dim)))
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected shape \(2, 7\), got \(7,\)"):
        venv.step(np.zeros(7))
    with pytest.raises(ValueError, match="expected 2 seeds"):
        venv.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="at least 1 env"):
        dgn_rs.make_vec("Lift", 0)


def test_bad_seeds_options_and_render_arguments():
    env = dgn_rs.make("Lift")
    for seed in (-1, 1.5, "1", True):
        with pytest.raises(ValueError, match="seed: expected a non-negative int"):
            env.reset(seed=seed)
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"x": 1})
    with pytest.raises(ValueError, match="render_mode"):
        dgn_rs.make("Lift", render_mode="human")
    bad = dgn_rs.make("Lift", render_mode="rgb_array", camera="nope", width=32, height=32)
    bad.reset(seed=0)
    with pytest.raises(ValueError, match="frontview"):
        bad.render()
    with pytest.raises(ValueError, match="image size"):
        dgn_rs.make("Lift", render_mode="rgb_array", width=4, height=4).render()
    with pytest.raises(ValueError, match="state"):
        env.reset_to(np.zeros(3))


def test_missing_files_and_bad_configs(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such run directory"):
        dgn_rs.Policy.load(tmp_path / "nope")
    with pytest.raises(FileNotFoundError, match="not a run directory"):
        dgn_rs.Policy.load(tmp_path)
    with pytest.raises(FileNotFoundError, match="no such config file"):
        dgn_rs.train(tmp_path / "missing.toml", tmp_path / "run")
    with pytest.raises(FileNotFoundError, match="demos.path"):
        dgn_rs.train({"demos.path": str(tmp_path / "none.hdf5")}, tmp_path / "run")
    with pytest.raises(FileNotFoundError, match="no such file"):
        dgn_rs.demos.replay(tmp_path / "none.hdf5")
    with pytest.raises(ValueError, match="td3.no_such_key|no_such_key"):
        dgn_rs.train({"td3": {"no_such_key": 1}}, tmp_path / "run")
    with pytest.raises(ValueError, match="unknown task"):
        dgn_rs.train({"task": "stack"}, tmp_path / "run")
    with pytest.raises(ValueError, match="expected a bool, number, string or list"):
        dgn_rs.train({"steps": None}, tmp_path / "run")
    with pytest.raises(ValueError, match="out"):
        dgn_rs.train({})
    with pytest.raises(ValueError, match="expected one of: ph, mh"):
        dgn_rs.demos.generate("Lift", 1, style="xx", path=tmp_path / "d.hdf5")
    with pytest.raises(ValueError, match="n: expected"):
        dgn_rs.demos.generate("Lift", -1, path=tmp_path / "d.hdf5")
    assert not (tmp_path / "run").exists(), "nothing ran"


@pytest.mark.parametrize("threads", [0, 2], ids=["caller", "pool"])
def test_a_rust_panic_arrives_as_a_runtime_error(threads):
    with pytest.raises(RuntimeError, match="dgn_rs internal error: boom") as e:
        dgn_rs._core._panic_for_tests("boom", threads)
    assert type(e.value) is RuntimeError, "not pyo3's PanicException (a BaseException)"
    # The interpreter and the package carry on.
    env = dgn_rs.make("Lift")
    env.reset(seed=0)
    env.step(np.zeros(7))
