# Target animations: one video per run (results/animations/{run}.mp4, or .gif where no
# encoder is installed): a frame per stored snapshot (output.snapshot_times_s of the run's
# scene), liquid, solid, walls and the frozen bed coloured apart, gauges marked, time stamped.
# `snakemake -c2 animations` renders the three pipeline runs; a sensitivity run by its file,
# e.g. results/animations/sensitivity_rho_s_1600.mp4.


rule animate:
    input:
        unpack(animation_inputs),
    output:
        report(
            f"results/animations/{{run}}.{animation_ext()}",
            caption="../report/animation.rst",
            category="Animations",
            labels={"run": "{run}"},
        ),
    log:
        f"{LOGS}/animate_{{run}}.log",
    wildcard_constraints:
        run="|".join(animation_runs()),
    conda:
        "../envs/mps.yaml"
    params:
        section=canonical("animations"),
    script:
        "../scripts/animate.py"
