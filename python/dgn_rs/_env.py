"""The robosuite tasks as gymnasium environments, over the Rust envs in `dgn_rs._core`."""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core

#: robosuite's task names, as `make` takes them (dgn's lift/can/square/tool_hang work too).
TASKS = ("Lift", "PickPlaceCan", "NutAssemblySquare", "ToolHang")

#: What robosuite's GymWrapper concatenates by default: the flat observation of ``flat=True``.
FLAT_KEYS = ("robot0_proprio-state", "object-state")

_SEED_BOUND = 2**63


def _task_name(task: Any) -> str:
    if not isinstance(task, str):
        raise ValueError(f"task: expected a task name such as 'Lift', got {task!r}")
    return task


def _seed(seed: Any, what: str = "seed") -> int:
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"{what}: expected a non-negative int, got {seed!r}")
    seed = int(seed)
    if not 0 <= seed < 2**64:
        raise ValueError(f"{what}: expected a non-negative int below 2**64, got {seed}")
    return seed


def _actions(action: Any, shape: tuple[int, ...]) -> np.ndarray:
    """`action` as a C-contiguous float64 array of `shape`, or a ValueError saying what was wrong
    (the Rust side refuses NaN and infinities)."""
    a = action if type(action) is np.ndarray else np.asarray(action)
    if a.dtype.kind not in "fiu":
        raise ValueError(
            f"action: expected real numbers (a float array of shape {shape}), got dtype {a.dtype}"
        )
    if a.shape != shape:
        raise ValueError(f"action: expected shape {shape}, got {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float64)


class _Layout:
    """Where each observation key sits in the flat buffer the Rust side fills."""

    def __init__(self, layout: list[tuple[str, int]]):
        self.keys = [k for k, _ in layout]
        self.slices: dict[str, slice] = {}
        at = 0
        for k, n in layout:
            self.slices[k] = slice(at, at + n)
            at += n
        self.dim = at
        missing = [k for k in FLAT_KEYS if k not in self.slices]
        if missing:
            raise RuntimeError(f"the env has no {missing} observations")
        self.flat_index = np.concatenate([np.arange(self.dim)[self.slices[k]] for k in FLAT_KEYS])
        # The flat keys are adjacent in robosuite's order: a view then does instead of a gather.
        lo, hi = self.flat_index[0], self.flat_index[-1] + 1
        self.flat_slice = slice(lo, hi) if np.array_equal(self.flat_index, np.arange(lo, hi)) else None

    def size(self, key: str) -> int:
        s = self.slices[key]
        return s.stop - s.start

    def space(self, flat: bool) -> spaces.Space:
        if flat:
            return spaces.Box(-np.inf, np.inf, (len(self.flat_index),), np.float64)
        return spaces.Dict(
            OrderedDict(
                (k, spaces.Box(-np.inf, np.inf, (self.size(k),), np.float64)) for k in self.keys
            )
        )

    def view(self, buf: np.ndarray, flat: bool):
        """The observation in `buf` (`(..., dim)`): views of it, so it must be fresh."""
        if buf.ndim == 1:
            if flat:
                return buf[self.flat_slice] if self.flat_slice is not None else buf[self.flat_index]
            return {k: buf[s] for k, s in self.slices.items()}
        if flat:
            return buf[:, self.flat_slice] if self.flat_slice is not None else buf[:, self.flat_index]
        return {k: buf[:, s] for k, s in self.slices.items()}


class DgnEnv(gym.Env):
    """A robosuite 1.4.1 task (Panda, OSC_POSE, 20 Hz) simulated by dgn-rs.

    Observations are robosuite's own keys as float64 (a `Dict`), or with ``flat=True`` the
    concatenation robosuite's GymWrapper makes (`robot0_proprio-state`, `object-state`). The
    reward is the sparse 0/1 success; an episode *terminates* at the first success and is
    *truncated* at the horizon (or when MuJoCo flags the simulation as unstable, which
    ``info["unstable"]`` then says). ``reset(seed=s)`` starts the same episode as the Rust
    ``RobosuiteEnv::reset(s)`` and ``dgn``'s own envs.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        task: str = "Lift",
        *,
        seed: int | None = None,
        flat: bool = False,
        horizon: int | None = None,
        physics: str = "fast",
        terminate_on_success: bool = True,
        render_mode: str | None = None,
        camera: str = "frontview",
        width: int = 256,
        height: int = 256,
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        if horizon is not None:
            horizon = _seed(horizon, "horizon")
        self._core = _core.Env(_task_name(task), horizon, physics, bool(terminate_on_success))
        self.terminate_on_success = bool(terminate_on_success)
        self.task = self._core.task
        self.horizon = self._core.horizon
        self.flat = bool(flat)
        self.render_mode = render_mode
        self.camera, self.width, self.height = camera, int(width), int(height)
        self._renderer = None
        self._layout = _Layout(self._core.layout())
        self.observation_space = self._layout.space(self.flat)
        self.action_space = spaces.Box(-1.0, 1.0, (7,), np.float32)
        self._first_seed = None if seed is None else _seed(seed)

    # gymnasium's API ------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if options:
            raise ValueError(f"options: this env takes none, got {options!r}")
        seed = None if seed is None else _seed(seed)
        super().reset(seed=seed)
        if seed is not None:
            episode = seed
        elif self._first_seed is not None:
            episode = self._first_seed
        else:
            episode = int(self.np_random.integers(_SEED_BOUND))
        self._first_seed = None
        buf = np.empty(self._layout.dim, np.float64)
        self._core.reset(episode, buf)
        return self._layout.view(buf, self.flat), {"success": False, "seed": episode}

    def step(self, action):
        a = _actions(action, (7,))
        buf = np.empty(self._layout.dim, np.float64)
        reward, success, done, unstable = self._core.step(a, buf)
        info = {"success": success}
        if unstable:
            info["unstable"] = True
        terminated = bool(done and success and self.terminate_on_success)
        truncated = bool(done and not terminated)
        return self._layout.view(buf, self.flat), float(reward), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        # An OpenGL context belongs to the thread that made it: one renderer per thread, which
        # goes with its thread.
        if self._renderer is None:
            self._renderer = threading.local()
        r = getattr(self._renderer, "r", None)
        if r is None:
            r = self._renderer.r = _core.Renderer(self.width, self.height)
        rgb = r.render(self._core, self.camera)
        return np.frombuffer(bytes(rgb), np.uint8).reshape(self.height, self.width, 3).copy()

    def close(self):
        self._renderer = None

    # robomimic's EnvRobosuite extras ---------------------------------------------------------

    def reset_to(self, state, model_xml: str | None = None):
        """robomimic's ``reset_to``: set the flattened state ``[time, qpos, qvel]`` (a demo's
        ``states`` row), optionally under the demo's ``model_file``; returns the observation."""
        state = np.ascontiguousarray(state, dtype=np.float64)
        if state.ndim != 1:
            raise ValueError(f"state: expected a 1-d array, got shape {state.shape}")
        buf = np.empty(self._layout.dim, np.float64)
        self._core.reset_to(state.tolist(), buf, model_xml)
        return self._layout.view(buf, self.flat)

    def get_state(self) -> np.ndarray:
        """The flattened simulation state ``[time, qpos, qvel]``."""
        return np.array(self._core.state(), np.float64)

    @property
    def nq(self) -> int:
        """Position coordinates of the model: `get_state()` is ``[time, qpos(nq), qvel]``."""
        return self._core.nq()

    def robomimic_obs(self) -> dict[str, np.ndarray]:
        """robomimic's observation keys (``object``, ``robot0_*``) recomputed from the current
        state, as robomimic datasets and ``dgn demos`` store them."""
        return OrderedDict((k, np.array(v, np.float64)) for k, v in self._core.robomimic_obs())

    def is_success(self) -> bool:
        return self._core.success()


