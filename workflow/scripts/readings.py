"""Adapter of rule readings_table: the paper's findings under each reading (docs/model.md §7.4).

A reading is (gauge origin, wave height, column placement). For each member (the main chain, or
ensemble members 0 .. readings.members - 1) and each reading, the multiphase record and the two
single-phase runs of that reading's column are read at that origin, the crests tabled
(mps.analysis.crest_table) and the findings evaluated with the crest heights of that reading
(mps.analysis.paper_findings); mps.ensemble.readings_summary counts them over the members. This
file only reads stores and writes the table.
"""

import csv
import json

import numpy as np
from _adapter import start, store_in  # workflow/scripts is on sys.path of a script: job

from mps.analysis import crest_table, gauge_record, gauges_from, paper_findings, run_up, snapshot_index
from mps.ensemble import readings_markdown, readings_summary, summarize
from mps.store import open_group, root_attrs

cfg = start(snakemake)  # noqa: F821
sm = snakemake  # noqa: F821
crest_cfg, tol = cfg["crest"], cfg["findings"]
g1, g3 = sm.params.gauges_m
readings = [tuple(r) for r in sm.params.readings]
default = tuple(sm.params.default)
members = [None if m < 0 else m for m in sm.params.members]  # None: the main chain
share = float(sm.params.share)
variants = ("flat", "bed")


def open_run(run_dir):
    """(gauges, gauges_by_origin or None, snapshots, d0) of a complete run; None if it failed."""
    status = store_in(run_dir, "status.json")
    if status.exists() and json.loads(status.read_text())["status"] != "complete":
        return None
    path = store_in(run_dir, "run.zarr")
    by_origin = open_group(path, "gauges_by_origin") if (path / "gauges_by_origin").exists() else None
    return (open_group(path, "gauges"), by_origin, open_group(path, "snapshots"),
            json.loads(root_attrs(path)["scene"])["d0"])


def records_at(run, origin):
    gauges = gauges_from(run[0], run[1], origin)
    t, e1 = gauge_record(gauges, g1)
    _, e3 = gauge_record(gauges, g3)
    return t, np.vstack([e1, e3])


t_ru = tol["run_up_time_s"]
findings = {r: [] for r in readings}
notes = {r: [] for r in readings}  # the runs that failed, "variant" or "member k variant"
columns = {r: [] for r in readings}  # (H, W, V) per member
d0 = None
for i, member in enumerate(members):
    label = "main chain" if member is None else f"member {member}"
    multi = open_run(sm.input.multiphase[i])
    if multi is None:
        raise SystemExit(f"[readings] the multiphase run {sm.input.multiphase[i]} ({label}) failed: "
                         "no reading can be evaluated on it")
    d0 = multi[3]
    for k, reading in enumerate(readings):
        origin, height, placement = reading
        at = i * len(readings) + k  # member by member, reading by reading (readings_inputs)
        ex = root_attrs(store_in(sm.input.extracts[at], "extract.zarr"))
        columns[reading].append((ex["H_m"], ex["W_m"], ex["V_m2"]))
        records = {"multiphase": records_at(multi, origin)}
        run_ups, failed = {}, []
        for j, variant in enumerate(variants):
            run = open_run(sm.input.runs[2 * at + j])
            if run is None:  # a blow-up: no record, the findings that need it do not hold
                failed.append(variant)
                t = records["multiphase"][0]
                records[variant] = (t, np.full((2, len(t)), np.nan))
                run_ups[variant] = float("nan")
                continue
            records[variant] = records_at(run, origin)
            snaps = run[2]
            try:
                s = snapshot_index(snaps.time.values, t_ru)
                run_ups[variant] = run_up(snaps.x.values[s], snaps.z.values[s], snaps.kind.values, run[3])
            except ValueError as err:
                print(f"[readings] run-up of {variant} ({label}, {reading}): {err}")
                run_ups[variant] = float("nan")
        table = crest_table(records, [g1, g3], crest_cfg["hump_fraction"], crest_cfg["prominence_fraction"])
        found = paper_findings(table, run_ups, tol, height=height)
        findings[reading].append(found)
        notes[reading] += [v if member is None else f"member {member} {v}" for v in failed]
        print(f"[readings] {label}, {origin} / {height} / {placement}: H = {ex['H_m']:.4f} m, "
              f"W = {ex['W_m']:.4f} m, {sum(f.holds is True for f in found)} of {len(found)} hold"
              + (f" (failed: {failed})" if failed else ""))


def column_cell(reading, j, digits):
    """H, W or V (j = 0, 1, 2) of a reading: its value, or median [10%, 90%] over the members."""
    s = summarize([c[j] for c in columns[reading]])
    if len(members) == 1:
        return f"{s.median:.{digits}f}"
    return f"{s.median:.{digits}f} [{s.q10:.{digits}f}, {s.q90:.{digits}f}]"


rows = readings_summary(findings, share)
claims = [f.claim for f in next(iter(findings.values()))[0]]
n = len(claims)
member_names = " ".join("main" if m is None else str(m) for m in members)
with open(sm.output.table, "w", newline="") as fh:
    w = csv.writer(fh)
    w.writerow(["origin", "height", "placement", "default", "H_m", "W_m", "V_m2", "failed_runs", "members",
                "member_runs", "findings", "hold_over_members", "undecided", "holds",
                *[f"finding_{i}" for i in range(1, n + 1)]])
    for r in rows:
        key = (r["origin"], r["height"], r["placement"])
        H, W, V = (summarize([c[j] for c in columns[key]]).median for j in range(3))
        w.writerow([*key, key == default, round(H, 4), round(W, 4), round(V, 5), "; ".join(notes[key]),
                    r["members"], member_names, r["findings"], r["hold"], r["undecided"],
                    " ".join(map(str, r["holds"])), *r["held_by"]])

runs_on = ("the unperturbed main chain (one run set per reading)" if members == [None] else
           f"ensemble members {members[0]} .. {members[-1]} (start.seed = member, jitter "
           "ensemble.perturbation_d0; one run set per member and reading); a finding holds over the "
           f"members when it holds in more than {share:.0%} of them (ensemble.share)")
header = "\n".join([
    "# The paper's findings under each reading",
    "",
    "Computed by the `readings` target (mps.analysis.paper_findings per member and reading, counted "
    "by mps.ensemble.readings_summary); docs/model.md §7.4 states the readings, §8 the findings. "
    f"Resolution d0 = {d0} m; runs: {runs_on}; tolerances: config section compare.findings. Gauge "
    f"origin: where the {g1:g} m and {g3:g} m gauges and H are measured from; height: the wave height "
    "of H and of the crests the findings compare; placement: where the water column stands.",
])
body = readings_markdown(rows, claims, header, default)
over = "" if len(members) == 1 else ", median [10%, 90%] over the members"
col_lines = ["", f"Columns (V, H, W of each reading{over}, docs/model.md §7.1):", "",
             "| gauge origin | height | column placement | V [m²] | H [m] | W [m] | failed runs |",
             "|---|---|---|---|---|---|---|"]
for key in readings:
    col_lines.append(f"| {key[0]} | {key[1]} | {key[2]} | {column_cell(key, 2, 5)} | {column_cell(key, 0, 4)} | "
                     f"{column_cell(key, 1, 4)} | {', '.join(notes[key]) or '-'} |")
with open(sm.output.markdown, "w") as fh:
    fh.write(body + "\n".join(col_lines) + "\n")
print(f"[readings] {len(rows)} readings x {len(members)} member(s) -> {sm.output.markdown}")
