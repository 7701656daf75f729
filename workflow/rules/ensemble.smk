# Target ensemble (docs/pipeline.md): ensemble.members runs of the main chain that differ only
# by a seeded perturbation of the initial particles far below d0 (scene key start: every fluid
# particle moved once by a uniform offset in [-jitter_d0, jitter_d0] d0, member k with seed k;
# the single-phase scenes inherit it from the member's multiphase scene). Each member is the
# main chain's own rules (use rule ... with:) on the paths results/ensemble/member_{k}/...,
# so each member is a cached job chain of its own: adding a member runs that member's jobs
# and the ensemble summary only. A member whose run blows up fails its job as the main run
# does (its diagnosis store kept in results/logs/ensemble/member_{k}/failed/).


use rule run_multiphase as ensemble_run_multiphase with:
    output:
        directory(ENS_MULTI_DIR),
    log:
        run=f"{ENS_LOGS}/run_multiphase.log",
        failed=directory(f"{ENS_LOGS}/failed/multiphase"),
    wildcard_constraints:
        member="[0-9]+",
    threads: config["threads"]["ensemble"]
    params:
        name="multiphase",
        section=section("multiphase"),
        sets=lambda w: ens_multi_sets(w.member),
        checkpoint=lambda w: f"{ENS_CHECKPOINTS.format(member=w.member)}/multiphase",


use rule extract as ensemble_extract with:
    input:
        run=ENS_MULTI_DIR,
    output:
        directory(ENS_EXTRACT_DIR),
    log:
        f"{ENS_LOGS}/extract.log",
    wildcard_constraints:
        member="[0-9]+",


use rule setup_single as ensemble_setup_single with:
    input:
        extract=ENS_EXTRACT_DIR,
    output:
        directory(ENS_SETUP_DIR),
    log:
        f"{ENS_LOGS}/setup_single_{{variant}}.log",
    wildcard_constraints:
        member="[0-9]+",
        variant="|".join(VARIANTS),


use rule run_single as ensemble_run_single with:
    input:
        setup=ENS_SETUP_DIR,
    output:
        directory(ENS_SINGLE_DIR),
    log:
        run=f"{ENS_LOGS}/run_single_{{variant}}.log",
        failed=directory(f"{ENS_LOGS}/failed/{{variant}}"),
    wildcard_constraints:
        member="[0-9]+",
        variant="|".join(VARIANTS),
    params:
        checkpoint=lambda w: f"{ENS_CHECKPOINTS.format(member=w.member)}/{w.variant}",


rule ensemble_summary:
    input:
        multiphase=ens_inputs(ENS_MULTI_DIR),
        extracts=ens_inputs(ENS_EXTRACT_DIR),
        flat=ens_inputs(ENS_SINGLE_DIR, variant="flat"),
        bed=ens_inputs(ENS_SINGLE_DIR, variant="bed"),
    output:
        gauges=report(
            "results/figures/ensemble_gauges.png",
            caption="../report/ensemble_gauges.rst",
            category="Ensemble",
        ),
        crests=report(
            "results/tables/ensemble_crests.csv",
            caption="../report/ensemble_crests.rst",
            category="Ensemble",
        ),
        crests_md="results/tables/ensemble_crests.md",
        members=report(
            "results/tables/ensemble_members.csv",
            caption="../report/ensemble_members.rst",
            category="Ensemble",
        ),
        findings=report(
            "results/tables/ensemble_findings.md",
            caption="../report/ensemble_findings.rst",
            category="Ensemble",
        ),
    log:
        f"{LOGS}/ensemble_summary.log",
    conda:
        "../envs/mps.yaml"
    params:
        section=section("ensemble"),
        crest=section("compare", "crest"),
        findings=section("compare", "findings"),
        members=ens_members(),
        # the two gauges of paper Fig. 5: the members' multiphase scene's (validate.smk)
        gauges_m=scene_gauges(ens_scene()),
        code=ENSEMBLE_CODE,
    script:
        "../scripts/ensemble.py"
