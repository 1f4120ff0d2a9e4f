"""The repository's generator scripts still reproduce what is committed."""
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_baseline_config_generator_reproduces_the_committed_configs(tmp_path):
    # The script writes next to itself (../configs), so it runs on a copy.
    shutil.copytree(ROOT / "tools", tmp_path / "tools")
    shutil.copytree(ROOT / "configs", tmp_path / "configs")
    subprocess.run([sys.executable, str(tmp_path / "tools" / "gen_baseline_configs.py")], check=True)
    changed = [
        str(p.relative_to(tmp_path))
        for p in sorted((tmp_path / "configs").rglob("*.toml"))
        if p.read_bytes() != (ROOT / p.relative_to(tmp_path)).read_bytes()
    ]
    assert changed == [], f"tools/gen_baseline_configs.py no longer writes these as committed: {changed}"
