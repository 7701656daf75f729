# Target readings (`snakemake -c2 readings`): the paper's findings under every reading of the
# words the paper leaves open (docs/model.md §7.4): gauge origin (readings.origins) x wave
# height (readings.heights) x column placement (readings.placements). H and W follow the
# reading (H from the multiphase record at that origin, by that height), so each (origin,
# height) has its own extract and each (origin, height, placement) its own two single-phase
# runs; the reading of the main chain reuses its stages (results/extract, results/single).
# readings.members > 0: the same on ensemble members 0 .. M-1 (the ensemble's multiphase runs,
# each member's own reading its ensemble chain), so the table counts k of M per finding.
# -> results/tables/readings.{md,csv}.
rule readings_extract:
    input:
        run=MULTI_DIR,
    output:
        directory(READ_EXTRACT_DIR),
    log:
        f"{LOGS}/readings/extract_{{origin}}_{{height}}.log",
    wildcard_constraints:
        origin="|".join(config["readings"]["origins"]),
        height="|".join(HEIGHTS),
    conda:
        "../envs/mps.yaml"
    params:
        section=lambda w: _sorted(
            {**section("extract"), "origin": w.origin, "height": w.height}
        ),
        code=ANALYSIS_CODE,
    script:
        "../scripts/extract.py"


rule readings_setup:
    input:
        extract=lambda w: read_extract_dir(w.origin, w.height),
    output:
        directory(READ_SETUP_DIR),
    log:
        f"{LOGS}/readings/setup_{{origin}}_{{height}}_{{placement}}_{{variant}}.log",
    wildcard_constraints:
        origin="|".join(config["readings"]["origins"]),
        height="|".join(HEIGHTS),
        placement="|".join(PLACEMENTS),
        variant="|".join(VARIANTS),
    conda:
        "../envs/mps.yaml"
    params:
        section=lambda w: _sorted({**section("single"), "placement": w.placement}),
        code=VARIANTS_CODE,
    script:
        "../scripts/setup_single.py"


# a run that blows up is recorded (status.json), not a failed job: its reading's findings
# that need it do not hold (the table says which run failed)
rule readings_run:
    input:
        setup=READ_SETUP_DIR,
    output:
        directory(READ_RUN_DIR),
    log:
        run=f"{LOGS}/readings/run_{{origin}}_{{height}}_{{placement}}_{{variant}}.log",
    wildcard_constraints:
        origin="|".join(config["readings"]["origins"]),
        height="|".join(HEIGHTS),
        placement="|".join(PLACEMENTS),
        variant="|".join(VARIANTS),
    conda:
        "../envs/mps.yaml"
    threads: config["threads"]["single"]
    params:
        name="single",
        section=section("single"),
        sets=[],  # the scene of the setup directory holds single.set
        checkpoint=lambda w: f"{CHECKPOINTS}/readings/{w.origin}_{w.height}_{w.placement}_{w.variant}",
        status=True,
        code=ENGINE_CODE,
    script:
        "../scripts/run_scene.py"


use rule readings_extract as ensemble_readings_extract with:
    input:
        run=ENS_MULTI_DIR,
    output:
        directory(ENS_READ_EXTRACT_DIR),
    log:
        f"{ENS_LOGS}/readings/extract_{{origin}}_{{height}}.log",
    wildcard_constraints:
        member="[0-9]+",
        origin="|".join(config["readings"]["origins"]),
        height="|".join(HEIGHTS),


use rule readings_setup as ensemble_readings_setup with:
    input:
        extract=lambda w: read_extract_dir(w.origin, w.height, w.member),
    output:
        directory(ENS_READ_SETUP_DIR),
    log:
        f"{ENS_LOGS}/readings/setup_{{origin}}_{{height}}_{{placement}}_{{variant}}.log",
    wildcard_constraints:
        member="[0-9]+",
        origin="|".join(config["readings"]["origins"]),
        height="|".join(HEIGHTS),
        placement="|".join(PLACEMENTS),
        variant="|".join(VARIANTS),


use rule readings_run as ensemble_readings_run with:
    input:
        setup=ENS_READ_SETUP_DIR,
    output:
        directory(ENS_READ_RUN_DIR),
    log:
        run=f"{ENS_LOGS}/readings/run_{{origin}}_{{height}}_{{placement}}_{{variant}}.log",
    wildcard_constraints:
        member="[0-9]+",
        origin="|".join(config["readings"]["origins"]),
        height="|".join(HEIGHTS),
        placement="|".join(PLACEMENTS),
        variant="|".join(VARIANTS),
    params:
        checkpoint=lambda w: f"{ENS_CHECKPOINTS.format(member=w.member)}/readings/{w.origin}_{w.height}_{w.placement}_{w.variant}",


rule readings_table:
    input:
        **readings_inputs(),
    output:
        table=report(
            "results/tables/readings.csv",
            caption="../report/readings.rst",
            category="Tables",
        ),
        markdown=report(
            "results/tables/readings.md",
            caption="../report/readings.rst",
            category="Tables",
        ),
    log:
        f"{LOGS}/readings.log",
    conda:
        "../envs/mps.yaml"
    params:
        section=section("compare"),
        readings=[list(r) for r in readings()],
        default=list(main_reading()),
        members=[-1 if m is None else m for m in read_members()],  # -1: the main chain
        share=config["ensemble"]["share"],
        # the two gauges of paper Fig. 5: those of the scene the runs were made with
        gauges_m=scene_gauges(
            multiphase_scene() if read_members() == [None] else ens_scene()
        ),
        code=READINGS_CODE,
    script:
        "../scripts/readings.py"


check_readings()
