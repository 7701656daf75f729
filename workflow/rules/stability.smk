# Target stability (docs/studies.md): where each scheme fails. Every alpha_dt x beta x scheme
# of each case (hydrostatic tank, dam break) is one cached run job with time.dt_max_s raised
# to stability.dt_max_s, so that the Courant number of eq. 4 sets dt. The engine's own watches
# decide a failure (mps.checks); --status records it (status, step, time, cause) and the job
# succeeds: a failed point is a row of the table, never a failed workflow.


rule stability_run:
    input:
        scene=lambda w: config["stability"]["cases"][w.case]["scene"],
        code=STUDY_ENGINE_CODE,
    output:
        directory(ST_RUN_DIR),
    log:
        f"{LOGS}/stability/{{case}}_{{scheme}}_alpha_{{alpha}}_beta_{{beta}}.log",
    wildcard_constraints:
        case="|".join(ST_CASES),
        scheme="|".join(SCHEMES),
        alpha=NUMBER,
        beta=NUMBER,
    conda:
        "../envs/mps.yaml"
    threads: 1
    params:
        section=lambda w: canonical("stability", "cases", w.case),
        dt_max_s=config["stability"]["dt_max_s"],
        sets=st_sets,
    shell:
        "echo stability.cases.{wildcards.case}: {params.section:q} dt_max_s={params.dt_max_s} > {log}; "
        "NUMBA_NUM_THREADS={threads} python -m mps run {input.scene:q} --out {output:q}/run.zarr "
        "{params.sets} --threads {threads} --status {output:q}/status.json 2>> {log}"


rule stability_summary:
    input:
        hydrostatic=st_run_dirs("hydrostatic"),
        dam_break=st_run_dirs("dam_break"),
        reference="reference/martin_moyce_1952_n2.csv",
        code=STUDIES_CODE,
    output:
        fig_hydrostatic=report(
            "results/figures/stability_hydrostatic.png",
            caption="../report/stability_hydrostatic.rst",
            category="Stability",
        ),
        fig_dam_break=report(
            "results/figures/stability_dam_break.png",
            caption="../report/stability_dam_break.rst",
            category="Stability",
        ),
        table_hydrostatic=report(
            "results/tables/stability_hydrostatic.csv",
            caption="../report/stability_table.rst",
            category="Stability",
        ),
        table_dam_break=report(
            "results/tables/stability_dam_break.csv",
            caption="../report/stability_table.rst",
            category="Stability",
        ),
        markdown=report(
            "results/tables/stability.md",
            caption="../report/stability_table.rst",
            category="Stability",
        ),
    log:
        f"{LOGS}/stability_summary.log",
    conda:
        "../envs/mps.yaml"
    params:
        section=canonical("stability"),
        points=json.dumps(st_points()),
    script:
        "../scripts/stability.py"
