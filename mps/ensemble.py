"""Ensembles of one scene: gauge bands, per-member crest statistics, findings over members.

The landslide is chaotic at particle level, so one run is one sample. An ensemble is N runs of
the same scene that differ only by a seeded perturbation of the initial particles (the scene's
``start`` jitter); each member has its own extraction and single-phase variants. Pure functions
on numpy arrays, dicts and :class:`mps.analysis.Finding` lists (no I/O); the numbers of a member
are those of the main chain (:func:`mps.analysis.crest_table`, :func:`mps.analysis.crest_ratio`,
:func:`mps.analysis.paper_findings`, docs/model.md §8).

Rules (stated once):

* *band*: each member's record is linearly interpolated onto a common time axis (the first
  member's samples inside the intersection of all members' time ranges); the band at a time is
  the quantiles of the members' levels there (numpy's default linear quantile). A dry gauge
  sample is NaN (mps.probes: the column ends in wall); an interpolated level is NaN when either
  bracketing sample is NaN, and the quantiles at a time are over the members with a finite level
  there (``n_finite`` counts them; NaN where none has one).
* *summary* of a statistic over members: median, 10% and 90% quantiles, min and max over the
  members where it is finite; ``n`` is that count, ``n_members`` all members (a missing crest
  is never averaged away silently: it shows as ``n < n_members``).
* *ensemble verdict* of a finding: k of N members hold it (a member where it cannot be
  evaluated, ``holds is None``, counts as not holding and is reported as n/a); it holds when
  k > share x N, is undecided when k == share x N, and does not hold when k < share x N
  (default share 0.5: a strict majority; a tie is undecided). All N members n/a: n/a.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from mps.analysis import Finding, crest_ratio, crest_table

DEFAULT_QUANTILES = (0.1, 0.5, 0.9)
SUMMARY_QUANTILES = (0.1, 0.5, 0.9)  # q10, median, q90 of :class:`Summary`


# --------------------------------------------------------------------------------------------- bands


@dataclass(frozen=True)
class Band:
    """Quantile curves of an ensemble of gauge records on a common time axis."""

    time: np.ndarray  # [s], shape (n_t,)
    quantiles: tuple[float, ...]
    levels: np.ndarray  # [m], shape (n_q, n_t): levels[j] is the quantiles[j] curve
    n_finite: np.ndarray  # members with a finite level at each time, shape (n_t,)

    def curve(self, q: float) -> np.ndarray:
        """The curve of quantile ``q`` (one of :attr:`quantiles`)."""
        for j, qj in enumerate(self.quantiles):
            if abs(qj - q) <= 1e-12:
                return self.levels[j]
        raise ValueError(f"quantile {q}: the band holds {list(self.quantiles)}")


def _check_record(k: int, t: np.ndarray, eta: np.ndarray) -> None:
    if t.ndim != 1 or eta.shape != t.shape:
        raise ValueError(f"records[{k}]: time and eta must be 1-D of one length, got {t.shape} and {eta.shape}")
    if len(t) < 2:
        raise ValueError(f"records[{k}]: {len(t)} sample(s), at least 2 are needed")
    if not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0.0):
        raise ValueError(f"records[{k}]: time must be finite and strictly increasing")


def interpolate_record(t: np.ndarray, eta: np.ndarray, t_new: np.ndarray) -> np.ndarray:
    """``eta(t)`` linearly interpolated at ``t_new`` (inside [t[0], t[-1]]), NaN where a
    bracketing sample is NaN (a dry gauge has no level to interpolate). At a sample time the
    sample itself is returned, bit for bit."""
    t, eta, t_new = np.asarray(t, float), np.asarray(eta, float), np.asarray(t_new, float)
    dry = ~np.isfinite(eta)
    values = np.interp(t_new, t, np.where(dry, 0.0, eta))
    # the dry mask interpolates to > 0 wherever a NaN sample has weight in the interpolation
    touched = np.interp(t_new, t, dry.astype(float)) > 0.0
    values[touched] = np.nan
    return values


def common_time_band(records: list[tuple[np.ndarray, np.ndarray]],
                     quantiles: tuple[float, ...] = DEFAULT_QUANTILES) -> Band:
    """Median and quantile band of the members' records ``[(t, eta), ...]`` of one gauge.

    Common axis: the first member's times inside [max_k t_k[0], min_k t_k[-1]] (the
    intersection of the ranges); each record is interpolated onto it
    (:func:`interpolate_record`); levels[j, i] = quantile ``quantiles[j]`` over the members with
    a finite level at time i (module docstring).
    """
    if len(records) == 0:
        raise ValueError("records: empty, an ensemble needs at least one member")
    q = tuple(float(v) for v in quantiles)
    if len(q) == 0 or any(not 0.0 <= v <= 1.0 for v in q):
        raise ValueError(f"quantiles = {list(quantiles)}: each must lie in [0, 1]")
    arrays = []
    for k, (t, eta) in enumerate(records):
        t, eta = np.asarray(t, float), np.asarray(eta, float)
        _check_record(k, t, eta)
        arrays.append((t, eta))
    t_lo = max(t[0] for t, _ in arrays)
    t_hi = min(t[-1] for t, _ in arrays)
    if t_lo > t_hi:
        raise ValueError(f"records: the members' time ranges do not overlap (latest start {t_lo} s, "
                         f"earliest end {t_hi} s)")
    t0 = arrays[0][0]
    axis = t0[(t0 >= t_lo) & (t0 <= t_hi)]
    stack = np.vstack([interpolate_record(t, eta, axis) for t, eta in arrays])  # (n_members, n_t)
    finite = np.isfinite(stack)
    n_finite = finite.sum(axis=0)
    levels = np.full((len(q), len(axis)), np.nan)
    some = n_finite > 0
    if np.any(some):
        levels[:, some] = np.nanquantile(stack[:, some], q, axis=0)
    return Band(axis, q, levels, n_finite)


# --------------------------------------------------------------------------------------------- statistics


def stat_names(gauges_m: list[float], multi: str = "multiphase", ratio: bool = True) -> list[str]:
    """Names of the per-member statistics, as the columns of the main chain's gauge table
    (``ratio``: with the crest ratio to ``multi`` at the first gauge, which ``multi`` lacks)."""
    names = []
    for x in gauges_m:
        names += [f"crest_{x:g}m_m", f"crest_time_{x:g}m_s"]
    if len(gauges_m) >= 2:
        names.append(f"travel_{gauges_m[0]:g}m_to_{gauges_m[1]:g}m_s")
    if ratio:
        names.append(f"crest_ratio_to_{multi}_{gauges_m[0]:g}m")
    return names


def member_statistics(records: dict[str, tuple[np.ndarray, np.ndarray]], gauges_m: list[float],
                      hump_fraction: float = 0.5, prominence_fraction: float = 0.05,
                      multi: str = "multiphase") -> dict[str, dict[str, float]]:
    """One member's statistics per run: crest height and time at each gauge, travel time from
    the first gauge to the second, and for every other run its crest / the ``multi`` crest at the
    first gauge (single/multi). ``records[run] = (time, eta[gauge, time])`` as for :func:`mps.analysis.crest_table`,
    whose numbers these are (so they equal the main chain's table)."""
    if multi not in records:
        raise ValueError(f"records: no run {multi!r} to take crest ratios against (runs: {sorted(records)})")
    table = crest_table(records, gauges_m, hump_fraction, prominence_fraction)
    out = {}
    for run, row in table.items():
        values = []
        for c in row["crests"]:
            values += [c.height_m, c.time_s]
        if len(gauges_m) >= 2:
            values.append(row["travel_s"])
        if run != multi:
            values.append(crest_ratio(table, run, multi, 0))
        names = stat_names(gauges_m, multi, ratio=run != multi)
        out[run] = {name: float(v) for name, v in zip(names, values, strict=True)}
    return out


@dataclass(frozen=True)
class Summary:
    """A statistic over the members (rules in the module docstring)."""

    median: float
    q10: float
    q90: float
    min: float
    max: float
    n: int  # members where it is finite
    n_members: int


def summarize(values) -> Summary:
    """:class:`Summary` of one statistic's member values (NaN members left out, counted)."""
    v = np.asarray(values, dtype=float).ravel()
    ok = v[np.isfinite(v)]
    if len(ok) == 0:
        return Summary(np.nan, np.nan, np.nan, np.nan, np.nan, 0, len(v))
    q10, med, q90 = (float(x) for x in np.quantile(ok, SUMMARY_QUANTILES))
    return Summary(med, q10, q90, float(ok.min()), float(ok.max()), len(ok), len(v))


def ensemble_summary(members: list[dict[str, dict[str, float]]]) -> dict[str, dict[str, Summary]]:
    """Per run and statistic, the :class:`Summary` over the members' :func:`member_statistics`.

    Every member must hold the same runs and statistics (ValueError naming the first mismatch).
    """
    if len(members) == 0:
        raise ValueError("members: empty, an ensemble needs at least one member")
    runs = list(members[0])
    for k, m in enumerate(members):
        if list(m) != runs:
            raise ValueError(f"members[{k}]: runs {list(m)}, member 0 has {runs}")
        for run in runs:
            if list(m[run]) != list(members[0][run]):
                raise ValueError(f"members[{k}][{run!r}]: statistics {list(m[run])}, "
                                 f"member 0 has {list(members[0][run])}")
    return {run: {name: summarize([m[run][name] for m in members]) for name in members[0][run]}
            for run in runs}


# --------------------------------------------------------------------------------------------- findings


# a number as mps.analysis._fmt writes it (3 significant digits, 'g' format), or its "n/a"
_NUMBER = re.compile(r"n/a|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _template(text: str) -> tuple[str, list[float]]:
    """``ours`` text split into its wording (numbers replaced by {}) and its numbers (n/a: NaN)."""
    numbers = [np.nan if m == "n/a" else float(m) for m in _NUMBER.findall(text)]
    return _NUMBER.sub("{}", text.replace("{", "{{").replace("}", "}}")), numbers


def _fmt(v: float) -> str:
    return "n/a" if not np.isfinite(v) else f"{v:.3g}"


@dataclass(frozen=True)
class EnsembleFinding:
    """A paper finding over the members (verdict rule in the module docstring)."""

    claim: str
    paper: str
    criterion: str
    ours: str  # each number of the members' "ours": median [q10, q90]
    k: int  # members where it holds
    n: int  # members
    n_na: int  # members where it could not be evaluated
    verdict: str  # "holds", "does not hold", "undecided", "n/a"


def ensemble_verdict(k: int, n: int, n_na: int = 0, share: float = 0.5) -> str:
    """'holds' if k > share n, 'undecided' if k == share n, 'does not hold' if k < share n;
    'n/a' if no member could evaluate it (n_na == n)."""
    if not 0.0 < share < 1.0:
        raise ValueError(f"share = {share}: must lie in (0, 1)")
    if not 0 <= k <= n - n_na:
        raise ValueError(f"k = {k} of n = {n} members ({n_na} n/a): need 0 <= k <= n - n_na")
    if n == 0 or n_na == n:
        return "n/a"
    threshold = share * n
    if abs(k - threshold) <= 1e-9 * n:  # a tie (k == n / 2 by default), up to the rounding of share * n
        return "undecided"
    return "holds" if k > threshold else "does not hold"


def ensemble_findings(member_findings: list[list[Finding]], share: float = 0.5) -> list[EnsembleFinding]:
    """Each paper finding over the members: k of N, the verdict, and the members' numbers.

    ``member_findings[m]`` is :func:`mps.analysis.paper_findings` of member m's table; every
    member must list the same claims in the same order. The ``ours`` column keeps the wording of
    the members' ``ours`` text and writes each number in it as median [10%, 90%] over the
    members (of the 3-digit numbers the text carries); if the wording differs between members
    (other than a number), the members' texts are listed instead.
    """
    if len(member_findings) == 0:
        raise ValueError("member_findings: empty, an ensemble needs at least one member")
    first = member_findings[0]
    for k, fs in enumerate(member_findings):
        claims = [f.claim for f in fs]
        if claims != [f.claim for f in first]:
            raise ValueError(f"member_findings[{k}]: claims differ from member 0's ({len(claims)} vs {len(first)})")
    n = len(member_findings)
    out = []
    for i, f0 in enumerate(first):
        column = [fs[i] for fs in member_findings]
        k = sum(f.holds is True for f in column)
        n_na = sum(f.holds is None for f in column)
        templates = [_template(f.ours) for f in column]
        wording = templates[0][0]
        if all(t == wording and len(v) == len(templates[0][1]) for t, v in templates):
            values = np.array([v for _, v in templates], dtype=float).reshape(n, -1)
            cells = []
            for j in range(values.shape[1]):
                s = summarize(values[:, j])
                cells.append(_fmt(s.median) if s.n == 0 or s.q10 == s.q90
                             else f"{_fmt(s.median)} [{_fmt(s.q10)}, {_fmt(s.q90)}]")
            ours = wording.format(*cells)
        else:
            ours = "; ".join(dict.fromkeys(f.ours for f in column))
        out.append(EnsembleFinding(f0.claim, f0.paper, f0.criterion, ours, k, n, n_na,
                                   ensemble_verdict(k, n, n_na, share)))
    return out


def ensemble_findings_markdown(findings: list[EnsembleFinding], header: str = "", share: float = 0.5) -> str:
    """The ensemble findings table as Markdown: finding, paper, ours (median [10%, 90%]), k of N,
    verdict (rule in the module docstring, ``share`` as used for the verdicts)."""
    lines = [header, ""] if header else []
    lines += ["| # | Paper finding | Paper | Ours: median [10%, 90%] | Holds in | Verdict |",
              "|---|---|---|---|---|---|"]
    for i, f in enumerate(findings, 1):
        held = f"{f.k} of {f.n}" + (f" ({f.n_na} n/a)" if f.n_na else "")
        lines.append(f"| {i} | {f.claim} | {f.paper} | {f.ours} | {held} | {f.verdict} |")
    n_hold = sum(f.verdict == "holds" for f in findings)
    n_und = sum(f.verdict == "undecided" for f in findings)
    n = findings[0].n if findings else 0
    lines += ["", f"{n_hold} of {len(findings)} findings hold in more than {share:.0%} of the {n} members"
              + (f"; {n_und} undecided (held in exactly {share:.0%})." if n_und else ".")]
    return "\n".join(lines) + "\n"


def summary_markdown(summary: dict[str, dict[str, Summary]], header: str = "", digits: int = 3) -> str:
    """The per-run statistics over the members as Markdown: one row per run and statistic."""
    lines = [header, ""] if header else []
    lines += ["| run | statistic | median | 10% | 90% | min | max | N |", "|---|---|---|---|---|---|---|---|"]
    for run, stats in summary.items():
        for name, s in stats.items():
            vals = " | ".join("n/a" if not np.isfinite(v) else f"{v:.{digits}g}"
                              for v in (s.median, s.q10, s.q90, s.min, s.max))
            count = f"{s.n}" if s.n == s.n_members else f"{s.n} of {s.n_members}"
            lines.append(f"| {run} | {name} | {vals} | {count} |")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------- readings


READING_KEYS = ("origin", "height", "placement")  # docs/model.md §7.4: one reading of the paper


def readings_summary(findings: dict[tuple, list[list[Finding]]], share: float = 0.5) -> list[dict]:
    """How many of the paper's findings hold under each reading (docs/model.md §7.4).

    ``findings[(origin, height, placement)]`` is one list of :func:`mps.analysis.paper_findings`
    per member (one run set, or each member of an ensemble), every list the same findings in the
    same order. Per reading, in the order given, with the reading's keys: ``holds`` (findings
    that hold, per member), ``held_by`` and ``na_by`` (per finding, the members in which it holds
    and in which it could not be evaluated), ``verdicts`` (per finding, the ensemble verdict of
    the module docstring with ``share``), ``hold`` and ``undecided`` (how many findings hold
    over the members, how many are undecided), ``members`` and ``findings`` (the counts N and n),
    ``share``. With one member a finding holds over it exactly when it holds in it.
    """
    rows = []
    n = None
    for key, members in findings.items():
        if not members:
            raise ValueError(f"reading {key}: no member")
        for m in members:
            if n is None:
                n = len(m)
            if len(m) != n:
                raise ValueError(f"reading {key}: a member with {len(m)} findings, others with {n}")
        held = np.array([[f.holds is True for f in m] for m in members], dtype=bool)
        na = np.array([[f.holds is None for f in m] for m in members], dtype=bool)
        big_n = len(members)
        verdicts = [ensemble_verdict(int(k), big_n, int(k_na), share)
                    for k, k_na in zip(held.sum(axis=0), na.sum(axis=0), strict=True)]
        rows.append({**dict(zip(READING_KEYS, key, strict=True)), "members": big_n, "findings": n,
                     "holds": held.sum(axis=1).tolist(), "held_by": held.sum(axis=0).tolist(),
                     "na_by": na.sum(axis=0).tolist(), "verdicts": verdicts,
                     "hold": verdicts.count("holds"), "undecided": verdicts.count("undecided"),
                     "share": share})
    return rows


def readings_markdown(rows: list[dict], claims: list[str], header: str = "",
                      default: tuple | None = None) -> str:
    """The readings table as Markdown (rows of :func:`readings_summary`): per reading, the
    findings that hold; with N > 1 members, those that hold over the members (verdict of the
    module docstring), the per-member count (min-max, mean) and in how many members each holds.
    ``claims`` numbers the findings; ``default`` marks the project's reading."""
    lines = [header, ""] if header else []
    several = any(r["members"] > 1 for r in rows)
    if several:
        lines += ["| gauge origin | height | column placement | findings that hold over the members "
                  "| per member | which (members holding it) |", "|---|---|---|---|---|---|"]
    else:
        lines += ["| gauge origin | height | column placement | findings that hold | which (#) |",
                  "|---|---|---|---|---|"]
    for r in rows:
        key = tuple(r[k] for k in READING_KEYS)
        name = [f"{v} (default)" if default is not None and key == tuple(default) and i == 0 else v
                for i, v in enumerate(key)]
        k, n, big_n = r["holds"], r["findings"], r["members"]
        if not several:
            which = ", ".join(str(i + 1) for i, c in enumerate(r["held_by"]) if c) or "none"
            lines.append(f"| {name[0]} | {name[1]} | {name[2]} | {k[0]} of {n} | {which} |")
            continue
        count = f"{r['hold']} of {n}" + (f" ({r['undecided']} undecided)" if r["undecided"] else "")
        which = ", ".join(f"{i + 1}{'*' if v == 'holds' else ''} ({c}/{big_n})"
                          for i, (c, v) in enumerate(zip(r["held_by"], r["verdicts"], strict=True)) if c) or "none"
        lines.append(f"| {name[0]} | {name[1]} | {name[2]} | {count} | {min(k)}-{max(k)} of {n} "
                     f"(mean {np.mean(k):.1f}, {big_n} members) | {which} |")
    if several:
        share = rows[0]["share"]
        lines += ["", f"\\* holds over the members: in more than {share:.0%} of them (undecided: in exactly "
                  f"{share:.0%})."]
    lines += ["", "Findings:"]
    lines += [f"{i}. {c}" for i, c in enumerate(claims, 1)]
    return "\n".join(lines) + "\n"
