"""`dgn demos` from Python: robomimic-format datasets from the scripted experts."""

from __future__ import annotations

import json
import os

from . import _core
from ._env import _seed


def generate(
    task: str,
    n: int,
    style: str = "ph",
    seed: int = 0,
    path: str | os.PathLike = "demos.hdf5",
    physics: str = "fast",
) -> dict:
    """Writes `n` successful scripted-expert demos of `task` to `path` as robomimic HDF5, the same
    file as ``dgn demos --task T --n N --style S --seed SEED --physics P -o PATH``. `style` is
    "ph" (one proficient strategy) or "mh" (three operators with ``mask/better|okay|worse``).
    Returns the generation statistics (demos, attempts, success_rate, mean_length, samples)."""
    if not isinstance(task, str):
        raise ValueError(f"task: expected a task name such as 'Lift', got {task!r}")
    n = _seed(n, "n")
    seed = _seed(seed)
    return json.loads(_core.generate_demos(task, n, style, seed, os.fspath(path), physics))


def replay(path: str | os.PathLike, task: str | None = None, physics: str | None = None) -> dict:
    """``dgn replay --json``: replays every demo of a robosuite or robomimic HDF5 file open-loop
    and reports the largest qpos and observation differences against the recorded ones."""
    return json.loads(_core.replay(os.fspath(path), task, physics))
