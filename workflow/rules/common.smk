# Helpers shared by the rules: result paths, config sections as params, code fingerprints,
# the `--set` items of the runs and the facts the rules read from the scenes.
import functools
import json
import os
import sys
import types
from pathlib import Path

import yaml
from snakemake.exceptions import WorkflowError

# the workflow's own modules, the mps package of this checkout (also a temporary copy)
sys.path.insert(0, str(Path(workflow.basedir, "workflow", "lib")))
sys.path.insert(0, workflow.basedir)
from fingerprint import fingerprint  # noqa: E402  (workflow/lib/fingerprint.py)
from mps.scene import SceneError, load_scene  # noqa: E402
from mps.schemes import SCHEMES as ENGINE_SCHEMES  # noqa: E402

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

VARIANTS = ("flat", "bed")  # docs/model.md §7 (mps.variants.VARIANTS)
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
# the diagnosis store of a main run that blew up (engine exit 3), kept in a log directory of the
# job: snakemake removes the outputs of a failed job, not its logs (workflow/scripts/run_scene.py)
FAILED = f"{LOGS}/failed"


def section(name, *keys):
    """One config section (or a subsection, by keys) as plain values with sorted keys: the params
    of its rules (snakemake reruns a job whose recorded params differ; the sorting keeps a
    reordering of keys in a config file from counting as a change)."""
    value = config[name]
    for key in keys:
        value = value[key]
    return _sorted(value)


def _sorted(value):
    if isinstance(value, dict):
        return {k: _sorted(value[k]) for k in sorted(value)}
    if isinstance(value, (list, tuple)):
        return [_sorted(v) for v in value]
    return value


def scene_sets(overrides):
    """The KEY=VALUE items of the `--set` arguments of a pipeline run (values as JSON, sorted keys)."""
    return [f"{k}={json.dumps(v)}" for k, v in sorted(overrides.items())]


# Code behind `python -m mps` is invisible to snakemake's code trigger: each rule carries, as
# the param `code`, a fingerprint of the package modules it uses (workflow/lib/fingerprint.py:
# the AST without docstrings, so a comment or docstring edit reruns nothing). The pipeline's
# own modules are kept apart so that an edit to them reruns only the stages that import them;
# every other module (any file of mps/, also one added later) counts as engine code.
PACKAGE = Path(workflow.basedir, "mps")
OWN_MODULES = (
    "analysis",
    "variants",
    "studies",
    "animation",
    "export",
    "ensemble",
    "convergence",
)
ALL_FILES = ("**/*.py", "**/*.yaml")


def modules(*names):
    """Globs of modules given by name: the module file or the package of that name."""
    return [g for n in names for g in (f"{n}.py", f"{n}/**/*.py")]


ENGINE_CODE = fingerprint(PACKAGE, ALL_FILES, exclude=OWN_MODULES)
ANALYSIS_CODE = fingerprint(PACKAGE, modules("__init__", "store", "analysis"))
# setup_single builds particles (engine code) and the variants
VARIANTS_CODE = fingerprint(
    PACKAGE, ALL_FILES, exclude=[m for m in OWN_MODULES if m != "variants"]
)
COMPARE_CODE = fingerprint(
    PACKAGE, modules("__init__", "store", "analysis", "variants")
)


# The studies (workflow/rules/speed_accuracy.smk, stability.smk): their run jobs do not import
# mps/studies.py, so an edit to it reruns only the tables and charts.
STUDY_ENGINE_CODE = ENGINE_CODE  # mps/studies.py is not engine code (OWN_MODULES)
STUDIES_CODE = fingerprint(PACKAGE, modules("__init__", "store", "analysis", "studies"))
SCHEMES = tuple(ENGINE_SCHEMES)  # the study runs take every scheme of mps.schemes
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
    """The KEY=VALUE items of the `--set` arguments of a study run (sorted keys)."""
    return [f"{k}={yaml_value(v)}" for k, v in sorted(overrides.items())]


# --- facts of the scenes, read from the scenes (resolved with a rule's `--set` items as
# mps.scene.load_scene resolves them for the engine), not repeated in the config
@functools.lru_cache(maxsize=None)
def _resolved(scene, sets):
    return load_scene(scene, list(sets))


def resolved_scene(scene, sets=()):
    """The scene file `scene` with the KEY=VALUE items `sets` applied and validated (SceneError
    if bad; check_config_scenes of validate.smk resolves every run's scene before any rule).
    """
    return _resolved(scene, tuple(sets))


def scene_gauges(scene):
    """The gauge positions of a resolved scene (gauges.x_m)."""
    return [float(x) for x in scene["gauges"]["x_m"]]


