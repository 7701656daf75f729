"""Post-processing of run stores: inflow volume, column height, crests, run-up, paper findings.

Pure functions on numpy arrays and xarray Datasets (no I/O); the pipeline adapters in
``workflow/scripts`` read the stores and call them. The rules are those of docs/model.md:

* §7.1 - inflow volume ``V`` (sediment below the still water level at t = 1.70 s, count
  x d0^2), column height ``H`` (largest wave height of the multiphase run: by default the
  highest water level at the 1 m gauge), column width ``W = V / H``, the frozen bed;
* §8 - the gauge table (crest height and time, travel time, single/multi crest ratio)
  and the paper's findings, each compared with our number (never forced).

Crest rules (stated once, used by every table):

* the *main crest* at a gauge is the highest water level of its record (NaN-free samples);
* the *main hump* around it is the contiguous stretch of the record in which eta stays above
  ``hump_fraction`` x crest (default 0.5);
* *peaks* of the hump are local maxima with a prominence of at least ``prominence_fraction`` x
  crest (scipy.signal.find_peaks); two peaks are *distinct* when the dip between the two
  highest ones is at least ``dip_fraction`` x crest, otherwise they count as merged;
* the *trough* after a crest (crest-to-trough height) is the lowest level from the crest until
  the record, having gone below z = 0, rises above it again (the next wave), or its end.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr
from scipy.signal import find_peaks

from mps import KIND_LIQUID, KIND_SOLID

TIME_TOL_S = 1.0e-6  # two times closer than this are the same output time


# --------------------------------------------------------------------------------------------- snapshots


def snapshot_index(times: np.ndarray, time_s: float, tol: float = TIME_TOL_S) -> int:
    """Index of the snapshot at ``time_s``; ValueError naming the available times if absent."""
    times = np.asarray(times, dtype=float)
    hits = np.nonzero(np.abs(times - time_s) <= tol)[0]
    if len(hits) == 0:
        raise ValueError(f"no snapshot at t = {time_s} s (snapshots at {times.round(6).tolist()} s): "
                         "add it to the scene's output.snapshot_times_s")
    return int(hits[0])


def sediment_at(snapshots: xr.Dataset, time_s: float) -> tuple[np.ndarray, np.ndarray]:
    """x, z of every solid particle at ``time_s`` (the frozen bed, docs/model.md §7.3)."""
    k = snapshot_index(snapshots.time.values, time_s)
    x_all = np.asarray(snapshots.x.values[k], dtype=float)
    # sediment that left the tank (excluded: NaN position from then on, mps.output) is not in it
    solid = (snapshots.kind.values == KIND_SOLID) & np.isfinite(x_all)
    x = x_all[solid]
    z = np.asarray(snapshots.z.values[k][solid], dtype=float)
    return x, z


def inflow_volume(z_solid: np.ndarray, d0: float, level: float = 0.0) -> tuple[float, int]:
    """docs/model.md §7.1: V = (number of sediment particles with z < level) x d0^2 [m^2 per unit width]."""
    count = int(np.count_nonzero(np.asarray(z_solid) < level))
    return count * d0 * d0, count


# --------------------------------------------------------------------------------------------- crests


@dataclass(frozen=True)
class Crest:
    """The main crest of one gauge record (rules in the module docstring)."""

    height_m: float  # highest water level above still water
    time_s: float
    trough_m: float  # lowest level after the crest, before the next wave
    trough_time_s: float
    n_peaks: int  # peaks of the main hump
    first_peak_time_s: float
    first_peak_m: float
    dip_fraction: float  # dip between the two highest hump peaks / crest (0 with one peak)

    @property
    def wave_height_m(self) -> float:
        return self.height_m - self.trough_m

    def as_dict(self) -> dict:
        d = asdict(self)
        d["wave_height_m"] = self.wave_height_m
        return d


NAN_CREST = Crest(*(np.nan,) * 4, 0, np.nan, np.nan, np.nan)


def main_crest(t: np.ndarray, eta: np.ndarray, hump_fraction: float = 0.5,
               prominence_fraction: float = 0.05) -> Crest:
    """Main crest, its hump peaks and the following trough of one gauge record ``eta(t)``."""
    t = np.asarray(t, dtype=float)
    eta = np.asarray(eta, dtype=float)
    ok = np.isfinite(eta)
    if not np.any(ok):
        return NAN_CREST
    t, eta = t[ok], eta[ok]
    i_max = int(np.argmax(eta))
    crest = float(eta[i_max])
    if crest <= 0.0:
        return Crest(crest, float(t[i_max]), crest, float(t[i_max]), 1, float(t[i_max]), crest, 0.0)
    # the hump: contiguous samples above hump_fraction x crest around the maximum
    above = eta > hump_fraction * crest
    lo = i_max
    while lo > 0 and above[lo - 1]:
        lo -= 1
    hi = i_max
    while hi < len(eta) - 1 and above[hi + 1]:
        hi += 1
    seg = eta[lo:hi + 1]
    # pad with the hump threshold so a peak at the hump edge is still a peak
    padded = np.concatenate([[hump_fraction * crest], seg, [hump_fraction * crest]])
    peaks, _ = find_peaks(padded, prominence=prominence_fraction * crest)
    peaks = peaks - 1 + lo
    if len(peaks) == 0:
        peaks = np.array([i_max])
    if len(peaks) >= 2:
        top2 = np.sort(peaks[np.argsort(eta[peaks])[-2:]])
        dip = min(eta[top2[0]], eta[top2[1]]) - float(eta[top2[0]:top2[1] + 1].min())
        dip_fraction = float(dip / crest)
    else:
        dip_fraction = 0.0
    first = int(peaks[0])
    i_tr, trough = _trough_after(eta, i_max)
    return Crest(crest, float(t[i_max]), trough, float(t[i_tr]), int(len(peaks)), float(t[first]),
                 float(eta[first]), dip_fraction)


def _trough_after(eta: np.ndarray, i_crest: int) -> tuple[int, float]:
    """Lowest level after the crest until eta, once below 0, rises above 0 again (or the end)."""
    end = len(eta)
    below = False
    for k in range(i_crest, len(eta)):
        if eta[k] < 0.0:
            below = True
        elif below and eta[k] > 0.0:
            end = k
            break
    seg = eta[i_crest:end]
    j = int(np.argmin(seg))
    return i_crest + j, float(seg[j])


def gauge_record(gauges: xr.Dataset, x_m: float, tol: float = 1.0e-6) -> tuple[np.ndarray, np.ndarray]:
    """(time, eta) of the gauge at ``x_m`` from the origin (``gauges`` group of a run store)."""
    gx = np.asarray(gauges.gauge_x.values, dtype=float)
    hits = np.nonzero(np.abs(gx - x_m) <= tol)[0]
    if len(hits) == 0:
        raise ValueError(f"no gauge at x = {x_m} m (gauges at {gx.tolist()} m)")
    return np.asarray(gauges.time.values, dtype=float), np.asarray(gauges.eta.values[hits[0]], dtype=float)


def gauges_from(gauges: xr.Dataset, by_origin: xr.Dataset | None, origin: str | None) -> xr.Dataset:
    """The gauge records measured from ``origin`` (docs/model.md §6.6), shaped as the ``gauges``
    group (``eta(gauge, time)``, ``gauge_x``): the ``gauges`` group itself for its own origin (or
    ``origin`` None), else that origin's slice of the ``gauges_by_origin`` group."""
    if origin is None or origin == gauges.attrs.get("origin"):
        return gauges
    have = [] if by_origin is None else [str(o) for o in by_origin.origin.values]
    if origin not in have:
        raise ValueError(f"gauge origin {origin!r}: the run recorded {[gauges.attrs.get('origin'), *have]}")
    return by_origin.sel(origin=origin)


