"""The Galerkin coarse operator A_c = P^T A P of the AMG set-up and of its refresh, and the
transpose R = P^T, parallel over rows.

Every row (of R, of AP, of A_c) is computed by one thread exactly as a serial loop over the
rows would compute it: the same terms in the same order, accumulated in a dense array of that
thread's own, its pattern in order of first contribution. Rows go out in fixed chunks of
``GALERKIN_CHUNK`` fine or ``COARSE_CHUNK`` coarse rows (a chunk's scratch arrays are allocated
once per chunk, not per row). A chunk writes its rows one after another from an offset that
bounds the rows before it (``_chunk_starts``), and the coarse rows are then packed
(``_pack_split``, ``_pack_rows``) at offsets from a prefix sum, so the result is the serial one
bit for bit, whatever the thread count.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

GALERKIN_CHUNK = 512  # fine rows per parallel task of AP: a chunk's scratch (two arrays of the coarse
# size) is allocated once per chunk; fixed by the row count, never by the thread count
COARSE_CHUNK = 64  # coarse rows per parallel task of R (AP): a refresh recomputes ~100-200 of them
TRANSPOSE_CHUNKS = 64  # at most this many chunks of fine rows in the transpose (its counts are one
# row of coarse columns per chunk)


@njit(cache=True, inline="always")
def _ap_row(i, tag, ptr, col, val, diag, pcol, pval, acc, mark, qcol, qval, e):
    """Row i of AP (A in split CSR with its diagonal apart, P in ELL form) written at
    ``qcol[e:], qval[e:]``: accumulated in the dense ``acc`` (zero again afterwards), its pattern
    recorded branch-free in order of first contribution (every contribution writes its column at
    the next free slot, the count advances only if ``mark`` has not seen it under ``tag``; so
    ``qcol`` needs one spare slot). Returns the end of the row."""
    w = pcol.shape[1]
    s = e
    d = diag[i]
    for t in range(w):
        c = pcol[i, t]
        acc[c] += d * pval[i, t]
        qcol[e] = c
        e += mark[c] != tag
        mark[c] = tag
    for k in range(ptr[i], ptr[i + 1]):
        j = col[k]
        a = val[k]
        for t in range(w):
            c = pcol[j, t]
            acc[c] += a * pval[j, t]
            qcol[e] = c
            e += mark[c] != tag
            mark[c] = tag
    for u in range(s, e):
        c = qcol[u]
        qval[u] = acc[c]
        acc[c] = 0.0
    return e


@njit(cache=True, inline="always")
def _rap_row(c, tag, rptr, rrow, rval, qstart, qend, qcol, qval, acc, mark, tcol):
    """Row c of R (AP) (R in CSR; AP by fine row i at ``qstart[i]:qend[i]``) accumulated in the
    dense ``acc``, its pattern written branch-free to ``tcol`` as in ``_ap_row`` (``mark``
    under ``tag``). Returns the row's entry count; the caller reads ``acc`` and zeroes it."""
    m = 0
    for t in range(rptr[c], rptr[c + 1]):
        i = rrow[t]
        wt = rval[t]
        for u in range(qstart[i], qend[i]):
            cc = qcol[u]
            acc[cc] += wt * qval[u]
            tcol[m] = cc
            m += mark[cc] != tag
            mark[cc] = tag
    return m


@njit(cache=True)
def _chunk_count(n, size):
    """How many chunks of ``size`` rows hold n rows (the last one may be shorter)."""
    return (n + size - 1) // size


@njit(cache=True)
def _exclusive_sum(counts, out):
    """out[0] = 0, out[i + 1] = out[i] + counts[i] (serial: one add per row)."""
    out[0] = 0
    for i in range(counts.shape[0]):
        out[i + 1] = out[i] + counts[i]


@njit(cache=True, parallel=True)
def transpose_ell(pcol, pval, nc):
    """R = P^T as a CSR of nc rows (rptr, rrow, rval), each row's entries in ascending fine row
    (then ELL slot), the zero padding of the ELL rows of P included. (Leaving out zero weights
    would change no sum, but it would change the sparsity pattern of the coarse operator - a
    padded row with no aggregate contributes explicit zeros to coarse row 0 - and with it the
    entry order of the next level's prolongator, i.e. rounding.)

    A counting sort in parallel: the fine rows in at most ``TRANSPOSE_CHUNKS`` consecutive
    chunks count their entries per coarse row, each chunk's offset in a coarse row is the sum of
    the counts of the chunks before it, and every chunk then fills its own slots in row order:
    the serial counting sort's result."""
    n = pcol.shape[0]
    w = pcol.shape[1]
    nch = max(1, min(TRANSPOSE_CHUNKS, _chunk_count(n, GALERKIN_CHUNK)))
    size = (n + nch - 1) // nch if n > 0 else 1
    fill = np.zeros((nch, nc), dtype=np.int64)
    for k in prange(nch):
        for i in range(k * size, min(n, (k + 1) * size)):
            for t in range(w):
                fill[k, pcol[i, t]] += 1
    total = np.empty(nc, dtype=np.int64)
    for c in prange(nc):  # each chunk's count -> its offset within row c
        s = 0
        for k in range(nch):
            m = fill[k, c]
            fill[k, c] = s
            s += m
        total[c] = s
    rptr = np.empty(nc + 1, dtype=np.int64)
    _exclusive_sum(total, rptr)
    rrow = np.empty(max(n * w, 1), dtype=np.int32)
    rval = np.empty(max(n * w, 1))
    for k in prange(nch):
        for i in range(k * size, min(n, (k + 1) * size)):
            for t in range(w):
                c = pcol[i, t]
                e = rptr[c] + fill[k, c]
                rrow[e] = i
                rval[e] = pval[i, t]
                fill[k, c] += 1
    return rptr, rrow, rval


