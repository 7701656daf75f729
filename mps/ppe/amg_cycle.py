"""The AMG V-cycle and its smoothers: Gauss-Seidel sweeps, restriction, prolongation and the
coarsest solve, applied to a :class:`mps.ppe.amg_setup.Hierarchy`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange
from numba.typed import List

from mps.ppe.amg_setup import Hierarchy
from mps.ppe.formats import HALF_ELL_FIT, HALF_ELL_WIDTH, EllHalves, _ell_halves, _half_width
from mps.ppe.parallel import (
    REDUCTION_BLOCK,
    _halves_row,
    block_sum,
    n_blocks,
    residual_halves,
    residual_split,
)


class LevelWork(NamedTuple):
    """The V-cycle's work vectors on one level: right-hand side ``f``, solution ``x`` and the
    residual before restriction ``res``."""

    f: np.ndarray
    x: np.ndarray
    res: np.ndarray


class VCycle(NamedTuple):
    """The state of the V-cycle preconditioner (``_vcycle``): the hierarchy, its finest level
    in ELL halves (``fine``, the same matrix as ``hierarchy.levels[0]``) and the work vectors
    of every level (a typed list of :class:`LevelWork`)."""

    hierarchy: Hierarchy
    fine: EllHalves
    work: List


class JacobiVCycle(NamedTuple):
    """:class:`VCycle` with l1-Jacobi smoothing (``_jacobi_vcycle``): also the inverse l1
    diagonals of every level (a typed list, ``_l1_inverses``)."""

    hierarchy: Hierarchy
    fine: EllHalves
    work: List
    l1inv: List


@njit(cache=True)
def _gs_forward_zero(ptr, mid, col, val, dinv, f, x):
    """One forward Gauss-Seidel sweep from x = 0: x_i = (f_i - sum_{j<i} a_ij x_j) / a_ii
    (lower ranges only)."""
    for i in range(dinv.shape[0]):
        s = f[i]
        for k in range(ptr[i], mid[i]):
            s -= val[k] * x[col[k]]
        x[i] = s * dinv[i]


@njit(cache=True)
def _restrict_gather(ptr, mid, col, val, x, rptr, rrow, rval, res, fc):
    """fc = P^T r with r = f - A x right after ``_gs_forward_zero`` (then r = -U x, the upper
    ranges only), in gather form through R = P^T: res = r first, then fc_c = sum_i R_ci res_i
    over R's row c in ascending i - the order in which the scatter form adds them, so the same
    sums, without its chains of read-modify-writes on fc."""
    for i in range(x.shape[0]):
        s = 0.0
        for k in range(mid[i], ptr[i + 1]):
            s -= val[k] * x[col[k]]
        res[i] = s
    for c in range(fc.shape[0]):
        s = 0.0
        for t in range(rptr[c], rptr[c + 1]):
            s += rval[t] * res[rrow[t]]
        fc[c] = s


@njit(cache=True)
def _prolong_add(pcol, pval, xc, x):
    """x += P xc, P in ELL form."""
    w = pcol.shape[1]
    for i in range(x.shape[0]):
        s = 0.0
        for t in range(w):
            s += pval[i, t] * xc[pcol[i, t]]
        x[i] += s


@njit(cache=True, parallel=True)
def _prolong_add_parallel(pcol, pval, xc, x):
    """``_prolong_add`` parallel over rows (the finest level's; each row's sum as there)."""
    w = pcol.shape[1]
    for i in prange(x.shape[0]):
        s = 0.0
        for t in range(w):
            s += pval[i, t] * xc[pcol[i, t]]
        x[i] += s


@njit(cache=True)
def _gs_backward(ptr, col, val, dinv, f, x):
    """One backward Gauss-Seidel sweep: x_i = (f_i - sum_{j!=i} a_ij x_j) / a_ii, i = n-1..0."""
    for i in range(dinv.shape[0] - 1, -1, -1):
        s = f[i]
        for k in range(ptr[i], ptr[i + 1]):
            s -= val[k] * x[col[k]]
        x[i] = s * dinv[i]


@njit(cache=True)
def _gs_forward_full(ptr, col, val, dinv, f, x):
    """One forward Gauss-Seidel sweep: x_i = (f_i - sum_{j!=i} a_ij x_j) / a_ii, i = 0..n-1."""
    for i in range(dinv.shape[0]):
        s = f[i]
        for k in range(ptr[i], ptr[i + 1]):
            s -= val[k] * x[col[k]]
        x[i] = s * dinv[i]


@njit(cache=True, inline="always")
def _lower_sum(lcol, lval, ptr, mid, col, val, x, i, s):
    """s - sum_{j<i} a_ij x_j over row i's lower head (ELL) and tail (CSR), in CSR order."""
    w = lcol.shape[1]
    for t in range(w):
        s -= lval[i, t] * x[lcol[i, t]]
    for k in range(ptr[i] + w, mid[i]):
        s -= val[k] * x[col[k]]
    return s