HEIGHTS = ("crest", "crest_to_trough")  # the two readings of a wave height (docs/model.md §7.1)


def crest_height(c: Crest, height: str = "crest") -> float:
    """A crest's height by one reading: the level above still water (``crest``) or the crest
    minus the trough after it (``crest_to_trough``)."""
    if height == "crest":
        return c.height_m
    if height == "crest_to_trough":
        return c.wave_height_m
    raise ValueError(f"height {height!r}: must be one of {HEIGHTS}")


def column_height(t: np.ndarray, eta: np.ndarray, measure: str = "crest") -> float:
    """docs/model.md §7.1: H from the multiphase record at the chosen gauge.

    ``crest``: the highest water level above z = 0; ``crest_to_trough``: that crest minus the
    trough that follows it (rules in the module docstring).
    """
    if measure not in HEIGHTS:
        raise ValueError(f"column height measure {measure!r}: must be 'crest' or 'crest_to_trough'")
    return crest_height(main_crest(t, eta), measure)


@dataclass(frozen=True)
class Inflow:
    """docs/model.md §7.1: the single-phase column that replaces the landslide."""

    volume_m2: float  # V
    height_m: float  # H
    width_m: float  # W = V / H
    n_below: int  # sediment particles below the still water level at time_s
    n_sediment: int
    time_s: float


