"""Code style is part of CI: ruff (pyproject [tool.ruff]) and snakefmt on the workflow."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent


def test_ruff_clean():
    r = subprocess.run([str(BIN / "ruff"), "check", "mps", "tests", "workflow", "benchmarks"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


def test_snakefmt_clean():
    r = subprocess.run([str(BIN / "snakefmt"), "--check", "Snakefile", "workflow"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


def test_conda_env_lists_the_package_dependencies():
    """workflow/envs/mps.yaml (--use-conda) carries every runtime dependency of pyproject.toml
    and of its `pipeline` extra's animation encoder, with the same lower bounds."""
    import tomllib

    import yaml

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = list(project["dependencies"]) + [d for d in project["optional-dependencies"]["pipeline"]
                                               if d.startswith("imageio-ffmpeg")]
    env = yaml.safe_load((ROOT / "workflow" / "envs" / "mps.yaml").read_text())
    listed = {str(d).replace(" ", "") for d in env["dependencies"]}
    missing = [d for d in wanted if d.replace(" ", "") not in listed]
    assert not missing, f"workflow/envs/mps.yaml lacks {missing}"
