"""Keeping an AMG hierarchy across steps (:class:`SACGSolver`): the kept coarse levels under the
current finest matrix, and the refresh of a kept hierarchy where the Dirichlet set changed.

Why the refresh: in the paper scheme's PPE the Dirichlet set (eq. 15, p = 0) changes every step
where PND noise moves particles across beta n0 (~26 rows per step at 70k particles in the dam
break's collapse, ~3 at 18k). A kept hierarchy then ages fast: on recorded 70k systems 15-18 CG
iterations on the next steps against 10-11 with a fresh one. The aggregates are not what ages:
kept aggregates with P smoothed again and A_c recomputed on the current matrix give 10-11, and
so does smoothing again only the rows whose pattern the Dirichlet set changed and recomputing
only the coarse rows they reach (~2% of level 1; docs/notes/performance.md §3.1). The kernels below
do that on every level, for 1/6 (70k dam break, early) to 0.4 (landslide at t = 1 s) of a build's
time; their Galerkin rows run parallel over rows (:mod:`mps.ppe.galerkin`).
"""

from __future__ import annotations

from time import perf_counter

import numpy as np
from numba import njit
from numba.typed import List

from mps.ppe.amg_setup import (
    SA_MAX_COARSE,
    SA_OMEGA,
    SA_THETA,
    Hierarchy,
    Level,
    Transfer,
    _dense_cholesky,
    build_hierarchy,
    keep_freed_heap,
)
from mps.ppe.assembly import PPESystem
from mps.ppe.formats import split_arrays
from mps.ppe.galerkin import galerkin_rows, transpose_ell
from mps.ppe.krylov import AMG_PCG, SMOOTHERS


@njit(cache=True)
def _row_map(particle_of_row, n_particles):
    """row_of_particle[q] = the row of particle q in this system, -1 if none."""
    row_of = np.full(n_particles, -1, dtype=np.int64)
    for r in range(particle_of_row.shape[0]):
        row_of[particle_of_row[r]] = r
    return row_of


@njit(cache=True)
def _with_fine_level(hierarchy, ptr, mid, col, val, diag, row0_of_particle, particle_of_row, P0c, P0v):
    """A hierarchy whose finest level is the current matrix (ptr, mid, col, val, diag) and
    whose coarse levels are those of an earlier one (``hierarchy``, levels >= 1). The current
    row r of particle q takes the prolongator row that q had then (``P0c``, ``P0v``,
    ``row0_of_particle``); a particle without a row then gets an empty row (zero weights),
    i.e. only the smoother corrects it. The V-cycle stays symmetric positive definite (the
    coarse operators are SPD, the smoother is Gauss-Seidel on the current matrix), so it still
    preconditions CG; the converged solution meets the same rtol on the current system."""
    m = diag.shape[0]
    w = P0c.shape[1]
    pc = np.zeros((m, w), dtype=np.int32)
    pv = np.zeros((m, w))
    for r in range(m):
        q = particle_of_row[r]
        r0 = row0_of_particle[q] if q < row0_of_particle.shape[0] else -1
        if r0 >= 0:
            for t in range(w):
                pc[r, t] = P0c[r0, t]
                pv[r, t] = P0v[r0, t]
    rptr, rrow, rval = transpose_ell(pc, pv, hierarchy.levels[1].diag.shape[0])
    return _with_level0(hierarchy, ptr, mid, col, val, diag, Transfer(pc, pv, rptr, rrow, rval))


@njit(cache=True)
def _with_level0(hierarchy, ptr, mid, col, val, diag, transfer0):
    """A new :class:`Hierarchy` (new level and transfer lists) whose finest level is the matrix
    (ptr, mid, col, val, diag) with ``transfer0`` (P and R) to level 1, and whose other levels,
    transfers and coarsest factor are those of ``hierarchy``, shared, not copied."""
    levels = List()
    transfers = List()
    levels.append(Level(ptr, mid, col, val, diag, 1.0 / diag))
    transfers.append(transfer0)
    for l in range(1, len(hierarchy.levels)):
        levels.append(hierarchy.levels[l])
    for l in range(1, len(hierarchy.transfers)):
        transfers.append(hierarchy.transfers[l])
    return Hierarchy(levels, transfers, hierarchy.coarse_factor)