@njit(cache=True, inline="always")
def _upper_sum(ucol, uval, ptr, mid, col, val, x, i, s):
    """s - sum_{j>i} a_ij x_j over row i's upper head (ELL) and tail (CSR), in CSR order."""
    w = ucol.shape[1]
    for t in range(w):
        s -= uval[i, t] * x[ucol[i, t]]
    for k in range(mid[i] + w, ptr[i + 1]):
        s -= val[k] * x[col[k]]
    return s


@njit(cache=True, parallel=True)
def _restrict_gather_ell(ucol, uval, ptr, mid, col, val, x, rptr, rrow, rval, res, fc):
    """``_restrict_gather`` over the upper ELL half of the finest level, parallel over rows
    (each row's sum as in the serial loops: no reduction across rows, the same bits)."""
    for i in prange(x.shape[0]):
        res[i] = _upper_sum(ucol, uval, ptr, mid, col, val, x, i, 0.0)
    for c in prange(fc.shape[0]):
        s = 0.0
        for t in range(rptr[c], rptr[c + 1]):
            s += rval[t] * res[rrow[t]]
        fc[c] = s


@njit(cache=True)
def _gs_forward_zero_ell(lcol, lval, ptr, mid, col, val, dinv, f, x):
    """``_gs_forward_zero`` over the ELL halves (``_ell_halves``); x must hold finite values
    (the padding reads x_i times zero)."""
    for i in range(dinv.shape[0]):
        x[i] = _lower_sum(lcol, lval, ptr, mid, col, val, x, i, f[i]) * dinv[i]


@njit(cache=True)
def _gs_backward_dot_halves(lcol, lval, ucol, uval, ptr, mid, col, val, dinv, f, x):
    """``_gs_backward`` over the ELL halves: x_i = (f_i - sum_{j!=i} a_ij x_j) / a_ii,
    i = n-1..0; returns f . x (fused into the sweep)."""
    fx = 0.0
    for i in range(dinv.shape[0] - 1, -1, -1):
        s = _lower_sum(lcol, lval, ptr, mid, col, val, x, i, f[i])
        s = _upper_sum(ucol, uval, ptr, mid, col, val, x, i, s)
        xi = s * dinv[i]
        x[i] = xi
        fx += xi * f[i]
    return fx


