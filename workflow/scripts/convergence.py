"""Adapter of rule convergence_summary: the landslide's crests against d0, per scheme.

Each point (scheme, d0) is sampled by its run (speed_accuracy's landslide run) and its members,
the same run from perturbed particles (one ``status.json`` each; a blow-up is a row with its
cause, not a sample). Crests come from ``mps.analysis.main_crest``. Per d0 the samples' median,
10-90% band and spread (``mps.convergence.band_half_width``); on the medians the observed order,
Richardson estimate and GCI error bar (``observed_order`` / ``summary``, three finest d0 that ran
to the end), each change between d0 against the spreads (``resolved_by_ensemble``) and the order
over every choice of one sample per d0 (``ensemble_order``). This file only reads the stores,
calls them, draws and writes.
"""

import csv
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from _adapter import start, store_in  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402

from mps.analysis import gauge_record, main_crest  # noqa: E402
from mps.convergence import (  # noqa: E402
    MONOTONE,
    band_half_width,
    ensemble_order,
    observed_order,
    resolved_by_ensemble,
    successive_ratios,
    summary,
)
from mps.ensemble import summarize  # noqa: E402
from mps.store import open_group  # noqa: E402

sm = snakemake  # noqa: F821
cfg = start(sm)
points = sm.params.points  # coarse to fine per scheme (common.smk conv_points)
gauges_m = sm.params.gauges_m
crest_cfg = cfg["crest"]
n_members = int(cfg["members"])
schemes = list(dict.fromkeys(p["scheme"] for p in points))
d0_all = sorted({float(p["d0"]) for p in points}, reverse=True)
STATS = [(f"crest_{x:g}m_m", "m", f"crest height at {x:g} m", i, "height_m") for i, x in enumerate(gauges_m)]
STATS += [(f"crest_time_{x:g}m_s", "s", f"crest time at {x:g} m", i, "time_s") for i, x in enumerate(gauges_m)]
NAN = float("nan")

# ------------------------------------------------------------------------------ read every sample
# sample 0 of a point is its run, sample k >= 1 its member k (params.members, in input order)
samples = [(p["scheme"], float(p["d0"]), 0, run_dir) for p, run_dir in zip(points, sm.input.runs, strict=True)]
samples += [(m["scheme"], float(m["d0"]), int(m["member"]), run_dir)
            for m, run_dir in zip(sm.params.members, sm.input.members, strict=True)]
sampled = {s: {d: {} for d in d0_all} for s in schemes}  # scheme -> d0 -> sample -> statistic -> value
failed = []  # (scheme, d0, sample, status record)
for scheme, d0, k, run_dir in samples:
    status = json.loads((Path(run_dir) / "status.json").read_text())
    if status["status"] != "complete":
        failed.append((scheme, d0, k, status))
        print(f"[convergence] {scheme} d0 = {d0:g} sample {k}: failed at t = {status['time']:.3f} s "
              f"({status['cause']})")
        continue
    g = open_group(store_in(run_dir, "run.zarr"), "gauges")
    crests = [main_crest(*gauge_record(g, x), crest_cfg["hump_fraction"], crest_cfg["prominence_fraction"])
              for x in gauges_m]
    sampled[scheme][d0][k] = {name: float(getattr(crests[i], attr)) for name, _, _, i, attr in STATS}


def sample_values(scheme, d0, name):
    """The finite values of a statistic over the samples of one point that ran to the end."""
    v = np.array([s[name] for s in sampled[scheme][d0].values()], dtype=float)
    return v[np.isfinite(v)]


def short(text):
    """A CSV cell at 4 significant digits for the Markdown table ('-' if empty)."""
    try:
        return f"{float(text):.4g}"
    except ValueError:
        return text or "-"


def cell(v):
    return "" if not np.isfinite(v) else f"{v:.6g}"


# ------------------------------------------------------------------------------ order per scheme and statistic
per_d0 = [f"{kind}_d0_{d:g}" for d in d0_all for kind in ("value", "q10", "q90", "n")]
fields = ["scheme", "statistic", "unit", *per_d0, "n_resolutions", "classification", "R", "p", "f_inf",
          "error_bar", "gci_fine", "ratios", "changes", "spreads", "resolved", "ensemble_statement",
          "choices", "choices_converging", "choices_p", "choices_f_inf", "statement", "sample", "fail_time_s",
          "cause"]