@njit(cache=True)
def _changed_rows(ptr, col, particle_of_row, row_ref, ptr_ref, col_ref, particle_of_row_ref, row_now, changed):
    """changed[r] = whether the Dirichlet set changed row r's pattern since the reference
    system (ptr_ref, col_ref, particle_of_row_ref; particle -> row maps ``row_ref``,
    ``row_now``): r's particle had no row then, or r has a neighbour that had none (r is a
    neighbour of a new row: the pattern is symmetric), or r's row then had a neighbour that has
    none now. Returns the count of changed rows."""
    m = ptr.shape[0] - 1
    changed[:] = False
    for r in range(m):
        if row_ref[particle_of_row[r]] < 0:  # new: it and its neighbours
            changed[r] = True
            for k in range(ptr[r], ptr[r + 1]):
                changed[col[k]] = True
    for r0 in range(ptr_ref.shape[0] - 1):
        if row_now[particle_of_row_ref[r0]] < 0:  # gone: its neighbours then that are still rows
            for k in range(ptr_ref[r0], ptr_ref[r0 + 1]):
                r = row_now[particle_of_row_ref[col_ref[k]]]
                if r >= 0:
                    changed[r] = True
    count = 0
    for r in range(m):
        count += changed[r]
    return count


@njit(cache=True)
def _rows_reaching(optr, ocol, nptr, ncol, touched, changed):
    """changed[J] = whether row J of a spliced level (``_splice_rows``) can differ from the
    level before: J was recomputed, or its row (before: optr, ocol; after: nptr, ncol) has an
    entry in a recomputed column. Returns the count."""
    count = 0
    for j in range(touched.shape[0]):
        c = touched[j]
        if not c:
            for k in range(optr[j], optr[j + 1]):
                if touched[ocol[k]]:
                    c = True
                    break
        if not c:
            for k in range(nptr[j], nptr[j + 1]):
                if touched[ncol[k]]:
                    c = True
                    break
        changed[j] = c
        count += c
    return count


@njit(cache=True)
def _refresh_prolongator(ptr, col, val, diag, changed, particle_of_row, row_ref, agg_ref, P0c, P0v, nc, theta,
                         omega, agg):
    """Prolongator rows for the current system from the reference one (``P0c, P0v`` by
    reference row, aggregates ``agg_ref``): an unchanged row keeps its row of P (matched by
    particle, as ``_with_fine_level`` does); a changed row is smoothed again on the current
    matrix, P_r = (I - w_r A) T with ``_prolongator``'s weights, the aggregates kept: a row that
    was there keeps its aggregate, a new one joins that of its strongest strong neighbour that
    was there (``_aggregate`` pass 2's rule; none: no coarse function, only the smoother
    corrects it). Fills ``agg`` (current rows) and returns (pcol, pval) in ELL form."""
    m = diag.shape[0]
    for r in range(m):
        r0 = row_ref[particle_of_row[r]]
        agg[r] = agg_ref[r0] if r0 >= 0 else -1
    for r in range(m):
        if row_ref[particle_of_row[r]] >= 0:
            continue
        best = -1
        bw = -1.0
        for k in range(ptr[r], ptr[r + 1]):
            j = col[k]
            a = agg[j]
            w = abs(val[k])
            if row_ref[particle_of_row[j]] >= 0 and a >= 0 and w >= theta * np.sqrt(diag[r] * diag[j]) and w > bw:
                bw = w
                best = a
        agg[r] = best
    mark = np.full(nc, -1, dtype=np.int64)
    width = P0c.shape[1]
    for r in range(m):  # the widest changed row
        if changed[r]:
            e = 0
            if agg[r] >= 0:
                mark[agg[r]] = r
                e += 1
            for k in range(ptr[r], ptr[r + 1]):
                a = agg[col[k]]
                if a >= 0 and mark[a] != r:
                    mark[a] = r
                    e += 1
            width = max(width, e)
    mark[:] = -1
    loc = np.empty(nc, dtype=np.int64)
    pcol = np.empty((m, width), dtype=np.int32)
    pval = np.zeros((m, width))
    for r in range(m):
        if not changed[r]:
            r0 = row_ref[particle_of_row[r]]
            for t in range(P0c.shape[1]):
                pcol[r, t] = P0c[r0, t]
                pval[r, t] = P0v[r0, t]
            for t in range(P0c.shape[1], width):  # zero-weight padding on the row's first column
                pcol[r, t] = P0c[r0, 0]
            continue
        s = diag[r]
        for k in range(ptr[r], ptr[r + 1]):
            s += abs(val[k])
        w = omega / s if s > 0.0 else 0.0
        e = 0
        a = agg[r]
        if a >= 0:
            mark[a] = r
            loc[a] = e
            pcol[r, e] = a
            pval[r, e] = 1.0 - w * diag[r]
            e += 1
        for k in range(ptr[r], ptr[r + 1]):
            a = agg[col[k]]
            if a < 0:
                continue
            v = -w * val[k]
            if mark[a] == r:
                pval[r, loc[a]] += v
            else:
                mark[a] = r
                loc[a] = e
                pcol[r, e] = a
                pval[r, e] = v
                e += 1
        c0 = pcol[r, 0] if e > 0 else 0
        for t in range(e, width):
            pcol[r, t] = c0
            pval[r, t] = 0.0
    return pcol, pval


