"""Adapter of rule stability_summary: the outcome map of every alpha_dt x beta x scheme per case.

Outcomes are the engine's own (``--status`` JSON: complete, or failed at step/time with the
cause of the tripped watch in ``mps.checks``); the measures of completed runs come from
``mps.studies`` (hydrostatic_measures; surge_front_error; interior_surface_share of the
diagnostics) and ``mps.analysis`` (main_crest at each gauge of the landslide). This file only
reads, draws, writes.
"""

import csv
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from _adapter import start, store_in  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402

from mps.analysis import gauge_record, main_crest  # noqa: E402
from mps.store import open_group, root_attrs  # noqa: E402
from mps.studies import hydrostatic_measures, interior_surface_share, surge_front_error  # noqa: E402

sm = snakemake  # noqa: F821
cfg = start(sm)
points = sm.params.points
NAN = float("nan")
DT_MAX = cfg["dt_max_s"]
MEASURE = {"hydrostatic": ("noise", "pressure noise std/mean of the lowest row"),
           "dam_break": ("rms_dZ", "RMS of dZ vs Martin & Moyce"),
           "landslide": None}
# the landslide's columns: crest height and time at each gauge of its scene (as the ensemble's)
GAUGES = [float(x) for x in sm.params.landslide_gauges_m]
CREST_FIELDS = [f for x in GAUGES for f in (f"crest_{x:g}m_m", f"crest_time_{x:g}m_s")]
if GAUGES:
    MEASURE["landslide"] = (f"crest_{GAUGES[0]:g}m_m", f"crest height at the {GAUGES[0]:g} m gauge")
EXTRA = {"hydrostatic": ["mean_ratio", "noise", "false_surface", "samples"], "dam_break": ["rms_dZ"],
         "landslide": CREST_FIELDS}


def read_point(case, p, run_dir):
    status = json.loads((Path(run_dir) / "status.json").read_text())
    row = {"case": case, "scheme": p["scheme"], "alpha_dt": float(p["alpha"]), "beta": float(p["beta"]),
           "dt_max_s": DT_MAX, "status": status["status"], "step": status.get("step"), "time_s": status.get("time"),
           "cause": status.get("cause", ""), "detail": status.get("detail", ""),
           "wall_time_s": status.get("wall_time_s", NAN),
           "lost_volume_m2": (status.get("excluded") or {}).get("lost_volume_m2", NAN)}
    row.update({k: (0 if k == "samples" else NAN) for k in EXTRA[case]})
    row["interior_surface_pct"] = NAN
    if status["status"] != "complete":
        return row
    store = store_in(run_dir, "run.zarr")
    attrs = root_attrs(store)
    scene = json.loads(attrs["scene"])
    row["interior_surface_pct"] = 100.0 * interior_surface_share(open_group(store, "diagnostics"),
                                                                 attrs["particle_counts"])
    if case == "hydrostatic":
        h = cfg["hydrostatic"]
        m = hydrostatic_measures(open_group(store, "snapshots"), scene["d0"],
                                 scene["physics"]["liquid"]["density_kg_m3"], scene["physics"]["gravity_m_s2"],
                                 sm.params.water_top_m, scene["t_end"] - h["measure_last_s"])
        row.update(mean_ratio=m["mean_ratio"], noise=m["noise"], false_surface=m["false_surface"],
                   samples=m["samples"])
    elif case == "landslide":
        g = open_group(store, "gauges")
        c = cfg["landslide"]["crest"]
        for x in GAUGES:
            crest = main_crest(*gauge_record(g, x), c["hump_fraction"], c["prominence_fraction"])
            row.update({f"crest_{x:g}m_m": crest.height_m, f"crest_time_{x:g}m_s": crest.time_s})
    else:
        g = open_group(store, "gauges")
        try:
            err = surge_front_error(g.time.values, g.x_front.values, sm.params.column_width_m,
                                    scene["physics"]["gravity_m_s2"], tuple(cfg["dam_break"]["t_range"]))
            row["rms_dZ"] = err["rms_dZ"]
        except ValueError as exc:  # t_end before the last reference T
            print(f"[stability] {case} {p}: {exc}")
    return row


def cell(v):
    if isinstance(v, float):
        return "" if not np.isfinite(v) else f"{v:.6g}"
    return "" if v is None else v