def inflow_column(snapshots: xr.Dataset, gauges: xr.Dataset, d0: float, time_s: float = 1.7,
                  gauge_m: float = 1.0, measure: str = "crest", level: float = 0.0) -> Inflow:
    """V, H and W (docs/model.md §7.1) from a multiphase run's snapshots and gauges."""
    _, z = sediment_at(snapshots, time_s)
    volume, n_below = inflow_volume(z, d0, level)
    t, eta = gauge_record(gauges, gauge_m)
    height = column_height(t, eta, measure)
    if not np.isfinite(height) or height <= 0.0:
        raise ValueError(f"column height H = {height} m at the {gauge_m} m gauge: must be positive")
    if volume <= 0.0:
        raise ValueError(f"inflow volume V = 0: no sediment below z = {level} m at t = {time_s} s")
    return Inflow(volume, height, volume / height, n_below, len(z), time_s)


# --------------------------------------------------------------------------------------------- run-up


def run_up(x: np.ndarray, z: np.ndarray, kind: np.ndarray, d0: float, x_shore: float = 0.0,
           touch_d0: float = 1.5, min_touching: int = 2) -> float:
    """Highest liquid level landward of the shoreline (x < x_shore) at one snapshot [m].

    The top edge (centre + d0/2) of the highest liquid particle landward of the shoreline that
    touches at least ``min_touching`` other particles (any kind) within ``touch_d0`` x d0, so a
    lone droplet does not count. NaN when no such particle exists.
    """
    from scipy.spatial import cKDTree

    x, z, kind = np.asarray(x, float), np.asarray(z, float), np.asarray(kind)
    inside = np.isfinite(x) & np.isfinite(z)  # excluded particles (NaN: left the tank) touch nothing
    x, z, kind = x[inside], z[inside], kind[inside]
    cand = np.nonzero((kind == KIND_LIQUID) & (x < x_shore))[0]
    if len(cand) == 0:
        return np.nan
    tree = cKDTree(np.column_stack([x, z]))
    counts = np.array([len(n) - 1 for n in tree.query_ball_point(np.column_stack([x[cand], z[cand]]),
                                                                 touch_d0 * d0)])
    ok = cand[counts >= min_touching]
    if len(ok) == 0:
        return np.nan
    return float(z[ok].max() + 0.5 * d0)


# --------------------------------------------------------------------------------------------- tables


def crest_table(records: dict[str, tuple[np.ndarray, np.ndarray]], gauges_m: list[float],
                hump_fraction: float = 0.5, prominence_fraction: float = 0.05) -> dict[str, dict]:
    """Per run: the main crest at every gauge and the travel time between the first two gauges.

    ``records[run] = (time, eta[gauge, time])`` with rows in the order of ``gauges_m``.
    """
    out = {}
    for run, (t, eta) in records.items():
        crests = [main_crest(t, eta[k], hump_fraction, prominence_fraction) for k in range(len(gauges_m))]
        row = {"crests": crests}
        row["travel_s"] = crests[1].time_s - crests[0].time_s if len(crests) >= 2 else np.nan
        out[run] = row
    return out