@njit(cache=True)
def _touched_coarse(changed, pcol, particle_of_row, row_ref, P0c, particle_of_row_ref, row_now, touched):
    """touched[c] = whether coarse row c of A_c = P^T A P can differ from the reference's
    through the changed rows: c is a column of the new or the old P row of a changed row, or of
    the old P row of a row that is gone. (An entry a_c[I, J] = sum_ij P_iI a_ij P_jJ changes
    with P_i, P_j or the pattern of a_ij, and a pattern change marks both rows changed. A gone
    row's columns are also those of its remaining neighbours' old rows unless all of those are
    gone too; marking them as well keeps that case right.) Returns the touched rows in
    ascending order."""
    touched[:] = False
    for r in range(changed.shape[0]):
        if changed[r]:
            for t in range(pcol.shape[1]):
                touched[pcol[r, t]] = True
            r0 = row_ref[particle_of_row[r]]
            if r0 >= 0:
                for t in range(P0c.shape[1]):
                    touched[P0c[r0, t]] = True
    for r0 in range(P0c.shape[0]):
        if row_now[particle_of_row_ref[r0]] < 0:
            for t in range(P0c.shape[1]):
                touched[P0c[r0, t]] = True
    return np.nonzero(touched)[0]


@njit(cache=True)
def _splice_rows(cptr, cmid, ccol, cval, cdiag, touched, rows, gptr, gcol, gval, gdiag):
    """A_c (split CSR) with its ``rows`` (``touched``) replaced by the recomputed ones
    (``galerkin_rows``) and, to stay symmetric, mirrored into the other rows: an untouched
    row J keeps its entries in untouched columns and takes a_JI = a_IJ (new) for every touched
    I. An empty coarse function (its aggregate lost every row) gets an identity row, as in
    ``build_hierarchy``. Returns (cptr, cmid, ccol, cval, cdiag) of the spliced matrix."""
    nc = cdiag.shape[0]
    nr = rows.shape[0]
    pos = np.full(nc, -1, dtype=np.int64)
    for g in range(nr):
        pos[rows[g]] = g
    tptr = np.zeros(nc + 1, dtype=np.int64)  # the new rows' entries by untouched column
    for g in range(nr):
        for u in range(gptr[g], gptr[g + 1]):
            if not touched[gcol[u]]:
                tptr[gcol[u] + 1] += 1
    for c in range(nc):
        tptr[c + 1] += tptr[c]
    fill = tptr[:nc].copy()
    trow = np.empty(max(tptr[nc], 1), dtype=np.int32)
    tval = np.empty(max(tptr[nc], 1))
    for g in range(nr):
        for u in range(gptr[g], gptr[g + 1]):
            c = gcol[u]
            if not touched[c]:
                trow[fill[c]] = rows[g]
                tval[fill[c]] = gval[u]
                fill[c] += 1
    cap = ccol.shape[0] + gptr[nr] + tptr[nc]
    optr = np.empty(nc + 1, dtype=np.int32)
    omid = np.empty(nc, dtype=np.int32)
    ocol = np.empty(max(cap, 1), dtype=np.int32)
    oval = np.empty(max(cap, 1))
    odiag = cdiag.copy()
    e = 0
    optr[0] = 0
    for c in range(nc):
        g = pos[c]
        if g >= 0:
            odiag[c] = gdiag[g] if gdiag[g] > 0.0 else 1.0
            for u in range(gptr[g], gptr[g + 1]):
                if gcol[u] < c:
                    ocol[e] = gcol[u]
                    oval[e] = gval[u]
                    e += 1
            omid[c] = e
            for u in range(gptr[g], gptr[g + 1]):
                if gcol[u] > c:
                    ocol[e] = gcol[u]
                    oval[e] = gval[u]
                    e += 1
        else:
            for k in range(cptr[c], cmid[c]):
                if not touched[ccol[k]]:
                    ocol[e] = ccol[k]
                    oval[e] = cval[k]
                    e += 1
            for u in range(tptr[c], tptr[c + 1]):
                if trow[u] < c:
                    ocol[e] = trow[u]
                    oval[e] = tval[u]
                    e += 1
            omid[c] = e
            for k in range(cmid[c], cptr[c + 1]):
                if not touched[ccol[k]]:
                    ocol[e] = ccol[k]
                    oval[e] = cval[k]
                    e += 1
            for u in range(tptr[c], tptr[c + 1]):
                if trow[u] > c:
                    ocol[e] = trow[u]
                    oval[e] = tval[u]
                    e += 1
        optr[c + 1] = e
    return optr, omid, ocol[:e], oval[:e], odiag


