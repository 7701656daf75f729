"""The readings of the paper (docs/model.md §7.4): heights by reading, gauges by origin, findings
per reading counted over one or several members (mps.analysis, mps.ensemble)."""

import numpy as np
import pytest
import xarray as xr

from mps.analysis import (
    Finding,
    crest_height,
    crest_ratio,
    crest_table,
    gauges_from,
    main_crest,
    paper_findings,
)
from mps.ensemble import readings_markdown, readings_summary
from tests.unit.test_analysis import TOL, T, _records, bump


def test_crest_height_by_reading():
    c = main_crest(T, bump(1.0, 0.10) - bump(1.4, 0.03))
    assert crest_height(c, "crest") == c.height_m == pytest.approx(0.10, abs=1e-3)
    assert crest_height(c, "crest_to_trough") == pytest.approx(0.13, abs=2e-3)
    with pytest.raises(ValueError, match="height 'peak'"):
        crest_height(c, "peak")


def test_findings_compare_crest_to_trough_heights_under_that_reading():
    """The single-phase crests are 0.8 of the multiphase crest (finding holds by crest), but the
    multiphase wave is followed by a deep trough, so crest-to-trough the ratio is 0.54: the
    ratio findings fail under that reading and the others are unchanged."""
    rec = _records()
    t, eta = rec["multiphase"]
    rec["multiphase"] = (t, np.vstack([eta[0] - bump(1.3, 0.072), eta[1]]))
    table = crest_table(rec, [1.0, 3.0])
    by_crest = paper_findings(table, {"flat": 0.05, "bed": 0.04}, TOL)
    by_wave = paper_findings(table, {"flat": 0.05, "bed": 0.04}, TOL, height="crest_to_trough")
    assert [f.holds for f in by_crest] == [True] * 12
    m1, f1 = table["multiphase"]["crests"][0], table["flat"]["crests"][0]
    ratio = crest_ratio(table, "flat", "multiphase", 0, "crest_to_trough")
    assert ratio == f1.wave_height_m / m1.wave_height_m and ratio < 0.7  # outside 0.8 +- 0.1
    changed = [i + 1 for i, (a, b) in enumerate(zip(by_crest, by_wave, strict=True)) if a.holds != b.holds]
    assert changed == [4, 5]


def test_gauges_from_takes_the_scene_group_or_the_origin_slice():
    eta = np.arange(12.0).reshape(2, 6)
    coords = {"time": np.arange(6.0), "gauge_x": ("gauge", [1.0, 3.0])}
    own = xr.Dataset({"eta": (("gauge", "time"), eta)}, coords=coords, attrs={"origin": "shoreline"})
    by = xr.Dataset({"eta": (("origin", "gauge", "time"), np.stack([eta, eta + 100]))},
                    coords={"origin": ["shoreline", "toe"], "time": np.arange(6.0), "gauge_x": ("gauge", [1.0, 3.0])})
    assert gauges_from(own, by, None) is own and gauges_from(own, by, "shoreline") is own
    toe = gauges_from(own, by, "toe")
    assert np.array_equal(toe.eta.values, eta + 100) and toe.eta.dims == ("gauge", "time")
    with pytest.raises(ValueError, match="'far_wall'"):
        gauges_from(own, by, "far_wall")
    with pytest.raises(ValueError, match="'toe'"):
        gauges_from(own, None, "toe")


def _findings(holds):
    return [Finding(f"claim {i}", "p", "o", "c", h) for i, h in enumerate(holds, 1)]


def test_readings_summary_one_member_and_several():
    one = {("shoreline", "crest", "still_water"): [_findings([True, False, None, True])],
           ("toe", "crest", "still_water"): [_findings([False, False, True, True])]}
    rows = readings_summary(one)
    assert [r["holds"] for r in rows] == [[2], [2]]
    assert rows[0]["held_by"] == [1, 0, 0, 1] and rows[0]["members"] == 1 and rows[0]["findings"] == 4
    assert (rows[1]["origin"], rows[1]["height"], rows[1]["placement"]) == ("toe", "crest", "still_water")
    md = readings_markdown(rows, [f"claim {i}" for i in range(1, 5)], "# t", ("shoreline", "crest", "still_water"))
    assert "| shoreline (default) | crest | still_water | 2 of 4 | 1, 4 |" in md
    assert "| toe | crest | still_water | 2 of 4 | 3, 4 |" in md and "4. claim 4" in md

    ens = {("toe", "crest_to_trough", "still_water_toe"): [_findings([True, True]), _findings([True, False]),
                                                          _findings([False, False])]}
    (row,) = readings_summary(ens)
    assert row["holds"] == [2, 1, 0] and row["held_by"] == [2, 1] and row["members"] == 3
    # over the members: claim 1 holds in 2 of 3 (> 50%), claim 2 in 1 of 3 (does not hold)
    assert row["verdicts"] == ["holds", "does not hold"] and row["hold"] == 1 and row["undecided"] == 0
    md = readings_markdown([row], ["a", "b"])
    assert "| 1 of 2 | 0-2 of 2 (mean 1.0, 3 members) | 1* (2/3), 2 (1/3) |" in md
    assert "in more than 50% of them" in md


def test_readings_verdicts_over_members_follow_the_share_and_count_na():
    """Four members: claim 1 holds in 2 (a tie at share 0.5: undecided), claim 2 in 3, claim 3
    in none and is n/a in all four; with share 0.25 claim 1 holds (2 > 1) and claim 2 too."""
    members = [_findings([True, True, None]), _findings([True, True, None]),
               _findings([False, True, None]), _findings([False, False, None])]
    (row,) = readings_summary({("toe", "crest", "still_water"): members})
    assert row["held_by"] == [2, 3, 0] and row["na_by"] == [0, 0, 4]
    assert row["verdicts"] == ["undecided", "holds", "n/a"] and (row["hold"], row["undecided"]) == (1, 1)
    md = readings_markdown([row], ["a", "b", "c"], default=("toe", "crest", "still_water"))
    assert "| toe (default) | crest | still_water | 1 of 3 (1 undecided) | 0-2 of 3 (mean 1.2, 4 members) " \
           "| 1 (2/4), 2* (3/4) |" in md
    (low,) = readings_summary({("toe", "crest", "still_water"): members}, share=0.25)
    assert low["verdicts"] == ["holds", "holds", "n/a"] and low["hold"] == 2
    assert "in more than 25% of them" in readings_markdown([low], ["a", "b", "c"])
    # one member: a finding holds over it exactly when it holds in it
    (one,) = readings_summary({("toe", "crest", "still_water"): members[2:3]})
    assert one["verdicts"] == ["does not hold", "holds", "n/a"] and one["hold"] == one["holds"][0] == 1


def test_readings_summary_refuses_uneven_members():
    with pytest.raises(ValueError, match="3 findings"):
        readings_summary({("a", "crest", "still_water"): [_findings([True, True]), _findings([True] * 3)]})
    with pytest.raises(ValueError, match="no member"):
        readings_summary({("a", "crest", "still_water"): []})
