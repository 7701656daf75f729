"""Pressure Poisson equation: assembly straight into CSR arrays, and the solvers.

The PPE of one unified pressure for both phases (SPEC section 1) is

    <div((1/rho) grad p)>_i = -(1/dt^2) (n*_i - n0) / n0,

with the MPS Laplacian (eq. 7) and the pairwise density factor of the gradient:

    <div((1/rho) grad p)>_i = (2 D0 / (lambda n0)) sum_j (2 / (rho_i + rho_j)) (p_j - p_i) w_ij.

In one phase 2/(rho_i + rho_j) = 1/rho and this is the standard MPS PPE
``<lap p>_i = -(rho/dt^2)(n*_i - n0)/n0``. With two densities the pairwise factor gives a
symmetric matrix (CG applies) whose discrete operator is div((1/rho) grad p): a resting
two-layer column gets the hydrostatic pressure of each layer (multiplying each row by
rho_i instead would solve lap p = rho S and compress the interface; GUIDE section 3).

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
from numba.extending import overload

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
def number_rows(kind, is_surface, order, row_of):
    """row_of[i] = PPE row of particle i, -1 if it has none; returns the row count. Rows are
    numbered in ``order``, a permutation of the particles. The stepper passes the neighbour
    list's cell order (:class:`mps.neighbors.NeighborList`: cells one d0 wide centred on the
    lattice sites, column by column), i.e. lattice order: a row's ~12 neighbours then split ~6 below and ~6 above the
    diagonal, which the fixed-width halves of the solvers' finest level (``_ell_halves``) are
    made for. Measured on a landslide PPE at t = 1 s numbered by particle index (rows of 0-15
    lower entries, 9,084 of 11,285 rows longer than the halves): the fine-level spmv took
    0.36 ms against 0.17 ms on a lattice-ordered dam-break PPE of 14,796 rows."""
    for i in range(kind.shape[0]):
        row_of[i] = -1
    m = 0
    for q in range(order.shape[0]):
        i = order[q]
        if kind[i] != KIND_DUMMY and not is_surface[i]:
            row_of[i] = m
            m += 1
    return m


@njit(cache=True, parallel=True)
def _row_sizes(x, z, kind, row_of, nbr, count, re, row_size):
    re2 = re * re
    for i in prange(x.shape[0]):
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
def _fill_rows(x, z, kind, rho, source, row_of, nbr, count, re, lap_coef, compressibility,
               indptr, indices, data, b, particle_of_row):
    for i in prange(x.shape[0]):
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
def _split_sizes_pairs(kind, row_of, pair_j, pair_w, pair_count, lower, upper):
    """Per row: how many off-diagonal entries of ``_fill_split_pairs`` fall below (column <
    row) and above the diagonal."""
    for i in prange(kind.shape[0]):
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
def _fill_split_pairs(kind, rho, source, row_of, pair_j, pair_w, pair_count, lap_coef, compressibility,
                      ptr, mid, col, val, diag, b, particle_of_row):
    """``_fill_rows`` with the weights w_ij of the PND pair list (same pairs, same order, same
    values), straight into split CSR: the entries A_ij = -c f_ij w_ij of row i with column <
    row go to [ptr, mid), the others to [mid, ptr + 1), each part in pair order, A_ii =
    c sum_j f_ij w_ij (+ kappa) to diag: exactly what ``_split_csr`` makes of the CSR of
    ``_fill_rows``."""
    for i in prange(kind.shape[0]):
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
    solvers use (``split = (ptr, mid, col, val, diag)``, see "Solvers" below) when it was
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
                 compressibility=0.0, order=None) -> PPESystem:
        """Rows of the non-dummy, non-surface particles, numbered in ``order`` (default: by
        particle index; see :func:`number_rows`); ``source`` is b per particle
        (:mod:`mps.terms.source`); ``compressibility`` (kappa/dt^2) is added to the diagonal."""
        m = number_rows(kind, is_surface, self.index_order if order is None else order, self.row_of)
        _row_sizes(x, z, kind, self.row_of, nbr, count, re, self.row_size)
        nnz = _prefix(self.row_size, m, self.indptr)
        if nnz > len(self.data):
            self.indices = np.empty(int(nnz * 1.3), dtype=np.int64)
            self.data = np.empty(int(nnz * 1.3))
        _fill_rows(x, z, kind, rho, source, self.row_of, nbr, count, re, lap_coef, compressibility,
                   self.indptr, self.indices, self.data, self.b, self.particle_of_row)
        return PPESystem(self.indptr[: m + 1], self.indices[:nnz], self.data[:nnz], self.b[:m],
                         self.particle_of_row[:m])

    def assemble_pairs(self, kind, rho, source, is_surface, pair_j, pair_w, pair_count, lap_coef,
                       compressibility=0.0, order=None) -> PPESystem:
        """:meth:`assemble` from the PND pair list of :func:`mps.terms.density.pnd_and_pairs`
        (weights for re = re_pnd, so only when the PPE radius is re_pnd): the same system,
        assembled straight into the split CSR of the numba solvers (no CSR pass, no
        conversion; a solver that wants the CSR gets it built on first access,
        :class:`PPESystem`)."""
        order = self.index_order if order is None else order
        if not hasattr(self, "s_ptr"):  # split-CSR buffers, on the first pair assembly
            n = len(self.row_of)
            self.s_ptr = np.empty(n + 1, dtype=np.int32)
            self.s_mid = np.empty(n, dtype=np.int32)
            self.s_lower = np.empty(n, dtype=np.int32)
            self.s_upper = np.empty(n, dtype=np.int32)
            self.s_diag = np.empty(n)
            self.s_col = np.empty(0, dtype=np.int32)
            self.s_val = np.empty(0)
        m = number_rows(kind, is_surface, order, self.row_of)
        _split_sizes_pairs(kind, self.row_of, pair_j, pair_w, pair_count, self.s_lower, self.s_upper)
        off = _split_prefix(self.s_lower, self.s_upper, m, self.s_ptr, self.s_mid)
        if off + 1 > len(self.s_val):
            self.s_col = np.empty(int(off * 1.3) + 1, dtype=np.int32)
            self.s_val = np.empty(int(off * 1.3) + 1)
        _fill_split_pairs(kind, rho, source, self.row_of, pair_j, pair_w, pair_count, lap_coef, compressibility,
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


# ---------------------------------------------------------------------------------------------
# Solvers. Each takes (system, x0, rtol, max_iterations) and returns (x, iterations, residual)
# with residual = |b - A x| / |b|, the TRUE relative residual (recomputed from x once at the
# end; CG restarts from x if its recursive residual has drifted). Choice by measurement:
# benchmarks/bench_solvers.py.
#
# Storage used by the numba solvers ("split CSR": assembled directly by the stepper,
# ``PPEAssembler.assemble_pairs``, else built once per solve from the CSR): the
# diagonal in its own array, the off-diagonals with int32 columns and each row ordered
# strictly-lower first, ``[ptr[i], mid[i])``, then strictly-upper, ``[mid[i], ptr[i + 1])``,
# so triangular sweeps run over a contiguous range with no branch per entry.
#
# State: ``solve_sa_cg`` rebuilds the AMG hierarchy every solve and carries nothing from one
# solve to the next except reusable memory (``keep_freed_heap``). The stepper's ``SACGSolver``
# (default ``reuse = SA_REUSE = 8``) caches the hierarchy across steps while it stays cheap and
# refreshes it where the free surface changed; its ``reset()`` drops it (call it at restart points).
# ---------------------------------------------------------------------------------------------

from numba.typed import List  # noqa: E402  (the AMG hierarchy: one array per level)


@njit(cache=True, parallel=True)
def _matvec(indptr, indices, data, v, out):
    """out = A v for a plain CSR matrix."""
    for r in prange(out.shape[0]):
        s = 0.0
        for k in range(indptr[r], indptr[r + 1]):
            s += data[k] * v[indices[k]]
        out[r] = s


@njit(cache=True)
def _split_csr(indptr, indices, data, ptr, mid, col, val, diag):
    """Split CSR (see above) of a CSR matrix: two passes over each row, lower then upper
    entries; diagonal entries (stored anywhere in the row) are summed into ``diag``."""
    n = diag.shape[0]
    e = 0
    ptr[0] = 0
    for i in range(n):
        d = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            c = indices[k]
            if c < i:
                col[e] = c
                val[e] = data[k]
                e += 1
            elif c == i:
                d += data[k]
        mid[i] = e
        for k in range(indptr[i], indptr[i + 1]):
            c = indices[k]
            if c > i:
                col[e] = c
                val[e] = data[k]
                e += 1
        ptr[i + 1] = e
        diag[i] = d
    return e


def _split(system: PPESystem):
    """Split CSR arrays (int32 columns) of the system's matrix (as assembled, if it was)."""
    if system.split is not None:
        return system.split
    m = system.m
    nnz = len(system.data)
    ptr = np.empty(m + 1, dtype=np.int32)
    mid = np.empty(m, dtype=np.int32)
    col = np.empty(max(nnz - m, 1), dtype=np.int32)
    val = np.empty(max(nnz - m, 1))
    diag = np.empty(m)
    _split_csr(system.indptr, system.indices, system.data, ptr, mid, col, val, diag)
    return ptr, mid, col, val, diag