def _liquid_regions(scene, shape, where):
    liquid = [r for r in scene["fluid"] if r["phase"] == "liquid"]
    if len(liquid) != 1 or shape not in liquid[0]:
        raise WorkflowError(
            f"{where}: the scene {scene['name']} must hold one liquid region, a {shape} "
            f"(fluid = {liquid})"
        )
    return liquid[0][shape]


def column_width(scene, where):
    """L of a dam break (Martin & Moyce): the width of the scene's one liquid rectangle."""
    x0, x1 = _liquid_regions(scene, "rectangle", where)["x_m"]
    return x1 - x0


def still_water_level(scene, where):
    """The still water level of a tank at rest: the scene's one liquid region below_level."""
    return float(_liquid_regions(scene, "below_level", where)["level_m"])


def multiphase_scene():
    """The resolved scene of the main multiphase run."""
    return resolved_scene(
        config["multiphase"]["scene"], scene_sets(config["multiphase"]["set"])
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
    cfg = config["speed_accuracy"][case]
    grid = cfg["grid"]
    points = [
        {"scheme": s, "d0": d, "rtol": r}
        for s in grid["schemes"]
        for d in grid["d0"]
        for r in grid["rtol"]
    ]
    points += cfg.get("points", [])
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


def sa_scene(case):
    """The resolved scene of a speed_accuracy case, at its first point (the points differ in
    scheme, d0 and rtol only)."""
    point = types.SimpleNamespace(case=case, **sa_points(case)[0])
    return resolved_scene(
        config["speed_accuracy"][case]["run"]["scene"], sa_sets(point)
    )


def speed_accuracy_outputs():
    return [
        f"results/{kind}/speed_accuracy_{case}.{ext}"
        for case in SA_CASES
        for kind, ext in (("figures", "png"), ("tables", "csv"))
    ]


# --- target stability (workflow/rules/stability.smk)
# the cases the summary knows how to measure, in table order; landslide is optional
ST_KNOWN_CASES = ("hydrostatic", "dam_break", "landslide")
ST_CASES = tuple(c for c in ST_KNOWN_CASES if c in config["stability"]["cases"])
ST_RUN_DIR = "results/stability/{case}/{scheme}/alpha_{alpha}_beta_{beta}"


def st_betas(case):
    """The case's own beta list where it has one, else stability.beta."""
    return config["stability"]["cases"][case].get("beta", config["stability"]["beta"])


def st_points(case):
    s = config["stability"]
    return [
        {"scheme": scheme, "alpha": study_number(a), "beta": study_number(b)}
        for scheme in s["schemes"]
        for a in s["alpha_dt"]
        for b in st_betas(case)
    ]


def st_run_dirs(case):
    return [ST_RUN_DIR.format(case=case, **p) for p in st_points(case)]


def st_summary_inputs(wildcards):
    return {
        **{case: st_run_dirs(case) for case in ST_CASES},
        "reference": "reference/martin_moyce_1952_n2.csv",
    }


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


def st_scene(case):
    """The resolved scene of a stability case, at its first point (the points differ in scheme,
    alpha_dt and beta only)."""
    point = types.SimpleNamespace(case=case, **st_points(case)[0])
    return resolved_scene(config["stability"]["cases"][case]["scene"], st_sets(point))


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
    """The main run's overrides with rho_s replaced (`--set` items, as run_multiphase builds them)."""
    return scene_sets(
        {**config["multiphase"]["set"], SOLID_DENSITY: float(wildcards.rho)}
    )


def sensitivity_outputs():
    return [
        "results/figures/sensitivity_rho_s.png",
        "results/tables/sensitivity_rho_s.csv",
    ]


# --- target animations (workflow/rules/animations.smk): one video per run
ANIMATION_CODE = fingerprint(
    PACKAGE, modules("__init__", "store", "animation", "variants")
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
    inputs = {"run": animation_runs()[wildcards.run]}
    if wildcards.run in VARIANTS:  # the setup marks the frozen bed (source 3)
        inputs["setup"] = SETUP_DIR.format(variant=wildcards.run)
    return inputs


def animation_outputs():
    return [f"results/animations/{run}.{animation_ext()}" for run in RUNS]


# --- target ensemble (workflow/rules/ensemble.smk): N members of the main chain, each started
# from the multiphase scene's particles moved by a seeded jitter far below d0 (scene key start)
ENS_MEMBER = "results/ensemble/member_{member}"
ENS_MULTI_DIR = f"{ENS_MEMBER}/multiphase/run"
ENS_EXTRACT_DIR = f"{ENS_MEMBER}/extract"
ENS_SETUP_DIR = f"{ENS_MEMBER}/single/{{variant}}/setup"
ENS_SINGLE_DIR = f"{ENS_MEMBER}/single/{{variant}}/run"
ENS_LOGS = f"{LOGS}/ensemble/member_{{member}}"
ENS_CHECKPOINTS = f"{CHECKPOINTS}/ensemble/member_{{member}}"
ENSEMBLE_CODE = fingerprint(
    PACKAGE, modules("__init__", "store", "analysis", "ensemble")
)
CONVERGENCE_CODE = fingerprint(
    PACKAGE, modules("__init__", "store", "analysis", "ensemble", "convergence")
)


def ens_members():
    """The members 0 .. N-1 (ensemble.members); member k runs with start.seed = k."""
    return list(range(config["ensemble"]["members"]))


def ens_multi_sets(member):
    """The `--set` items of member k's multiphase run: multiphase.set, then ensemble.set, then
    the perturbation (start.jitter_d0 = ensemble.perturbation_d0, start.seed = k), last so
    that it wins."""
    ens = config["ensemble"]
    return scene_sets({**config["multiphase"]["set"], **ens["set"]}) + study_sets(
        {"start.jitter_d0": float(ens["perturbation_d0"]), "start.seed": int(member)}
    )


def ens_scene(member=0):
    """The resolved scene of one member's multiphase run."""
    return resolved_scene(config["multiphase"]["scene"], ens_multi_sets(member))


def ens_inputs(template, **wildcards):
    return expand(template, member=ens_members(), **wildcards)


def ensemble_outputs():
    return [
        "results/figures/ensemble_gauges.png",
        "results/tables/ensemble_crests.csv",
        "results/tables/ensemble_crests.md",
        "results/tables/ensemble_members.csv",
        "results/tables/ensemble_findings.md",
    ]


# --- target convergence (workflow/rules/convergence.smk): the landslide at every
# convergence.d0 for each scheme of convergence.schemes, through the run jobs (and paths) of
# speed_accuracy's landslide case, so that a point both targets name is one run
def conv_points():
    """(scheme, d0, rtol) of every point as the study paths write them, coarse to fine per scheme."""
    c = config["convergence"]
    return [
        {"scheme": s, "d0": study_number(d), "rtol": study_number(c["rtol"])}
        for s in c["schemes"]
        for d in sorted(c["d0"], reverse=True)
    ]


def conv_run_dirs():
    return [SA_RUN_DIR.format(case="landslide", **p) for p in conv_points()]


# convergence.members samples per point: the point's run (speed_accuracy's) and members 1 .. N-1,
# its scene started from the particles moved as the ensemble's members are (start.jitter_d0 =
# ensemble.perturbation_d0, start.seed = k)
CONV_MEMBER_DIR = (
    "results/convergence/landslide/{scheme}/d0_{d0}_rtol_{rtol}/member_{member}"
)


def conv_member_points():
    """(scheme, d0, rtol, member) of every perturbed member, point by point as conv_points."""
    n = config["convergence"]["members"]
    return [{**p, "member": k} for p in conv_points() for k in range(1, n)]


def conv_member_sets(wildcards):
    """The `--set` items of a member: its point's (sa_sets), then the perturbation, last so that it wins."""
    point = types.SimpleNamespace(
        case="landslide", scheme=wildcards.scheme, d0=wildcards.d0, rtol=wildcards.rtol
    )
    perturbation = {
        "start.jitter_d0": float(config["ensemble"]["perturbation_d0"]),
        "start.seed": int(wildcards.member),
    }
    return sa_sets(point) + study_sets(perturbation)


def conv_inputs(wildcards):
    return {
        "runs": conv_run_dirs(),
        "members": [CONV_MEMBER_DIR.format(**m) for m in conv_member_points()],
    }


def convergence_outputs():
    return [
        "results/figures/convergence.png",
        "results/tables/convergence.csv",
        "results/tables/convergence.md",
    ]


# --- target readings (workflow/rules/readings.smk): the findings under each reading of the paper
READ_EXTRACT_DIR = "results/readings/{origin}/{height}/extract"
READ_SETUP_DIR = "results/readings/{origin}/{height}/{placement}/{variant}/setup"
READ_RUN_DIR = "results/readings/{origin}/{height}/{placement}/{variant}/run"
HEIGHTS = ("crest", "crest_to_trough")  # mps.analysis.HEIGHTS
PLACEMENTS = ("still_water", "still_water_toe")  # mps.variants.PLACEMENTS
READINGS_CODE = (
    ENSEMBLE_CODE  # readings.py: mps.analysis, counted over members by mps.ensemble
)


def main_reading():
    """(origin, height, placement) of the main chain: the multiphase scene's gauge origin,
    extract.height and single.placement (absent: still_water)."""
    from mps.layouts import build_layout

    scene = multiphase_scene()
    origin = scene["gauges"].get("origin") or next(
        iter(build_layout(scene["layout"]).reference_points)
    )
    return (
        origin,
        config["extract"]["height"],
        config["single"].get("placement", "still_water"),
    )


def readings():
    r = config["readings"]
    return [
        (o, h, p) for o in r["origins"] for h in r["heights"] for p in r["placements"]
    ]


# readings.members > 0: the readings are evaluated on ensemble members 0 .. M-1 (their
# multiphase runs are the ensemble's jobs), each member with its own extracts and single-phase
# runs; a member's own reading reuses its ensemble chain (results/ensemble/member_{k}/...)
ENS_READ = f"{ENS_MEMBER}/readings/{{origin}}/{{height}}"
ENS_READ_EXTRACT_DIR = f"{ENS_READ}/extract"
ENS_READ_SETUP_DIR = f"{ENS_READ}/{{placement}}/{{variant}}/setup"
ENS_READ_RUN_DIR = f"{ENS_READ}/{{placement}}/{{variant}}/run"


def read_members():
    """The run sets the readings are evaluated on: ensemble members 0 .. readings.members - 1,
    or [None] (the main chain alone) when readings.members is 0."""
    return list(range(config["readings"]["members"])) or [None]


def read_multi_dir(member=None):
    return MULTI_DIR if member is None else ENS_MULTI_DIR.format(member=member)


def read_extract_dir(origin, height, member=None):
    """The extract of one (origin, height): the chain's own (main or member) for its reading."""
    own = (origin, height) == main_reading()[:2]
    if member is None:
        return (
            EXTRACT_DIR
            if own
            else READ_EXTRACT_DIR.format(origin=origin, height=height)
        )
    if own:
        return ENS_EXTRACT_DIR.format(member=member)
    return ENS_READ_EXTRACT_DIR.format(member=member, origin=origin, height=height)


def read_dir(kind, origin, height, placement, variant, member=None):
    """The setup or run directory of one variant under one reading (the chain's own for its reading)."""
    setup = kind == "setup"
    if (origin, height, placement) == main_reading():
        if member is None:
            return (SETUP_DIR if setup else SINGLE_DIR).format(variant=variant)
        return (ENS_SETUP_DIR if setup else ENS_SINGLE_DIR).format(
            member=member, variant=variant
        )
    where = dict(origin=origin, height=height, placement=placement, variant=variant)
    if member is None:
        return (READ_SETUP_DIR if setup else READ_RUN_DIR).format(**where)
    pattern = ENS_READ_SETUP_DIR if setup else ENS_READ_RUN_DIR
    return pattern.format(member=member, **where)


def readings_inputs():
    """Member by member (read_members), reading by reading, variant by variant."""
    runs, members = readings(), read_members()
    return {
        "multiphase": [read_multi_dir(m) for m in members],
        "extracts": [read_extract_dir(o, h, m) for m in members for o, h, _ in runs],
        "setups": [
            read_dir("setup", *r, v, m) for m in members for r in runs for v in VARIANTS
        ],
        "runs": [
            read_dir("run", *r, v, m) for m in members for r in runs for v in VARIANTS
        ],
    }


def readings_outputs():
    return ["results/tables/readings.md", "results/tables/readings.csv"]


def check_readings():
    """readings.origins among the origins the multiphase run records (mps.probes.recorded_origins)."""
    from mps.layouts import build_layout
    from mps.probes import recorded_origins

    scene = multiphase_scene()
    if scene["gauges"]["rule"] == "volume":  # its flat-bed test needs the particles
        from mps.geometry import build_particles
        from mps.model import re_max_of_scene

        p, _, layout = build_particles(scene, re_max_of_scene(scene))
        xzk = (p.x, p.z, p.kind)
    else:
        layout, xzk = build_layout(scene["layout"]), (None, None, None)
    known = recorded_origins(
        layout.reference_points, layout.x_range, scene["gauges"], scene["d0"], *xzk
    ) or {main_reading()[0]: None}
    n, n_ens = config["readings"]["members"], config["ensemble"]["members"]
    if n > n_ens:
        _stop(
            f"config readings.members: {n} is more than ensemble.members ({n_ens}); the readings "
            f"are evaluated on ensemble members 0 .. readings.members - 1 (0: the main chain alone)"
        )
    for o in config["readings"]["origins"]:
        if o not in known:
            _stop(
                f"config readings.origins: {o!r} is not an origin the multiphase scene's gauges are "
                f"recorded from ({sorted(known)})"
            )
