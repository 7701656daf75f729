"""The study targets `speed_accuracy` and `stability` on config/quick.yaml (docs/studies.md).

Runs both targets with `snakemake -c1` (a test worker holds one core) in a temporary copy of
the repository (the helpers of test_pipeline.py), checks their tables and charts, their
caching (adding a point reruns only that point and its chart) and that a run stopped by an
engine watch is a row of the stability table, not a failed workflow. A few minutes.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest
import yaml

from tests.pipeline.test_pipeline import _snakemake, copy_checkout, dry_jobs, edit_quick_config

pytestmark = pytest.mark.slow
TARGETS = ("speed_accuracy", "stability")


def _merged_config(work: Path) -> dict:
    def merge(a, b):
        for k, v in b.items():
            a[k] = merge(a.get(k, {}), v) if isinstance(v, dict) and isinstance(a.get(k), dict) else v
        return a

    return merge(yaml.safe_load((work / "config/config.yaml").read_text()),
                 yaml.safe_load((work / "config/quick.yaml").read_text()))


def _rows(path: Path) -> list[dict]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def _float(v: str) -> float:
    return float(v) if v != "" else math.nan


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    work = copy_checkout(tmp_path_factory.mktemp("studies"),
                         ("Snakefile", "workflow", "config", "mps", "reference"))
    res = _snakemake(work, "-c1", *TARGETS, timeout=3600)
    assert res.returncode == 0, (res.stdout + res.stderr)[-4000:]
    return work


def test_outputs_exist(studies):
    r = studies / "results"
    for f in ["figures/speed_accuracy_dam_break.png", "figures/speed_accuracy_landslide.png",
              "figures/stability_hydrostatic.png", "figures/stability_dam_break.png",
              "figures/stability_landslide.png",
              "tables/speed_accuracy_dam_break.csv", "tables/speed_accuracy_landslide.csv",
              "tables/stability_hydrostatic.csv", "tables/stability_dam_break.csv",
              "tables/stability_landslide.csv", "tables/stability.md"]:
        assert (r / f).stat().st_size > 0, f
    for log in ["speed_accuracy_dam_break", "speed_accuracy_landslide", "stability_summary"]:
        assert (r / "logs" / f"{log}.log").stat().st_size > 0


@pytest.mark.parametrize("case", ["dam_break", "landslide"])
def test_speed_accuracy_table(studies, case):
    cfg = _merged_config(studies)["speed_accuracy"][case]
    g = cfg["grid"]
    expected = {(s, float(d), float(rt)) for s in g["schemes"] for d in g["d0"] for rt in g["rtol"]}
    rows = _rows(studies / f"results/tables/speed_accuracy_{case}.csv")
    assert {(r["scheme"], float(r["d0_m"]), float(r["rtol"])) for r in rows} == expected
    assert len(rows) == len(expected)
    error = "rms_dZ" if case == "dam_break" else "mean_height_err_rel"
    complete = [r for r in rows if r["status"] == "complete"]
    assert complete, rows
    for r in complete:
        assert _float(r["wall_time_s"]) > 0 and int(r["n_steps"]) > 0
        assert _float(r["lost_volume_m2"]) >= 0  # the run's --status record carries what left the tank
        assert math.isfinite(_float(r[error])) and _float(r[error]) >= 0
    assert any(r["pareto"] == "True" for r in complete)
    if case == "landslide":
        finest = min(float(d) for d in g["d0"])
        ref = [r for r in rows if r["scheme"] == cfg["reference_scheme"] and float(r["d0_m"]) == finest]
        assert _float(ref[0][error]) == 0.0
        gauges = yaml.safe_load((studies / cfg["run"]["scene"]).read_text())["gauges"]["x_m"]  # the scene's
        for r in complete:
            for x in gauges:
                assert math.isfinite(_float(r[f"time_err_{x:g}m_s"]))


@pytest.mark.parametrize("case", ["hydrostatic", "dam_break", "landslide"])
def test_stability_table(studies, case):
    cfg = _merged_config(studies)["stability"]
    betas = cfg["cases"][case].get("beta", cfg["beta"])  # a case's own list replaces stability.beta
    expected = {(s, float(a), float(b)) for s in cfg["schemes"] for a in cfg["alpha_dt"] for b in betas}
    rows = _rows(studies / f"results/tables/stability_{case}.csv")
    assert {(r["scheme"], float(r["alpha_dt"]), float(r["beta"])) for r in rows} == expected
    for r in rows:
        assert r["status"] in ("complete", "failed")
        assert float(r["dt_max_s"]) == cfg["dt_max_s"]
        if r["status"] == "failed":
            assert r["cause"] and 0 <= float(r["time_s"]) and int(r["step"]) >= 0
        else:
            assert 0.0 <= _float(r["interior_surface_pct"]) <= 100.0  # from the run's diagnostics
            assert _float(r["lost_volume_m2"]) >= 0
            if case == "hydrostatic":
                assert math.isfinite(_float(r["noise"])) and math.isfinite(_float(r["false_surface"]))
            if case == "landslide":  # the crest at each gauge of the scene (1 m and 3 m)
                assert 0.0 < _float(r["crest_1m_m"]) < 0.2 and 0.0 < _float(r["crest_time_1m_s"]) <= 1.0
                assert "crest_3m_m" in r
    md = (studies / "results/tables/stability.md").read_text()
    assert md.count("| beta \\ alpha_dt |") == 3 * len(cfg["schemes"])
    assert "## landslide" in md


def test_completed_targets_are_up_to_date(studies):
    assert dry_jobs(studies, *TARGETS) == {}


def test_adding_a_point_reruns_only_that_point_and_its_chart(studies):
    point = {"scheme": "paper", "d0": 0.009, "rtol": 1.0e-8}
    original = edit_quick_config(studies, lambda c: c["speed_accuracy"]["dam_break"].update(points=[point]))
    try:
        assert dry_jobs(studies, *TARGETS) == {"speed_accuracy_run": 1, "speed_accuracy_dam_break": 1}
    finally:
        (studies / "config/quick.yaml").write_text(original)


@pytest.mark.parametrize(("change", "expected"), [
    (lambda c: c["stability"].update(alpha_dt=[0.2, 0.4, 0.8]),
     {"stability_run": 1 * 2 * 3, "stability_summary": 1}),  # the new column: 1 beta x 2 schemes x 3 cases
    (lambda c: c["speed_accuracy"].update(plot={"dpi": 90}),
     {"speed_accuracy_dam_break": 1, "speed_accuracy_landslide": 1}),
    (lambda c: c["stability"].setdefault("hydrostatic", {}).update(measure_last_s=0.15), {"stability_summary": 1}),
])
def test_config_edit_reruns_only_what_reads_it(studies, change, expected):
    original = edit_quick_config(studies, change)
    try:
        assert dry_jobs(studies, *TARGETS) == expected
    finally:
        (studies / "config/quick.yaml").write_text(original)


def test_studies_code_edit_reruns_only_tables_and_charts(studies):
    path = studies / "mps/studies.py"
    original = path.read_text()
    path.write_text(original + "\n# a comment\n")  # the code fingerprint is as before
    try:
        assert dry_jobs(studies, *TARGETS) == {}
    finally:
        path.write_text(original)
    path.write_text(original + "\n_EDITED = 1\n")
    try:
        assert dry_jobs(studies, *TARGETS) == {"speed_accuracy_dam_break": 1, "speed_accuracy_landslide": 1,
                                                  "stability_summary": 1}
    finally:
        path.write_text(original)


def test_a_run_stopped_by_an_engine_watch_is_a_row(studies):
    """Force failures with a tight speed bound on the dam break: the target still succeeds."""
    def tight(c):
        c["stability"]["cases"]["dam_break"]["set"]["checks.max_speed_m_s"] = 0.2

    original = edit_quick_config(studies, tight)
    try:
        cfg = _merged_config(studies)["stability"]
        n = len(cfg["alpha_dt"]) * len(cfg["beta"]) * len(cfg["schemes"])  # the dam break's runs
        assert dry_jobs(studies, "stability") == {"stability_run": n, "stability_summary": 1}
        res = _snakemake(studies, "-c1", "stability")
        assert res.returncode == 0, (res.stdout + res.stderr)[-4000:]
        rows = _rows(studies / "results/tables/stability_dam_break.csv")
        assert rows and all(r["status"] == "failed" for r in rows)
        for r in rows:
            assert r["cause"] == "speed" and float(r["time_s"]) > 0 and "0.2" in r["detail"]
        assert "FAILED" in (studies / "results/tables/stability.md").read_text()
        # the hydrostatic runs were not touched
        assert all(r["status"] in ("complete", "failed") for r in _rows(studies / "results/tables/"
                                                                          "stability_hydrostatic.csv"))
    finally:
        (studies / "config/quick.yaml").write_text(original)