def sensitivity_rows(statuses: dict, d0: dict, table: dict[str, dict],
                     gauges_m: list[float], lost: dict | None = None) -> tuple[list[str], list[list]]:
    """The density-sensitivity table: (field names, one row per run, in the order of ``statuses``).

    ``statuses[run]`` is the run's ``--status`` record (``status``, and for a failed run ``time``,
    ``cause``, ``detail``); ``table`` is :func:`crest_table` of the complete runs only. A failed
    run is a row with its failure time and cause and no crests: a blow-up is never a result.
    ``lost[run]`` (optional; :func:`mps.studies.lost_fluid` of the run store's diagnostics, a
    failed run's too) adds the columns ``lost_volume_m2`` and ``lost_fraction``: the fluid
    that left the tank during the run, next to its result.
    """
    fields = ["rho_s_kg_m3", "d0_m", "status"]
    for x in gauges_m:
        fields += [f"crest_{x:g}m_m", f"crest_time_{x:g}m_s"]
    fields.append(f"travel_{gauges_m[0]:g}m_to_{gauges_m[1]:g}m_s" if len(gauges_m) > 1 else "travel_s")
    fields += ["fail_time_s", "cause"]
    if lost is not None:
        fields += ["lost_volume_m2", "lost_fraction"]
    rows = []
    for run, status in statuses.items():
        row = [run, d0[run], status["status"]]
        if status["status"] == "complete":
            for c in table[run]["crests"]:
                row += [round(c.height_m, 4), round(c.time_s, 4)]
            travel = table[run]["travel_s"]
            row += [round(travel, 4) if np.isfinite(travel) else "", "", ""]
        else:
            row += [""] * (2 * len(gauges_m) + 1)
            row += [round(float(status["time"]), 4), f"{status['cause']}: {status.get('detail', '')}"]
        if lost is not None:
            gone = lost.get(run)
            row += ["", ""] if gone is None else [float(f"{gone['lost_volume_m2']:.6g}"),
                                                  float(f"{gone['lost_fraction']:.6g}")]
        rows.append(row)
    return fields, rows


def crest_ratio(table: dict[str, dict], run: str, reference: str, gauge_index: int = 0,
                height: str = "crest") -> float:
    """Crest height of ``run`` over that of ``reference`` at one gauge (single/multi at 1 m), the
    heights by the reading ``height`` (:func:`crest_height`)."""
    return (crest_height(table[run]["crests"][gauge_index], height)
            / crest_height(table[reference]["crests"][gauge_index], height))


@dataclass(frozen=True)
class Finding:
    claim: str  # what the paper reports (docs/model.md §8)
    paper: str
    ours: str
    criterion: str
    holds: bool | None  # None: could not be evaluated (missing data)


def _verdict(cond) -> bool | None:
    if cond is None:
        return None
    try:
        return bool(cond)
    except (TypeError, ValueError):
        return None


def _fmt(v: float, unit: str = "", digits: int = 3) -> str:
    return "n/a" if v is None or not np.isfinite(v) else f"{v:.{digits}g}{unit}"


