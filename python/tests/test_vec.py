"""The vector env: the same episodes as single envs, under gymnasium's next-step autoreset."""

import threading
import time

import numpy as np
import pytest

import dgn_rs


@pytest.mark.parametrize("flat", [False, True], ids=["dict", "flat"])
def test_vector_env_steps_like_n_single_envs_with_next_step_autoreset(flat):
    n, horizon, steps = 3, 7, 24
    venv = dgn_rs.make_vec("Lift", n, flat=flat, horizon=horizon)
    singles = [dgn_rs.make("Lift", flat=flat, horizon=horizon) for _ in range(n)]
    assert venv.num_envs == n and venv.single_action_space.shape == (7,)
    assert venv.action_space.shape == (n, 7)
    obs, info = venv.reset(seed=40)
    assert obs in venv.observation_space
    assert info["seed"].tolist() == [40, 41, 42]
    seeds = [40 + i for i in range(n)]
    ref = [e.reset(seed=s)[0] for e, s in zip(singles, seeds)]
    pending = [False] * n

    def same(batch, i, single):
        if flat:
            return batch[i].tobytes() == single.tobytes()
        return all(batch[k][i].tobytes() == single[k].tobytes() for k in single)

    assert all(same(obs, i, ref[i]) for i in range(n))
    rng = np.random.default_rng(0)
    autoresets = 0
    for t in range(steps):
        a = rng.uniform(-1, 1, (n, 7)).astype(np.float32)
        obs, rew, term, trunc, info = venv.step(a)
        for i, e in enumerate(singles):
            if pending[i]:
                seeds[i] += n
                o, _ = e.reset(seed=seeds[i])
                r, te, tr, ok = 0.0, False, False, False
                pending[i] = False
                autoresets += 1
            else:
                o, r, te, tr, inf = e.step(a[i])
                ok = inf["success"]
                pending[i] = te or tr
            assert same(obs, i, o), (t, i)
            assert (rew[i], term[i], trunc[i], info["success"][i]) == (r, te, tr, ok), (t, i)
    assert autoresets == 3 * n, "each env: 7 steps then a reset step, three times in 24"


def test_vector_reset_is_deterministic_and_steps_release_the_gil():
    venv = dgn_rs.make_vec("PickPlaceCan", 2, flat=True, seed=5)
    a, _ = venv.reset()
    b, _ = venv.reset(seed=5)
    c, _ = venv.reset(seed=[5, 6])
    assert a.tobytes() == b.tobytes() == c.tobytes()
    assert not np.array_equal(a[0], a[1])
    # Another Python thread runs while Rust steps the envs.
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.0005)

    th = threading.Thread(target=tick)
    th.start()
    zeros = np.zeros((2, 7))
    t0 = time.perf_counter()
    for _ in range(30):
        venv.step(zeros)
    t1 = time.perf_counter()
    stop.set()
    th.join()
    during = [x for x in ticks if t0 <= x <= t1]
    assert len(during) >= 10, f"only {len(during)} ticks in {t1 - t0:.3f} s of stepping"
