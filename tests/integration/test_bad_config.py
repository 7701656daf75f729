"""Bad pipeline configs stop at DAG build, before any job: a corpus of configs through the
Snakefile's own checks (``snakemake -n`` on a temporary copy of the workflow): exit non-zero,
one line naming the key, no job run (the scene corpus: tests/unit/test_bad_input.py).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tests.conftest import REPO

SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")

# (name, config overrides merged over config/config.yaml, parts of the message)
BAD_CONFIGS = [
    ("unknown key", {"single": {"colour": "blue"}}, ["'single.colour'", "allowed keys"]),
    ("beta above 1", {"stability": {"beta": [0.9, 1.2]}}, ["stability.beta.1 = 1.2", "< 1"]),
    ("no threads", {"threads": {"multiphase": 0}}, ["threads.multiphase = 0", ">= 1"]),
    ("unknown scheme", {"speed_accuracy": {"landslide": {"points": [{"scheme": "fancy", "d0": 0.02, "rtol": 1e-8}]}}},
     ["speed_accuracy.landslide.points.0.scheme", "fancy", "paper"]),
    ("scene typo", {"multiphase": {"set": {"dd0": 0.02}}}, ["multiphase.set", "'dd0'", "did you mean 'd0'"]),
    ("t_end before snapshots", {"multiphase": {"set": {"t_end": 2.0}}},
     ["multiphase.set", "output.snapshot_times_s", "[2.5, 3.0]", "t_end = 2.0"]),
    ("d0 too coarse", {"speed_accuracy": {"dam_break": {"grid": {"d0": [0.05]}}}},
     ["speed_accuracy.dam_break", "d0 = 0.05", "too coarse"]),
    ("gauge outside", {"stability": {"cases": {"dam_break": {"scene": "config/scenes/dam_break.yaml",
                                                             "set": {"t_end": 0.4, "gauges.x_m": [0.3, 0.9]}}}}},
     ["stability.cases.dam_break", "gauges.x_m.1 = 0.9", "outside the tank"]),
    ("single beta", {"single": {"set": {"free_surface.beta": 1.5}}}, ["single.set", "free_surface.beta = 1.5", "< 1"]),
    ("extract time", {"extract": {"time_s": 1.75}}, ["extract.time_s = 1.75", "snapshot time"]),
    ("compare gauges", {"multiphase": {"set": {"gauges.x_m": [1.0, 2.0, 3.0]}}},
     ["gauges.x_m = [1.0, 2.0, 3.0]", "exactly two gauges"]),
    ("animation fps", {"animations": {"fps": "fast"}}, ["animations.fps", '"fast"', '"auto"']),
    ("animation speed", {"animations": {"speed": 0}}, ["animations.speed = 0", "> 0"]),
]


@pytest.fixture(scope="module")
def workflow_copy(tmp_path_factory):
    work = tmp_path_factory.mktemp("workflow")
    ignore = shutil.ignore_patterns("results", ".snakemake", "__pycache__", "*.pyc")
    for name in ("Snakefile", "workflow", "config", "mps", "reference"):
        src = REPO / name
        shutil.copytree(src, work / name, ignore=ignore) if src.is_dir() else shutil.copy2(src, work / name)
    return work


def _dry_run(work: Path, *configfiles: str) -> subprocess.CompletedProcess:
    args = [SNAKEMAKE, "-n", "speed_accuracy", "stability", "all"]
    if configfiles:
        args += ["--configfile", *configfiles]
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    return subprocess.run(args, cwd=work, env=env, capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("configfile", [None, "config/quick.yaml"])
def test_real_pipeline_configs_pass_the_checks(workflow_copy, configfile):
    res = _dry_run(workflow_copy, *([configfile] if configfile else []))
    assert res.returncode == 0, res.stdout + res.stderr


@pytest.mark.parametrize(("name", "change", "parts"), BAD_CONFIGS, ids=[c[0] for c in BAD_CONFIGS])
def test_bad_pipeline_config_stops_before_any_job(workflow_copy, name, change, parts):
    path = workflow_copy / "config" / "bad.yaml"
    path.write_text(yaml.safe_dump(change))
    res = _dry_run(workflow_copy, "config/bad.yaml")
    out = res.stdout + res.stderr
    assert res.returncode != 0, out
    assert "Traceback" not in out and "File \"" not in out, out
    lines = [ln for ln in res.stderr.splitlines() if ln.strip() and not ln.startswith("Config file")]
    assert len(lines) == 1 and lines[0].startswith("bad config: "), res.stderr
    for part in parts:
        assert part in lines[0], f"{part!r} not in {lines[0]!r}"
    assert not (workflow_copy / "results").exists()


def test_every_engine_scheme_is_a_study_and_convergence_scheme(workflow_copy):
    """The studies' and convergence's scheme lists take every scheme of mps.schemes (the
    config schema and the run jobs' wildcard): `enhanced` plans its own runs."""
    from mps.schemes import SCHEMES

    names = sorted(SCHEMES)
    assert "enhanced" in names
    path = workflow_copy / "config" / "schemes.yaml"
    path.write_text(yaml.safe_dump({"convergence": {"schemes": names},
                                    "stability": {"schemes": names}}))
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    res = subprocess.run([SNAKEMAKE, "-n", "convergence", "stability", "--configfile", "config/schemes.yaml"],
                         cwd=workflow_copy, env=env, capture_output=True, text=True, timeout=120)
    out = res.stdout + res.stderr
    assert res.returncode == 0, out
    for name in names:
        assert f"results/speed_accuracy/landslide/{name}/d0_0.01_rtol_1e-08" in out, name
        assert f"results/stability/hydrostatic/{name}/" in out, name


def _threads_of(out: str, rule: str) -> list[int]:
    """The threads of every job of ``rule`` in a `snakemake -n` listing (1 where none is printed)."""
    threads = []
    for block in out.split("\nrule ")[1:]:
        name, body = block.split(":", 1)
        if name == rule:
            body = body.split("\n\n", 1)[0]
            found = [ln.split(":", 1)[1] for ln in body.splitlines() if ln.strip().startswith("threads:")]
            threads.append(int(found[0]) if found else 1)
    return threads


@pytest.mark.parametrize(("threads", "expected"), [({}, 1), ({"threads": {"ensemble": 2}}, 2)])
def test_ensemble_members_run_with_threads_ensemble(workflow_copy, threads, expected):
    """A member's multiphase run takes threads.ensemble (default 1: two members side by side at
    -c2), not threads.multiphase (2); its single-phase runs keep threads.single."""
    path = workflow_copy / "config" / "threads.yaml"
    path.write_text(yaml.safe_dump(threads))
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    res = subprocess.run([SNAKEMAKE, "-n", "-c2", "ensemble", "--configfile", "config/threads.yaml"],
                         cwd=workflow_copy, env=env, capture_output=True, text=True, timeout=120)
    out = res.stdout + res.stderr
    assert res.returncode == 0, out
    assert _threads_of(out, "ensemble_run_multiphase") == [expected] * 8
    assert _threads_of(out, "ensemble_run_single") == [1] * 16