ELL_WIDTH = 12  # interior rows of the MPS PPE (re = 2.1 d0) have 12 off-diagonals


@njit(cache=True)
def _ell_head(ptr, col, val, width, ecol, evals):
    """Fixed-width head of each split-CSR row: the first ``width`` off-diagonals of row i go to
    ecol[i, :], evals[i, :] (padding: column i, value 0); the rest stays in the CSR at
    [ptr[i] + width, ptr[i + 1]). Loops over the head have one trip count, so the row ends
    cost no mispredicted branches (ELLPACK/hybrid format; Bell & Garland, SC 2009)."""
    for i in range(ecol.shape[0]):
        s = ptr[i]
        m = ptr[i + 1] - s
        for t in range(width):
            if t < m:
                ecol[i, t] = col[s + t]
                evals[i, t] = val[s + t]
            else:
                ecol[i, t] = i
                evals[i, t] = 0.0


@njit(cache=True)
def _spmv_dot_ell(ecol, evals, ptr, col, val, diag, v, out):
    """out = A v with the rows' heads in ELL form (``_ell_head``); returns v . out."""
    w = ecol.shape[1]
    s2 = 0.0
    for i in range(diag.shape[0]):
        s = diag[i] * v[i]
        for t in range(w):
            s += evals[i, t] * v[ecol[i, t]]
        for k in range(ptr[i] + w, ptr[i + 1]):
            s += val[k] * v[col[k]]
        out[i] = s
        s2 += s * v[i]
    return s2


@njit(cache=True)
def _residual(ptr, col, val, diag, b, x, r):
    """r = b - A x (split CSR); returns |r|^2."""
    rr = 0.0
    for i in range(diag.shape[0]):
        s = b[i] - diag[i] * x[i]
        for k in range(ptr[i], ptr[i + 1]):
            s -= val[k] * x[col[k]]
        r[i] = s
        rr += s * s
    return rr


def _operator_dot(operator, v, out):
    """out = A v, returns v . out; ``operator`` = (ecol, evals, ptr, col, val, diag): rows'
    heads in ELL form (``_spmv_dot_ell``), or (lcol, lval, ucol, uval, ptr, mid, col, val,
    diag): the ELL halves of the AMG's finest level (``_spmv_dot_halves``). Jitted code only."""
    raise NotImplementedError("_operator_dot is resolved at numba compile time (see its overload)")


@overload(_operator_dot)
def _operator_dot_kind(operator, v, out):
    if len(operator) == 6:
        def head(operator, v, out):
            ecol, evals, ptr, col, val, diag = operator
            return _spmv_dot_ell(ecol, evals, ptr, col, val, diag, v, out)
        return head
    if len(operator) == 9:
        def halves(operator, v, out):
            lcol, lval, ucol, uval, ptr, mid, col, val, diag = operator
            return _spmv_dot_halves(lcol, lval, ucol, uval, ptr, mid, col, val, diag, v, out)
        return halves
    return None


def _precondition_dot(preconditioner, r, z):
    """z = M^-1 r, returns r . z; ``preconditioner`` = () (none: z = r, the dot summed in the
    order of the CG update loop), (ptr, mid, col, val, dinv, work): MIC(0)/DIC(0)
    (``_mic_apply_dot``), or the 15 arrays and lists of ``_vcycle``. Jitted code only."""
    raise NotImplementedError("_precondition_dot is resolved at numba compile time (see its overload)")


@overload(_precondition_dot)
def _precondition_dot_kind(preconditioner, r, z):
    if len(preconditioner) == 0:
        def identity(preconditioner, r, z):
            rz = 0.0
            for i in range(r.shape[0]):
                ri = r[i]
                z[i] = ri
                rz += ri * ri
            return rz
        return identity
    if len(preconditioner) == 6:
        def mic(preconditioner, r, z):
            ptr, mid, col, val, dinv, v = preconditioner
            return _mic_apply_dot(ptr, mid, col, val, dinv, r, v, z)
        return mic
    if len(preconditioner) == 15:
        def vcycle(preconditioner, r, z):
            Ap, Am, Ac, Av, Adinv, Pc, Pv, Rp, Rr, Rv, chol, ell, F, X, W = preconditioner
            return _vcycle(Ap, Am, Ac, Av, Adinv, Pc, Pv, Rp, Rr, Rv, chol, ell, F, X, W, r, z)
        return vcycle
    return None


