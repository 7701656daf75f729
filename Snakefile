# The landslide-wave pipeline (docs/pipeline.md): the two-phase landslide run, the inflow
# column extracted from it, the two single-phase variants, and the comparison with the paper.
from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/run_multiphase.smk"
include: "workflow/rules/extract.smk"
include: "workflow/rules/setup_single.smk"
include: "workflow/rules/run_single.smk"
include: "workflow/rules/compare.smk"


rule all:
    default_target: True
    input:
        compare_outputs(),
