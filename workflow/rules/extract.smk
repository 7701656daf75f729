# Stage 2: V, H, W and the frozen bed from the multiphase run (SPEC section 3)
# -> results/extract/extract.zarr.


rule extract:
    input:
        run=MULTI_DIR,
        code=ANALYSIS_CODE,
    output:
        directory(EXTRACT_DIR),
    log:
        f"{LOGS}/extract.log",
    conda:
        "../envs/mps.yaml"
    params:
        section=canonical("extract"),
    script:
        "../scripts/extract.py"
