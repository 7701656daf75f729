# Helpers shared by the rules: result paths, canonical config sections, code inputs.
import json
import os
import shlex
import sys
from pathlib import Path

import yaml
from snakemake.exceptions import WorkflowError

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
# restart checkpoints of the long runs: outside the directory() outputs, which snakemake
# removes when a job fails, so that a rerun resumes an interrupted run (mps.checkpoint)
CHECKPOINTS = "results/checkpoints"


def canonical(name, *keys):
    """One config section (or a subsection, by keys) as canonical JSON (sorted keys): the only
    params of its rules."""
    section = config[name]
    for key in keys:
        section = section[key]
    return json.dumps(section, sort_keys=True, separators=(",", ":"))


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
OWN_MODULES = ("analysis.py", "variants.py", "studies.py", "animation.py", "export.py")
ENGINE_CODE = _package_files(["**/*.py", "schemas/*.yaml"], exclude=OWN_MODULES)
ANALYSIS_CODE = _package_files(["__init__.py", "store.py", "analysis.py"])
VARIANTS_CODE = [*ENGINE_CODE, *_package_files(["variants.py"])]
COMPARE_CODE = _package_files(["__init__.py", "store.py", "analysis.py", "variants.py"])


# The studies (workflow/rules/speed_accuracy.smk, stability.smk): their run jobs do not import
# mps/studies.py, so an edit to it reruns only the tables and charts.
STUDY_ENGINE_CODE = ENGINE_CODE  # mps/studies.py is not engine code (OWN_MODULES)
STUDIES_CODE = _package_files(["__init__.py", "store.py", "analysis.py", "studies.py"])
SCHEMES = ("paper", "stabilized")  # mps.schemes
NUMBER = r"[0-9.]+(e[-+]?[0-9]+)?"  # a number as study_number writes it into a path


def study_number(value):
    """A number as it appears in a study path (wildcard): 0.004, 1e-08."""
    return f"{float(value):g}"


def yaml_value(value):
    """A `--set` value the engine reads back as the same YAML value (floats keep a dot: 1.0e-08)."""
    if isinstance(value, float):
        text = repr(value)
        mantissa, e, exponent = text.partition("e")
        return text if "." in mantissa or not e else f"{mantissa}.0e{exponent}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(yaml_value(v) for v in value) + "]"
    return json.dumps(value)


def study_sets(overrides):
    """`--set key=value` arguments of a study run (sorted keys)."""
    return " ".join(
        f"--set {shlex.quote(f'{k}={yaml_value(v)}')}"
        for k, v in sorted(overrides.items())
    )


def compare_outputs():
    return [
        "results/figures/gauges.png",
        *[f"results/figures/snapshots_{run}.png" for run in RUNS],
        "results/tables/gauges.csv",
        "results/tables/paper_findings.md",
    ]


# --- target speed_accuracy (workflow/rules/speed_accuracy.smk)
SA_CASES = ("dam_break", "landslide")
SA_RUN_DIR = "results/speed_accuracy/{case}/{scheme}/d0_{d0}_rtol_{rtol}"


def sa_points(case):
    """The points of a case: its grid (schemes x d0 x rtol) then its extra points, unique."""
    section = config["speed_accuracy"][case]
    grid = section["grid"]
    points = [
        {"scheme": s, "d0": d, "rtol": r}
        for s in grid["schemes"]
        for d in grid["d0"]
        for r in grid["rtol"]
    ]
    points += section.get("points", [])
    unique = {}
    for p in points:
        key = (p["scheme"], study_number(p["d0"]), study_number(p["rtol"]))
        unique.setdefault(key, dict(zip(("scheme", "d0", "rtol"), key)))
    return list(unique.values())


def sa_run_dirs(case):
    return [SA_RUN_DIR.format(case=case, **p) for p in sa_points(case)]


def sa_sets(wildcards):
    run = config["speed_accuracy"][wildcards.case]["run"]
    return study_sets(
        {
            **run.get("set", {}),
            "d0": float(wildcards.d0),
            "scheme": wildcards.scheme,
            "solver.rtol": float(wildcards.rtol),
        }
    )


def speed_accuracy_outputs():
    return [
        f"results/{kind}/speed_accuracy_{case}.{ext}"
        for case in SA_CASES
        for kind, ext in (("figures", "png"), ("tables", "csv"))
    ]


# --- target stability (workflow/rules/stability.smk)
ST_CASES = ("hydrostatic", "dam_break")
ST_RUN_DIR = "results/stability/{case}/{scheme}/alpha_{alpha}_beta_{beta}"