@njit(cache=True)
def _pcg(operator, preconditioner, ptr, col, val, diag, b, x, rtol, maxiter):
    """Preconditioned conjugate gradients (Hestenes & Stiefel 1952; Saad, Iterative Methods for
    Sparse Linear Systems, 2003, alg. 9.1) in one jitted loop with fused vector updates, for
    every solver here: ``operator`` is the matrix in the layout its product runs on and
    ``preconditioner`` the state of M^-1, both tuples of arrays dispatched at compile time
    (``_operator_dot``, ``_precondition_dot``: each kind compiles to its own loop, nothing is
    decided per iteration). Stops on the recursive residual, then
    checks the true one (split CSR ``ptr, col, val, diag``) and restarts from x if they
    disagree. Returns (iterations, true relative residual)."""
    n = b.shape[0]
    r = np.empty(n)
    z = np.zeros(n)  # finite from the start: ELL padding reads z_i times zero
    q = np.empty(n)
    aq = np.empty(n)
    bb = 0.0
    for i in range(n):
        bb += b[i] * b[i]
    if bb == 0.0:
        x[:] = 0.0
        return 0, 0.0
    tol2 = rtol * rtol * bb
    it = 0
    while True:  # restarts only if the recursive residual drifted from the true one
        rr = _residual(ptr, col, val, diag, b, x, r)
        if rr <= tol2 or it >= maxiter or not np.isfinite(rr):
            return it, np.sqrt(rr / bb)
        rz = _precondition_dot(preconditioner, r, z)
        q[:] = z
        while it < maxiter:
            it += 1
            qaq = _operator_dot(operator, q, aq)
            if not qaq > 0.0:  # breakdown (A not SPD, or NaN): leave to the true residual
                break
            alpha = rz / qaq
            rr = 0.0
            for i in range(n):
                x[i] += alpha * q[i]
                ri = r[i] - alpha * aq[i]
                r[i] = ri
                rr += ri * ri
            if rr <= tol2:
                break
            rz_new = _precondition_dot(preconditioner, r, z)
            if rz == 0.0:
                break
            beta = rz_new / rz
            rz = rz_new
            for i in range(n):
                q[i] = z[i] + beta * q[i]


@njit(cache=True)
def _mic_factor(ptr, mid, col, val, diag, tau, dinv):
    """Inverse pivots 1/e_i of the modified incomplete Cholesky MIC(0) factor in D-ILU form
    M = (E + L) E^-1 (E + U) with E = diag(e):

        e_i = a_ii - sum_{k<i} (a_ik / e_k) (a_ik + tau (s_k - a_ik)),  s_k = sum_{j>k} a_kj

    (Bridson, Fluid Simulation for Computer Graphics, 2008, sec. 4.3.5; tau = 0 is the
    diagonal incomplete Cholesky DIC(0), i.e. IC(0) with the off-diagonals of A kept, which
    for a zero-fill factor of a symmetric matrix equals IC(0) proper up to the D-ILU
    scaling; Meijerink & van der Vorst, Math. Comp. 31, 1977). A pivot that would fall
    below a_ii / 4 is replaced by a_ii (positivity safeguard)."""
    n = diag.shape[0]
    upper = np.zeros(n)  # s_k
    for k in range(n):
        s = 0.0
        for q in range(mid[k], ptr[k + 1]):
            s += val[q]
        upper[k] = s
    e = np.empty(n)
    for i in range(n):
        aii = diag[i]
        acc = 0.0
        for q in range(ptr[i], mid[i]):
            c = col[q]
            a = val[q]
            acc += a * dinv[c] * (a + tau * (upper[c] - a))
        ei = aii - acc
        if ei <= 0.25 * aii:
            ei = aii
        e[i] = ei
        dinv[i] = 1.0 / ei


@njit(cache=True)
def _mic_apply_dot(ptr, mid, col, val, dinv, r, v, z):
    """z = M^-1 r for M = (E + L) E^-1 (E + U): forward (E + L) v = r over the lower ranges,
    back z = v - E^-1 U z over the upper ranges. Returns r . z (fused into the back sweep)."""
    n = dinv.shape[0]
    for i in range(n):
        s = r[i]
        for k in range(ptr[i], mid[i]):
            s -= val[k] * v[col[k]]
        v[i] = s * dinv[i]
    rz = 0.0
    for i in range(n - 1, -1, -1):
        s = 0.0
        for k in range(mid[i], ptr[i + 1]):
            s += val[k] * z[col[k]]
        zi = v[i] - s * dinv[i]
        z[i] = zi
        rz += zi * r[i]
    return rz


@njit(cache=True)
def _ic_pcg(ptr, mid, col, val, diag, b, x, rtol, maxiter, precondition, tau):
    """``_pcg`` with the rows' heads in ELL form (``_ell_head``), optionally preconditioned by
    MIC(0)/DIC(0) (``_mic_factor``)."""
    n = b.shape[0]
    ecol = np.empty((n, ELL_WIDTH), dtype=np.int32)
    evals = np.empty((n, ELL_WIDTH))
    _ell_head(ptr, col, val, ELL_WIDTH, ecol, evals)
    operator = (ecol, evals, ptr, col, val, diag)
    if not precondition:
        return _pcg(operator, (), ptr, col, val, diag, b, x, rtol, maxiter)
    dinv = np.empty(n)
    _mic_factor(ptr, mid, col, val, diag, tau, dinv)
    return _pcg(operator, (ptr, mid, col, val, dinv, np.empty(n)), ptr, col, val, diag, b, x, rtol, maxiter)


def _ic_solve(system: PPESystem, x0, rtol, max_iterations, precondition, tau):
    x = np.array(x0, dtype=np.float64, copy=True)
    if system.m == 0:
        return x, 0, 0.0
    ptr, mid, col, val, diag = _split(system)
    it, res = _ic_pcg(ptr, mid, col, val, diag, system.b, x, rtol, max_iterations, precondition, tau)
    return x, int(it), float(res)


def solve_cg(system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int):
    """Plain conjugate gradients (numba, split CSR, fused updates)."""
    return _ic_solve(system, x0, rtol, max_iterations, False, 0.0)


def solve_dic_cg(system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int):
    """CG preconditioned by diagonal incomplete Cholesky DIC(0) (numba)."""
    return _ic_solve(system, x0, rtol, max_iterations, True, 0.0)


def solve_mic_cg(system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int):
    """CG preconditioned by modified incomplete Cholesky MIC(0), tau = 0.97 (numba)."""
    return _ic_solve(system, x0, rtol, max_iterations, True, 0.97)


# --------------------------------------------------------------------------- smoothed aggregation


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
def _transpose_ell(pcol, pval, nc):
    """R = P^T as a CSR of nc rows (rptr, rrow, rval), by counting sort: each row's entries in
    ascending fine row (then ELL slot), the zero padding of the ELL rows of P included. (Leaving
    out zero weights would change no sum, but it would change the sparsity pattern of the
    coarse operator - a padded row with no aggregate contributes explicit zeros to coarse row
    0 - and with it the entry order of the next level's prolongator, i.e. rounding.)"""
    n = pcol.shape[0]
    w = pcol.shape[1]
    rptr = np.zeros(nc + 1, dtype=np.int64)
    for i in range(n):
        for t in range(w):
            rptr[pcol[i, t] + 1] += 1
    for c in range(nc):
        rptr[c + 1] += rptr[c]
    fill = rptr[:nc].copy()
    rrow = np.empty(max(n * w, 1), dtype=np.int32)
    rval = np.empty(max(n * w, 1))
    for i in range(n):
        for t in range(w):
            c = pcol[i, t]
            rrow[fill[c]] = i
            rval[fill[c]] = pval[i, t]
            fill[c] += 1
    return rptr, rrow, rval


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
def _rap_row(c, tag, rptr, rrow, rval, qptr, qcol, qval, acc, mark, tcol):
    """Row c of R (AP) (R in CSR, AP in CSR by fine row) accumulated in the dense ``acc``, its
    pattern written branch-free to ``tcol`` as in ``_ap_row`` (``mark`` under ``tag``).
    Returns the row's entry count; the caller reads ``acc`` and zeroes it."""
    m = 0
    for t in range(rptr[c], rptr[c + 1]):
        i = rrow[t]
        wt = rval[t]
        for u in range(qptr[i], qptr[i + 1]):
            cc = qcol[u]
            acc[cc] += wt * qval[u]
            tcol[m] = cc
            m += mark[cc] != tag
            mark[cc] = tag
    return m


