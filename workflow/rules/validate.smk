# Bad input stops the workflow at DAG build, before any job runs, with one line naming the key,
# the value and what is allowed (exit 1). First the config against workflow/schemas/
# config.schema.yaml (then snakemake's `validate`, which fills the defaults); then, by
# check_config_scenes() once the helpers of common.smk exist, every scene a run job would get is resolved with exactly
# the `--set` arguments of its rule (mps.scene.load_scene: keys, ranges, d0 against the tank,
# gauges and regions inside it, snapshot times within t_end), and the stages that read a run's
# output are checked against its resolved scene (extract.time_s a snapshot time, the gauges of
# extract and compare among the run's gauges). About 1 s for the whole config.
import shlex
import sys
import types
from pathlib import Path

import jsonschema
import yaml
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

# the mps package of this checkout (also a temporary copy)
sys.path.insert(0, workflow.basedir)
from mps.scene import (
    SceneError,
    apply_overrides,
    format_error,
    load_scene,
    validate_scene,
)  # noqa: E402

CONFIG_SCHEMA = "workflow/schemas/config.schema.yaml"


def _stop(message):
    print(f"bad config: {message}", file=sys.stderr)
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


def _set_args(sets):
    """The KEY=VALUE items of a rule's `--set` arguments, as the job's command line holds them."""
    return shlex.split(sets)[1::2]


def _resolve(where, scene, sets):
    try:
        return load_scene(scene, _set_args(sets))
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
    # the single-phase scenes: the multiphase scene without its solid, then single.set (their
    # water column comes from the extract stage and is checked by setup_single)
    liquid = {**multi, "fluid": [r for r in multi["fluid"] if r["phase"] != "solid"]}
    try:
        single = validate_scene(
            apply_overrides(liquid, _set_args(scene_sets(config["single"]["set"])))
        )
    except SceneError as err:
        raise WorkflowError(
            f"config single.set (on the multiphase scene without its solid): {err}"
        ) from None
    ex = config["extract"]
    _among(
        "extract.time_s",
        [ex["time_s"]],
        multi["output"]["snapshot_times_s"],
        "a snapshot time of the multiphase scene (output.snapshot_times_s)",
    )
    _among(
        "extract.gauge_m",
        [ex["gauge_m"]],
        multi["gauges"]["x_m"],
        "a gauge of the multiphase scene (gauges.x_m)",
    )
    for name, scene in (("multiphase", multi), ("single-phase", single)):
        _among(
            "compare.gauges_m",
            config["compare"]["gauges_m"],
            scene["gauges"]["x_m"],
            f"a gauge of the {name} scene (gauges.x_m)",
        )
    for case in SA_CASES:
        run = config["speed_accuracy"][case]["run"]
        for p in sa_points(case):
            w = types.SimpleNamespace(case=case, **p)
            where = f"speed_accuracy.{case} point scheme={p['scheme']} d0={p['d0']} rtol={p['rtol']}"
            scene = _resolve(where, run["scene"], sa_sets(w))
        if case == "landslide":
            _among(
                "speed_accuracy.landslide.gauges_m",
                config["speed_accuracy"][case]["gauges_m"],
                scene["gauges"]["x_m"],
                "a gauge of its scene (gauges.x_m)",
            )
    for case in ST_CASES:
        for p in st_points():
            w = types.SimpleNamespace(case=case, **p)
            where = f"stability.cases.{case} point scheme={p['scheme']} alpha_dt={p['alpha']} beta={p['beta']}"
            _resolve(where, config["stability"]["cases"][case]["scene"], st_sets(w))


check_config_schema(config)
