# Bad input stops the workflow at DAG build, before any job runs, with one line naming the key,
# the value and what is allowed (exit 1). First the numbers handed over by --config are read
# back from the strings snakemake makes of them (workflow/lib/config_args.py); then the config
# is checked against workflow/schemas/config.schema.yaml (then snakemake's `validate`, which
# fills the defaults); then check_config_scenes(), called once the helpers of common.smk
# exist, resolves every scene a run job would get with exactly the `--set` items of its job
# (mps.scene.load_scene: keys, ranges, d0 against the tank, gauges and regions inside it,
# snapshot times within t_end) and checks the stages that read a run's output against its
# resolved scene (extract.time_s a snapshot time, extract.gauge_m one of its gauges, the
# scene facts the tables read: two gauges to compare, the dam break's liquid column, the
# hydrostatic tank's still water; every ensemble member's scene, with the stages after it on
# member 0's; every convergence point's scene and its scheme). About 1 s for the whole config.
# Functions only: the rules are in the other files of workflow/rules.
import sys
import types
from pathlib import Path

import jsonschema
import yaml
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

# the mps package of this checkout (also a temporary copy), the workflow's own modules
sys.path.insert(0, workflow.basedir)
sys.path.insert(0, str(Path(workflow.basedir, "workflow", "lib")))
from config_args import read_numbers, string_note  # noqa: E402
from mps.scene import (
    SceneError,
    apply_overrides,
    format_error,
    load_scene,
    validate_scene,
)  # noqa: E402

CONFIG_SCHEMA = "workflow/schemas/config.schema.yaml"


# the strings of --config that spell no number (read_numbers has replaced the others)
CONFIG_STRINGS = read_numbers(config, workflow.config_settings.config)


def _stop(message):
    print(f"bad config: {string_note(str(message), CONFIG_STRINGS)}", file=sys.stderr)
    sys.exit(1)


def check_config_schema(cfg):
    schema = yaml.safe_load(Path(workflow.basedir, CONFIG_SCHEMA).read_text())
    errors = sorted(
        jsonschema.Draft202012Validator(schema).iter_errors(cfg),
        key=lambda e: [str(p) for p in e.absolute_path],
    )
    if errors:
        _stop(format_error(errors[0], "config"))
    validate(
        cfg, str(Path(workflow.basedir, CONFIG_SCHEMA))
    )  # fills the defaults of the schema into config


def _resolve(where, scene, sets):
    """The scene a job gets (its KEY=VALUE `--set` items applied), or the error naming `where`."""
    try:
        return resolved_scene(scene, sets)
    except SceneError as err:
        raise WorkflowError(f"config {where} (scene {scene}): {err}") from None


def _among(where, values, allowed, what):
    for v in values:
        if not any(abs(v - a) <= 1e-6 for a in allowed):
            raise WorkflowError(f"config {where} = {v}: not {what} ({sorted(allowed)})")


def check_config_scenes():
    try:
        _check_config_scenes()
    except WorkflowError as err:
        _stop(err)


def _check_config_scenes():
    multi = _resolve(
        "multiphase.set",
        config["multiphase"]["scene"],
        scene_sets(config["multiphase"]["set"]),
    )
    _check_chain(multi, "")
    for case in SA_CASES:
        run = config["speed_accuracy"][case]["run"]
        for p in sa_points(case):
            w = types.SimpleNamespace(case=case, **p)
            where = f"speed_accuracy.{case} point scheme={p['scheme']} d0={p['d0']} rtol={p['rtol']}"
            _resolve(where, run["scene"], sa_sets(w))
    column_width(sa_scene("dam_break"), "speed_accuracy.dam_break.run")
    for case in ST_CASES:
        for p in st_points(case):
            w = types.SimpleNamespace(case=case, **p)
            where = f"stability.cases.{case} point scheme={p['scheme']} alpha_dt={p['alpha']} beta={p['beta']}"
            _resolve(where, config["stability"]["cases"][case]["scene"], st_sets(w))
    still_water_level(st_scene("hydrostatic"), "stability.cases.hydrostatic")
    column_width(st_scene("dam_break"), "stability.cases.dam_break")
    _check_ensemble()
    _check_convergence()