@njit(cache=True)
def _refresh_levels(hierarchy, aggregates, ptr, mid, col, val, diag, changed, particle_of_row, row_ref,
                    particle_of_row_ref, row_now, theta, omega):
    """``_refresh_hierarchy``'s level loop on copies of the kept lists (the kept ones stay as
    they are): returns the refreshed hierarchy and aggregates."""
    h = _with_level0(hierarchy, ptr, mid, col, val, diag, hierarchy.transfers[0])
    levels, transfers, chol = h.levels, h.transfers, h.coarse_factor
    aggs = List()
    for level in range(len(aggregates)):
        aggs.append(aggregates[level])
    por, rref, pref, rnow = particle_of_row, row_ref, particle_of_row_ref, row_now  # level 0: by particle
    for level in range(len(transfers)):
        c = level + 1
        a = levels[level]
        ac = levels[c]
        kept = transfers[level]
        nc = ac.diag.shape[0]
        agg = np.empty(a.diag.shape[0], dtype=np.int32)
        pcol, pval = _refresh_prolongator(a.ptr, a.col, a.val, a.diag, changed, por, rref, aggs[level], kept.pcol,
                                          kept.pval, nc, theta, omega, agg)
        touched = np.empty(nc, dtype=np.bool_)
        rows = _touched_coarse(changed, pcol, por, rref, kept.pcol, pref, rnow, touched)
        rptr, rrow, rval = transpose_ell(pcol, pval, nc)
        aggs[level] = agg
        transfers[level] = Transfer(pcol, pval, rptr, rrow, rval)
        if rows.shape[0] == 0:
            return Hierarchy(levels, transfers, chol), aggs
        gptr, gcol, gval, gdiag = galerkin_rows(a.ptr, a.col, a.val, a.diag, pcol, pval, rptr, rrow, rval, rows, nc)
        cptr, cmid, ccol, cval, cdiag = _splice_rows(ac.ptr, ac.mid, ac.col, ac.val, ac.diag, touched, rows, gptr,
                                                     gcol, gval, gdiag)
        changed = np.empty(nc, dtype=np.bool_)
        _rows_reaching(ac.ptr, ac.col, cptr, ccol, touched, changed)
        levels[c] = Level(cptr, cmid, ccol, cval, cdiag, 1.0 / cdiag)
        same = np.arange(nc)  # coarse levels keep their rows: identity maps
        por, rref, pref, rnow = same, same, same, same
    last = levels[len(levels) - 1]
    if chol.shape[0] == last.diag.shape[0]:
        chol = _dense_cholesky(last.ptr, last.col, last.val, last.diag)
    return Hierarchy(levels, transfers, chol), aggs