@njit(cache=True)
def _chol_solve(a, f, x):
    """x = (L L^T)^-1 f for the dense factor of ``_dense_cholesky`` (L on and below the diagonal
    of a, L^T above it): forward L y = f, back L^T x = y, both along rows of a."""
    n = f.shape[0]
    for i in range(n):
        s = f[i]
        for k in range(i):
            s -= a[i, k] * x[k]
        x[i] = s / a[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= a[i, k] * x[k]  # a[i, k] = L_ki
        x[i] = s / a[i, i]


@njit(cache=True)
def _coarsest_solve(a, chol, fc, xc):
    """xc = A_c^-1 fc on the coarsest level ``a``: its dense Cholesky factor ``chol`` when it
    has one (``_dense_cholesky``), else a forward sweep from zero and four symmetric
    Gauss-Seidel sweeps."""
    if chol.shape[0] == fc.shape[0]:
        _chol_solve(chol, fc, xc)
    else:
        _gs_forward_zero(a.ptr, a.mid, a.col, a.val, a.dinv, fc, xc)
        for _ in range(4):
            _gs_backward(a.ptr, a.col, a.val, a.dinv, fc, xc)
            _gs_forward_full(a.ptr, a.col, a.val, a.dinv, fc, xc)
        _gs_backward(a.ptr, a.col, a.val, a.dinv, fc, xc)


@njit(cache=True)
def _coarse_correction(levels, transfers, chol, work):
    """The V(1,1)-cycle below the finest level, from work[1].f (the restricted residual) to
    work[1].x: forward Gauss-Seidel from zero and restriction on the way down, the coarsest
    solve, prolongation and backward Gauss-Seidel on the way up (at least two levels)."""
    nlev = len(levels)
    for l in range(1, nlev - 1):
        t = transfers[l]
        a = levels[l]
        w = work[l]
        _gs_forward_zero(a.ptr, a.mid, a.col, a.val, a.dinv, w.f, w.x)
        _restrict_gather(a.ptr, a.mid, a.col, a.val, w.x, t.rptr, t.rrow, t.rval, w.res, work[l + 1].f)
    lc = nlev - 1
    _coarsest_solve(levels[lc], chol, work[lc].f, work[lc].x)
    for l in range(nlev - 2, 0, -1):
        a = levels[l]
        w = work[l]
        _prolong_add(transfers[l].pcol, transfers[l].pval, work[l + 1].x, w.x)
        _gs_backward(a.ptr, a.col, a.val, a.dinv, w.f, w.x)


@njit(cache=True)
def _vcycle(hierarchy, fine, work, r, z):
    """z = B r, one symmetric V(1,1)-cycle: forward Gauss-Seidel from zero before the coarse
    correction, backward Gauss-Seidel after it (so B is symmetric positive definite and may
    precondition CG; Briggs, Henson & McCormick, A Multigrid Tutorial, 2000, ch. 3 and 8).
    Coarsest level: dense Cholesky, or symmetric Gauss-Seidel sweeps when too large.
    The finest level's sweeps use its ELL halves ``fine`` (``_ell_halves``; z must hold finite
    values). The finest level's restriction and prolongation run parallel over rows (no
    reduction: the same bits at any thread count). Returns r . z."""
    levels, transfers, chol = hierarchy.levels, hierarchy.transfers, hierarchy.coarse_factor
    lcol, lval, ucol, uval = fine.lcol, fine.lval, fine.ucol, fine.uval
    a0 = levels[0]
    if len(levels) == 1:  # no coarse level: the coarsest solve on A itself
        _coarsest_solve(a0, chol, r, z)
        rz = 0.0
        for i in range(r.shape[0]):
            rz += r[i] * z[i]
        return rz
    t0 = transfers[0]
    _gs_forward_zero_ell(lcol, lval, a0.ptr, a0.mid, a0.col, a0.val, a0.dinv, r, z)
    _restrict_gather_ell(ucol, uval, a0.ptr, a0.mid, a0.col, a0.val, z, t0.rptr, t0.rrow, t0.rval, work[0].res,
                         work[1].f)
    _coarse_correction(levels, transfers, chol, work)
    _prolong_add_parallel(t0.pcol, t0.pval, work[1].x, z)
    return _gs_backward_dot_halves(lcol, lval, ucol, uval, a0.ptr, a0.mid, a0.col, a0.val, a0.dinv, r, z)


@njit(cache=True)
def _amg_work(levels):
    """The finest level in ELL halves (``_ell_halves``, an :class:`EllHalves`) and the V-cycle's
    work vectors per level (a typed list of :class:`LevelWork`)."""
    a0 = levels[0]
    ptr, mid, col, val = a0.ptr, a0.mid, a0.col, a0.val
    n = a0.diag.shape[0]
    w = _half_width(ptr, mid, HALF_ELL_WIDTH, HALF_ELL_FIT)
    lcol = np.empty((n, w), dtype=np.int32)
    lval = np.empty((n, w))
    ucol = np.empty((n, w), dtype=np.int32)
    uval = np.empty((n, w))
    _ell_halves(ptr, mid, col, val, w, lcol, lval, ucol, uval)
    work = List()
    for l in range(len(levels)):
        m = levels[l].diag.shape[0]
        work.append(LevelWork(np.empty(m), np.empty(m), np.empty(m)))
    return EllHalves(lcol, lval, ucol, uval, ptr, mid, col, val, a0.diag), work


# ------------------------------------------------------------------- l1-Jacobi smoothing
#
# x <- x + D_l1^-1 (f - A x) with d_l1,i = a_ii + sum_j |a_ij| (Baker, Falgout, Kolev & Yang,
# SIAM J. Sci. Comput. 33, 2011, sec. 6): convergent without a damping weight for every SPD
# matrix (2 D_l1 - A is SPD), so the V(1,1)-cycle with one sweep before and after the coarse
# correction is symmetric positive definite and preconditions CG. Every row is updated from
# the previous iterate: the sweeps run parallel over rows, with no order between them.


@njit(cache=True, parallel=True)
def _l1_inverse(ptr, col, val, diag, out):
    """out_i = 1 / (a_ii + sum_j |a_ij|), the inverse l1 diagonal of a split-CSR matrix."""
    for i in prange(diag.shape[0]):
        s = diag[i]
        for k in range(ptr[i], ptr[i + 1]):
            s += abs(val[k])
        out[i] = 1.0 / s


@njit(cache=True)
def _l1_inverses(levels):
    """The inverse l1 diagonal of every level (a typed list)."""
    out = List()
    for l in range(len(levels)):
        a = levels[l]
        d = np.empty(a.diag.shape[0])
        _l1_inverse(a.ptr, a.col, a.val, a.diag, d)
        out.append(d)
    return out


@njit(cache=True, parallel=True)
def _scale(d, f, x):
    """x = D f (one l1-Jacobi sweep from x = 0)."""
    for i in prange(x.shape[0]):
        x[i] = d[i] * f[i]


@njit(cache=True, parallel=True)
def _correct(d, res, x):
    """x += D res (an l1-Jacobi sweep, res = f - A x)."""
    for i in prange(x.shape[0]):
        x[i] += d[i] * res[i]


@njit(cache=True, parallel=True)
def _correct_dot(d, res, f, x, part):
    """x += D res; returns f . x in the fixed blocks of :mod:`mps.ppe.parallel`."""
    n = x.shape[0]
    nb = n_blocks(n)
    for k in prange(nb):
        s = 0.0
        for i in range(k * REDUCTION_BLOCK, min(n, (k + 1) * REDUCTION_BLOCK)):
            xi = x[i] + d[i] * res[i]
            x[i] = xi
            s += xi * f[i]
        part[k] = s
    return block_sum(part, nb)


@njit(cache=True, parallel=True)
def _gather(rptr, rrow, rval, res, fc):
    """fc = R res, R = P^T in CSR, each coarse row summed in ascending fine row."""
    for c in prange(fc.shape[0]):
        s = 0.0
        for t in range(rptr[c], rptr[c + 1]):
            s += rval[t] * res[rrow[t]]
        fc[c] = s


@njit(cache=True)
def _jacobi_vcycle(hierarchy, fine, work, l1inv, r, z, part):
    """z = B r, one symmetric V(1,1)-cycle with l1-Jacobi smoothing: x = D_l1^-1 f on the way
    down, x += D_l1^-1 (f - A x) on the way up, the coarsest level as in ``_vcycle``. Every
    step is parallel over rows; the one reduction, r . z, is summed in fixed blocks. Returns
    r . z."""
    levels, transfers, chol = hierarchy.levels, hierarchy.transfers, hierarchy.coarse_factor
    nlev = len(levels)
    if nlev == 1:  # no coarse level: the coarsest solve of ``_vcycle`` on A itself
        return _vcycle(hierarchy, fine, work, r, z)
    for l in range(nlev - 1):
        t = transfers[l]
        w = work[l]
        if l == 0:
            _scale(l1inv[0], r, z)
            residual_halves(fine.lcol, fine.lval, fine.ucol, fine.uval, fine.ptr, fine.mid, fine.col, fine.val,
                            fine.diag, r, z, w.res)
        else:
            a = levels[l]
            _scale(l1inv[l], w.f, w.x)
            residual_split(a.ptr, a.col, a.val, a.diag, w.f, w.x, w.res)
        _gather(t.rptr, t.rrow, t.rval, w.res, work[l + 1].f)
    lc = nlev - 1
    _coarsest_solve(levels[lc], chol, work[lc].f, work[lc].x)
    for l in range(nlev - 2, 0, -1):
        a = levels[l]
        w = work[l]
        _prolong_add(transfers[l].pcol, transfers[l].pval, work[l + 1].x, w.x)
        residual_split(a.ptr, a.col, a.val, a.diag, w.f, w.x, w.res)
        _correct(l1inv[l], w.res, w.x)
    _prolong_add_parallel(transfers[0].pcol, transfers[0].pval, work[1].x, z)
    res = work[0].res
    residual_halves(fine.lcol, fine.lval, fine.ucol, fine.uval, fine.ptr, fine.mid, fine.col, fine.val, fine.diag,
                    r, z, res)
    return _correct_dot(l1inv[0], res, r, z, part)


# ------------------------------------------------------------------- two-colour block Gauss-Seidel
#
# The finest level's rows are cut into consecutive chunks of at least CHUNK_BANDWIDTHS
# bandwidths (and at least REDUCTION_BLOCK rows), so a row couples only to rows of its own
# chunk and of the two chunks beside it. Sweeping the even chunks first and then the odd ones is Gauss-Seidel in the
# row order pi = (even chunks, odd chunks), each chunk in row order: chunks of one colour do not
# couple, so they are swept in parallel and the result is that of the serial sweep in pi,
# whatever thread takes whatever chunk. The backward sweep in the reverse of pi is its adjoint,
# so the V(1,1)-cycle stays symmetric positive definite (Saad, Iterative Methods for Sparse
# Linear Systems, 2003, sec. 12.4, multicolouring). In the lattice (cell) row order of the
# assembly a row's neighbours lie within a few columns of cells, so the rows with a neighbour
# in another chunk ("crossing" rows) are a band at each chunk boundary; the other rows are swept
# and restricted exactly as in ``_vcycle`` (lower half forward from zero, r = -U x). The coarser
# levels keep the serial sweeps of ``_vcycle`` (a tenth of the finest level's work, or less).

CHUNK_BANDWIDTHS = 4  # a chunk is at least this many bandwidths long (and REDUCTION_BLOCK rows): the
# crossing band at its two ends is then at most about half of it


class BlockVCycle(NamedTuple):
    """:class:`VCycle` with the finest level's sweeps in two-colour chunks (``_block_vcycle``):
    also the chunk boundaries ``bounds`` and the crossing-row flags ``crossing``
    (``_chunks``)."""

    hierarchy: Hierarchy
    fine: EllHalves
    work: List
    bounds: np.ndarray
    crossing: np.ndarray


@njit(cache=True, parallel=True)
def _chunks(ptr, col, n):
    """(bounds, crossing): boundaries 0 = b_0 < b_1 < ... < b_K = n of consecutive row chunks
    of max(REDUCTION_BLOCK, CHUNK_BANDWIDTHS (bandwidth + 1)) rows (the last one shorter),
    bandwidth = max |j - i| over the off-diagonal entries (i, j), so a row couples to its chunk
    and the two beside it only; crossing[i] = 1 where row i has a neighbour in another chunk.
    Both depend on the matrix alone (a maximum is the same in any order), never on the thread
    count."""
    reach = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        d = 0
        for k in range(ptr[i], ptr[i + 1]):
            d = max(d, abs(col[k] - i))
        reach[i] = d
    bandwidth = reach.max() if n > 0 else 0
    size = max(REDUCTION_BLOCK, CHUNK_BANDWIDTHS * (bandwidth + 1))
    nchunks = max((n + size - 1) // size, 1)
    bounds = np.empty(nchunks + 1, dtype=np.int64)
    for k in range(nchunks):
        bounds[k] = k * size
    bounds[nchunks] = n
    crossing = np.zeros(n, dtype=np.uint8)
    for i in prange(n):
        lo = (i // size) * size
        if i - reach[i] < lo or i + reach[i] >= lo + size:  # else no neighbour can be outside
            hi = min(lo + size, n)
            for k in range(ptr[i], ptr[i + 1]):
                if col[k] < lo or col[k] >= hi:
                    crossing[i] = 1
                    break
    return bounds, crossing


@njit(cache=True, parallel=True)
def _block_gs_forward_zero(lcol, lval, ucol, uval, ptr, mid, col, val, dinv, f, x, bounds, crossing):
    """Forward Gauss-Seidel from x = 0 in the two-colour chunk order: the even chunks in
    parallel (their rows see only rows below them in the chunk, the odd chunks beside them
    still zero: the lower half), then the odd chunks in parallel (their rows see the rows below
    them in the chunk and, crossing rows, the swept even chunks beside them: the upper half
    too)."""
    n = dinv.shape[0]
    nchunks = bounds.shape[0] - 1
    for i in prange(n):
        x[i] = 0.0
    for kk in prange((nchunks + 1) // 2):
        k = 2 * kk
        for i in range(bounds[k], bounds[k + 1]):
            x[i] = _lower_sum(lcol, lval, ptr, mid, col, val, x, i, f[i]) * dinv[i]
    for kk in prange(nchunks // 2):
        k = 2 * kk + 1
        for i in range(bounds[k], bounds[k + 1]):
            s = _lower_sum(lcol, lval, ptr, mid, col, val, x, i, f[i])
            if crossing[i]:
                s = _upper_sum(ucol, uval, ptr, mid, col, val, x, i, s)
            x[i] = s * dinv[i]


@njit(cache=True, parallel=True)
def _block_restrict_gather(lcol, lval, ucol, uval, ptr, mid, col, val, diag, f, x, crossing, rptr, rrow, rval,
                           res, fc):
    """fc = P^T r, r = f - A x right after ``_block_gs_forward_zero``: r = -U x on a row with
    all its neighbours in its chunk (as ``_restrict_gather_ell``), the full f - A x on a
    crossing row; then the gather through R = P^T, parallel over coarse rows."""
    for i in prange(x.shape[0]):
        if crossing[i]:
            res[i] = f[i] - _halves_row(lcol, lval, ucol, uval, ptr, mid, col, val, diag, x, i)
        else:
            res[i] = _upper_sum(ucol, uval, ptr, mid, col, val, x, i, 0.0)
    for c in prange(fc.shape[0]):
        s = 0.0
        for t in range(rptr[c], rptr[c + 1]):
            s += rval[t] * res[rrow[t]]
        fc[c] = s


@njit(cache=True, parallel=True)
def _block_gs_backward_dot(lcol, lval, ucol, uval, ptr, mid, col, val, dinv, f, x, bounds, part):
    """The adjoint of ``_block_gs_forward_zero``'s order: the odd chunks in parallel, then the
    even ones, each chunk from its last row to its first, x_i = (f_i - sum_{j!=i} a_ij x_j) /
    a_ii. Returns f . x, summed per chunk (into ``part``) and then in chunk order."""
    nchunks = bounds.shape[0] - 1
    for c in range(2):
        colour = 1 - c  # odd chunks first
        for kk in prange((nchunks + 1 - colour) // 2):
            k = 2 * kk + colour
            fx = 0.0
            for i in range(bounds[k + 1] - 1, bounds[k] - 1, -1):
                s = _lower_sum(lcol, lval, ptr, mid, col, val, x, i, f[i])
                xi = _upper_sum(ucol, uval, ptr, mid, col, val, x, i, s) * dinv[i]
                x[i] = xi
                fx += xi * f[i]
            part[k] = fx
    return block_sum(part, nchunks)


@njit(cache=True)
def _block_vcycle(hierarchy, fine, work, bounds, crossing, r, z, part):
    """z = B r, the symmetric V(1,1)-cycle of ``_vcycle`` with the finest level's sweeps in
    two-colour chunks (``_block_gs_forward_zero``, ``_block_gs_backward_dot``) and its
    restriction through ``_block_restrict_gather``: every step on the finest level is
    parallel; the coarser levels as in ``_vcycle``. Returns r . z."""
    levels, transfers, chol = hierarchy.levels, hierarchy.transfers, hierarchy.coarse_factor
    nlev = len(levels)
    if nlev == 1:  # no coarse level: the coarsest solve of ``_vcycle`` on A itself
        return _vcycle(hierarchy, fine, work, r, z)
    f0 = fine
    t0 = transfers[0]
    _block_gs_forward_zero(f0.lcol, f0.lval, f0.ucol, f0.uval, f0.ptr, f0.mid, f0.col, f0.val, levels[0].dinv, r,
                           z, bounds, crossing)
    _block_restrict_gather(f0.lcol, f0.lval, f0.ucol, f0.uval, f0.ptr, f0.mid, f0.col, f0.val, f0.diag, r, z,
                           crossing, t0.rptr, t0.rrow, t0.rval, work[0].res, work[1].f)
    _coarse_correction(levels, transfers, chol, work)
    _prolong_add_parallel(t0.pcol, t0.pval, work[1].x, z)
    return _block_gs_backward_dot(f0.lcol, f0.lval, f0.ucol, f0.uval, f0.ptr, f0.mid, f0.col, f0.val,
                                  levels[0].dinv, r, z, bounds, part)