@njit(cache=True)
def _chunk_starts(cap, size):
    """start[k] = where chunk k (rows k size .. (k + 1) size - 1) begins: the sum of the row
    bounds ``cap`` of the chunks before it, one spare slot per chunk (the branch-free pattern's
    last write)."""
    n = cap.shape[0]
    nchunks = _chunk_count(n, size)
    start = np.empty(nchunks + 1, dtype=np.int64)
    start[0] = 0
    for k in range(nchunks):
        s = start[k] + 1
        for i in range(k * size, min(n, (k + 1) * size)):
            s += cap[i]
        start[k + 1] = s
    return start


@njit(cache=True, parallel=True)
def _ap_rows(ptr, col, val, diag, pcol, pval, nc, needed):
    """The rows i of AP with ``needed[i]`` (the others empty), row i at ``qstart[i]:qend[i]``
    of (qcol, qval). A row holds at most (1 + row length of A) * w entries and never more than
    nc; a chunk's rows lie one after another from the sum of those bounds over the chunks before
    it, so what is written is packed but for a gap after each chunk. Returns (qstart, qend,
    qcol, qval)."""
    n = diag.shape[0]
    w = pcol.shape[1]
    cap = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        if needed[i]:
            cap[i] = min((1 + ptr[i + 1] - ptr[i]) * w, nc)
    nchunks = _chunk_count(n, GALERKIN_CHUNK)
    start = _chunk_starts(cap, GALERKIN_CHUNK)
    qstart = np.empty(n, dtype=np.int64)
    qend = np.empty(n, dtype=np.int64)
    qcol = np.empty(max(start[nchunks], 1), dtype=np.int32)
    qval = np.empty(max(start[nchunks], 1))
    for k in prange(nchunks):
        acc = np.zeros(nc)  # the chunk's own: zero again after each row
        mark = np.full(nc, -1, dtype=np.int64)
        e = start[k]
        for i in range(k * GALERKIN_CHUNK, min(n, (k + 1) * GALERKIN_CHUNK)):
            qstart[i] = e
            if needed[i]:
                e = _ap_row(i, i, ptr, col, val, diag, pcol, pval, acc, mark, qcol, qval, e)
            qend[i] = e
    return qstart, qend, qcol, qval


@njit(cache=True, parallel=True)
def _rap_rows(rows, rptr, rrow, rval, qstart, qend, qcol, qval, nc):
    """Rows ``rows`` of A_c = R (AP), row g (coarse row rows[g]) at ``tstart[g]`` of (tcol,
    tval) with ``count[g]`` entries in order of first contribution, the diagonal among them;
    packed by chunk as in ``_ap_rows``. Returns (tstart, count, tcol, tval)."""
    nr = rows.shape[0]
    cap = np.empty(nr, dtype=np.int64)
    for g in prange(nr):
        m = 0
        for t in range(rptr[rows[g]], rptr[rows[g] + 1]):
            i = rrow[t]
            m += qend[i] - qstart[i]
        cap[g] = min(m, nc)
    nchunks = _chunk_count(nr, COARSE_CHUNK)
    start = _chunk_starts(cap, COARSE_CHUNK)
    tstart = np.empty(nr, dtype=np.int64)
    tcol = np.empty(max(start[nchunks], 1), dtype=np.int32)
    tval = np.empty(max(start[nchunks], 1))
    count = np.empty(nr, dtype=np.int64)
    for k in prange(nchunks):
        acc = np.zeros(nc)
        mark = np.full(nc, -1, dtype=np.int64)
        s = start[k]
        for g in range(k * COARSE_CHUNK, min(nr, (k + 1) * COARSE_CHUNK)):
            m = _rap_row(rows[g], g, rptr, rrow, rval, qstart, qend, qcol, qval, acc, mark, tcol[s:])
            for u in range(s, s + m):
                cc = tcol[u]
                tval[u] = acc[cc]
                acc[cc] = 0.0
            tstart[g] = s
            count[g] = m
            s += m
    return tstart, count, tcol, tval