def _refresh_hierarchy(hierarchy, aggregates, row_ref, ptr_ref, col_ref, particle_of_row_ref, ptr, mid, col, val,
                       diag, particle_of_row, row_now, theta, omega):
    """The kept ``hierarchy`` (aggregates ``aggregates``) refreshed for the current matrix where
    the Dirichlet set changed since its reference system, level by level with the aggregates
    kept: the changed rows (``_changed_rows``; on a coarse level ``_rows_reaching``) get their
    prolongator rows smoothed again on the current matrix (``_refresh_prolongator``), the
    coarse rows those reach are recomputed (``_touched_coarse``, ``galerkin_rows``) and
    spliced in (``_splice_rows``), and so on down to the coarsest level, which is factored
    again (``_refresh_levels``). Returns (hierarchy, aggregates), or None if no row changed."""
    changed = np.empty(diag.shape[0], dtype=np.bool_)
    if _changed_rows(ptr, col, particle_of_row, row_ref, ptr_ref, col_ref, particle_of_row_ref, row_now,
                     changed) == 0:
        return None
    return _refresh_levels(hierarchy, aggregates, ptr, mid, col, val, diag, changed, particle_of_row, row_ref,
                           particle_of_row_ref, row_now, theta, omega)


SA_REUSE = 8  # at most this many solves per AMG hierarchy in the stepper (the scene default,
# solver.amg_reuse_steps, is the same 8); 1 = rebuild every step
SA_REUSE_SLACK = 1  # a kept hierarchy is dropped after a solve needing more than this many CG
# iterations above the solve that built it (SACGSolver)


