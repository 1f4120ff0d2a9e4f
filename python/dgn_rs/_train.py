"""`dgn train` from Python."""

from __future__ import annotations

import json
import math
import os
import sys
from typing import Any, Mapping

from . import _core
from ._policy import Policy

# Keys of `dgn train`'s own flags, the rest go through as `--set KEY=VALUE`.
_CHOOSERS = ("task", "algo", "preset")


def _toml(key: str, v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, (str, os.PathLike)):
        return json.dumps(os.fspath(v))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(key, x) for x in v) + "]"
    raise ValueError(f"config key {key!r}: expected a bool, number, string or list, got {v!r}")


def _flatten(d: Mapping, prefix: str = "") -> list[tuple[str, Any]]:
    out = []
    for k, v in d.items():
        if not isinstance(k, str):
            raise ValueError(f"config key {k!r}: expected a string")
        key = prefix + k
        if isinstance(v, Mapping):
            out += _flatten(v, key + ".")
        else:
            out.append((key, v))
    return out


def train(
    config: Mapping | str | os.PathLike | None = None,
    out: str | os.PathLike | None = None,
    *,
    resume: bool = False,
    quiet: bool = False,
    **overrides: Any,
) -> Policy:
    """Runs `dgn train` and returns the trained `Policy`.

    `config` is a TOML file (``dgn train --config``), or a dict: its ``task``, ``algo`` and
    ``preset`` pick the shipped config (``configs/<task>_<algo>[_cpu].toml``; defaults lift, dgn,
    cpu) and every other key, nested (``{"td3": {"tau": 0.005}}``) or dotted
    (``{"td3.tau": 0.005}``), overrides a field as ``--set`` does. Keyword arguments override
    too. `out` is the run directory. Progress and evaluations go to stderr; unknown keys and
    bad values raise ValueError with the command line's message.
    """
    if out is None:
        raise ValueError("out: expected the run directory to write")
    out = os.fspath(out)
    file = None
    items: list[tuple[str, Any]] = []
    if isinstance(config, Mapping):
        items = _flatten(config)
    elif isinstance(config, (str, os.PathLike)):
        file = os.fspath(config)
        if not os.path.isfile(file):
            raise FileNotFoundError(f"{file}: no such config file")
    elif config is not None:
        raise ValueError(f"config: expected a dict or a TOML file's path, got {config!r}")
    items += _flatten(overrides)
    chosen = {k: None for k in _CHOOSERS}
    sets = []
    for k, v in items:
        if k in _CHOOSERS and file is None:
            if not isinstance(v, str):
                raise ValueError(f"config key {k!r}: expected a string, got {v!r}")
            chosen[k] = v
        else:
            sets.append((k, _toml(k, v)))
    if resume and (file is not None or any(chosen.values())):
        raise ValueError("resume=True continues the run in `out` with its own config.toml")
    curve = _core.train(
        out, file, chosen["task"], chosen["algo"], chosen["preset"], sets, resume, quiet
    )
    print(curve, end="", file=sys.stderr)
    return Policy.load(out)
