"""Targets ensemble and convergence on config/quick.yaml (docs/pipeline.md), then their caching.

The repository is copied to a temporary directory as in test_pipeline.py and
`snakemake -c1 ensemble convergence --configfile config/quick.yaml` is run there (one core: a
test worker holds one): three members of the quick main chain at d0 = 0.03 m (the quick
ensemble.set) and the quick landslide at d0 = 0.04, 0.03, 0.025 m, each d0 sampled twice (its
run and one perturbed member, quick convergence.members); then `readings` over ensemble members
0 and 1 (readings.members).
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from mps.analysis import gauge_record, gauges_from, main_crest
from mps.store import is_complete, open_group, root_attrs
from tests.pipeline.test_pipeline import build_targets, copy_checkout, dry_jobs, edit_quick_config

pytestmark = pytest.mark.slow

TARGETS = ("ensemble", "convergence")
MEMBER_JOBS = {"ensemble_run_multiphase": 1, "ensemble_extract": 1, "ensemble_setup_single": 2,
               "ensemble_run_single": 2}
D0 = ("0.04", "0.03", "0.025")  # the quick convergence.d0
RUN_DIRS = {"multiphase": "multiphase/run", "flat": "single/flat/run", "bed": "single/bed/run"}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return build_targets(copy_checkout(tmp_path_factory.mktemp("ensemble")), "ensemble + convergence (quick)",
                         *TARGETS)


def _rows(path):
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_members_are_perturbed_runs_of_the_main_chain(built):
    etas = []
    for k in range(3):
        member = built / f"results/ensemble/member_{k}"
        for run in RUN_DIRS.values():
            store = member / run / "run.zarr"
            assert is_complete(store), store
            scene = json.loads(root_attrs(store)["scene"])
            assert scene["start"] == {"jitter_d0": 1.0e-3, "seed": k}, store
            # ensemble.set over the quick multiphase.set: its d0, multiphase.set's t_end
            assert scene["d0"] == 0.03 and scene["t_end"] == 2.8
        assert is_complete(member / "extract/extract.zarr")
        etas.append(open_group(member / "multiphase/run/run.zarr", "gauges").eta.values)
    # the spread is real: a perturbation of 1e-3 d0 changes the gauge records
    for k in (1, 2):
        assert etas[k].shape == etas[0].shape
        assert not np.allclose(etas[k], etas[0], equal_nan=True), k


def test_ensemble_tables_summarise_every_member(built):
    tables = built / "results/tables"
    assert (built / "results/figures/ensemble_gauges.png").stat().st_size > 0
    members = _rows(tables / "ensemble_members.csv")
    assert [(r["member"], r["run"]) for r in members] == [(str(k), run) for k in range(3) for run in RUN_DIRS]
    crests = {(r["run"], r["statistic"]): r for r in _rows(tables / "ensemble_crests.csv")}
    assert {run for run, _ in crests} == {"multiphase", "flat", "bed", "extract"}
    for run, run_dir in RUN_DIRS.items():
        for gauge in (1, 3):
            name = f"crest_{gauge}m_m"
            # each member's crest, recomputed from its store (compare.crest defaults), lies in the band
            values = []
            for k in range(3):
                g = open_group(built / f"results/ensemble/member_{k}/{run_dir}/run.zarr", "gauges")
                values.append(main_crest(*gauge_record(g, float(gauge)), 0.5, 0.05).height_m)
                row = next(r for r in members if r["member"] == str(k) and r["run"] == run)
                assert float(row[name]) == pytest.approx(values[-1], rel=1e-5)
            s = crests[(run, name)]
            assert s["n"] == "3" and s["n_members"] == "3"
            lo, q10, med, q90, hi = (float(s[c]) for c in ("min", "q10", "median", "q90", "max"))
            assert lo == pytest.approx(min(values), rel=1e-5) and hi == pytest.approx(max(values), rel=1e-5)
            assert med == pytest.approx(np.median(values), rel=1e-5)
            assert lo <= q10 <= med <= q90 <= hi and lo < hi, (run, name)
    md = (tables / "ensemble_crests.md").read_text()
    assert md.count("\n| multiphase |") == 5 and md.count("\n| flat |") == 6 and "| extract | H_m |" in md
    findings = (tables / "ensemble_findings.md").read_text()
    rows = [line for line in findings.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert len(rows) == 12 and all(" of 3" in line for line in rows)
    assert all(line.rstrip(" |").rsplit("| ", 1)[1] in ("holds", "does not hold", "undecided", "n/a")
               for line in rows)
    assert "findings hold in more than 50% of the 3 members" in findings


def test_convergence_table_per_scheme_and_statistic(built):
    rows = _rows(built / "results/tables/convergence.csv")
    assert (built / "results/figures/convergence.png").stat().st_size > 0
    stats = [r["statistic"] for r in rows if r["statistic"] != "failed run"]
    assert stats == ["crest_1m_m", "crest_3m_m", "crest_time_1m_s", "crest_time_3m_s"]
    assert {r["scheme"] for r in rows} == {"paper"}
    for r in rows:
        if r["statistic"] == "failed run":  # a blown-up sample is a row with its cause, not a sample
            assert r["cause"] and r["fail_time_s"] and r["sample"] in ("0", "1")
            continue
        assert r["classification"] in ("monotone convergence", "oscillatory", "divergent", "undetermined")
        assert r["statement"]
        if r["n_resolutions"] == "3" and all(r[f"n_d0_{d}"] == "2" for d in D0):
            # the spread of each d0 is set against both changes, the order over all 2^3 choices
            assert len(r["resolved"].split(";")) == 2 and r["ensemble_statement"]
            assert r["choices"] == "8" and 0 <= int(r["choices_converging"]) <= 8
        if r["classification"] == "monotone convergence" and r["p"]:
            assert r["f_inf"] and r["error_bar"] and r["statement"].startswith("converges")
    # the points are speed_accuracy's landslide runs (shared paths, rtol 1e-8)
    for d0 in D0:
        status = built / f"results/speed_accuracy/landslide/paper/d0_{d0}_rtol_1e-08/status.json"
        assert json.loads(status.read_text())["status"] in ("complete", "failed")
    md = (built / "results/tables/convergence.md").read_text()
    assert "## paper" in md and md.count("\n| crest") == 4


def test_convergence_band_is_drawn_from_the_samples_of_each_d0(built):
    """Sample 0 of a point is speed_accuracy's run, sample 1 the same run from perturbed particles:
    they differ, and the table's median and band summarise exactly the two crests."""
    table = _rows(built / "results/tables/convergence.csv")
    rows = {r["statistic"]: r for r in table if r["statistic"] != "failed run"}
    checked = []
    for d0 in D0:
        runs = [built / f"results/speed_accuracy/landslide/paper/d0_{d0}_rtol_1e-08",
                built / f"results/convergence/landslide/paper/d0_{d0}_rtol_1e-08/member_1"]
        stores = [run / "run.zarr" for run in runs]
        if not all(is_complete(store) for store in stores):
            continue  # a blown-up sample is a failed row (test above)
        starts = [json.loads(root_attrs(store)["scene"]).get("start") for store in stores]
        assert starts[1] == {"jitter_d0": 1.0e-3, "seed": 1} and starts[0] != starts[1]
        gauges = [open_group(store, "gauges") for store in stores]
        assert not np.allclose(gauges[0].eta.values, gauges[1].eta.values, equal_nan=True), d0
        for gauge in (1, 3):
            values = [main_crest(*gauge_record(g, float(gauge)), 0.5, 0.05).height_m for g in gauges]
            r = rows[f"crest_{gauge}m_m"]
            assert float(r[f"value_d0_{d0}"]) == pytest.approx(np.median(values), rel=1e-5)
            assert r[f"n_d0_{d0}"] == "2"
            lo, hi = float(r[f"q10_d0_{d0}"]), float(r[f"q90_d0_{d0}"])
            assert lo == pytest.approx(np.quantile(values, 0.1), rel=1e-5)
            assert hi == pytest.approx(np.quantile(values, 0.9), rel=1e-5)
        checked.append(d0)
    assert checked, "no d0 has both samples complete"