@njit(cache=True)
def _galerkin(ptr, col, val, diag, pcol, pval, nc):
    """Coarse operator A_c = P^T A P in split CSR, P in ELL form: first AP row by row, then
    A_c row c = sum_{i in P^T row c} P_ic (AP)_i through the transpose of P. Returns (cptr,
    cmid, ccol, cval, cdiag) and R = P^T (``_transpose_ell``).

    Each row is accumulated in a dense array ``acc`` (zero between rows) and its pattern
    recorded branch-free: every contribution writes its column at the row's next free slot and
    advances the count only if the column is new to the row (``mark``), as in the neighbour
    search. Entries keep the order of their first contribution and every sum its order of
    terms, so the result is that of the marker/branch form it replaced, bit for bit (checked
    on the recorded 18k / 70k dam-break levels) except that an entry whose every contribution
    is an exact zero (the zero padding of an empty row of P times a negative a_ij) may now be
    +0.0 where it was -0.0, which changes no nonzero value; in 0.87-0.91x its time at the
    finest level (18k: 6.3 against 7.2 ms; 70k: 28.1-28.7 against 30.6-32.0 ms; 2026-12-17,
    1 thread, min of 9)."""
    n = diag.shape[0]
    w = pcol.shape[1]
    mark = np.full(nc, -1, dtype=np.int32)
    acc = np.zeros(nc)  # the current row's sums by column; zero again after each row
    # AP, an n x nc CSR; a row holds at most (1 + row length of A) * w entries, and never
    # more than nc; one slot more, as every contribution writes a column before it is counted
    cap = 0
    for i in range(n):
        cap += min((1 + ptr[i + 1] - ptr[i]) * w, nc)
    qptr = np.empty(n + 1, dtype=np.int64)
    qcol = np.empty(cap + 1, dtype=np.int32)
    qval = np.empty(cap)
    e = 0
    qptr[0] = 0
    for i in range(n):
        e = _ap_row(i, i, ptr, col, val, diag, pcol, pval, acc, mark, qcol, qval, e)
        qptr[i + 1] = e
    rptr, rrow, rval = _transpose_ell(pcol, pval, nc)
    # A_c = R (AP)
    cap = 0
    for c in range(nc):
        m = 0
        for t in range(rptr[c], rptr[c + 1]):
            i = rrow[t]
            m += qptr[i + 1] - qptr[i]
        cap += min(m, nc)
    tcol = np.empty(nc + 1, dtype=np.int32)  # one coarse row's pattern (and the spare slot)
    for c in range(nc):
        mark[c] = -1
    cptr = np.empty(nc + 1, dtype=np.int32)
    cmid = np.empty(nc, dtype=np.int32)
    ccol = np.empty(cap, dtype=np.int32)
    cval = np.empty(cap)
    cdiag = np.zeros(nc)
    e = 0
    cptr[0] = 0
    for c in range(nc):
        m = _rap_row(c, c, rptr, rrow, rval, qptr, qcol, qval, acc, mark, tcol)
        for u in range(m):
            cc = tcol[u]
            if cc < c:
                ccol[e] = cc
                cval[e] = acc[cc]
                e += 1
            elif cc == c:
                cdiag[c] = acc[cc]
        cmid[c] = e
        for u in range(m):
            cc = tcol[u]
            if cc > c:
                ccol[e] = cc
                cval[e] = acc[cc]
                e += 1
        for u in range(m):
            acc[tcol[u]] = 0.0
        cptr[c + 1] = e
    return cptr, cmid, ccol[:e], cval[:e], cdiag, rptr, rrow, rval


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
def _amg_setup(ptr, mid, col, val, diag, theta, omega, max_coarse, max_levels):
    """Smoothed-aggregation AMG hierarchy (Vanek, Mandel & Brezina 1996) of a split-CSR SPD
    matrix: aggregate (``_aggregate``), smooth the prolongator (``_prolongator``), Galerkin
    coarse operator (``_galerkin``), until a level has <= max_coarse rows or stops shrinking;
    the coarsest level is factored densely. Returns numba typed lists, one entry per level
    (P in ELL form and R = P^T in CSR, one per coarse level), and the dense factor."""
    Ap, Am, Ac, Av, Ad, Adinv, Pc, Pv, Rp, Rr, Rv, chol, _ = _amg_build(ptr, mid, col, val, diag, theta, omega,
                                                                        max_coarse, max_levels)
    return Ap, Am, Ac, Av, Ad, Adinv, Pc, Pv, Rp, Rr, Rv, chol


@njit(cache=True)
def _amg_build(ptr, mid, col, val, diag, theta, omega, max_coarse, max_levels):
    """``_amg_setup`` that also returns the aggregates of every level with a prolongator (a
    typed list, one array per level; ``SACGSolver`` keeps them to refresh the hierarchy,
    ``_refresh_hierarchy``)."""
    Ap = List()
    Am = List()
    Ac = List()
    Av = List()
    Ad = List()
    Adinv = List()
    Pc = List()
    Pv = List()
    Rp = List()
    Rr = List()
    Rv = List()
    Ag = List()
    Ap.append(ptr)
    Am.append(mid)
    Ac.append(col)
    Av.append(val)
    Ad.append(diag)
    Adinv.append(1.0 / diag)
    n = diag.shape[0]
    while n > max_coarse and len(Ap) < max_levels:
        p, c, v, d = Ap[-1], Ac[-1], Av[-1], Ad[-1]
        agg = np.empty(n, dtype=np.int32)
        nc = _aggregate(p, c, v, d, theta, agg)
        if nc == 0 or nc > 0.8 * n:
            break
        pcol, pval = _prolongator(p, c, v, d, agg, nc, omega)
        cptr, cmid, ccol, cval, cdiag, rptr, rrow, rval = _galerkin(p, c, v, d, pcol, pval, nc)
        for i in range(nc):  # an empty coarse function (cannot happen for SPD A): identity row
            if cdiag[i] <= 0.0:
                cdiag[i] = 1.0
        Ag.append(agg)
        Pc.append(pcol)
        Pv.append(pval)
        Rp.append(rptr)
        Rr.append(rrow)
        Rv.append(rval)
        Ap.append(cptr)
        Am.append(cmid)
        Ac.append(ccol)
        Av.append(cval)
        Ad.append(cdiag)
        Adinv.append(1.0 / cdiag)
        n = nc
    chol = _dense_cholesky(Ap[-1], Ac[-1], Av[-1], Ad[-1]) if n <= 4 * max_coarse else np.zeros((0, 0))
    return Ap, Am, Ac, Av, Ad, Adinv, Pc, Pv, Rp, Rr, Rv, chol, Ag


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