@njit(cache=True, parallel=True)
def _pack_split(tstart, count, tcol, tval, nc):
    """The coarse rows 0..nc-1 of ``_rap_rows`` in split CSR: each row's entries left of the
    diagonal, then right of it, each part in order of first contribution, the diagonal apart.
    Returns (cptr, cmid, ccol, cval, cdiag)."""
    off = np.empty(nc, dtype=np.int64)
    cdiag = np.zeros(nc)
    for c in prange(nc):
        m = 0
        for u in range(tstart[c], tstart[c] + count[c]):
            if tcol[u] != c:
                m += 1
        off[c] = m
    start = np.empty(nc + 1, dtype=np.int64)
    _exclusive_sum(off, start)
    e_all = start[nc]
    cptr = np.empty(nc + 1, dtype=np.int32)
    cmid = np.empty(nc, dtype=np.int32)
    ccol = np.empty(e_all, dtype=np.int32)
    cval = np.empty(e_all)
    for c in prange(nc):
        e = start[c]
        s, t_end = tstart[c], tstart[c] + count[c]
        for u in range(s, t_end):
            cc = tcol[u]
            if cc < c:
                ccol[e] = cc
                cval[e] = tval[u]
                e += 1
            elif cc == c:
                cdiag[c] = tval[u]
        cmid[c] = e
        for u in range(s, t_end):
            cc = tcol[u]
            if cc > c:
                ccol[e] = cc
                cval[e] = tval[u]
                e += 1
        cptr[c] = start[c]
    cptr[nc] = e_all
    return cptr, cmid, ccol, cval, cdiag


@njit(cache=True, parallel=True)
def _pack_rows(rows, tstart, count, tcol, tval):
    """The rows of ``_rap_rows`` as (gptr, gcol, gval, gdiag): each row's off-diagonal entries
    in order of first contribution, its diagonal apart."""
    nr = rows.shape[0]
    off = np.empty(nr, dtype=np.int64)
    gdiag = np.zeros(nr)
    for g in prange(nr):
        m = 0
        for u in range(tstart[g], tstart[g] + count[g]):
            if tcol[u] != rows[g]:
                m += 1
        off[g] = m
    gptr = np.empty(nr + 1, dtype=np.int64)
    _exclusive_sum(off, gptr)
    gcol = np.empty(max(gptr[nr], 1), dtype=np.int32)
    gval = np.empty(max(gptr[nr], 1))
    for g in prange(nr):
        e = gptr[g]
        c = rows[g]
        for u in range(tstart[g], tstart[g] + count[g]):
            cc = tcol[u]
            if cc == c:
                gdiag[g] = tval[u]
            else:
                gcol[e] = cc
                gval[e] = tval[u]
                e += 1
    return gptr, gcol, gval, gdiag


@njit(cache=True)
def galerkin(ptr, col, val, diag, pcol, pval, nc):
    """Coarse operator A_c = P^T A P in split CSR, P in ELL form: first AP row by row
    (``_ap_rows``), then A_c row c = sum_{i in P^T row c} P_ic (AP)_i through the transpose of P
    (``transpose_ell``, ``_rap_rows``). Returns (cptr, cmid, ccol, cval, cdiag) and R = P^T.

    Each row is accumulated in a dense array (zero between rows) and its pattern recorded
    branch-free: every contribution writes its column at the row's next free slot and advances
    the count only if the column is new to the row, as in the neighbour search. Entries keep the
    order of their first contribution and every sum its order of terms. An entry whose every
    contribution is an exact zero (the zero padding of an empty row of P times a negative a_ij)
    may be +0.0 where a marker form gives -0.0, which changes no nonzero value."""
    n = diag.shape[0]
    qstart, qend, qcol, qval = _ap_rows(ptr, col, val, diag, pcol, pval, nc, np.ones(n, dtype=np.bool_))
    rptr, rrow, rval = transpose_ell(pcol, pval, nc)
    tstart, count, tcol, tval = _rap_rows(np.arange(nc), rptr, rrow, rval, qstart, qend, qcol, qval, nc)
    cptr, cmid, ccol, cval, cdiag = _pack_split(tstart, count, tcol, tval, nc)
    return cptr, cmid, ccol, cval, cdiag, rptr, rrow, rval


@njit(cache=True)
def galerkin_rows(ptr, col, val, diag, pcol, pval, rptr, rrow, rval, rows, nc):
    """Rows ``rows`` of A_c = R A P (R = P^T in CSR: rptr, rrow, rval; P in ELL form) on the
    current matrix, as ``galerkin`` computes them but only where needed: the rows of AP that
    those coarse rows read (each once), then row I = sum_{i in R row I} P_iI (AP)_i. Returns
    (gptr, gcol, gval, gdiag): the off-diagonal entries of each row (its pattern in order of
    first contribution) and its diagonal."""
    needed = np.zeros(diag.shape[0], dtype=np.bool_)  # the fine rows whose AP row those coarse rows read
    for g in range(rows.shape[0]):
        for t in range(rptr[rows[g]], rptr[rows[g] + 1]):
            needed[rrow[t]] = True
    qstart, qend, qcol, qval = _ap_rows(ptr, col, val, diag, pcol, pval, nc, needed)
    tstart, count, tcol, tval = _rap_rows(rows, rptr, rrow, rval, qstart, qend, qcol, qval, nc)
    return _pack_rows(rows, tstart, count, tcol, tval)