def _check_chain(multi, members):
    """The stages after a multiphase run, checked against its resolved scene ``multi``
    (``members``: "" for the main chain, else the ensemble members it stands for)."""
    of = f" (ensemble members {members})" if members else ""
    # the single-phase scenes: the multiphase scene without its solid, then single.set (their
    # water column comes from the extract stage and is checked by setup_single)
    liquid = {**multi, "fluid": [r for r in multi["fluid"] if r["phase"] != "solid"]}
    try:
        single = validate_scene(
            apply_overrides(liquid, scene_sets(config["single"]["set"]))
        )
    except SceneError as err:
        raise WorkflowError(
            f"config single.set (on the multiphase scene without its solid{of}): {err}"
        ) from None
    ex = config["extract"]
    _among(
        "extract.time_s",
        [ex["time_s"]],
        multi["output"]["snapshot_times_s"],
        f"a snapshot time of the multiphase scene{of} (output.snapshot_times_s)",
    )
    _among(
        "extract.gauge_m",
        [ex["gauge_m"]],
        multi["gauges"]["x_m"],
        f"a gauge of the multiphase scene{of} (gauges.x_m)",
    )
    # compare (paper Fig. 5): the two gauges of the multiphase scene, the travel time from
    # the first to the second; the single-phase runs must record the same gauges
    gauges = scene_gauges(multi)
    if len(gauges) != 2:
        raise WorkflowError(
            f"multiphase scene {config['multiphase']['scene']}{of}: gauges.x_m = {gauges}: compare "
            "needs exactly two gauges (paper Fig. 5: the travel time from the first to the second)"
        )
    if scene_gauges(single) != gauges:
        raise WorkflowError(
            f"config single.set{of}: the single-phase scene's gauges.x_m = {scene_gauges(single)}: "
            f"compare needs the gauges of the multiphase scene ({gauges})"
        )


def _check_ensemble():
    """Every member's multiphase scene (multiphase.set, ensemble.set, then start.jitter_d0 and
    start.seed = k), and the stages after it on member 0's (the members differ in the seed only).
    """
    members = ens_members()
    for k in members:
        where = f"ensemble member {k} (multiphase.set + ensemble.set + start.jitter_d0, start.seed = {k})"
        scene = _resolve(where, config["multiphase"]["scene"], ens_multi_sets(k))
        if k == 0:
            _check_chain(scene, f"0 .. {members[-1]}")


def _check_convergence():
    """convergence.schemes among the schemes of mps.schemes (and of the run jobs' wildcard), and
    the scene of every point as speed_accuracy_run resolves it."""
    from mps.schemes import SCHEMES as KNOWN

    c = config["convergence"]
    for s in c["schemes"]:
        if s not in KNOWN or s not in SCHEMES:
            raise WorkflowError(
                f"config convergence.schemes: {s!r} is not a scheme of mps.schemes "
                f"({sorted(set(KNOWN) & set(SCHEMES))})"
            )
    run = config["speed_accuracy"]["landslide"]["run"]
    for p in conv_points():
        w = types.SimpleNamespace(case="landslide", **p)
        where = f"convergence point scheme={p['scheme']} d0={p['d0']} rtol={p['rtol']} (speed_accuracy.landslide.run)"
        _resolve(where, run["scene"], sa_sets(w))
    if c["members"] > 1:  # a member's scene: its point's with the perturbation
        p = conv_member_points()[0]
        w = types.SimpleNamespace(**p)
        where = (
            f"convergence member {p['member']} of scheme={p['scheme']} d0={p['d0']} "
            f"(speed_accuracy.landslide.run, ensemble.perturbation_d0)"
        )
        _resolve(where, run["scene"], conv_member_sets(w))


check_config_schema(config)
