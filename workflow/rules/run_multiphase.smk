# Stage 1: the two-phase landslide run (SPEC sections 1-2) -> results/multiphase/run/run.zarr.
# On a blow-up (exit 3) the diagnosis store is moved to results/failed/ (snakemake removes
# the outputs of a failed job) and the job fails.


rule run_multiphase:
    input:
        scene=config["multiphase"]["scene"],
        code=ENGINE_CODE,
    output:
        directory(MULTI_DIR),
    log:
        f"{LOGS}/run_multiphase.log",
    conda:
        "../envs/mps.yaml"
    threads: config["threads"]["multiphase"]
    params:
        section=canonical("multiphase"),
        sets=scene_sets(config["multiphase"]["set"]),
    shell:
        "echo multiphase: {params.section:q} > {log}; "
        "NUMBA_NUM_THREADS={threads} python -m mps run {input.scene:q} --out {output:q}/run.zarr "
        "{params.sets} --threads {threads} --checkpoint {CHECKPOINTS}/multiphase 2>> {log} "
        "|| {{ rc=$?; mkdir -p results/failed; rm -rf results/failed/multiphase.failed.zarr; "
        "mv {output:q}/run.failed.zarr results/failed/multiphase.failed.zarr 2> /dev/null; exit $rc; }}"