rows, orders, choices = [], {}, {}
for scheme in schemes:
    for name, unit, _, _, _ in STATS:
        row = dict.fromkeys(fields, "")
        row.update(scheme=scheme, statistic=name, unit=unit)
        h, f, spread, sets = [], [], [], []  # coarse to fine, d0 with at least one finite sample
        for d in d0_all:
            v = sample_values(scheme, d, name)
            band = summarize(v)
            q10, med, q90 = band.q10, band.median, band.q90
            row.update({f"value_d0_{d:g}": cell(med), f"q10_d0_{d:g}": cell(q10), f"q90_d0_{d:g}": cell(q90),
                        f"n_d0_{d:g}": str(len(v))})
            if len(v):
                h.append(d)
                f.append(med)
                spread.append(band_half_width(v) if len(v) > 1 else NAN)  # one sample has no spread
                sets.append(v)
        row["n_resolutions"] = len(h)
        if len(h) < 3:
            row["statement"] = (f"{len(h)} resolution(s) ran to the end with this crest: an observed order "
                                "needs three")
            rows.append(row)
            continue
        order = observed_order(h, f)
        orders[(scheme, name)] = order
        check = None
        if n_members > 1 and np.all(np.isfinite(spread)):
            check = resolved_by_ensemble(h, f, spread)
            row.update(changes=";".join(f"{c:+.4g}" for c in check.changes),
                       spreads=";".join(f"{x:.4g}" for x in check.spreads),
                       resolved=";".join("yes" if r else "no" for r in check.resolved),
                       ensemble_statement=check.statement)
        elif n_members > 1:
            row["ensemble_statement"] = "spread unknown: a d0 has fewer than two samples that ran to the end"
        if n_members > 1:
            e = ensemble_order(h, sets)
            choices[(scheme, name)] = e
            row.update(choices=str(e.n_combinations), choices_converging=str(e.counts[MONOTONE]),
                       choices_p=";".join(cell(x) for x in e.p), choices_f_inf=";".join(cell(x) for x in e.f_inf))
        row.update(classification=order.classification, R=cell(order.R), p=cell(order.p), f_inf=cell(order.f_inf),
                   error_bar=cell(order.error_bar), gci_fine=cell(order.gci_fine),
                   ratios=";".join(f"{r:.3g}" for r in successive_ratios(h, f)),
                   statement=summary(order, unit, check))
        rows.append(row)
for scheme, d0, k, status in failed:
    row = dict.fromkeys(fields, "")
    row.update(scheme=scheme, statistic="failed run", sample=str(k), **{f"value_d0_{d0:g}": "failed"},
               fail_time_s=f"{float(status['time']):.4g}", cause=f"{status['cause']}: {status.get('detail', '')}",
               statement=f"d0 = {d0:g} sample {k} failed at t = {float(status['time']):.3g} s: not a sample")
    rows.append(row)

with open(sm.output.table, "w", newline="") as fh:
    w = csv.DictWriter(fh, fieldnames=fields)
    w.writeheader()
    w.writerows(rows)


def choices_text(e):
    """The order over every choice of one sample per d0, for the Markdown table."""
    if e is None:
        return "-"
    text = f"{e.counts[MONOTONE]} of {e.n_combinations} converge"
    if np.isfinite(e.p[1]):
        p10, p50, p90 = e.p
        f10, f50, f90 = e.f_inf
        text += f"; p {p50:.2g} [{p10:.2g}, {p90:.2g}], f_inf {f50:.4g} [{f10:.4g}, {f90:.4g}]"
    return text


seeds = "seed 1" if n_members == 2 else f"seeds 1-{n_members - 1}"
lines = ["# Resolution convergence of the landslide's crests", "",
         "The landslide (speed_accuracy.landslide.run) at each d0, PPE rtol "
         f"{cfg['rtol']:g}; crests by mps.analysis.main_crest. Each d0 is sampled {n_members} time(s): its run"
         + (f" and {n_members - 1} run(s) started from particles moved by a seeded jitter far below d0 (ensemble."
            f"perturbation_d0, {seeds})" if n_members > 1 else "")
         + "; a cell is the samples' median [10%, 90%]. Observed order p, Richardson estimate f_inf and its GCI "
         "error bar (Celik et al. 2008, safety factor 1.25) of the medians at the three finest d0 that ran to the "
         "end (mps.convergence.observed_order)."]
if n_members > 1:
    lines += ["", "A change of the median between successive d0 is resolved when it exceeds the spreads (half the "
              "10-90% range) of both d0 added in quadrature (mps.convergence.resolved_by_ensemble); the choices "
              "column is the order of every choice of one sample per d0 among the three finest (ensemble_order): "
              "how many converge monotonically, and the median [10%, 90%] of p and f_inf over those."]
