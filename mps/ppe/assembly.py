"""Assembly of the pressure Poisson equation straight into CSR (or split CSR) arrays.

The PPE of one unified pressure for both phases (docs/model.md §2.2, §4.3) is

    <div((1/rho) grad p)>_i = -(1/dt^2) (n*_i - n0) / n0,

with the MPS Laplacian (eq. 7) and the pairwise density factor of the gradient:

    <div((1/rho) grad p)>_i = (2 D0 / (lambda n0)) sum_j (2 / (rho_i + rho_j)) (p_j - p_i) w_ij.

In one phase 2/(rho_i + rho_j) = 1/rho and this is the standard MPS PPE
``<lap p>_i = -(rho/dt^2)(n*_i - n0)/n0``. With two densities the pairwise factor gives a
symmetric matrix (CG applies) whose discrete operator is div((1/rho) grad p): a resting
two-layer column gets the hydrostatic pressure of each layer (multiplying each row by
rho_i instead would solve lap p = rho S and compress the interface).

A wall has no density of its own: in a wall-fluid pair it takes the fluid particle's, so the
pair factor is 1/rho_fluid, the same 1/rho_i the gradient (eq. 5) applies to that particle.
Without this a sediment layer resting on the floor carried 1.09 of its hydrostatic pressure
at the bottom (walls at rho_l); with it 1.02 (tests/validation/test_two_phase.py).

Rows: every non-dummy particle that is not on the free surface (fluid and pressure walls).
Surface particles are Dirichlet p = 0 and drop out; dummies carry no pressure and are not in
the sum. Stored negated, ``A p = b`` with A symmetric positive definite:

    A_ii = c sum_j f_ij w_ij (+ kappa/dt^2),   A_ij = -c f_ij w_ij (j a row),   b_i = source_i,

with the source of :mod:`mps.terms.source` (standard: b_i = (n*_i - n0) / (n0 dt^2)) and an
optional compressibility kappa on the diagonal (zero in the ``paper`` scheme).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from mps import KIND_DUMMY, KIND_SOLID
from mps.weight import weight


@njit(cache=True, inline="always")
def _pair_inverse_density(rho, kind, i, j):
    """2 / (rho_i + rho_j) between fluid particles; a wall takes its partner's density, so a
    wall-fluid pair uses 1/rho of the fluid particle (the gradient's 1/rho_i, eq. 5)."""
    ri = rho[i]
    rj = rho[j]
    if kind[i] > KIND_SOLID:
        ri = rj
    if kind[j] > KIND_SOLID:
        rj = ri
    return 2.0 / (ri + rj)


@njit(cache=True)
def number_rows(kind, is_surface, row_order, row_of):
    """row_of[i] = PPE row of particle i, -1 if it has none; returns the row count. Rows are
    numbered in ``row_order``, a permutation of the particles. The stepper passes the neighbour
    list's cell order (:class:`mps.neighbors.NeighborList`: cells one d0 wide centred on the
    lattice sites, column by column), i.e. lattice order: a row's ~12 neighbours then split ~6 below and ~6 above the
    diagonal, which the fixed-width halves of the solvers' finest level (:func:`mps.ppe.formats._ell_halves`) are
    made for. Measured on a landslide PPE at t = 1 s numbered by particle index (rows of 0-15
    lower entries, 9,084 of 11,285 rows longer than the halves): the fine-level spmv took
    0.36 ms against 0.17 ms on a lattice-ordered dam-break PPE of 14,796 rows."""
    for i in range(kind.shape[0]):
        row_of[i] = -1
    m = 0
    for q in range(row_order.shape[0]):
        i = row_order[q]
        if kind[i] != KIND_DUMMY and not is_surface[i]:
            row_of[i] = m
            m += 1
    return m


@njit(cache=True, parallel=True)
def _row_sizes(visit, x, z, kind, row_of, nbr, count, re, row_size):
    re2 = re * re
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        r = row_of[i]
        if r < 0:
            continue
        m = 1
        for k in range(count[i]):
            j = nbr[i, k]
            if row_of[j] >= 0 and (x[j] - x[i]) ** 2 + (z[j] - z[i]) ** 2 < re2:
                m += 1
        row_size[r] = m


@njit(cache=True, parallel=True)
def _fill_rows(visit, x, z, kind, rho, source, row_of, nbr, count, re, lap_coef, compressibility,
               indptr, indices, data, b, particle_of_row):
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        r = row_of[i]
        if r < 0:
            continue
        particle_of_row[r] = i
        s = indptr[r]
        indices[s] = r
        diag = 0.0
        e = s + 1
        for k in range(count[i]):
            j = nbr[i, k]
            if kind[j] == KIND_DUMMY:
                continue
            wij = weight(np.sqrt((x[j] - x[i]) ** 2 + (z[j] - z[i]) ** 2), re)
            if wij > 0.0:
                a = lap_coef * _pair_inverse_density(rho, kind, i, j) * wij
                diag += a
                if row_of[j] >= 0:
                    indices[e] = row_of[j]
                    data[e] = -a
                    e += 1
        data[s] = diag + compressibility
        b[r] = source[i]


@njit(cache=True, parallel=True)
def _split_sizes_pairs(visit, kind, row_of, pair_j, pair_w, pair_count, lower, upper):
    """Per row: how many off-diagonal entries of ``_fill_split_pairs`` fall below (column <
    row) and above the diagonal."""
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        r = row_of[i]
        if r < 0:
            continue
        lo = 0
        up = 0
        for k in range(pair_count[i]):
            c = row_of[pair_j[i, k]]
            if c >= 0 and pair_w[i, k] > 0.0:
                if c < r:
                    lo += 1
                else:
                    up += 1
        lower[r] = lo
        upper[r] = up


@njit(cache=True)
def _split_prefix(lower, upper, m, ptr, mid):
    """ptr/mid of the split CSR from the per-row counts; returns the off-diagonal count."""
    ptr[0] = 0
    for r in range(m):
        mid[r] = ptr[r] + lower[r]
        ptr[r + 1] = mid[r] + upper[r]
    return ptr[m]


@njit(cache=True, parallel=True)
def _fill_split_pairs(visit, kind, rho, source, row_of, pair_j, pair_w, pair_count, lap_coef, compressibility,
                      ptr, mid, col, val, diag, b, particle_of_row):
    """``_fill_rows`` with the weights w_ij of the PND pair list (same pairs, same order, same
    values), straight into split CSR: the entries A_ij = -c f_ij w_ij of row i with column <
    row go to [ptr, mid), the others to [mid, ptr + 1), each part in pair order, A_ii =
    c sum_j f_ij w_ij (+ kappa) to diag: exactly what ``_split_csr`` makes of the CSR of
    ``_fill_rows``."""
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        r = row_of[i]
        if r < 0:
            continue
        particle_of_row[r] = i
        lo = ptr[r]
        up = mid[r]
        d = 0.0
        for k in range(pair_count[i]):
            j = pair_j[i, k]
            wij = pair_w[i, k]
            if kind[j] == KIND_DUMMY or not wij > 0.0:
                continue
            a = lap_coef * _pair_inverse_density(rho, kind, i, j) * wij  # c f_ij w_ij
            d += a
            c = row_of[j]
            if c >= 0:
                if c < r:
                    col[lo] = c
                    val[lo] = -a
                    lo += 1
                else:
                    col[up] = c
                    val[up] = -a
                    up += 1
        diag[r] = d + compressibility
        b[r] = source[i]


@njit(cache=True)
def _prefix(row_size, m, indptr):
    indptr[0] = 0
    for r in range(m):
        indptr[r + 1] = indptr[r] + row_size[r]
    return indptr[m]


class PPESystem:
    """A ``m x m`` system (views into reusable buffers) and its particle map ``particle_of_row``.

    The matrix is held as CSR (``indptr``, ``indices``, ``data``), or as the split CSR the numba
    solvers use (``split = (ptr, mid, col, val, diag)``, see :mod:`mps.ppe.formats`) when it was
    assembled straight into that form (:meth:`PPEAssembler.assemble_pairs`); the CSR of such a
    system is then built on first access (rows: diagonal, then the split row), so every
    consumer of ``indptr``/``indices``/``data`` still works."""

    def __init__(self, indptr, indices, data, b, particle_of_row, split=None):
        self._csr = None if indptr is None else (indptr, indices, data)
        self.b = b
        self.particle_of_row = particle_of_row
        self.split = split

    @property
    def m(self) -> int:
        return len(self.b)

    def _csr_arrays(self):
        if self._csr is None:
            ptr, _mid, col, val, diag = self.split
            m = self.m
            rows = np.arange(m)
            lengths = np.diff(ptr[: m + 1]).astype(np.int64) + 1
            indptr = np.zeros(m + 1, dtype=np.int64)
            np.cumsum(lengths, out=indptr[1:])
            indices = np.empty(indptr[m], dtype=np.int64)
            data = np.empty(indptr[m])
            indices[indptr[:-1]] = rows
            data[indptr[:-1]] = diag
            off = np.ones(indptr[m], dtype=bool)
            off[indptr[:-1]] = False
            indices[off] = col[: ptr[m]]
            data[off] = val[: ptr[m]]
            self._csr = (indptr, indices, data)
        return self._csr

    @property
    def indptr(self) -> np.ndarray:
        return self._csr_arrays()[0]

    @property
    def indices(self) -> np.ndarray:
        return self._csr_arrays()[1]

    @property
    def data(self) -> np.ndarray:
        return self._csr_arrays()[2]

    def to_scipy(self):
        """An independent scipy CSR copy: scipy may sort indices in place, which must never
        reorder the reusable assembly buffers behind this system."""
        import scipy.sparse as sp

        return sp.csr_matrix((self.data.copy(), self.indices.copy(), self.indptr.copy()), shape=(self.m, self.m))


class PPEAssembler:
    """Reusable buffers for assembling the PPE of up to ``n`` particles."""

    def __init__(self, n: int):
        self.row_of = np.empty(n, dtype=np.int64)
        self.row_size = np.empty(n, dtype=np.int64)
        self.indptr = np.empty(n + 1, dtype=np.int64)
        self.b = np.empty(n)
        self.particle_of_row = np.empty(n, dtype=np.int64)
        self.indices = np.empty(0, dtype=np.int64)
        self.data = np.empty(0)
        self.index_order = np.arange(n, dtype=np.int64)

    def assemble(self, x, z, kind, rho, source, is_surface, nbr, count, re, lap_coef,
                 compressibility=0.0, row_order=None, visit=None) -> PPESystem:
        """Rows of the non-dummy, non-surface particles, numbered in ``row_order`` (default: by
        particle index; see :func:`number_rows`); ``source`` is b per particle
        (:mod:`mps.terms.source`); ``compressibility`` (kappa/dt^2) is added to the diagonal.
        ``visit``: the order in which the parallel loops take the particles
        (:func:`mps.terms.balanced_order`; default by index); it changes no value."""
        row_order = self.index_order if row_order is None else row_order
        visit = self.index_order if visit is None else visit
        m = number_rows(kind, is_surface, row_order, self.row_of)
        _row_sizes(visit, x, z, kind, self.row_of, nbr, count, re, self.row_size)
        nnz = _prefix(self.row_size, m, self.indptr)
        if nnz > len(self.data):
            self.indices = np.empty(int(nnz * 1.3), dtype=np.int64)
            self.data = np.empty(int(nnz * 1.3))
        _fill_rows(visit, x, z, kind, rho, source, self.row_of, nbr, count, re, lap_coef, compressibility,
                   self.indptr, self.indices, self.data, self.b, self.particle_of_row)
        return PPESystem(self.indptr[: m + 1], self.indices[:nnz], self.data[:nnz], self.b[:m],
                         self.particle_of_row[:m])

    def assemble_pairs(self, kind, rho, source, is_surface, pair_j, pair_w, pair_count, lap_coef,
                       compressibility=0.0, row_order=None, visit=None) -> PPESystem:
        """:meth:`assemble` from the PND pair list of :func:`mps.terms.density.pnd_and_pairs`
        (weights for re = re_pnd, so only when the PPE radius is re_pnd): the same system,
        assembled straight into the split CSR of the numba solvers (no CSR pass, no
        conversion; a solver that wants the CSR gets it built on first access,
        :class:`PPESystem`)."""
        row_order = self.index_order if row_order is None else row_order
        visit = self.index_order if visit is None else visit
        if not hasattr(self, "s_ptr"):  # split-CSR buffers, on the first pair assembly
            n = len(self.row_of)
            self.s_ptr = np.empty(n + 1, dtype=np.int32)
            self.s_mid = np.empty(n, dtype=np.int32)
            self.s_lower = np.empty(n, dtype=np.int32)
            self.s_upper = np.empty(n, dtype=np.int32)
            self.s_diag = np.empty(n)
            self.s_col = np.empty(0, dtype=np.int32)
            self.s_val = np.empty(0)
        m = number_rows(kind, is_surface, row_order, self.row_of)
        _split_sizes_pairs(visit, kind, self.row_of, pair_j, pair_w, pair_count, self.s_lower, self.s_upper)
        off = _split_prefix(self.s_lower, self.s_upper, m, self.s_ptr, self.s_mid)
        if off + 1 > len(self.s_val):
            self.s_col = np.empty(int(off * 1.3) + 1, dtype=np.int32)
            self.s_val = np.empty(int(off * 1.3) + 1)
        _fill_split_pairs(visit, kind, rho, source, self.row_of, pair_j, pair_w, pair_count, lap_coef, compressibility,
                          self.s_ptr, self.s_mid, self.s_col, self.s_val, self.s_diag, self.b, self.particle_of_row)
        split = (self.s_ptr[: m + 1], self.s_mid[:m], self.s_col[: max(off, 1)], self.s_val[: max(off, 1)],
                 self.s_diag[:m])
        return PPESystem(None, None, None, self.b[:m], self.particle_of_row[:m], split=split)


@njit(cache=True, parallel=True)
def scatter_pressure(sol, particle_of_row, p):
    """p = 0 everywhere, then the solution on the PPE rows."""
    for i in prange(p.shape[0]):
        p[i] = 0.0
    for r in prange(sol.shape[0]):
        p[particle_of_row[r]] = sol[r]
