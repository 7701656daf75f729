# Helpers shared by the rules: result paths, canonical config sections, code inputs.
import json
import os
import shlex
import sys
from pathlib import Path

import yaml

# Jobs run with the interpreter that runs snakemake (the project .venv) and import the mps
# package of this checkout (also when the checkout is a temporary copy, as in the tests).
os.environ.update(
    PATH=os.pathsep.join(
        [str(Path(sys.executable).parent), os.environ.get("PATH", "")]
    ),
    PYTHONPATH=os.pathsep.join(
        p for p in (workflow.basedir, os.environ.get("PYTHONPATH", "")) if p
    ),
)

VARIANTS = ("flat", "bed")  # SPEC section 3 (mps.variants.VARIANTS)
RUNS = ("multiphase", *VARIANTS)

# every store sits one level down inside a directory() output, away from the
# .snakemake_timestamp file snakemake writes into directory outputs
MULTI_DIR = "results/multiphase/run"
EXTRACT_DIR = "results/extract"
SETUP_DIR = "results/single/{variant}/setup"
SINGLE_DIR = "results/single/{variant}/run"
LOGS = "results/logs"


def canonical(name):
    """One config section as canonical JSON (sorted keys): the only params of its rules."""
    return json.dumps(config[name], sort_keys=True, separators=(",", ":"))


def scene_sets(overrides):
    """`--set key=value` arguments of `python -m mps run` (values as JSON, sorted keys)."""
    return " ".join(
        f"--set {shlex.quote(f'{k}={json.dumps(v)}')}"
        for k, v in sorted(overrides.items())
    )


def _package_files(patterns, exclude=()):
    base = Path(workflow.basedir)
    found = set()
    for pattern in patterns:
        found.update(p for p in (base / "mps").glob(pattern) if p.name not in exclude)
    return sorted(os.path.relpath(p) for p in found)


# Code behind `python -m mps` is invisible to snakemake's code trigger: the package files a
# stage uses are listed as its inputs (snakemake checksums them, so only a content change
# reruns). The pipeline's own modules are kept apart so that an edit to them reruns only the
# stages that import them.
OWN_MODULES = ("analysis.py", "variants.py")
ENGINE_CODE = _package_files(["**/*.py", "schemas/*.yaml"], exclude=OWN_MODULES)
ANALYSIS_CODE = _package_files(["__init__.py", "store.py", "analysis.py"])
VARIANTS_CODE = [*ENGINE_CODE, *_package_files(["variants.py"])]
COMPARE_CODE = _package_files(["__init__.py", "store.py", "analysis.py", "variants.py"])


def compare_outputs():
    return [
        "results/figures/gauges.png",
        *[f"results/figures/snapshots_{run}.png" for run in RUNS],
        "results/tables/gauges.csv",
        "results/tables/paper_findings.md",
    ]