def test_completed_targets_are_up_to_date(built):
    assert dry_jobs(built, *TARGETS) == {}


def test_a_new_member_runs_only_its_own_chain(built):
    path = built / "config/quick.yaml"
    original = edit_quick_config(built, lambda c: c["ensemble"].update(members=4))
    try:
        assert dry_jobs(built, "ensemble") == {**MEMBER_JOBS, "ensemble_summary": 1}
        # convergence samples its points with its own members: the ensemble is not its input
        assert dry_jobs(built, *TARGETS) == {**MEMBER_JOBS, "ensemble_summary": 1}
    finally:
        path.write_text(original)
    original = edit_quick_config(built, lambda c: c["convergence"].update(members=3))
    try:  # a third sample per d0: one member run per d0 and the summary
        assert dry_jobs(built, *TARGETS) == {"convergence_member_run": 3, "convergence_summary": 1}
    finally:
        path.write_text(original)
    assert dry_jobs(built, *TARGETS) == {}


def test_convergence_shares_the_speed_accuracy_runs(built):
    """The quick speed_accuracy landslide grid is paper and stabilized at d0 = 0.04, 0.03: its paper
    points are the convergence runs already made, so only the two stabilized runs are left."""
    assert dry_jobs(built, "results/tables/speed_accuracy_landslide.csv") == {
        "speed_accuracy_run": 2, "speed_accuracy_landslide": 1}


