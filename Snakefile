# The landslide-wave pipeline (docs/pipeline.md): the two-phase landslide run, the inflow
# column extracted from it, the two single-phase variants, and the comparison with the paper.
# Separate targets, not part of `all` (docs/studies.md): speed_accuracy, stability.
from snakemake.utils import min_version

min_version("9.0")


configfile: "config/config.yaml"


# the config against workflow/schemas/config.schema.yaml (one line naming the key), defaults filled
include: "workflow/rules/validate.smk"
include: "workflow/rules/common.smk"


check_config_scenes()  # every scene a run job would get, resolved before any job


include: "workflow/rules/run_multiphase.smk"
include: "workflow/rules/extract.smk"
include: "workflow/rules/setup_single.smk"
include: "workflow/rules/run_single.smk"
include: "workflow/rules/compare.smk"
include: "workflow/rules/speed_accuracy.smk"
include: "workflow/rules/stability.smk"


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
