"""Trained policies, and the policy state they act on."""

from __future__ import annotations

import os
from collections import deque

import numpy as np

from . import _core


class Policy:
    """A trained policy: the deterministic evaluation action of its method (TD3's mean action
    for RLPD, DGN and RFT; IQL's tanh mean; BC's output; IBRL's greedy choice).

    It acts on the policy state of the official DGN wrapper (three frames of the task's
    `state_keys`, newest first, float32): build it with `PolicyState`.
    """

    def __init__(self, core: "_core.Policy"):
        self._core = core

    @staticmethod
    def load(run_dir: str | os.PathLike) -> "Policy":
        """The newest policy of a `dgn train` run directory (or of a policy directory)."""
        return Policy(_core.Policy.load(os.fspath(run_dir)))

    @property
    def obs_dim(self) -> int:
        return self._core.obs_dim

    @property
    def action_dim(self) -> int:
        return self._core.action_dim

    def act(self, obs) -> np.ndarray:
        """The action (float32, in [-1, 1]) for a state of `obs_dim` values, or one row of
        actions per row of a `(batch, obs_dim)` array. The same state gives the same action."""
        x = np.asarray(obs)
        if x.dtype.kind not in "fiu":
            raise ValueError(f"obs: expected real numbers, got dtype {x.dtype}")
        if x.ndim not in (1, 2) or x.shape[-1] != self.obs_dim:
            raise ValueError(
                f"obs: expected shape ({self.obs_dim},) or (batch, {self.obs_dim}), got {x.shape}"
            )
        rows = 1 if x.ndim == 1 else x.shape[0]
        x = np.ascontiguousarray(x, dtype=np.float32)
        out = np.empty((rows, self.action_dim), np.float32)
        self._core.act(x, rows, out)
        return out[0] if x.ndim == 1 else out


class PolicyState:
    """The official DGN wrapper's policy state from an env's dict observations
    (`env/robosuite_wrapper.py`): the task's `state_keys` per frame (`object` is robosuite's
    `object-state`), the last three frames newest first, zero-padded, as float32 — what training
    and `Policy` use."""

    def __init__(self, task: str):
        self.keys = _core.state_keys(task)
        self.frames: deque = deque(maxlen=_core.state_stack())

    def _frame(self, obs) -> np.ndarray:
        if not isinstance(obs, dict):
            raise ValueError("obs: expected an env's dict observation (make(..., flat=False))")
        parts = [np.asarray(obs["object-state" if k == "object" else k]) for k in self.keys]
        return np.concatenate(parts).astype(np.float32)

    def reset(self, obs) -> np.ndarray:
        """The state of an episode's first observation."""
        self.frames.clear()
        return self.push(obs)

    def push(self, obs) -> np.ndarray:
        """The state after the next observation."""
        f = self._frame(obs)
        self.frames.appendleft(f)
        out = np.zeros(self.frames.maxlen * f.size, np.float32)
        for i, fr in enumerate(self.frames):
            out[i * f.size : (i + 1) * f.size] = fr
        return out
