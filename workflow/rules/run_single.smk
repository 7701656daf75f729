# Stage 4: the single-phase runs from the prepared particles -> results/single/{variant}/run/run.zarr.
# With -c2 the two variants run side by side, one thread each.


rule run_single:
    input:
        setup=SETUP_DIR,
        code=ENGINE_CODE,
    output:
        directory(SINGLE_DIR),
    log:
        f"{LOGS}/run_single_{{variant}}.log",
    wildcard_constraints:
        variant="|".join(VARIANTS),
    conda:
        "../envs/mps.yaml"
    threads: config["threads"]["single"]
    params:
        section=canonical("single"),
    shell:
        "echo single: {params.section:q} > {log}; "
        "NUMBA_NUM_THREADS={threads} python -m mps run {input.setup:q}/scene.yaml "
        "--initial {input.setup:q}/particles.zarr --out {output:q}/run.zarr --threads {threads} "
        "--checkpoint {CHECKPOINTS}/{wildcards.variant} 2>> {log} "
        "|| {{ rc=$?; mkdir -p results/failed; rm -rf results/failed/{wildcards.variant}.failed.zarr; "
        "mv {output:q}/run.failed.zarr results/failed/{wildcards.variant}.failed.zarr 2> /dev/null; exit $rc; }}"