# --------------------------------------------------------------------------------------------- target readings
# over ensemble members (readings.members): members 0 and 1 of the ensemble above, both gauge
# origins, the quick height (crest) and one placement: per member one more extraction (the toe's)
# and two more single-phase runs; the shoreline reading is the member's own ensemble chain

READ_MEMBERS = {"members": 2, "placements": ["still_water"]}
READ_JOBS = {"ensemble_readings_extract": 1, "ensemble_readings_setup": 2, "ensemble_readings_run": 2}


@pytest.fixture(scope="module")
def read_members(built):
    edit_quick_config(built, lambda c: c["readings"].update(READ_MEMBERS))
    # the member's own reading (shoreline, crest, still water) is its ensemble chain: not rerun
    assert dry_jobs(built, "readings") == {k: 2 * v for k, v in READ_JOBS.items()} | {"readings_table": 1}
    return build_targets(built, "readings over 2 members (quick)", "readings")


def test_readings_count_each_finding_over_the_members(read_members):
    rows = _rows(read_members / "results/tables/readings.csv")
    assert [(r["origin"], r["height"], r["placement"]) for r in rows] == [
        ("shoreline", "crest", "still_water"), ("toe", "crest", "still_water")]
    for r in rows:
        assert r["members"] == "2" and r["member_runs"] == "0 1" and r["findings"] == "12"
        per_member = [int(k) for k in r["holds"].split()]
        held_by = [int(r[f"finding_{i}"]) for i in range(1, 13)]
        assert len(per_member) == 2 and sum(per_member) == sum(held_by) and max(held_by) <= 2
        # over 2 members at share 0.5: a finding holds when both hold it, is undecided with one
        assert int(r["hold_over_members"]) == held_by.count(2) and int(r["undecided"]) == held_by.count(1)
    md = (read_members / "results/tables/readings.md").read_text()
    assert "ensemble members 0 .. 1" in md and md.count(", 2 members) |") == 2
    # the shoreline reading on member k is member k's ensemble chain: the H column summarises
    # those extracts (median [10%, 90%] over the members)
    H = [root_attrs(read_members / f"results/ensemble/member_{k}/extract/extract.zarr")["H_m"] for k in (0, 1)]
    cell = f"{np.median(H):.4f} [{np.quantile(H, 0.1):.4f}, {np.quantile(H, 0.9):.4f}]"
    line = [x for x in md.splitlines() if x.startswith("| shoreline | crest | still_water | 0.")]
    assert len(line) == 1 and f" | {cell} | " in line[0], (line, cell)


def test_a_members_toe_reading_runs_from_that_members_record(read_members):
    Hs = []
    for k in (0, 1):
        member = read_members / f"results/ensemble/member_{k}"
        multi = member / "multiphase/run/run.zarr"
        gauges = gauges_from(open_group(multi, "gauges"), open_group(multi, "gauges_by_origin"), "toe")
        base = member / "readings/toe/crest"
        ex = root_attrs(base / "extract/extract.zarr")
        assert ex["H_m"] == pytest.approx(main_crest(*gauge_record(gauges, 1.0)).height_m, rel=1e-12)
        Hs.append(ex["H_m"])
        for variant in ("flat", "bed"):
            run = base / f"still_water/{variant}/run"
            status = json.loads((run / "status.json").read_text())["status"]
            assert status in ("complete", "failed")
            scene = json.loads(root_attrs(base / f"still_water/{variant}/setup/particles.zarr")["scene"])
            assert scene["start"] == {"jitter_d0": 1.0e-3, "seed": k}  # the member's start, inherited
            assert scene["fluid"][-1]["rectangle"]["z_m"] == [0.0, ex["H_m"]]
    assert Hs[0] != Hs[1]  # the members' records differ, so do their columns


def test_a_new_readings_member_runs_only_its_own_readings(read_members):
    assert dry_jobs(read_members, "readings") == {}
    path = read_members / "config/quick.yaml"
    original = edit_quick_config(read_members, lambda c: c["readings"].update(members=3))
    try:  # member 2's ensemble chain exists: its toe extraction, two runs and the table
        assert dry_jobs(read_members, "readings") == {**READ_JOBS, "readings_table": 1}
    finally:
        path.write_text(original)