@njit(cache=True)
def _gs_backward(ptr, col, val, dinv, f, x):
    """One backward Gauss-Seidel sweep: x_i = (f_i - sum_{j!=i} a_ij x_j) / a_ii, i = n-1..0."""
    for i in range(dinv.shape[0] - 1, -1, -1):
        s = f[i]
        for k in range(ptr[i], ptr[i + 1]):
            s -= val[k] * x[col[k]]
        x[i] = s * dinv[i]


@njit(cache=True)
def _gs_backward_dot(ptr, col, val, dinv, f, x):
    """``_gs_backward`` that also returns f . x."""
    fx = 0.0
    for i in range(dinv.shape[0] - 1, -1, -1):
        s = f[i]
        for k in range(ptr[i], ptr[i + 1]):
            s -= val[k] * x[col[k]]
        xi = s * dinv[i]
        x[i] = xi
        fx += xi * f[i]
    return fx


HALF_ELL_WIDTH = 6  # interior rows of the MPS PPE: 6 strictly-lower and 6 strictly-upper entries
# (lattice-ordered rows of a still or gently moving fluid); the halves are never narrower
HALF_ELL_FIT = 0.90  # ... and as wide as needed for this fraction of the rows (``_half_width``):
# with 0.95 the 18k dam break got width 7 in 14 of 60 solves (3-5% of its rows longer than 6),
# where 7 is slower than 6; with 0.90 it keeps 6 and the landslide at t = 1.5 s gets 8


@njit(cache=True)
def _half_width(ptr, mid, w_min, fit):
    """Width of the finest level's ELL halves: the smallest w >= w_min such that a fraction
    ``fit`` of the rows has at most w strictly-lower and at most w strictly-upper entries.
    Measured, 1 thread, ms per AMG-CG iteration (interleaved, min of 7) at width 6 / 7 / 8 / 9 /
    10: landslide d0 = 0.01 at t = 1.5 s (disordered rows: 62% with more than 6 entries on one
    side, 27% > 7, 7% > 8; w = 8 chosen) 1.24 / 1.11 / 1.03 / 1.05 / 1.07; dam break 18k (3% > 6;
    w = 6) 1.10 / 1.11 / 1.10 / 1.19 / 1.28, and 70k 4.32 / 4.71 / 5.12 at 6 / 7 / 8 (separate
    runs): a tail costs a loop of its own, padding a multiply by zero. The width changes no sum
    (entries keep their CSR order; the padding adds exact zeros)."""
    n = mid.shape[0]
    hist = np.zeros(65, dtype=np.int64)
    for i in range(n):
        h = max(mid[i] - ptr[i], ptr[i + 1] - mid[i])
        hist[min(h, 64)] += 1
    need = fit * n
    seen = 0
    for w in range(65):
        seen += hist[w]
        if seen >= need:
            return max(w, w_min)
    return max(64, w_min)


@njit(cache=True)
def _ell_halves(ptr, mid, col, val, w, lcol, lval, ucol, uval):
    """Fixed-width heads of the strictly-lower and strictly-upper ranges of each split-CSR row:
    the first ``w`` entries of [ptr[i], mid[i]) go to lcol[i, :], lval[i, :], those of
    [mid[i], ptr[i + 1]) to ucol, uval (padding: column i, value 0); the rest stays in the CSR
    at [ptr[i] + w, mid[i]) and [mid[i] + w, ptr[i + 1]). Every sweep of the finest level then
    runs loops of one trip count (ELLPACK/hybrid; Bell & Garland, SC 2009), and visits a row's
    entries in the split-CSR order (lower, then upper), so its sums are those of the CSR loops
    plus exact zeros."""
    for i in range(lcol.shape[0]):
        s = ptr[i]
        m = mid[i] - s
        for t in range(w):
            if t < m:
                lcol[i, t] = col[s + t]
                lval[i, t] = val[s + t]
            else:
                lcol[i, t] = i
                lval[i, t] = 0.0
        s = mid[i]
        m = ptr[i + 1] - s
        for t in range(w):
            if t < m:
                ucol[i, t] = col[s + t]
                uval[i, t] = val[s + t]
            else:
                ucol[i, t] = i
                uval[i, t] = 0.0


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


@njit(cache=True)
def _restrict_gather_ell(ucol, uval, ptr, mid, col, val, x, rptr, rrow, rval, res, fc):
    """``_restrict_gather`` over the upper ELL half of the finest level."""
    for i in range(x.shape[0]):
        res[i] = _upper_sum(ucol, uval, ptr, mid, col, val, x, i, 0.0)
    for c in range(fc.shape[0]):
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
    """``_gs_backward_dot`` over the ELL halves: x_i = (f_i - sum_{j!=i} a_ij x_j) / a_ii,
    i = n-1..0, returns f . x."""
    fx = 0.0
    for i in range(dinv.shape[0] - 1, -1, -1):
        s = _lower_sum(lcol, lval, ptr, mid, col, val, x, i, f[i])
        s = _upper_sum(ucol, uval, ptr, mid, col, val, x, i, s)
        xi = s * dinv[i]
        x[i] = xi
        fx += xi * f[i]
    return fx


@njit(cache=True)
def _spmv_dot_halves(lcol, lval, ucol, uval, ptr, mid, col, val, diag, v, out):
    """out = A v over the ELL halves (CSR order: diagonal, lower, upper); returns v . out."""
    w = lcol.shape[1]
    s2 = 0.0
    for i in range(diag.shape[0]):
        s = diag[i] * v[i]
        for t in range(w):
            s += lval[i, t] * v[lcol[i, t]]
        for k in range(ptr[i] + w, mid[i]):
            s += val[k] * v[col[k]]
        for t in range(w):
            s += uval[i, t] * v[ucol[i, t]]
        for k in range(mid[i] + w, ptr[i + 1]):
            s += val[k] * v[col[k]]
        out[i] = s
        s2 += s * v[i]
    return s2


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
def _vcycle(Ap, Am, Ac, Av, Adinv, Pc, Pv, Rp, Rr, Rv, chol, ell, F, X, W, r, z):
    """z = B r, one symmetric V(1,1)-cycle: forward Gauss-Seidel from zero before the coarse
    correction, backward Gauss-Seidel after it (so B is symmetric positive definite and may
    precondition CG; Briggs, Henson & McCormick, A Multigrid Tutorial, 2000, ch. 3 and 8).
    Coarsest level: dense Cholesky, or symmetric Gauss-Seidel sweeps when too large.
    The finest level's sweeps use its ELL halves ``ell = (lcol, lval, ucol, uval)``
    (``_ell_halves``; z must hold finite values). Returns r . z."""
    lcol, lval, ucol, uval = ell
    nlev = len(Ap)
    for l in range(nlev - 1):
        if l == 0:
            _gs_forward_zero_ell(lcol, lval, Ap[0], Am[0], Ac[0], Av[0], Adinv[0], r, z)
            _restrict_gather_ell(ucol, uval, Ap[0], Am[0], Ac[0], Av[0], z, Rp[0], Rr[0], Rv[0], W[0], F[1])
        else:
            _gs_forward_zero(Ap[l], Am[l], Ac[l], Av[l], Adinv[l], F[l], X[l])
            _restrict_gather(Ap[l], Am[l], Ac[l], Av[l], X[l], Rp[l], Rr[l], Rv[l], W[l], F[l + 1])
    lc = nlev - 1
    if lc == 0:
        fc = r
        xc = z
    else:
        fc = F[lc]
        xc = X[lc]
    if chol.shape[0] == fc.shape[0]:
        _chol_solve(chol, fc, xc)
    else:
        _gs_forward_zero(Ap[lc], Am[lc], Ac[lc], Av[lc], Adinv[lc], fc, xc)
        for _ in range(4):
            _gs_backward(Ap[lc], Ac[lc], Av[lc], Adinv[lc], fc, xc)
            _gs_forward_full(Ap[lc], Ac[lc], Av[lc], Adinv[lc], fc, xc)
        _gs_backward(Ap[lc], Ac[lc], Av[lc], Adinv[lc], fc, xc)
    if lc == 0:
        rz = 0.0
        for i in range(r.shape[0]):
            rz += r[i] * z[i]
        return rz
    for l in range(nlev - 2, 0, -1):
        _prolong_add(Pc[l], Pv[l], X[l + 1], X[l])
        _gs_backward(Ap[l], Ac[l], Av[l], Adinv[l], F[l], X[l])
    _prolong_add(Pc[0], Pv[0], X[1], z)
    return _gs_backward_dot_halves(lcol, lval, ucol, uval, Ap[0], Am[0], Ac[0], Av[0], Adinv[0], r, z)