class DgnVectorEnv(VectorEnv):
    """`num_envs` copies of a task stepped in parallel on Rust threads, with the GIL released.

    An env whose episode ended is reset by the next `step` (gymnasium's ``NEXT_STEP``
    autoreset: that step ignores its action and returns the first observation, reward 0).
    ``reset(seed=s)`` starts env ``i`` from seed ``s + i``; each later episode of env ``i`` takes
    the seed ``num_envs`` above its previous one.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        task: str = "Lift",
        num_envs: int = 1,
        *,
        seed: int | None = None,
        flat: bool = False,
        horizon: int | None = None,
        physics: str = "fast",
        threads: int = 0,
    ):
        n = _seed(num_envs, "n")
        if horizon is not None:
            horizon = _seed(horizon, "horizon")
        self._core = _core.VecEnv(_task_name(task), n, horizon, physics, _seed(threads, "threads"))
        self.num_envs = n
        self.task = self._core.task
        self.flat = bool(flat)
        self.render_mode = None
        self._layout = _Layout(self._core.layout())
        self.single_observation_space = self._layout.space(self.flat)
        self.single_action_space = spaces.Box(-1.0, 1.0, (7,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self._first_seed = None if seed is None else _seed(seed)

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        if options:
            raise ValueError(f"options: this env takes none, got {options!r}")
        if isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise ValueError(f"seed: expected {self.num_envs} seeds, got {len(seed)}")
            seeds = [_seed(s) for s in seed]
            super().reset(seed=seeds[0])
        else:
            seed = self._first_seed if seed is None else _seed(seed)
            super().reset(seed=seed)
            base = seed if seed is not None else int(self.np_random.integers(_SEED_BOUND))
            seeds = [(base + i) % 2**64 for i in range(self.num_envs)]
        self._first_seed = None
        buf = np.empty((self.num_envs, self._layout.dim), np.float64)
        self._core.reset(seeds, buf)
        info = {"seed": np.array(seeds, np.uint64), "_seed": np.ones(self.num_envs, bool)}
        return self._layout.view(buf, self.flat), info

    def step(self, actions):
        a = _actions(actions, (self.num_envs, 7))
        buf = np.empty((self.num_envs, self._layout.dim), np.float64)
        rewards, success, done, unstable, _ = self._core.step(a, buf)
        success = np.array(success, bool)
        done = np.array(done, bool)
        unstable = np.array(unstable, bool)
        ones = np.ones(self.num_envs, bool)
        info = {"success": success, "_success": ones}
        if unstable.any():
            info["unstable"], info["_unstable"] = unstable, unstable.copy()
        obs = self._layout.view(buf, self.flat)
        return obs, np.array(rewards, np.float64), done & success, done & ~success, info

    def close_extras(self, **kwargs):
        self._core = None


def _spec(task: str, kwargs: dict) -> EnvSpec:
    name = next((t for t in TASKS if t.lower() == task.lower()), task)
    return EnvSpec(id=f"dgn_rs/{name}-v0", entry_point="dgn_rs._env:DgnEnv", kwargs=kwargs)


def make(task: str = "Lift", **kwargs) -> DgnEnv:
    """A `gymnasium.Env` of `task` ("Lift", "PickPlaceCan", "NutAssemblySquare", "ToolHang").

    Keywords: ``seed`` (of the first ``reset()``), ``flat``, ``horizon``, ``physics`` ("fast" or
    "robosuite"), ``render_mode="rgb_array"``, ``camera``, ``width``, ``height``.
    """
    env = DgnEnv(task, **kwargs)
    env.spec = _spec(env.task, dict(task=env.task, **{k: v for k, v in kwargs.items() if k != "render_mode"}))
    return env


def make_vec(task: str = "Lift", n: int = 1, **kwargs) -> DgnVectorEnv:
    """A `gymnasium.vector.VectorEnv` of `n` copies of `task`, stepped on Rust threads.

    Keywords: ``seed``, ``flat``, ``horizon``, ``physics``, ``threads`` (0: one per env, at most
    one per core).
    """
    return DgnVectorEnv(task, n, **kwargs)


def _register() -> None:
    for t in TASKS:
        env_id = f"dgn_rs/{t}-v0"
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="dgn_rs._env:DgnEnv", kwargs={"task": t})
