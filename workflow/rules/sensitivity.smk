# Target sensitivity: the landslide rerun for every rho_s of sensitivity.rho_s_kg_m3 (the paper
# gives no sediment density), the gauge records plotted together and their crests tabled.
# A run is the main multiphase run with physics.solid.density_kg_m3 overridden (the same
# command and --set overrides as run_multiphase); the rho_s of the main run itself reuses
# results/multiphase/run instead of running it twice. A blow-up is recorded in status.json
# (--status, as in the studies) with the last state in run.failed.zarr beside it, and becomes a
# row of the table, never a failed job: one density that fails does not stop the others.


rule sensitivity_run:
    input:
        scene=config["multiphase"]["scene"],
        code=ENGINE_CODE,
    output:
        directory(SENS_RUN_DIR),
    log:
        f"{LOGS}/sensitivity/run_rho_s_{{rho}}.log",
    wildcard_constraints:
        rho=NUMBER,
    conda:
        "../envs/mps.yaml"
    threads: config["threads"]["multiphase"]
    params:
        section=canonical("multiphase"),
        sets=sens_sets,
    shell:
        "echo multiphase: {params.section:q} rho_s={wildcards.rho} > {log}; "
        "NUMBA_NUM_THREADS={threads} python -m mps run {input.scene:q} --out {output:q}/run.zarr "
        "{params.sets} --threads {threads} --checkpoint {CHECKPOINTS}/sensitivity_rho_s_{wildcards.rho} "
        "--status {output:q}/status.json 2>> {log}"


rule sensitivity_gauges:
    input:
        runs=[sens_run_dir(rho) for rho in sens_points()],
        code=ANALYSIS_CODE,
    output:
        figure=report(
            "results/figures/sensitivity_rho_s.png",
            caption="../report/sensitivity_rho_s.rst",
            category="Sensitivity",
        ),
        table=report(
            "results/tables/sensitivity_rho_s.csv",
            caption="../report/sensitivity_rho_s_table.rst",
            category="Sensitivity",
        ),
    log:
        f"{LOGS}/sensitivity_gauges.log",
    conda:
        "../envs/mps.yaml"
    params:
        section=canonical("sensitivity"),
        rho_s=json.dumps(sens_points()),
    script:
        "../scripts/sensitivity.py"
