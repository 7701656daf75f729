# Target speed_accuracy (docs/studies.md): wall time against error for the dam break (surge
# front against Martin & Moyce 1952) and the landslide (crests against the finest run).
# One cached run job per point (case, scheme, d0, rtol) -> results/speed_accuracy/.../run.zarr
# and status.json; a blow-up is recorded there (--status), never a failed job. The run jobs
# carry only their case's `run` subsection as params, so adding a point reruns that point and
# the chart of its case.


rule speed_accuracy_run:
    input:
        scene=lambda w: config["speed_accuracy"][w.case]["run"]["scene"],
        code=STUDY_ENGINE_CODE,
    output:
        directory(SA_RUN_DIR),
    log:
        f"{LOGS}/speed_accuracy/{{case}}_{{scheme}}_d0_{{d0}}_rtol_{{rtol}}.log",
    wildcard_constraints:
        case="|".join(SA_CASES),
        scheme="|".join(SCHEMES),
        d0=NUMBER,
        rtol=NUMBER,
    conda:
        "../envs/mps.yaml"
    threads: 1
    params:
        section=lambda w: canonical("speed_accuracy", w.case, "run"),
        sets=sa_sets,
    shell:
        "echo speed_accuracy.{wildcards.case}.run: {params.section:q} > {log}; "
        "NUMBA_NUM_THREADS={threads} python -m mps run {input.scene:q} --out {output:q}/run.zarr "
        "{params.sets} --threads {threads} --status {output:q}/status.json 2>> {log}"


rule speed_accuracy_dam_break:
    input:
        runs=sa_run_dirs("dam_break"),
        reference="reference/martin_moyce_1952_n2.csv",
        code=STUDIES_CODE,
    output:
        figure=report(
            "results/figures/speed_accuracy_dam_break.png",
            caption="../report/speed_accuracy_dam_break.rst",
            category="Speed and accuracy",
        ),
        table=report(
            "results/tables/speed_accuracy_dam_break.csv",
            caption="../report/speed_accuracy_dam_break_table.rst",
            category="Speed and accuracy",
        ),
    log:
        f"{LOGS}/speed_accuracy_dam_break.log",
    conda:
        "../envs/mps.yaml"
    params:
        section=canonical("speed_accuracy", "dam_break"),
        plot=canonical("speed_accuracy", "plot"),
        points=json.dumps(sa_points("dam_break")),
        case="dam_break",
    script:
        "../scripts/speed_accuracy.py"


rule speed_accuracy_landslide:
    input:
        runs=sa_run_dirs("landslide"),
        code=STUDIES_CODE,
    output:
        figure=report(
            "results/figures/speed_accuracy_landslide.png",
            caption="../report/speed_accuracy_landslide.rst",
            category="Speed and accuracy",
        ),
        table=report(
            "results/tables/speed_accuracy_landslide.csv",
            caption="../report/speed_accuracy_landslide_table.rst",
            category="Speed and accuracy",
        ),
    log:
        f"{LOGS}/speed_accuracy_landslide.log",
    conda:
        "../envs/mps.yaml"
    params:
        section=canonical("speed_accuracy", "landslide"),
        plot=canonical("speed_accuracy", "plot"),
        points=json.dumps(sa_points("landslide")),
        case="landslide",
    script:
        "../scripts/speed_accuracy.py"
