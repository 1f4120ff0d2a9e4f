"""`dgn_rs.train` runs `dgn train`'s loop: the same config gives the same CSVs and policy."""

import csv
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import dgn_rs
from conftest import FIXTURES, ROOT, dgn

DEMOS = FIXTURES / "robomimic" / "dgn_written_lift.hdf5"

# The Rust suite's tiny real Lift run (tests/train.rs): small nets and budget, two fixture demos.
SETS = {
    "warmup_episodes": 1,
    "hidden": 32,
    "td3.batch_size": 32,
    "horizon": 30,
    "dgn.update_every": 30,
}


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("train")
    args = ["train", "--task", "lift", "--algo", "dgn", "--preset", "cpu", "--seed", "2"]
    args += ["--steps", "60", "--eval-every", "30", "--eval-episodes", "2", "--threads", "1"]
    args += ["--demos", DEMOS, "--num-demos", "2", "--quiet", "--out", d / "cli"]
    for k, v in SETS.items():
        args += ["--set", f"{k}={v}"]
    dgn(*args)
    config = {
        "task": "lift", "algo": "dgn", "preset": "cpu", "seed": 2, "steps": 60,
        "eval_every": 30, "eval_episodes": 2, "threads": 1,
        "demos": {"path": str(DEMOS), "num": 2},
    }
    # Nested and dotted keys, and keyword overrides, all reach the config.
    policy = dgn_rs.train(config, d / "py", quiet=True, **{"dgn": {"update_every": 30}},
                          **{k: v for k, v in SETS.items() if k != "dgn.update_every"})
    return d / "cli", d / "py", policy


def test_train_writes_the_same_eval_csv_and_config_as_dgn_train(runs):
    cli, py, _ = runs
    a, b = _rows(cli / "eval.csv"), _rows(py / "eval.csv")
    assert [r["step"] for r in a] == ["0", "30", "60"]
    assert list(a[0]) == list(b[0]) and "success_rate" in a[0]
    assert a == b  # every column: eval.csv has no wall-clock one
    assert (cli / "config.toml").read_text() == (py / "config.toml").read_text()
    ta, tb = _rows(cli / "train.csv"), _rows(py / "train.csv")
    assert len(ta) == len(tb) == 2
    wall = [k for k in ta[0] if "wall" in k or "time" in k]
    assert wall, list(ta[0])
    for ra, rb in zip(ta, tb):
        assert {k: v for k, v in ra.items() if k not in wall} == {k: v for k, v in rb.items() if k not in wall}
    assert (py / "DONE").exists()


def test_the_returned_policy_is_the_runs_and_acts_deterministically(runs):
    cli, py, policy = runs
    assert (policy.obs_dim, policy.action_dim) == (57, 7)
    loaded, theirs = dgn_rs.Policy.load(py), dgn_rs.Policy.load(cli)
    env = dgn_rs.make("Lift", horizon=30)
    stack = dgn_rs.PolicyState("Lift")
    obs, _ = env.reset(seed=0)
    states = [stack.reset(obs)]
    for _ in range(5):
        a = policy.act(states[-1])
        assert a.shape == (7,) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
        assert a.tobytes() == policy.act(states[-1]).tobytes()
        assert a.tobytes() == loaded.act(states[-1]).tobytes() == theirs.act(states[-1]).tobytes()
        obs, *_ = env.step(a)
        states.append(stack.push(obs))
    batch = policy.act(np.stack(states))
    assert batch.shape == (6, 7)
    assert batch.tobytes() == np.stack([policy.act(s) for s in states]).tobytes()
    with pytest.raises(ValueError, match=r"expected shape \(57,\) or \(batch, 57\)"):
        policy.act(np.zeros(10))
    with pytest.raises(ValueError, match="finite"):
        policy.act(np.full(57, np.nan))


def test_a_finished_run_directory_is_refused(runs):
    _, py, _ = runs
    with pytest.raises(ValueError, match="already holds a run"):
        dgn_rs.train({"steps": 60}, py)
    # resume=True of a finished run is a no-op that keeps its logs and returns its policy.
    before = (py / "eval.csv").read_text()
    policy = dgn_rs.train(out=py, resume=True, quiet=True)
    assert (py / "eval.csv").read_text() == before and policy.obs_dim == 57
    with pytest.raises(ValueError, match="resume=True continues"):
        dgn_rs.train({"task": "can"}, py, resume=True)


def test_a_run_from_a_config_file_matches_and_ctrl_c_stops_a_run(runs, tmp_path):
    cli, py, _ = runs
    # The run's own config.toml as `config`: the same run again.
    dgn_rs.train(py / "config.toml", tmp_path / "again", quiet=True)
    assert _rows(tmp_path / "again" / "eval.csv") == _rows(cli / "eval.csv")
    # Ctrl-C (SIGINT) during a long run raises KeyboardInterrupt at the next episode's end,
    # after a checkpoint there (dgn-core's Observer::should_stop), and writes no DONE.
    run = tmp_path / "interrupted"
    script = (
        "import dgn_rs, sys\n"
        f"dgn_rs.train({{'task': 'lift', 'steps': 1_000_000, 'eval_every': 1_000_000, "
        f"'eval_episodes': 1, 'threads': 1, 'demos': {{'path': {str(DEMOS)!r}, 'num': 2}}, "
        f"**{SETS!r}}}, {str(run)!r})\n"
    )
    p = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True)
    seen = []
    for line in p.stderr:
        seen.append(line)
        if line.startswith("eval step"):
            break
    assert seen and seen[-1].startswith("eval step"), "".join(seen)
    time.sleep(1.0)
    p.send_signal(signal.SIGINT)
    try:
        rest = p.communicate(timeout=60)[1]
    except subprocess.TimeoutExpired:
        p.kill()
        pytest.fail("the run did not stop within 60 s of SIGINT")
    assert p.returncode != 0 and "KeyboardInterrupt" in rest, rest
    assert (run / "config.toml").exists() and not (run / "DONE").exists()
    latest = (run / "checkpoints" / "LATEST").read_text().strip()
    steps = [int(r["step"]) for r in _rows(run / "train.csv")]
    assert latest == f"step-{steps[-1]:09d}", (latest, steps[-3:])
