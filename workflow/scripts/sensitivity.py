"""Adapter of rule sensitivity_gauges: the landslide's gauge records for every rho_s together.

Crests come from ``mps.analysis`` (main_crest through crest_table); this file only reads the
run stores, draws and writes.
"""

import csv
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from _adapter import start, store_in  # noqa: E402

from mps.analysis import crest_table, gauge_record  # noqa: E402
from mps.store import open_group, root_attrs  # noqa: E402

sm = snakemake  # noqa: F821
cfg = start(sm)
rhos = json.loads(sm.params.rho_s)
gauges_m = cfg["gauges_m"]
records, d0 = {}, {}
for rho, run_dir in zip(rhos, sm.input.runs, strict=True):
    store = store_in(run_dir, "run.zarr")
    scene = json.loads(root_attrs(store)["scene"])
    stored = scene["physics"]["solid"]["density_kg_m3"]
    if stored != float(rho):
        raise ValueError(f"run {run_dir}: rho_s {stored} kg/m^3 in the store, expected {rho}")
    g = open_group(store, "gauges")
    rows = [gauge_record(g, x) for x in gauges_m]
    records[rho] = (rows[0][0], np.vstack([eta for _, eta in rows]))
    d0[rho] = scene["d0"]
table = crest_table(records, gauges_m, cfg["crest"]["hump_fraction"], cfg["crest"]["prominence_fraction"])

fields = ["rho_s_kg_m3", "d0_m"]
for x in gauges_m:
    fields += [f"crest_{x:g}m_m", f"crest_time_{x:g}m_s"]
fields.append(f"travel_{gauges_m[0]:g}m_to_{gauges_m[1]:g}m_s" if len(gauges_m) > 1 else "travel_s")
with open(sm.output.table, "w", newline="") as fh:
    w = csv.writer(fh)
    w.writerow(fields)
    for rho in rhos:
        row = [rho, d0[rho]]
        for c in table[rho]["crests"]:
            row += [round(c.height_m, 4), round(c.time_s, 4)]
        travel = table[rho]["travel_s"]
        row.append(round(travel, 4) if np.isfinite(travel) else "")
        w.writerow(row)
        crests = zip(table[rho]["crests"], gauges_m, strict=True)
        print(f"[sensitivity] rho_s {rho}: " + ", ".join(
            f"crest {c.height_m:.4f} m at {c.time_s:.2f} s ({x:g} m)" for c, x in crests))

fig, axes = plt.subplots(len(gauges_m), 1, figsize=(8, 2.6 * len(gauges_m) + 0.6), sharex=True, squeeze=False)
colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.85, len(rhos)))
for k, (ax, x) in enumerate(zip(axes[:, 0], gauges_m, strict=True)):
    for rho, colour in zip(rhos, colours, strict=True):
        t, eta = records[rho]
        ax.plot(t, eta[k], color=colour, lw=1.2, label=f"rho_s = {rho} kg/m^3")
        c = table[rho]["crests"][k]
        if np.isfinite(c.height_m):
            ax.plot([c.time_s], [c.height_m], "o", ms=4, color=colour)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_ylabel("water level [m]")
    ax.set_title(f"x = {x:g} m", fontsize=10)
    ax.set_xlim(*cfg["plot"]["t_range_s"])
axes[-1, 0].set_xlabel("t [s]")
axes[0, 0].legend(fontsize=8, loc="upper right")
fig.suptitle(f"Landslide, sediment density sensitivity (d0 = {d0[rhos[0]]:g} m)", fontsize=10)
fig.tight_layout()
fig.savefig(sm.output.figure, dpi=cfg["plot"]["dpi"])
plt.close(fig)
