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

Rows: every non-dummy particle that is not on the free surface (fluid and pressure walls).
Surface particles are Dirichlet p = 0 and drop out; dummies carry no pressure and are not in
the sum. Stored negated, ``A p = b`` with A symmetric positive definite:

    A_ii = c sum_j f_ij w_ij,   A_ij = -c f_ij w_ij (j a row),   b_i = (n*_i - n0) / (n0 dt^2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from mps import KIND_DUMMY
from mps.weight import weight


@njit(cache=True)
def number_rows(kind, is_surface, row_of):
    """row_of[i] = PPE row of particle i, -1 if it has none; returns the row count."""
    m = 0
    for i in range(kind.shape[0]):
        if kind[i] != KIND_DUMMY and not is_surface[i]:
            row_of[i] = m
            m += 1
        else:
            row_of[i] = -1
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
def _fill_rows(x, z, kind, rho, n_star, row_of, nbr, count, re, lap_coef, src_coef, n0,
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
                a = lap_coef * 2.0 / (rho[i] + rho[j]) * wij
                diag += a
                if row_of[j] >= 0:
                    indices[e] = row_of[j]
                    data[e] = -a
                    e += 1
        data[s] = diag
        b[r] = src_coef * (n_star[i] - n0)


@njit(cache=True)
def _prefix(row_size, m, indptr):
    indptr[0] = 0
    for r in range(m):
        indptr[r + 1] = indptr[r] + row_size[r]
    return indptr[m]


@dataclass
class PPESystem:
    """A ``m x m`` CSR system (views into reusable buffers) and its particle map."""

    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    b: np.ndarray
    particle_of_row: np.ndarray

    @property
    def m(self) -> int:
        return len(self.b)

    def to_scipy(self):
        import scipy.sparse as sp

        return sp.csr_matrix((self.data, self.indices, self.indptr), shape=(self.m, self.m))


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

    def assemble(self, x, z, kind, rho, n_star, is_surface, nbr, count, re, lap_coef, n0, dt,
                 relaxation=1.0) -> PPESystem:
        m = number_rows(kind, is_surface, self.row_of)
        _row_sizes(x, z, kind, self.row_of, nbr, count, re, self.row_size)
        nnz = _prefix(self.row_size, m, self.indptr)
        if nnz > len(self.data):
            self.indices = np.empty(int(nnz * 1.3), dtype=np.int64)
            self.data = np.empty(int(nnz * 1.3))
        src_coef = relaxation / (n0 * dt * dt)
        _fill_rows(x, z, kind, rho, n_star, self.row_of, nbr, count, re, lap_coef, src_coef, n0,
                   self.indptr, self.indices, self.data, self.b, self.particle_of_row)
        return PPESystem(self.indptr[: m + 1], self.indices[:nnz], self.data[:nnz], self.b[:m],
                         self.particle_of_row[:m])


@njit(cache=True, parallel=True)
def scatter_pressure(sol, particle_of_row, p):
    """p = 0 everywhere, then the solution on the PPE rows."""
    for i in prange(p.shape[0]):
        p[i] = 0.0
    for r in prange(sol.shape[0]):
        p[particle_of_row[r]] = sol[r]


# ---------------------------------------------------------------------------------------------
# Solvers. Each takes (system, x0, rtol, max_iterations) and returns (x, iterations, residual)
# with residual = |b - A x| / |b|. Choice by measurement: benchmarks/bench_solvers.py.
# ---------------------------------------------------------------------------------------------


@njit(cache=True, parallel=True)
def _matvec(indptr, indices, data, v, out):
    for r in prange(out.shape[0]):
        s = 0.0
        for k in range(indptr[r], indptr[r + 1]):
            s += data[k] * v[indices[k]]
        out[r] = s


@njit(cache=True, parallel=True)
def _dot(a, b):
    s = 0.0
    for i in prange(a.shape[0]):
        s += a[i] * b[i]
    return s


@njit(cache=True)
def _mic_diagonal(indptr, indices, data, tau, d):
    """Diagonal of the modified incomplete Cholesky MIC(0) factor in D-ILU form
    M = (E + L) E^-1 (E + U): e_i = a_ii - sum_{k<i} (a_ik / e_k)(a_ki + tau (s_k - a_ki)),
    s_k = sum_{j>k} a_kj (Bridson, Fluid Simulation for Computer Graphics, 2008, sec. 4.3.5;
    tau = 0 gives plain DIC). Falls back to a_ii where the factor would lose positivity."""
    m = d.shape[0]
    upper = np.zeros(m)  # s_k
    for r in range(m):
        for k in range(indptr[r], indptr[r + 1]):
            if indices[k] > r:
                upper[r] += data[k]
    for i in range(m):
        aii = 0.0
        e = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            c = indices[k]
            if c == i:
                aii = data[k]
            elif c < i:
                a = data[k]
                e += a / d[c] * (a + tau * (upper[c] - a))
        e = aii - e
        d[i] = e if e > 0.25 * aii else aii


@njit(cache=True)
def _mic_apply(indptr, indices, data, d, r, v, z):
    """z = M^-1 r for M = (E + L) E^-1 (E + U): forward (E + L) v = r, back z = v - E^-1 U z."""
    m = d.shape[0]
    for i in range(m):
        s = r[i]
        for k in range(indptr[i], indptr[i + 1]):
            c = indices[k]
            if c < i:
                s -= data[k] * v[c]
        v[i] = s / d[i]
    for i in range(m - 1, -1, -1):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            c = indices[k]
            if c > i:
                s += data[k] * z[c]
        z[i] = v[i] - s / d[i]


@njit(cache=True)
def _pcg(indptr, indices, data, b, x, rtol, maxiter, precondition, tau):
    """(Preconditioned) conjugate gradients in one jitted loop: no Python per iteration."""
    m = b.shape[0]
    r = np.empty(m)
    zv = np.empty(m)
    q = np.empty(m)
    ap = np.empty(m)
    tmp = np.empty(m)
    d = np.empty(m)
    if precondition:
        _mic_diagonal(indptr, indices, data, tau, d)
    _matvec(indptr, indices, data, x, ap)
    for i in range(m):
        r[i] = b[i] - ap[i]
    bnorm = np.sqrt(_dot(b, b))
    if bnorm == 0.0:
        for i in range(m):
            x[i] = 0.0
        return 0, 0.0
    rnorm = np.sqrt(_dot(r, r))
    if rnorm <= rtol * bnorm:
        return 0, rnorm / bnorm
    if precondition:
        _mic_apply(indptr, indices, data, d, r, tmp, zv)
    else:
        zv[:] = r
    q[:] = zv
    rz = _dot(r, zv)
    it = 0
    while it < maxiter:
        it += 1
        _matvec(indptr, indices, data, q, ap)
        alpha = rz / _dot(q, ap)
        for i in range(m):
            x[i] += alpha * q[i]
            r[i] -= alpha * ap[i]
        rnorm = np.sqrt(_dot(r, r))
        if rnorm <= rtol * bnorm:
            break
        if precondition:
            _mic_apply(indptr, indices, data, d, r, tmp, zv)
        else:
            zv[:] = r
        rz_new = _dot(r, zv)
        beta = rz_new / rz
        rz = rz_new
        for i in range(m):
            q[i] = zv[i] + beta * q[i]
    return it, rnorm / bnorm


def _true_residual(system: PPESystem, x: np.ndarray) -> float:
    bnorm = np.linalg.norm(system.b)
    if bnorm == 0.0:
        return 0.0
    out = np.empty_like(x)
    _matvec(system.indptr, system.indices, system.data, x, out)
    return float(np.linalg.norm(system.b - out) / bnorm)


def solve_cg(system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int):
    """Plain conjugate gradients (numba)."""
    x = x0.copy()
    it, res = _pcg(system.indptr, system.indices, system.data, system.b, x, rtol, max_iterations, False, 0.0)
    return x, it, res


def solve_dic_cg(system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int):
    """CG preconditioned by diagonal incomplete Cholesky DIC(0) (numba)."""
    x = x0.copy()
    it, res = _pcg(system.indptr, system.indices, system.data, system.b, x, rtol, max_iterations, True, 0.0)
    return x, it, res


def solve_mic_cg(system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int):
    """CG preconditioned by modified incomplete Cholesky MIC(0), tau = 0.97 (numba)."""
    x = x0.copy()
    it, res = _pcg(system.indptr, system.indices, system.data, system.b, x, rtol, max_iterations, True, 0.97)
    return x, it, res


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
    """CG preconditioned by a smoothed-aggregation AMG V-cycle (pyamg), rebuilt every call."""
    import pyamg

    ml = pyamg.smoothed_aggregation_solver(system.to_scipy(), symmetry="symmetric", max_coarse=500)
    residuals: list[float] = []
    x = ml.solve(system.b, x0=x0, tol=rtol, maxiter=max_iterations, accel="cg", residuals=residuals)
    return x, max(len(residuals) - 1, 0), _true_residual(system, x)


SOLVERS = {
    "cg": solve_cg,
    "dic_cg": solve_dic_cg,
    "mic_cg": solve_mic_cg,
    "scipy_cg": solve_scipy_cg,
    "amg_cg": solve_amg_cg,
}