for scheme in schemes:
    lines += ["", f"## {scheme}", "",
              "| statistic | " + " | ".join(f"d0 = {d:g}" for d in d0_all)
              + " | order and Richardson estimate (medians) | sample choices | changes against the spread |",
              "|---|" + "---|" * len(d0_all) + "---|---|---|"]
    for r in rows:
        if r["scheme"] != scheme or r["statistic"] == "failed run":
            continue
        cells = []
        for d in d0_all:
            n = int(r[f"n_d0_{d:g}"] or 0)
            cells.append("-" if n == 0 else short(r[f"value_d0_{d:g}"]) if n == 1 else
                         f"{short(r[f'value_d0_{d:g}'])} [{short(r[f'q10_d0_{d:g}'])}, {short(r[f'q90_d0_{d:g}'])}]")
        key = (scheme, r["statistic"])
        order_text = summary(orders[key], r["unit"]) if key in orders else r["statement"]
        lines.append(f"| {r['statistic']} | " + " | ".join(cells)
                     + f" | {order_text} | {choices_text(choices.get(key))} | {r['ensemble_statement'] or '-'} |")
    for s, d0, k, status in failed:
        if s == scheme:
            lines.append(f"\nd0 = {d0:g}, sample {k}: failed at t = {float(status['time']):.3g} s "
                         f"({status['cause']}: {status.get('detail', '')}); not a sample.")
with open(sm.output.table_md, "w") as fh:
    fh.write("\n".join(lines) + "\n")

# ------------------------------------------------------------------------------ chart
colours = dict(zip(schemes, plt.get_cmap("tab10").colors, strict=False))
fig, axes = plt.subplots(2, len(gauges_m), figsize=(5.0 * len(gauges_m), 7.0), squeeze=False)
for name, unit, title, i, attr in STATS:
    ax = axes[0 if attr == "height_m" else 1, i]
    for scheme in schemes:
        colour = colours[scheme]
        bands = [(d, summarize(sample_values(scheme, d, name))) for d in d0_all]
        pts = [(d, b.q10, b.median, b.q90) for d, b in bands if b.n]
        if pts:
            d, q10, med, q90 = (np.array(x) for x in zip(*pts, strict=True))
            ax.errorbar(d, med, yerr=[med - q10, q90 - med], fmt="o-", color=colour, ms=4, lw=1.0, capsize=3,
                        label=f"{scheme}: median" + (" and 10-90% of the samples" if n_members > 1 else ""))
        if n_members > 1:
            dots = [(d, x) for d in d0_all for x in sample_values(scheme, d, name)]
            if dots:
                ax.plot(*zip(*dots, strict=True), ".", color=colour, ms=3, alpha=0.5)
        order = orders.get((scheme, name))
        if order is not None and order.converges:
            ax.errorbar([0.0], [order.f_inf], yerr=[order.error_bar], fmt="s", ms=4, capsize=3,
                        color=colour, label=f"{scheme}: Richardson, p = {order.p:.1f} (GCI bar)")
    ax.set_xlim(left=-0.0005)
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v * 1e3:g}"))  # mm: metre ticks overlap
    ax.set_xlabel("d0 [mm]")
    ax.set_ylabel(f"{title} [{unit}]")
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
legend = {}  # every axis's entries once (a Richardson estimate is drawn where its statistic converges)
for ax in axes.flat:
    for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
        legend.setdefault(label, handle)
labels, handles = list(legend), list(legend.values())
fig.legend(handles, labels, loc="lower center", ncol=min(3, max(1, len(labels))), fontsize=8, frameon=False)
if failed:
    axes[1, 0].text(0.01, 0.02, "failed (not drawn): " + "; ".join(
        f"{s} d0 = {d:g} sample {k} at t = {float(st['time']):.2f} s ({st['cause']})" for s, d, k, st in failed),
        transform=axes[1, 0].transAxes, fontsize=7, va="bottom", color="tab:red")
fig.suptitle(f"Landslide: main crests against d0, {n_members} sample(s) per d0 (Richardson estimate at d0 = 0)",
             fontsize=10)
fig.tight_layout(rect=(0, 0.06, 1, 1))
fig.savefig(sm.output.figure, dpi=cfg["plot"]["dpi"])
plt.close(fig)
print(f"[convergence] {len(samples)} samples, {len(failed)} failed, {len(orders)} orders")