def st_points():
    s = config["stability"]
    return [
        {"scheme": scheme, "alpha": study_number(a), "beta": study_number(b)}
        for scheme in s["schemes"]
        for a in s["alpha_dt"]
        for b in s["beta"]
    ]


def st_run_dirs(case):
    return [ST_RUN_DIR.format(case=case, **p) for p in st_points()]


def st_snapshot_times(case):
    """Snapshots every snapshot_interval_s from 0 to t_end (the case's set, else its scene)."""
    c = config["stability"]["cases"][case]
    step = c.get("snapshot_interval_s")
    if step is None:
        return None
    t_end = c.get("set", {}).get("t_end")
    if t_end is None:
        t_end = yaml.safe_load(Path(c["scene"]).read_text())["t_end"]
    n = int(t_end / step + 1e-9)
    return [round(k * step, 9) for k in range(n + 1)]


def st_sets(wildcards):
    c = config["stability"]["cases"][wildcards.case]
    sets = {
        **c.get("set", {}),
        "scheme": wildcards.scheme,
        "time.alpha_dt": float(wildcards.alpha),
        "free_surface.beta": float(wildcards.beta),
        "time.dt_max_s": float(config["stability"]["dt_max_s"]),
    }
    times = st_snapshot_times(wildcards.case)
    if times is not None:
        sets["output.snapshot_times_s"] = times
    return study_sets(sets)


def stability_outputs():
    return [
        *[f"results/figures/stability_{case}.png" for case in ST_CASES],
        *[f"results/tables/stability_{case}.csv" for case in ST_CASES],
        "results/tables/stability.md",
    ]


# --- target sensitivity (workflow/rules/sensitivity.smk): the landslide for several rho_s
SENS_RUN_DIR = "results/sensitivity/rho_s_{rho}/run"
# the scene key the sensitivity runs override
SOLID_DENSITY = "physics.solid.density_kg_m3"


def base_solid_density():
    """rho_s of the main multiphase run (its `set`, else its scene file), or None if neither says."""
    overrides = config["multiphase"]["set"]
    if SOLID_DENSITY in overrides:
        return float(overrides[SOLID_DENSITY])
    scene = yaml.safe_load(Path(config["multiphase"]["scene"]).read_text())
    value = scene.get("physics", {}).get("solid", {}).get("density_kg_m3")
    return None if value is None else float(value)


def sens_points():
    return [study_number(rho) for rho in config["sensitivity"]["rho_s_kg_m3"]]


def sens_run_dir(rho):
    """The run of one rho_s: the main multiphase run where rho_s is its own (no second run)."""
    base = base_solid_density()
    if base is not None and float(rho) == base:
        return MULTI_DIR
    return SENS_RUN_DIR.format(rho=study_number(rho))


def sens_sets(wildcards):
    """The main run's overrides with rho_s replaced (`--set` arguments, as run_multiphase builds them)."""
    return scene_sets(
        {**config["multiphase"]["set"], SOLID_DENSITY: float(wildcards.rho)}
    )


def sensitivity_outputs():
    return [
        "results/figures/sensitivity_rho_s.png",
        "results/tables/sensitivity_rho_s.csv",
    ]


# --- target animations (workflow/rules/animations.smk): one video per run
ANIMATION_CODE = _package_files(
    ["__init__.py", "store.py", "animation.py", "variants.py"]
)


def animation_ext():
    """mp4, or gif where no encoder is installed (animations.format: auto); checked at parse time."""
    if workflow.basedir not in sys.path:  # import mps of this checkout, as the jobs do
        sys.path.insert(0, workflow.basedir)
    from mps.animation import resolve_format

    try:
        return resolve_format(config["animations"]["format"])
    except ValueError as err:
        raise WorkflowError(str(err)) from None


def animation_runs():
    """Run name -> run directory: the three pipeline runs and every sensitivity run."""
    runs = {"multiphase": MULTI_DIR}
    runs.update({v: SINGLE_DIR.format(variant=v) for v in VARIANTS})
    for rho in sens_points():
        runs.setdefault(f"sensitivity_rho_s_{rho}", sens_run_dir(rho))
    return runs


def animation_inputs(wildcards):
    inputs = {"run": animation_runs()[wildcards.run], "code": ANIMATION_CODE}
    if wildcards.run in VARIANTS:  # the setup marks the frozen bed (source 3)
        inputs["setup"] = SETUP_DIR.format(variant=wildcards.run)
    return inputs


def animation_outputs():
    return [f"results/animations/{run}.{animation_ext()}" for run in RUNS]