@njit(cache=True)
def _gs_forward_full(ptr, col, val, dinv, f, x):
    """One forward Gauss-Seidel sweep: x_i = (f_i - sum_{j!=i} a_ij x_j) / a_ii, i = 0..n-1."""
    for i in range(dinv.shape[0]):
        s = f[i]
        for k in range(ptr[i], ptr[i + 1]):
            s -= val[k] * x[col[k]]
        x[i] = s * dinv[i]


@njit(cache=True)
def _amg_work(Ap, Am, Ac, Av, Ad):
    """The finest level's ELL halves (``_ell_halves``) and the V-cycle's work vectors per
    level: F (right-hand side), X (solution), W (the residual before restriction)."""
    ptr, mid, col, val = Ap[0], Am[0], Ac[0], Av[0]
    n = Ad[0].shape[0]
    w = _half_width(ptr, mid, HALF_ELL_WIDTH, HALF_ELL_FIT)
    lcol = np.empty((n, w), dtype=np.int32)
    lval = np.empty((n, w))
    ucol = np.empty((n, w), dtype=np.int32)
    uval = np.empty((n, w))
    _ell_halves(ptr, mid, col, val, w, lcol, lval, ucol, uval)
    F = List()
    X = List()
    W = List()
    for l in range(len(Ap)):
        F.append(np.empty(Ad[l].shape[0]))
        X.append(np.empty(Ad[l].shape[0]))
        W.append(np.empty(Ad[l].shape[0]))
    return (lcol, lval, ucol, uval), F, X, W


@njit(cache=True)
def _amg_pcg(Ap, Am, Ac, Av, Ad, Adinv, Pc, Pv, Rp, Rr, Rv, chol, b, x, rtol, maxiter):
    """``_pcg`` preconditioned by the AMG V-cycle ``_vcycle``, the finest level in ELL halves
    for both the V-cycle's sweeps and the CG's products."""
    ell, F, X, W = _amg_work(Ap, Am, Ac, Av, Ad)
    ptr, mid, col, val, diag = Ap[0], Am[0], Ac[0], Av[0], Ad[0]
    return _pcg(ell + (ptr, mid, col, val, diag), (Ap, Am, Ac, Av, Adinv, Pc, Pv, Rp, Rr, Rv, chol, ell, F, X, W),
                ptr, col, val, diag, b, x, rtol, maxiter)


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


def solve_sa_cg(system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int,
                theta: float = SA_THETA, omega: float = SA_OMEGA, max_coarse: int = SA_MAX_COARSE):
    """CG preconditioned by a smoothed-aggregation AMG V(1,1)-cycle with Gauss-Seidel
    smoothing, all in numba; the hierarchy is rebuilt every call (the matrix changes every
    step). See ``_amg_setup``, ``_vcycle``, ``_amg_pcg``."""
    keep_freed_heap()
    x = np.array(x0, dtype=np.float64, copy=True)
    if system.m == 0:
        return x, 0, 0.0
    ptr, mid, col, val, diag = _split(system)
    h = _amg_setup(ptr, mid, col, val, diag, theta, omega, max_coarse, 12)
    it, res = _amg_pcg(*h, system.b, x, rtol, max_iterations)
    return x, int(it), float(res)


@njit(cache=True)
def _row_map(particle_of_row, n_particles):
    """row_of_particle[q] = the row of particle q in this system, -1 if none."""
    row_of = np.full(n_particles, -1, dtype=np.int64)
    for r in range(particle_of_row.shape[0]):
        row_of[particle_of_row[r]] = r
    return row_of