tables = {}
for case in sm.params.cases:
    rows = [read_point(case, p, d) for p, d in zip(points[case], getattr(sm.input, case), strict=True)]
    tables[case] = rows
    extra = [*EXTRA[case], "interior_surface_pct"]
    fields = ["case", "scheme", "alpha_dt", "beta", "dt_max_s", "status", "step", "time_s", "cause", "detail",
              "wall_time_s", "lost_volume_m2", *extra]
    with open(getattr(sm.output, f"table_{case}"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(fields)
        for r in rows:
            w.writerow([cell(r[f]) for f in fields])
    n_fail = sum(r["status"] != "complete" for r in rows)
    print(f"[stability] {case}: {len(rows)} points, {n_fail} failed")

# ----------------------------------------------------------------------------- charts
alphas, schemes = cfg["alpha_dt"], cfg["schemes"]
for case, rows in tables.items():
    key, name = MEASURE[case]
    betas = sm.params.betas[case]
    values = np.array([r[key] for r in rows if r["status"] == "complete"], dtype=float)
    values = values[np.isfinite(values)]
    norm = Normalize(*(values.min(), values.max()) if len(values) else (0.0, 1.0))
    cmap = plt.get_cmap("viridis")
    width = max(4.4, 1.0 * len(alphas) + 0.8)  # one inch per alpha_dt column, so the cell texts fit
    fig, axes = plt.subplots(1, len(schemes), figsize=(width * len(schemes) + 1.2, 4.0), squeeze=False,
                             layout="constrained")
    for ax, scheme in zip(axes[0], schemes, strict=True):
        for r in rows:
            if r["scheme"] != scheme:
                continue
            i, j = alphas.index(r["alpha_dt"]), betas.index(r["beta"])
            if r["status"] == "complete":
                v = r[key]
                color = cmap(norm(v)) if np.isfinite(v) else "lightgray"
                text = f"ok\n{key}\n{v:.3g}" if np.isfinite(v) else "ok"
                if case == "hydrostatic" and np.isfinite(r["false_surface"]):
                    text += f"\nfalse s. {r['false_surface']:.1f}"
                text += f"\np=0 in {r['interior_surface_pct']:.1f}%"
                tcolor = "w" if np.isfinite(v) and norm(v) < 0.6 else "k"
            else:
                color, tcolor = "#f4a6a6", "k"
                text = f"FAILED\nt = {r['time_s']:.3f}\n{r['cause']}"
            ax.add_patch(plt.Rectangle((i - 0.5, j - 0.5), 1, 1, color=color, ec="w", lw=2))
            ax.text(i, j, text, ha="center", va="center", fontsize=6.5, color=tcolor)
        ax.set_xlim(-0.5, len(alphas) - 0.5)
        ax.set_ylim(-0.5, len(betas) - 0.5)
        ax.set_xticks(range(len(alphas)), [f"{a:g}" for a in alphas])
        ax.set_yticks(range(len(betas)), [f"{b:g}" for b in betas])
        ax.set_xlabel("alpha_dt (Courant number, eq. 4)")
        ax.set_ylabel("beta (free surface, eq. 15)")
        ax.set_title(scheme, fontsize=10)
    sc = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sc, ax=axes[0].tolist(), label=f"{key} (completed runs)")
    fig.suptitle(f"Stability, {case.replace('_', ' ')}: outcome (red = failed, engine watch) and {name}\n"
                 f"time.dt_max_s = {DT_MAX:g} s (raised from 1 ms so that alpha_dt sets dt)", fontsize=9)
    fig.savefig(getattr(sm.output, f"fig_{case}"), dpi=cfg["plot"]["dpi"], bbox_inches="tight")
    plt.close(fig)

# ----------------------------------------------------------------------------- markdown
lines = ["# Stability map", "",
         f"Every run with time.dt_max_s = {DT_MAX:g} s (raised from the 1 ms default so that the Courant "
         "number alpha_dt sets dt; output times still cap a step at their interval). A failure is the "
         "engine's own watch (mps.checks) as recorded by `--status`.", ""]
for case, rows in tables.items():
    key, name = MEASURE[case]
    betas = sm.params.betas[case]
    lines += [f"## {case.replace('_', ' ')}", "",
              f"Cell: `ok <{key}> / <p=0 inside>` ({name}; mean share of the fluid particles flagged free "
              "surface with a full neighbourhood, diagnostics n_interior_surface) or `FAILED t=<s> <cause>`.", ""]
    for scheme in schemes:
        lines += [f"**{scheme}**", "", "| beta \\ alpha_dt | " + " | ".join(f"{a:g}" for a in alphas) + " |",
                  "|---" * (len(alphas) + 1) + "|"]
        for b in betas:
            cells = []
            for a in alphas:
                r = next(r for r in rows if r["scheme"] == scheme and r["alpha_dt"] == a and r["beta"] == b)
                if r["status"] == "complete":
                    v = r[key]
                    cells.append((f"ok {v:.3g}" if np.isfinite(v) else "ok") + f" / {r['interior_surface_pct']:.1f}%")
                else:
                    cells.append(f"FAILED t={r['time_s']:.3f} {r['cause']}")
            lines.append(f"| {b:g} | " + " | ".join(cells) + " |")
        lines.append("")
Path(sm.output.markdown).write_text("\n".join(lines))