class SACGSolver:
    """:func:`mps.ppe.solvers.solve_sa_cg` that keeps its AMG hierarchy for up to ``reuse`` consecutive solves.

    Built on solve 0 of a cycle (the stepper solves once per step), it preconditions the next
    solves with its coarse levels and prolongator rows matched to the current rows by particle
    (``_with_fine_level``); the finest level, the smoother and the CG run on the current matrix,
    so every solve meets rtol on its own system. With ``refresh`` (the default) a solve whose
    Dirichlet set (the free surface) changed near some rows since the hierarchy's last
    reference first refreshes it there, keeping the aggregates (``_refresh_hierarchy``); that
    change is what ages a kept hierarchy fastest (measured on the dam break, steps 20-80, 1
    thread: 70k particles 12.2 CG iterations per solve and 28 builds in 60 steps without it,
    10.2 and 8 with it at reuse 8; 18k 9.6 and 19 against 9.2 and 7). The cycle ends after
    ``reuse`` solves, or as soon as a solve on the kept hierarchy needs more than ``slack`` CG
    iterations above the solve that built it (the next solve builds afresh). A solve that does
    not converge on the kept hierarchy is repeated with a fresh one.

    Cross-step state: the hierarchy, its aggregates, its reference system's particle -> row
    map and pattern, its age and the iterations of its first solve. Results depend on where
    the cycles start, so :meth:`reset` (drop all of it; the next solve builds afresh) must be
    called at the same steps in runs that must agree bit for bit, e.g. at every checkpoint in
    both the uninterrupted and the resumed run.
    Deterministic otherwise (set-up kernels serial, the solve's reductions in fixed blocks of
    rows, :mod:`mps.ppe.parallel`, and the cycle ends on iteration counts, not on timings: no
    dependence on the thread count or the machine).

    ``smoother``: the V-cycle's, one of ``SMOOTHERS`` ("gauss_seidel", the default: serial
    sweeps; "l1_jacobi": parallel over rows, ``_jacobi_vcycle``; "block_gauss_seidel": the
    finest level's sweeps parallel over two-colour row chunks, ``_block_vcycle``)."""

    def __init__(self, n_particles: int, reuse: int = SA_REUSE, theta: float = SA_THETA, omega: float = SA_OMEGA,
                 max_coarse: int = SA_MAX_COARSE, slack: int = SA_REUSE_SLACK, refresh: bool = True,
                 smoother: str = "gauss_seidel"):
        if smoother not in SMOOTHERS:
            raise ValueError(f"smoother = {smoother!r}: must be one of {SMOOTHERS}")
        self.smoother = smoother
        self._amg_pcg = AMG_PCG[smoother]  # the smoother's own jitted loop: only it compiles
        self.n_particles = n_particles
        self.reuse = max(1, int(reuse))
        self.slack = int(slack)
        self.refresh = bool(refresh)
        self.theta, self.omega, self.max_coarse = theta, omega, max_coarse
        self.builds = 0  # hierarchies built (diagnostics)
        self.refreshes = 0  # kept hierarchies refreshed where the Dirichlet set changed (diagnostics)
        # wall time of the solve's three parts, summed over solves (diagnostics, benchmarks/bench_step.py):
        # building hierarchies, refreshing or matching kept ones, and the preconditioned CG itself
        self.seconds = {"build": 0.0, "kept": 0.0, "pcg": 0.0}
        self.reset()

    def reset(self) -> None:
        """Drop the cached hierarchy: the next solve builds a new one (restart points)."""
        self._h = None
        self._row0 = None
        self._P0 = None
        self._aggs = None
        self._ref = None
        self._age = 0
        self._fresh_iterations = 0

    def _keep(self, system, ptr, col, h, aggs, row_of_particle) -> None:
        """Keep hierarchy ``h`` with the current system as its reference: its particle -> row
        map, aggregates and pattern (copied: the assembler refills its arrays every step)."""
        self._h = h
        self._row0 = row_of_particle
        self._P0 = (h.transfers[0].pcol, h.transfers[0].pval)
        self._aggs = aggs
        self._ref = (ptr.copy(), col.copy(), system.particle_of_row.copy()) if self.refresh else None

    def _build(self, system, ptr, mid, col, val, diag):
        t = perf_counter()
        h, aggs = build_hierarchy(ptr, mid, col, val, diag, self.theta, self.omega, self.max_coarse, 12)
        self.builds += 1
        self._age = 1
        if self.reuse > 1 and len(h.levels) > 1:  # one level: the coarse factor is A itself, not kept
            self._keep(system, ptr, col, h, aggs, _row_map(system.particle_of_row, self.n_particles))
        else:
            self._h = h
            self._row0 = None
        self.seconds["build"] += perf_counter() - t
        return h

    def _kept(self, system, ptr, mid, col, val, diag):
        """The kept hierarchy for the current system: refreshed where the Dirichlet set changed
        (``_refresh_hierarchy``, with ``refresh``), else with its P rows matched by particle
        (``_with_fine_level``)."""
        if self.refresh:
            row_now = _row_map(system.particle_of_row, self.n_particles)
            fresh = _refresh_hierarchy(self._h, self._aggs, self._row0, *self._ref, ptr, mid, col, val, diag,
                                       system.particle_of_row, row_now, self.theta, self.omega)
            if fresh is not None:
                self.refreshes += 1
                self._keep(system, ptr, col, *fresh, row_now)
                return fresh[0]
        return _with_fine_level(self._h, ptr, mid, col, val, diag, self._row0, system.particle_of_row, *self._P0)

    def __call__(self, system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int):
        keep_freed_heap()
        x = np.array(x0, dtype=np.float64, copy=True)
        if system.m == 0:
            return x, 0, 0.0
        ptr, mid, col, val, diag = split_arrays(system)
        if self._row0 is not None and self._age < self.reuse:
            t = perf_counter()
            hier = self._kept(system, ptr, mid, col, val, diag)
            self._age += 1
            self.seconds["kept"] += perf_counter() - t
            it, res = self._pcg(hier, system.b, x, rtol, max_iterations)
            if res <= rtol * (1.0 + 1e-9):
                if it > self._fresh_iterations + self.slack:  # aged: the next solve builds afresh
                    self._row0 = None
                return x, int(it), float(res)
            x[:] = x0  # did not converge with the old hierarchy: start over with a new one
        h = self._build(system, ptr, mid, col, val, diag)
        it, res = self._pcg(h, system.b, x, rtol, max_iterations)
        self._fresh_iterations = int(it)
        return x, int(it), float(res)

    def _pcg(self, hierarchy, b, x, rtol, max_iterations):
        t = perf_counter()
        out = self._amg_pcg(hierarchy, b, x, rtol, max_iterations)
        self.seconds["pcg"] += perf_counter() - t
        return out