@njit(cache=True)
def _with_fine_level(Ap, Am, Ac, Av, Ad, Adinv, Pc, Pv, Rp, Rr, Rv, ptr, mid, col, val, diag, row0_of_particle,
                     particle_of_row, P0c, P0v):
    """A hierarchy whose finest level is the current matrix (ptr, mid, col, val, diag) and
    whose coarse levels are those of an earlier one (Ap, ... for levels >= 1). The current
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
    rptr, rrow, rval = _transpose_ell(pc, pv, Ad[1].shape[0])
    return _with_level0(Ap, Am, Ac, Av, Ad, Adinv, Pc, Pv, Rp, Rr, Rv, ptr, mid, col, val, diag, pc, pv, rptr, rrow,
                        rval)


@njit(cache=True)
def _with_level0(Ap, Am, Ac, Av, Ad, Adinv, Pc, Pv, Rp, Rr, Rv, ptr, mid, col, val, diag, pcol, pval, rptr, rrow,
                 rval):
    """New hierarchy lists whose finest level is the matrix (ptr, mid, col, val, diag) with
    prolongator (pcol, pval) and restriction (rptr, rrow, rval) to level 1, and whose other
    levels are those of (Ap, ...), shared, not copied."""
    Bp = List()
    Bm = List()
    Bc = List()
    Bv = List()
    Bd = List()
    Bdinv = List()
    Qc = List()
    Qv = List()
    Sp = List()
    Sr = List()
    Sv = List()
    Bp.append(ptr)
    Bm.append(mid)
    Bc.append(col)
    Bv.append(val)
    Bd.append(diag)
    Bdinv.append(1.0 / diag)
    Qc.append(pcol)
    Qv.append(pval)
    Sp.append(rptr)
    Sr.append(rrow)
    Sv.append(rval)
    for l in range(1, len(Ap)):
        Bp.append(Ap[l])
        Bm.append(Am[l])
        Bc.append(Ac[l])
        Bv.append(Av[l])
        Bd.append(Ad[l])
        Bdinv.append(Adinv[l])
    for l in range(1, len(Pc)):
        Qc.append(Pc[l])
        Qv.append(Pv[l])
        Sp.append(Rp[l])
        Sr.append(Rr[l])
        Sv.append(Rv[l])
    return Bp, Bm, Bc, Bv, Bd, Bdinv, Qc, Qv, Sp, Sr, Sv


# ------------------------------------------------------------- refreshing a kept hierarchy
#
# Why: in the paper scheme's PPE the Dirichlet set (eq. 15, p = 0) changes every step where PND
# noise moves particles across beta n0 (~26 rows per step at 70k particles in the dam break's
# collapse, ~3 at 18k). A kept hierarchy then ages fast: on recorded 70k systems 15-18 CG
# iterations on the next steps against 10-11 with a fresh one. The aggregates are not what
# ages: kept aggregates with P smoothed again and A_c recomputed on the current matrix give
# 10-11, and so does smoothing again only the rows whose pattern the Dirichlet set changed and
# recomputing only the coarse rows they reach (~2% of level 1; docs/performance_notes.md,
# session 10). These kernels do that on every level, for ~1/6 of a build's time.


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
def _galerkin_rows(ptr, col, val, diag, pcol, pval, rptr, rrow, rval, rows, nc):
    """Rows ``rows`` of A_c = R A P (R = P^T in CSR: rptr, rrow, rval; P in ELL form) on the
    current matrix, as ``_galerkin`` computes them but only where needed: first the rows of AP
    that those coarse rows read (each once), then row I = sum_{i in R row I} P_iI (AP)_i, both
    accumulated densely. Returns (gptr, gcol, gval, gdiag): the off-diagonal entries of each
    row (its pattern in order of first contribution) and its diagonal."""
    n = diag.shape[0]
    w = pcol.shape[1]
    nr = rows.shape[0]
    needed = np.zeros(n, dtype=np.bool_)  # the fine rows whose AP row those coarse rows read
    for g in range(nr):
        for t in range(rptr[rows[g]], rptr[rows[g] + 1]):
            needed[rrow[t]] = True
    cap = 0
    for i in range(n):
        if needed[i]:
            cap += min((1 + ptr[i + 1] - ptr[i]) * w, nc)
    mark = np.full(nc, -1, dtype=np.int32)
    acc = np.zeros(nc)
    qptr = np.empty(n + 1, dtype=np.int64)  # AP in CSR by fine row, empty where not needed
    qcol = np.empty(cap + 1, dtype=np.int32)
    qval = np.empty(cap)
    e = 0
    qptr[0] = 0
    for i in range(n):
        if needed[i]:
            e = _ap_row(i, i, ptr, col, val, diag, pcol, pval, acc, mark, qcol, qval, e)
        qptr[i + 1] = e
    mark[:] = -1
    cap = 0
    for g in range(nr):
        m = 0
        for t in range(rptr[rows[g]], rptr[rows[g] + 1]):
            i = rrow[t]
            m += qptr[i + 1] - qptr[i]
        cap += min(m, nc)
    tcol = np.empty(nc + 1, dtype=np.int32)
    gptr = np.empty(nr + 1, dtype=np.int64)
    gcol = np.empty(max(cap, 1), dtype=np.int32)
    gval = np.empty(max(cap, 1))
    gdiag = np.zeros(nr)
    e = 0
    gptr[0] = 0
    for g in range(nr):
        c = rows[g]
        m = _rap_row(c, g, rptr, rrow, rval, qptr, qcol, qval, acc, mark, tcol)
        for v in range(m):
            cc = tcol[v]
            if cc == c:
                gdiag[g] = acc[cc]
            else:
                gcol[e] = cc
                gval[e] = acc[cc]
                e += 1
            acc[cc] = 0.0
        gptr[g + 1] = e
    return gptr, gcol, gval, gdiag


@njit(cache=True)
def _splice_rows(cptr, cmid, ccol, cval, cdiag, touched, rows, gptr, gcol, gval, gdiag):
    """A_c (split CSR) with its ``rows`` (``touched``) replaced by the recomputed ones
    (``_galerkin_rows``) and, to stay symmetric, mirrored into the other rows: an untouched
    row J keeps its entries in untouched columns and takes a_JI = a_IJ (new) for every touched
    I. An empty coarse function (its aggregate lost every row) gets an identity row, as in
    ``_amg_build``. Returns (cptr, cmid, ccol, cval, cdiag) of the spliced matrix."""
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
def _refresh_levels(Ap, Am, Ac, Av, Ad, Adinv, Pc, Pv, Rp, Rr, Rv, chol, Ag, ptr, mid, col, val, diag, changed,
                    particle_of_row, row_ref, particle_of_row_ref, row_now, theta, omega):
    """``_refresh_hierarchy``'s level loop on copies of the kept lists (the kept ones stay as
    they are): returns the refreshed hierarchy and aggregates."""
    Bp, Bm, Bc, Bv, Bd, Bdinv, Qc, Qv, Sp, Sr, Sv = _with_level0(Ap, Am, Ac, Av, Ad, Adinv, Pc, Pv, Rp, Rr, Rv, ptr,
                                                                  mid, col, val, diag, Pc[0], Pv[0], Rp[0], Rr[0],
                                                                  Rv[0])
    Bg = List()
    for level in range(len(Ag)):
        Bg.append(Ag[level])
    por, rref, pref, rnow = particle_of_row, row_ref, particle_of_row_ref, row_now  # level 0: by particle
    for level in range(len(Pc)):
        c = level + 1
        nc = Bd[c].shape[0]
        agg = np.empty(Bd[level].shape[0], dtype=np.int32)
        pcol, pval = _refresh_prolongator(Bp[level], Bc[level], Bv[level], Bd[level], changed, por, rref, Bg[level],
                                          Qc[level], Qv[level], nc, theta, omega, agg)
        touched = np.empty(nc, dtype=np.bool_)
        rows = _touched_coarse(changed, pcol, por, rref, Qc[level], pref, rnow, touched)
        rptr, rrow, rval = _transpose_ell(pcol, pval, nc)
        Bg[level] = agg
        Qc[level] = pcol
        Qv[level] = pval
        Sp[level] = rptr
        Sr[level] = rrow
        Sv[level] = rval
        if rows.shape[0] == 0:
            return Bp, Bm, Bc, Bv, Bd, Bdinv, Qc, Qv, Sp, Sr, Sv, chol, Bg
        gptr, gcol, gval, gdiag = _galerkin_rows(Bp[level], Bc[level], Bv[level], Bd[level], pcol, pval, rptr, rrow,
                                                 rval, rows, nc)
        cptr, cmid, ccol, cval, cdiag = _splice_rows(Bp[c], Bm[c], Bc[c], Bv[c], Bd[c], touched, rows, gptr, gcol,
                                                     gval, gdiag)
        changed = np.empty(nc, dtype=np.bool_)
        _rows_reaching(Bp[c], Bc[c], cptr, ccol, touched, changed)
        Bp[c] = cptr
        Bm[c] = cmid
        Bc[c] = ccol
        Bv[c] = cval
        Bd[c] = cdiag
        Bdinv[c] = 1.0 / cdiag
        same = np.arange(nc)  # coarse levels keep their rows: identity maps
        por, rref, pref, rnow = same, same, same, same
    last = len(Bp) - 1
    if chol.shape[0] == Bd[last].shape[0]:
        chol = _dense_cholesky(Bp[last], Bc[last], Bv[last], Bd[last])
    return Bp, Bm, Bc, Bv, Bd, Bdinv, Qc, Qv, Sp, Sr, Sv, chol, Bg


def _refresh_hierarchy(h, aggs, row_ref, ptr_ref, col_ref, particle_of_row_ref, ptr, mid, col, val, diag,
                       particle_of_row, row_now, theta, omega):
    """The kept hierarchy ``h`` (aggregates ``aggs``) refreshed for the current matrix where
    the Dirichlet set changed since its reference system, level by level with the aggregates
    kept: the changed rows (``_changed_rows``; on a coarse level ``_rows_reaching``) get their
    prolongator rows smoothed again on the current matrix (``_refresh_prolongator``), the
    coarse rows those reach are recomputed (``_touched_coarse``, ``_galerkin_rows``) and
    spliced in (``_splice_rows``), and so on down to the coarsest level, which is factored
    again (``_refresh_levels``). Returns (hierarchy, aggregates), or None if no row changed."""
    changed = np.empty(diag.shape[0], dtype=np.bool_)
    if _changed_rows(ptr, col, particle_of_row, row_ref, ptr_ref, col_ref, particle_of_row_ref, row_now,
                     changed) == 0:
        return None
    *hier, aggs = _refresh_levels(*h, aggs, ptr, mid, col, val, diag, changed, particle_of_row, row_ref,
                                  particle_of_row_ref, row_now, theta, omega)
    return tuple(hier), aggs

SA_REUSE = 8  # at most this many solves per AMG hierarchy in the stepper (the scene default,
# solver.amg_reuse_steps, is the same 8); 1 = rebuild every step
SA_REUSE_SLACK = 1  # a kept hierarchy is dropped after a solve needing more than this many CG
# iterations above the solve that built it (SACGSolver)


class SACGSolver:
    """``solve_sa_cg`` that keeps its AMG hierarchy for up to ``reuse`` consecutive solves.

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
    Deterministic otherwise (serial kernels, and the cycle ends on iteration counts, not on
    timings: no dependence on the thread count or the machine)."""

    def __init__(self, n_particles: int, reuse: int = SA_REUSE, theta: float = SA_THETA, omega: float = SA_OMEGA,
                 max_coarse: int = SA_MAX_COARSE, slack: int = SA_REUSE_SLACK, refresh: bool = True):
        self.n_particles = n_particles
        self.reuse = max(1, int(reuse))
        self.slack = int(slack)
        self.refresh = bool(refresh)
        self.theta, self.omega, self.max_coarse = theta, omega, max_coarse
        self.builds = 0  # hierarchies built (diagnostics)
        self.refreshes = 0  # kept hierarchies refreshed where the Dirichlet set changed (diagnostics)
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
        self._P0 = (h[6][0], h[7][0])
        self._aggs = aggs
        self._ref = (ptr.copy(), col.copy(), system.particle_of_row.copy()) if self.refresh else None

    def _build(self, system, ptr, mid, col, val, diag):
        *h, aggs = _amg_build(ptr, mid, col, val, diag, self.theta, self.omega, self.max_coarse, 12)
        h = tuple(h)
        self.builds += 1
        self._age = 1
        if self.reuse > 1 and len(h[0]) > 1:  # one level: the coarse factor is A itself, not kept
            self._keep(system, ptr, col, h, aggs, _row_map(system.particle_of_row, self.n_particles))
        else:
            self._h = h
            self._row0 = None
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
        *levels, chol = self._h
        return _with_fine_level(*levels, ptr, mid, col, val, diag, self._row0, system.particle_of_row,
                                *self._P0) + (chol,)

    def __call__(self, system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int):
        keep_freed_heap()
        x = np.array(x0, dtype=np.float64, copy=True)
        if system.m == 0:
            return x, 0, 0.0
        ptr, mid, col, val, diag = _split(system)
        if self._row0 is not None and self._age < self.reuse:
            hier = self._kept(system, ptr, mid, col, val, diag)
            self._age += 1
            it, res = _amg_pcg(*hier, system.b, x, rtol, max_iterations)
            if res <= rtol * (1.0 + 1e-9):
                if it > self._fresh_iterations + self.slack:  # aged: the next solve builds afresh
                    self._row0 = None
                return x, int(it), float(res)
            x[:] = x0  # did not converge with the old hierarchy: start over with a new one
        h = self._build(system, ptr, mid, col, val, diag)
        it, res = _amg_pcg(*h, system.b, x, rtol, max_iterations)
        self._fresh_iterations = int(it)
        return x, int(it), float(res)


def make_solver(name: str, n_particles: int, amg_reuse_steps: int = SA_REUSE, amg_refresh: bool = True):
    """The solver a stepper calls: ``SOLVERS[name]``, except ``sa_cg``, which gets a
    :class:`SACGSolver` of its own (hierarchy reuse and refresh; its ``reset()`` drops the cache)."""
    if name == "sa_cg":
        return SACGSolver(n_particles, reuse=amg_reuse_steps, refresh=amg_refresh)
    return SOLVERS[name]


def _true_residual(system: PPESystem, x: np.ndarray) -> float:
    bnorm = np.linalg.norm(system.b)
    if bnorm == 0.0:
        return 0.0
    out = np.empty_like(x)
    _matvec(system.indptr, system.indices, system.data, x, out)
    return float(np.linalg.norm(system.b - out) / bnorm)


def solve_scipy_cg(system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int):
    """scipy.sparse.linalg.cg (reference implementation, Python loop per iteration)."""
    import scipy.sparse.linalg as spla

    count = [0]

    def cb(_):
        count[0] += 1

    x, _info = spla.cg(system.to_scipy(), system.b, x0=x0, rtol=rtol, atol=0.0, maxiter=max_iterations,
                       callback=cb)
    return x, count[0], _true_residual(system, x)


def solve_amg_cg(system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int):
    """CG preconditioned by a smoothed-aggregation AMG V-cycle (pyamg), rebuilt every call.
    pyamg gets a copy of the matrix: it rewrites the values of the matrix it is given (seen with
    pyamg 5.4: the true residual computed afterwards was then garbage)."""
    import pyamg

    ml = pyamg.smoothed_aggregation_solver(system.to_scipy().copy(), symmetry="symmetric", max_coarse=500)
    residuals: list[float] = []
    x = ml.solve(system.b, x0=x0, tol=rtol, maxiter=max_iterations, accel="cg", residuals=residuals)
    return x, max(len(residuals) - 1, 0), _true_residual(system, x)



SOLVERS = {
    "cg": solve_cg,
    "dic_cg": solve_dic_cg,
    "mic_cg": solve_mic_cg,
    "sa_cg": solve_sa_cg,
    "scipy_cg": solve_scipy_cg,
    "amg_cg": solve_amg_cg,
}
