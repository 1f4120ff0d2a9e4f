import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "fixtures"


def dgn_bin() -> Path:
    """The `dgn` command line these tests compare against (`cargo build --release --bin dgn`)."""
    path = Path(os.environ.get("DGN_BIN", ROOT / "target" / "release" / "dgn"))
    if not path.is_file():
        pytest.fail(f"{path}: no dgn binary; build it with `cargo build --release --bin dgn` or set DGN_BIN")
    return path


def dgn(*args, cwd=ROOT) -> subprocess.CompletedProcess:
    r = subprocess.run([str(dgn_bin()), *map(str, args)], cwd=cwd, capture_output=True, text=True)
    assert r.returncode == 0, f"dgn {' '.join(map(str, args))} failed:\n{r.stderr}"
    return r
