# The landslide-wave pipeline (docs/pipeline.md): the two-phase landslide run, the inflow
# column extracted from it, the two single-phase variants, and the comparison with the paper.
# Separate targets, not part of `all`: speed_accuracy, stability (docs/studies.md),
# animations, sensitivity, ensemble, convergence, readings (docs/pipeline.md). Cluster runs: profiles/slurm (README).
import os

from snakemake.utils import min_version

min_version("9.0")


configfile: "config/config.yaml"


# the config against workflow/schemas/config.schema.yaml (one line naming the key), defaults filled
include: "workflow/rules/validate.smk"


# Provenance for the report captions (workflow/report/*.rst): the config files that made the
# results, in the order they are merged (the Snakefile's, then each --configfile over it).
# Added after validation; no rule reads it (rules carry only their own sections).
_overrides = [str(f) for f in workflow.overwrite_configfiles]
config["_report"] = {
    "configfiles": [
        os.path.relpath(f)
        for f in [str(f) for f in workflow.configfiles if str(f) not in _overrides]
        + _overrides
    ]
}


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"


check_config_scenes()  # every scene a run job would get, resolved before any job


include: "workflow/rules/run_multiphase.smk"
include: "workflow/rules/extract.smk"
include: "workflow/rules/setup_single.smk"
include: "workflow/rules/run_single.smk"
include: "workflow/rules/compare.smk"
include: "workflow/rules/speed_accuracy.smk"
include: "workflow/rules/stability.smk"
include: "workflow/rules/sensitivity.smk"
include: "workflow/rules/animations.smk"
include: "workflow/rules/ensemble.smk"
include: "workflow/rules/convergence.smk"
include: "workflow/rules/readings.smk"


# on a cluster (profiles/slurm) only the engine runs are submitted as jobs; the targets and the
# light stages (extraction, set-up, tables, charts, videos) run where snakemake runs
localrules:
    all,
    speed_accuracy,
    stability,
    sensitivity,
    animations,
    extract,
    setup_single,
    compare,
    speed_accuracy_dam_break,
    speed_accuracy_landslide,
    stability_summary,
    sensitivity_gauges,
    animate,
    ensemble,
    convergence,
    ensemble_extract,
    ensemble_setup_single,
    ensemble_summary,
    convergence_summary,
    readings,
    readings_extract,
    readings_setup,
    readings_table,
    ensemble_readings_extract,
    ensemble_readings_setup,


rule all:
    default_target: True
    input:
        compare_outputs(),


# `snakemake -c2 speed_accuracy`: wall time against error, dam break and landslide
rule speed_accuracy:
    input:
        speed_accuracy_outputs(),


# `snakemake -c2 stability`: where each scheme fails (alpha_dt x beta x scheme)
rule stability:
    input:
        stability_outputs(),


# `snakemake -c2 sensitivity`: the landslide for every rho_s of sensitivity.rho_s_kg_m3
rule sensitivity:
    input:
        sensitivity_outputs(),


# `snakemake -c2 animations`: one video per pipeline run (results/animations/)
rule animations:
    input:
        animation_outputs(),


# `snakemake -c2 ensemble`: ensemble.members perturbed runs of the main chain, bands and verdicts
rule ensemble:
    input:
        ensemble_outputs(),


# `snakemake -c2 convergence`: crests against d0 per scheme, observed order and Richardson estimate
rule convergence:
    input:
        convergence_outputs(),


# `snakemake -c2 readings`: the findings under each reading of the paper (docs/model.md §7.4)
rule readings:
    input:
        readings_outputs(),
