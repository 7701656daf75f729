# Target stability (docs/studies.md): where each scheme fails. Every alpha_dt x beta x scheme
# of each case (hydrostatic tank, dam break, and the landslide where stability.cases has it; a
# case's own beta list replaces stability.beta) is one cached run job with time.dt_max_s raised
# to stability.dt_max_s, so that the Courant number of eq. 4 sets dt. The engine's own watches
# decide a failure (mps.checks); --status records it (status, step, time, cause) and the job
# succeeds: a failed point is a row of the table, never a failed workflow.


rule stability_run:
    input:
        scene=lambda w: config["stability"]["cases"][w.case]["scene"],
    output:
        directory(ST_RUN_DIR),
    log:
        run=f"{LOGS}/stability/{{case}}_{{scheme}}_alpha_{{alpha}}_beta_{{beta}}.log",
    wildcard_constraints:
        case="|".join(ST_CASES),
        scheme="|".join(SCHEMES),
        alpha=NUMBER,
        beta=NUMBER,
    conda:
        "../envs/mps.yaml"
    threads: 1
    params:
        name=lambda w: f"stability.cases.{w.case}",
        section=lambda w: section("stability", "cases", w.case),
        dt_max_s=config["stability"]["dt_max_s"],
        sets=st_sets,
        checkpoint=None,
        status=True,
        code=STUDY_ENGINE_CODE,
    script:
        "../scripts/run_scene.py"


rule stability_summary:
    input:
        unpack(st_summary_inputs),
    output:
        **{
            f"fig_{case}": report(
                f"results/figures/stability_{case}.png",
                caption=f"../report/stability_{case}.rst",
                category="Stability",
            )
            for case in ST_CASES
        },
        **{
            f"table_{case}": report(
                f"results/tables/stability_{case}.csv",
                caption="../report/stability_table.rst",
                category="Stability",
            )
            for case in ST_CASES
        },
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
        section=section("stability"),
        cases=list(ST_CASES),
        points={case: st_points(case) for case in ST_CASES},
        betas={case: st_betas(case) for case in ST_CASES},
        # the scene facts the measures need: the hydrostatic tank's still water level, L of
        # the dam break's water column (Martin & Moyce)
        water_top_m=still_water_level(
            st_scene("hydrostatic"), "stability.cases.hydrostatic"
        ),
        column_width_m=column_width(st_scene("dam_break"), "stability.cases.dam_break"),
        # the landslide's gauges (its crest columns), none without the case
        landslide_gauges_m=(
            st_scene("landslide")["gauges"]["x_m"] if "landslide" in ST_CASES else []
        ),
        code=STUDIES_CODE,
    script:
        "../scripts/stability.py"
