"""Smoothed-aggregation AMG set-up (Vanek, Mandel & Brezina, Computing 56, 1996): aggregates,
smoothed prolongators, Galerkin coarse operators, the dense factor of the coarsest level.

A hierarchy is a :class:`Hierarchy`: its ``levels`` (a numba typed list of :class:`Level`, the
matrix A_l of each level, finest first), its ``transfers`` (a typed list of :class:`Transfer`,
P_l and R_l = P_l^T between level l and l + 1) and the dense Cholesky factor of the coarsest
level (``coarse_factor``; empty when that level is too large to factor). The V-cycle that
applies it is :mod:`mps.ppe.amg_cycle`; keeping it across steps, :mod:`mps.ppe.amg_reuse`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.typed import List

from mps.ppe.galerkin import galerkin


class Level(NamedTuple):
    """A_l of one level in split CSR (:mod:`mps.ppe.formats`) and its inverse diagonal."""

    ptr: np.ndarray  # int32, n + 1
    mid: np.ndarray  # int32, n: end of row i's strictly-lower range
    col: np.ndarray  # int32 off-diagonal columns
    val: np.ndarray  # off-diagonal values
    diag: np.ndarray  # a_ii
    dinv: np.ndarray  # 1 / a_ii (the smoothers')


class Transfer(NamedTuple):
    """Prolongator P_l (n_l x n_{l+1}) in ELL form (``pcol``, ``pval``: each row padded with zero
    weights to one width, ``_prolongator``) and restriction R_l = P_l^T in CSR (``rptr``,
    ``rrow``, ``rval``: :func:`mps.ppe.galerkin.transpose_ell`)."""

    pcol: np.ndarray
    pval: np.ndarray
    rptr: np.ndarray
    rrow: np.ndarray
    rval: np.ndarray


class Hierarchy(NamedTuple):
    """An AMG hierarchy: ``levels[0]`` the system's matrix, ``transfers[l]`` between levels l
    and l + 1 (one fewer than levels), ``coarse_factor`` the dense Cholesky factor of the
    coarsest level (``_dense_cholesky``), shape (0, 0) if it is not factored."""

    levels: List
    transfers: List
    coarse_factor: np.ndarray


SA_THETA = 0.05  # strength threshold: keeps the 8 lattice neighbours (|a_ij| / sqrt(a_ii a_jj)
# ~ 0.17 and ~ 0.07 in the fluid), drops the distance-2 ring (~ 0.008); measured: 9-10 CG
# iterations at rtol 1e-8 against 14-15 with theta = 0 (every coupling strong) and a cheaper solve
SA_OMEGA = 1.8  # prolongator smoothing weight, local (Gershgorin) scaling
SA_MAX_COARSE = 300


_HEAP_KEPT = False


def keep_freed_heap() -> None:
    """Ask glibc malloc to keep freed memory for reuse instead of returning it to the kernel.

    One AMG setup allocates and frees ~20 MB of work arrays (18k particles; ~4x at 70k). With
    glibc's defaults the large blocks are mmap-ed and unmapped, or the heap top trimmed, every
    solve, and the next solve pays a page fault (and a zeroed page) per 4 KiB it touches:
    measured ~2 ms of process CPU per step of the 18k dam break. Raising the mmap and trim
    thresholds (mallopt(3)) keeps the peak heap mapped; it changes no value anywhere (memory
    only: the process keeps its peak footprint). No-op where glibc is not the allocator."""
    global _HEAP_KEPT
    if _HEAP_KEPT:
        return
    _HEAP_KEPT = True
    try:
        import ctypes
        import ctypes.util

        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        m_trim_threshold, m_top_pad, m_mmap_threshold = -1, -2, -3
        libc.mallopt(m_mmap_threshold, 256 << 20)  # blocks below 256 MiB come from the heap
        libc.mallopt(m_trim_threshold, 1 << 30)  # and the heap top is not given back
        libc.mallopt(m_top_pad, 16 << 20)
    except (OSError, AttributeError):
        pass


@njit(cache=True)
def _aggregate(ptr, col, val, diag, theta, agg):
    """Standard (greedy) aggregation on the strength graph |a_ij| >= theta sqrt(a_ii a_jj)
    (Vanek, Mandel & Brezina, Computing 56, 1996, sec. 5; the three passes of pyamg's
    ``standard_aggregation``): 1. a node whose strong neighbours are all free seeds an
    aggregate of itself and them; 2. a free node joins the pass-1 aggregate of its strongest
    neighbour; 3. a node still free seeds an aggregate with its free neighbours. Nodes with
    no strong neighbour get agg = -1 (no coarse basis function). Returns the count."""
    n = diag.shape[0]
    for i in range(n):
        agg[i] = -1
    nagg = 0
    for i in range(n):  # pass 1
        if agg[i] != -1:
            continue
        has = False
        free = True
        for k in range(ptr[i], ptr[i + 1]):
            j = col[k]
            if abs(val[k]) >= theta * np.sqrt(diag[i] * diag[j]):
                has = True
                if agg[j] != -1:
                    free = False
                    break
        if not has:
            agg[i] = -2  # isolated in the strength graph
        elif free:
            agg[i] = nagg
            for k in range(ptr[i], ptr[i + 1]):
                j = col[k]
                if abs(val[k]) >= theta * np.sqrt(diag[i] * diag[j]):
                    agg[j] = nagg
            nagg += 1
    n1 = nagg
    for i in range(n):  # pass 2: marked -3 - a until pass 3
        if agg[i] != -1:
            continue
        best = -1
        bw = -1.0
        for k in range(ptr[i], ptr[i + 1]):
            j = col[k]
            a = agg[j]
            w = abs(val[k])
            if 0 <= a < n1 and w >= theta * np.sqrt(diag[i] * diag[j]) and w > bw:
                bw = w
                best = a
        if best >= 0:
            agg[i] = -3 - best
    for i in range(n):  # pass 3
        a = agg[i]
        if a <= -3:
            agg[i] = -3 - a
        elif a == -2:
            agg[i] = -1
        elif a == -1:
            agg[i] = nagg
            for k in range(ptr[i], ptr[i + 1]):
                j = col[k]
                if agg[j] == -1 and abs(val[k]) >= theta * np.sqrt(diag[i] * diag[j]):
                    agg[j] = nagg
            nagg += 1
    return nagg


@njit(cache=True)
def _prolongator(ptr, col, val, diag, agg, nc, omega):
    """Smoothed-aggregation prolongator P = (I - W A) T (Vanek, Mandel & Brezina 1996):
    T the piecewise-constant aggregate basis (T_i = e_agg(i), unnormalised), W the local
    Jacobi weights w_i = omega / sum_j |a_ij| (Gershgorin, pyamg's ``weighting='local'``;
    omega = 1.8 gives ~0.9 / a_ii inside the fluid, where rho(D^-1 A) ~ 1.5).
    Returns (pcol, pval) in fixed-width (ELL) form, shape (n, max entries per row)."""
    n = diag.shape[0]
    pptr = np.empty(n + 1, dtype=np.int32)
    cap = ptr[n] + n
    pcol = np.empty(cap, dtype=np.int32)
    pval = np.empty(cap)
    mark = np.full(nc, -1, dtype=np.int32)
    loc = np.empty(nc, dtype=np.int32)
    e = 0
    pptr[0] = 0
    for i in range(n):
        s = diag[i]
        for k in range(ptr[i], ptr[i + 1]):
            s += abs(val[k])
        w = omega / s if s > 0.0 else 0.0
        a = agg[i]
        if a >= 0:
            mark[a] = i
            loc[a] = e
            pcol[e] = a
            pval[e] = 1.0 - w * diag[i]
            e += 1
        for k in range(ptr[i], ptr[i + 1]):
            a = agg[col[k]]
            if a < 0:
                continue
            v = -w * val[k]
            if mark[a] == i:
                pval[loc[a]] += v
            else:
                mark[a] = i
                loc[a] = e
                pcol[e] = a
                pval[e] = v
                e += 1
        pptr[i + 1] = e
    # fixed-width (ELL) copy: rows of 1-6 entries padded with zero weights on the row's first
    # column, so that the loops over a row of P have one trip count (no mispredicted exits)
    width = 1
    for i in range(n):
        width = max(width, pptr[i + 1] - pptr[i])
    ecol = np.empty((n, width), dtype=np.int32)
    eval_ = np.zeros((n, width))
    for i in range(n):
        s = pptr[i]
        c0 = pcol[s] if pptr[i + 1] > s else 0
        for t in range(width):
            if s + t < pptr[i + 1]:
                ecol[i, t] = pcol[s + t]
                eval_[i, t] = pval[s + t]
            else:
                ecol[i, t] = c0
    return ecol, eval_


@njit(cache=True)
def _dense_cholesky(ptr, col, val, diag):
    """Dense Cholesky factor of a small SPD matrix in split CSR (coarsest AMG level): L on and
    below the diagonal, L^T above it (for ``_chol_solve``);
    a pivot lost to rounding is replaced by the diagonal entry (the preconditioner stays SPD).

    L_jj = sqrt(a_jj - sum_{k<j} L_jk^2),  L_ij = (a_ij - sum_{k<j} L_ik L_jk) / L_jj  (i > j),

    with the sums over the envelope only: row i of L is zero left of the first nonzero of row
    i of A (``first[i]``; Cholesky fills in only inside the envelope, George & Liu, Computer
    Solution of Large Sparse Positive Definite Systems, 1981, ch. 4), so the skipped terms are
    exact zeros and the factor is the one of the full dense loops, bit for bit."""
    n = diag.shape[0]
    a = np.zeros((n, n))
    first = np.empty(n, dtype=np.int64)
    for i in range(n):
        a[i, i] = diag[i]
        f = i
        for k in range(ptr[i], ptr[i + 1]):
            a[i, col[k]] = val[k]
            f = min(f, col[k])
        first[i] = f
    for j in range(n):
        s = a[j, j]
        for k in range(first[j], j):
            s -= a[j, k] * a[j, k]
        if s <= 1e-12 * diag[j]:
            s = diag[j] if diag[j] > 0.0 else 1.0
        ljj = np.sqrt(s)
        a[j, j] = ljj
        for i in range(j + 1, n):
            if first[i] > j:  # outside the envelope: L_ij = 0
                continue
            s = a[i, j]
            for k in range(max(first[i], first[j]), j):
                s -= a[i, k] * a[j, k]
            a[i, j] = s / ljj
    for i in range(n):  # the strict upper triangle holds L^T (rows of L^T contiguous for the back solve)
        for j in range(i + 1, n):
            a[i, j] = a[j, i]
    return a


@njit(cache=True)
def build_hierarchy(ptr, mid, col, val, diag, theta, omega, max_coarse, max_levels):
    """Smoothed-aggregation AMG hierarchy (Vanek, Mandel & Brezina 1996) of a split-CSR SPD
    matrix: aggregate (``_aggregate``), smooth the prolongator (``_prolongator``), Galerkin
    coarse operator (:func:`mps.ppe.galerkin.galerkin`, parallel over rows), until a level has
    <= max_coarse rows or stops shrinking;
    the coarsest level is factored densely (if it has <= 4 max_coarse rows). Returns the
    :class:`Hierarchy` and the aggregates of every level with a prolongator (a typed list, one
    array per level; ``SACGSolver`` keeps them to refresh the hierarchy,
    :func:`mps.ppe.amg_reuse._refresh_hierarchy`)."""
    levels = List()
    transfers = List()
    aggregates = List()
    levels.append(Level(ptr, mid, col, val, diag, 1.0 / diag))
    n = diag.shape[0]
    while n > max_coarse and len(levels) < max_levels:
        a = levels[-1]
        p, c, v, d = a.ptr, a.col, a.val, a.diag
        agg = np.empty(n, dtype=np.int32)
        nc = _aggregate(p, c, v, d, theta, agg)
        if nc == 0 or nc > 0.8 * n:
            break
        pcol, pval = _prolongator(p, c, v, d, agg, nc, omega)
        cptr, cmid, ccol, cval, cdiag, rptr, rrow, rval = galerkin(p, c, v, d, pcol, pval, nc)
        for i in range(nc):  # an empty coarse function (cannot happen for SPD A): identity row
            if cdiag[i] <= 0.0:
                cdiag[i] = 1.0
        aggregates.append(agg)
        transfers.append(Transfer(pcol, pval, rptr, rrow, rval))
        levels.append(Level(cptr, cmid, ccol, cval, cdiag, 1.0 / cdiag))
        n = nc
    last = levels[-1]
    chol = _dense_cholesky(last.ptr, last.col, last.val, last.diag) if n <= 4 * max_coarse else np.zeros((0, 0))
    return Hierarchy(levels, transfers, chol), aggregates
