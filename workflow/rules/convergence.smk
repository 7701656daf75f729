# Target convergence (docs/pipeline.md): the landslide at every d0 of convergence.d0 for each
# scheme of convergence.schemes. The runs are speed_accuracy's landslide runs (rule
# speed_accuracy_run, path SA_RUN_DIR, PPE rtol convergence.rtol): a point that both targets
# name is one cached run, and a blow-up is its recorded result (--status), a row of the table.
# Each point is sampled convergence.members times: its run and members 1 .. N-1, the same run
# started from particles moved by a seeded jitter far below d0 (as the ensemble's members), each
# a cached job of its own (CONV_MEMBER_DIR). Their median, 10-90% band and spread are taken at
# every d0 (mps.convergence.resolved_by_ensemble, ensemble_order).


use rule speed_accuracy_run as convergence_member_run with:
    input:
        scene=config["speed_accuracy"]["landslide"]["run"]["scene"],
    output:
        directory(CONV_MEMBER_DIR),
    log:
        run=f"{LOGS}/convergence/{{scheme}}_d0_{{d0}}_rtol_{{rtol}}_member_{{member}}.log",
    wildcard_constraints:
        scheme="|".join(SCHEMES),
        d0=NUMBER,
        rtol=NUMBER,
        member="[1-9][0-9]*",
    params:
        name="speed_accuracy.landslide.run",
        section=section("speed_accuracy", "landslide", "run"),
        sets=conv_member_sets,


rule convergence_summary:
    input:
        unpack(conv_inputs),
    output:
        figure=report(
            "results/figures/convergence.png",
            caption="../report/convergence.rst",
            category="Convergence",
        ),
        table=report(
            "results/tables/convergence.csv",
            caption="../report/convergence_table.rst",
            category="Convergence",
        ),
        table_md="results/tables/convergence.md",
    log:
        f"{LOGS}/convergence_summary.log",
    conda:
        "../envs/mps.yaml"
    params:
        section=section("convergence"),
        points=conv_points(),
        gauges_m=scene_gauges(sa_scene("landslide")),
        members=conv_member_points(),  # in the order of input.members
        code=CONVERGENCE_CODE,
    script:
        "../scripts/convergence.py"