def paper_findings(table: dict[str, dict], run_up_m: dict[str, float], tol: dict,
                   multi: str = "multiphase", singles: tuple[str, str] = ("flat", "bed"),
                   height: str = "crest") -> list[Finding]:
    """Every finding of the paper (docs/model.md §8) with our number beside it and whether it holds.

    ``table`` from :func:`crest_table` (gauge 0 = 1 m, gauge 1 = 3 m), ``run_up_m[run]`` the
    run-up at the run-up time, ``tol`` the tolerances of the ``compare.findings`` config
    section. The crest heights compared (findings 4, 5 and 10) are taken by the reading
    ``height`` (:func:`crest_height`); the peak shapes (dips) are always relative to the crest.
    A criterion with a NaN input does not hold (it is reported as ``n/a``).
    """
    flat, bed = singles
    m1, m3 = table[multi]["crests"][0], table[multi]["crests"][1]
    out: list[Finding] = []
    dip = tol["dip_fraction"]
    out.append(Finding(
        "1 m, multiphase: the main crest has two peaks (a sharp one from the falling jet, then the crest)",
        "2 peaks", f"{m1.n_peaks} peak(s), dip {_fmt(m1.dip_fraction * 100, '%', 2)} of the crest",
        f">= 2 hump peaks with a dip >= {dip:.0%} of the crest", _verdict(m1.n_peaks >= 2 and m1.dip_fraction >= dip)))
    t_jet, t_tol = tol["jet_peak_time_s"], tol["time_s"]
    out.append(Finding(
        "1 m, multiphase: the first (jet) peak comes near t = 0.85 s",
        f"{t_jet} s", _fmt(m1.first_peak_time_s, " s"),
        f"abs(t - {t_jet}) <= {t_tol} s", _verdict(abs(m1.first_peak_time_s - t_jet) <= t_tol)))
    out.append(Finding(
        "3 m, multiphase: the two peaks have nearly merged",
        "merged", f"{m3.n_peaks} peak(s), dip {_fmt(m3.dip_fraction * 100, '%', 2)} of the crest",
        f"one hump peak, or a dip < {dip:.0%} of the crest and smaller than at 1 m",
        _verdict(m3.n_peaks == 1 or (m3.dip_fraction < dip and m3.dip_fraction < m1.dip_fraction))))
    ratio, r_tol = tol["crest_ratio"], tol["crest_ratio_abs"]
    for s in singles:
        r = crest_ratio(table, s, multi, 0, height)
        out.append(Finding(
            f"1 m: the single-phase crest ({s}) is ~20% lower than the multiphase crest",
            f"ratio {ratio}", f"ratio {_fmt(r)}", f"abs(ratio - {ratio}) <= {r_tol}",
            _verdict(abs(r - ratio) <= r_tol)))
    tr_m, tr_s, tr_tol = tol["travel_multi_s"], tol["travel_single_s"], tol["travel_abs_s"]
    tm = table[multi]["travel_s"]
    out.append(Finding("travel of the main crest 1 m -> 3 m, multiphase", f"{tr_m} s", _fmt(tm, " s"),
                       f"abs(t - {tr_m}) <= {tr_tol} s", _verdict(abs(tm - tr_m) <= tr_tol)))
    for s in singles:
        ts = table[s]["travel_s"]
        out.append(Finding(f"travel of the main crest 1 m -> 3 m, single-phase ({s})", f"~{tr_s} s",
                           _fmt(ts, " s"), f"abs(t - {tr_s}) <= {tr_tol} s", _verdict(abs(ts - tr_s) <= tr_tol)))
    slowest = min(table[s]["travel_s"] for s in singles)
    out.append(Finding("the multiphase crest travels faster than both single-phase crests",
                       f"{tr_m} s < {tr_s} s", f"{_fmt(tm, ' s')} vs {_fmt(slowest, ' s')} (faster single)",
                       "multiphase travel < each single-phase travel", _verdict(tm < slowest)))
    f3, b3 = table[flat]["crests"][1], table[bed]["crests"][1]
    hb3, hf3 = crest_height(b3, height), crest_height(f3, height)
    out.append(Finding("3 m, single-phase: with the bed the crest is lower", "lower",
                       f"bed {_fmt(hb3, ' m')} vs flat {_fmt(hf3, ' m')}", "bed < flat",
                       _verdict(hb3 < hf3)))
    out.append(Finding("3 m, single-phase: with the bed the crest is later", "later",
                       f"bed {_fmt(b3.time_s, ' s')} vs flat {_fmt(f3.time_s, ' s')}", "bed > flat",
                       _verdict(b3.time_s > f3.time_s)))
    rf, rb = run_up_m.get(flat, np.nan), run_up_m.get(bed, np.nan)
    ru_tol = tol["run_up_slightly_abs_m"]
    out.append(Finding(f"run-up at t = {tol['run_up_time_s']} s, single-phase: slightly lower with the bed",
                       "slightly lower", f"bed {_fmt(rb, ' m')} vs flat {_fmt(rf, ' m')}",
                       f"0 < flat - bed <= {ru_tol} m", _verdict(0.0 < rf - rb <= ru_tol)))
    return out


def findings_markdown(findings: list[Finding], header: str = "") -> str:
    """The paper-findings table as Markdown (docs/model.md §8)."""
    mark = {True: "yes", False: "no", None: "n/a"}
    lines = [header, ""] if header else []
    lines += ["| # | Paper finding | Paper | Ours | Criterion | Holds |", "|---|---|---|---|---|---|"]
    for i, f in enumerate(findings, 1):
        lines.append(f"| {i} | {f.claim} | {f.paper} | {f.ours} | {f.criterion} | {mark[f.holds]} |")
    n_yes = sum(f.holds is True for f in findings)
    lines += ["", f"{n_yes} of {len(findings)} findings hold."]
    return "\n".join(lines) + "\n"
