"""PPE matrix properties and every solver in mps.pressure.SOLVERS on a real assembled system."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from mps import KIND_DUMMY
from mps.pressure import SOLVERS, PPEAssembler, PPESystem
from mps.terms.density import particle_number_density
from mps.terms.source import pnd_source
from mps.terms.surface import surface_by_pnd
from tests.conftest import interior, neighbour_list, simulate, square_lattice


@pytest.fixture(scope="module")
def system():
    """The PPE of the dam break after 0.05 s at d0 = 0.01 (moving, with a free surface):
    built from the run's own state with the engine's kernels, as the stepper does."""
    sim = simulate("dam_break", ["d0=0.01", "t_end=0.05", "output.snapshot_times_s=[]"])
    s, prm = sim.state, sim.params
    nl = sim.stepper.neighbors
    nl.build(s.x, s.z)
    n = np.zeros(s.n)
    particle_number_density(s.x, s.z, s.kind, nl.nbr, nl.count, prm.re_pnd, n)
    surf = np.zeros(s.n, dtype=np.bool_)
    surface_by_pnd(n, s.kind, prm.beta * prm.n0, surf)
    b = np.zeros(s.n)
    pnd_source(n, prm.n0, 1.0e-3, 1.0, b)
    sysm = PPEAssembler(s.n).assemble(s.x, s.z, s.kind, s.rho, b, surf, nl.nbr, nl.count, prm.re_pnd,
                                      prm.lap_coef_pnd)
    assert sysm.m > 200 and np.linalg.norm(sysm.b) > 0
    # own copies. NB: to_scipy() shares `data` with the system (scipy copies int64 indices down to
    # int32), so a scipy op that sorts indices in place would scramble the system: use .copy()
    sysm = PPESystem(*(np.array(a, copy=True) for a in (sysm.indptr, sysm.indices, sysm.data, sysm.b,
                                                         sysm.particle_of_row)))
    return sysm, s


def test_ppe_matrix_symmetric_positive_diagonal_diagonally_dominant(system):
    sysm, s = system
    A = sysm.to_scipy().copy()
    assert abs(A - A.T).max() <= 1e-12 * abs(A).max()  # symmetric to round-off
    d = A.diagonal()
    assert np.all(d > 0)
    off = np.asarray(abs(A).sum(axis=1)).ravel() - d
    assert np.all(off <= d * (1 + 1e-12))  # weakly diagonally dominant (Dirichlet rows drop out)
    assert np.all(A.data[A.indices != np.repeat(np.arange(sysm.m), np.diff(A.indptr))] <= 0)
    # rows are non-dummy, non-surface particles only
    assert np.all(s.kind[sysm.particle_of_row] != KIND_DUMMY)
    # positive definite: the smallest eigenvalue is positive
    lam = spla.eigsh(A, k=1, which="SA", return_eigenvectors=False, tol=1e-6, maxiter=5000)[0]
    assert lam > 0


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_solver_reaches_rtol_against_spsolve(system, name):
    sysm, _ = system
    A = sysm.to_scipy().copy().tocsc()
    exact = spla.spsolve(A, sysm.b)
    rtol = 1e-8
    x, iterations, residual = SOLVERS[name](sysm, np.zeros(sysm.m), rtol, 5000)
    true_res = np.linalg.norm(sysm.b - A @ x) / np.linalg.norm(sysm.b)
    assert iterations > 0
    assert residual <= rtol * (1 + 1e-9)  # the solver's own (recursive) estimate
    # the true residual may drift from CG's recursive one by round-off: allow a factor 2
    assert true_res <= 2 * rtol
    # error bound: |x - x*| / |x*| <= cond(A) * rtol; cond ~ 1e3-1e4 here -> 1e-4 is safe
    assert np.linalg.norm(x - exact) / np.linalg.norm(exact) < 1e-4


def test_solver_warm_start_from_solution_needs_no_iterations(system):
    sysm, _ = system
    exact = spla.spsolve(sysm.to_scipy().copy().tocsc(), sysm.b)
    x, iterations, residual = SOLVERS["mic_cg"](sysm, exact, 1e-8, 5000)
    assert iterations <= 1 and residual <= 1e-8


def test_ppe_operator_is_minus_laplacian_over_rho_on_quadratic_field():
    """A p = -(1/rho) <lap p> (the matrix is stored negated): exact -4/rho for p = x^2 + z^2 on
    interior rows of a full lattice (round-off tolerance)."""
    from mps.weight import lattice_constants

    d0, rho = 0.01, 1000.0
    x, z, kind = square_lattice(15, d0)
    c = lattice_constants(2.1, d0)
    nl = neighbour_list(x, z, c.re)
    surf = np.zeros(len(x), dtype=np.bool_)
    sysm = PPEAssembler(len(x)).assemble(x, z, kind, np.full_like(x, rho), np.zeros_like(x), surf, nl.nbr,
                                         nl.count, c.re, 4.0 / (c.lambda0 * c.n0))
    A = sysm.to_scipy().copy()
    p = (x**2 + z**2)[sysm.particle_of_row]
    inner = interior(x, z, 3 * d0)[sysm.particle_of_row]
    np.testing.assert_allclose((A @ p)[inner], -4.0 / rho, rtol=1e-9)


def test_half_width_fits_the_requested_fraction_of_rows():
    """The finest level's ELL halves are as wide as `fit` of the rows need, never below w_min."""
    from mps.pressure import _half_width

    lower = np.array([6] * 90 + [8] * 7 + [12] * 3)
    upper = np.array([6] * 97 + [9] * 3)
    ptr = np.zeros(101, dtype=np.int32)
    ptr[1:] = np.cumsum(lower + upper)
    mid = (ptr[:-1] + lower).astype(np.int32)
    assert _half_width(ptr, mid, 6, 0.95) == 8  # 97 rows have <= 8 on both sides
    assert _half_width(ptr, mid, 6, 0.90) == 6
    assert _half_width(ptr, mid, 6, 1.0) == 12
    assert _half_width(ptr, mid, 7, 0.50) == 7  # never below w_min


def test_ell_width_changes_no_sum(system):
    """Wider or narrower ELL halves only move entries between head and tail in CSR order and pad
    with exact zeros: products and Gauss-Seidel sweeps are bit for bit the same at every width
    (so the adaptive width cannot change a result). Rows in particle-index order, so many rows
    are longer than 6 on one side."""
    from mps.pressure import _ell_halves, _gs_backward_dot_halves, _split, _spmv_dot_halves

    sysm, _ = system
    ptr, mid, col, val, diag = _split(sysm)
    m = len(diag)
    assert np.mean(np.maximum(mid - ptr[:-1], ptr[1:] - mid) > 6) > 0.05
    v = np.random.default_rng(3).standard_normal(m)
    outs, sweeps = [], []
    for w in (4, 6, 9, 16):
        halves = [np.empty((m, w), dtype=np.int32), np.empty((m, w)), np.empty((m, w), dtype=np.int32),
                  np.empty((m, w))]
        _ell_halves(ptr, mid, col, val, w, *halves)
        out = np.empty(m)
        dot = _spmv_dot_halves(*halves, ptr, mid, col, val, diag, v, out)
        x = np.zeros(m)
        fx = _gs_backward_dot_halves(*halves, ptr, mid, col, val, 1.0 / diag, v, x)
        outs.append((out, dot))
        sweeps.append((x, fx))
    for (out, dot), (x, fx) in zip(outs[1:], sweeps[1:], strict=True):
        assert np.array_equal(out, outs[0][0]) and dot == outs[0][1]
        assert np.array_equal(x, sweeps[0][0]) and fx == sweeps[0][1]


def test_amg_coarse_operators_are_galerkin_products(system):
    """Every coarse level of the AMG hierarchy is A_c = P^T A P of the level above (scipy's
    sparse product as the reference, to rounding), symmetric, with a positive diagonal, and
    R = P^T; the levels shrink. Checks the branch-free accumulation of ``_galerkin``."""
    import scipy.sparse as sp

    from mps.pressure import SA_OMEGA, SA_THETA, _amg_setup, _split

    sysm, _ = system
    ptr, mid, col, val, diag = _split(sysm)
    # a coarsest level of <= 8 rows, so this small system (d0 = 0.01) gets several levels
    Ap, Am, Ac, Av, Ad, _Adinv, Pc, Pv, Rp, Rr, Rv, _chol = _amg_setup(ptr, mid, col, val, diag, SA_THETA,
                                                                       SA_OMEGA, 8, 12)
    assert len(Ap) >= 3, [len(d) for d in Ad]

    def dense(level):
        p, c, v, d = Ap[level], Ac[level], Av[level], Ad[level]
        n = len(d)
        rows = np.repeat(np.arange(n), np.diff(p[: n + 1]))
        return sp.csr_matrix((v[: p[n]], (rows, c[: p[n]])), shape=(n, n)) + sp.diags(d)

    for level in range(len(Ap) - 1):
        a = dense(level)
        n, nc = a.shape[0], len(Ad[level + 1])
        assert nc < 0.5 * n
        pc, pv = Pc[level], Pv[level]
        p = sp.csr_matrix((pv.ravel(), (np.repeat(np.arange(n), pc.shape[1]), pc.ravel())), shape=(n, nc))
        expected = (p.T @ a @ p).toarray()
        got = dense(level + 1).toarray()
        scale = np.abs(expected).max()
        assert np.abs(got - expected).max() <= 1e-12 * scale
        assert np.abs(got - got.T).max() <= 1e-12 * scale
        assert (np.diag(got) > 0).all()
        r = sp.csr_matrix((Rv[level], Rr[level], Rp[level]), shape=(nc, n)).toarray()
        assert np.array_equal(r, p.T.toarray())


def _without_rows(sysm, drop):
    """The system with rows ``drop`` left out (their particles on the free surface, p = 0): the
    submatrix, as the assembler would make it (a Dirichlet neighbour keeps its share of the
    diagonal), rows in the same order."""
    keep = np.setdiff1d(np.arange(sysm.m), drop)
    a = sysm.to_scipy().tocsr()[keep][:, keep].tocsr()
    a.sort_indices()
    return PPESystem(a.indptr.astype(np.int64), a.indices.astype(np.int64), a.data.copy(), sysm.b[keep].copy(),
                     sysm.particle_of_row[keep].copy())


def test_refreshed_hierarchy_is_the_galerkin_hierarchy_of_the_new_dirichlet_set(system):
    """A kept AMG hierarchy refreshed for a changed Dirichlet set (``_refresh_hierarchy``):
    built on the system with 12 rows left out, refreshed for the system with 12 other rows left
    out (so 12 rows are new and 12 gone, and no other value changes). The result is the
    hierarchy a build with the same aggregates gives: on every level P_l equals
    ``_prolongator`` of the level's matrix with the kept aggregates (a new row joins its
    strongest neighbour's aggregate), A_{l+1} = P_l^T A_l P_l (scipy's product, to rounding),
    and the coarsest factor is that of the new coarsest matrix. Between two equal systems
    there is nothing to refresh."""
    import scipy.sparse as sp

    from mps.pressure import (
        SA_OMEGA,
        SA_THETA,
        _amg_build,
        _dense_cholesky,
        _prolongator,
        _refresh_hierarchy,
        _row_map,
        _split,
    )

    sysm, s = system
    rows = np.random.default_rng(7).permutation(sysm.m)[:24]
    ref, now = _without_rows(sysm, rows[:12]), _without_rows(sysm, rows[12:])
    ptr0, mid0, col0, val0, diag0 = (a.copy() for a in _split(ref))
    *h0, aggs0 = _amg_build(ptr0, mid0, col0, val0, diag0, SA_THETA, SA_OMEGA, 8, 12)
    assert len(h0[0]) >= 3, [len(d) for d in h0[4]]
    row_ref, row_now = _row_map(ref.particle_of_row, s.n), _row_map(now.particle_of_row, s.n)
    split = _split(now)
    assert _refresh_hierarchy(tuple(h0), aggs0, row_ref, ptr0, col0, ref.particle_of_row, ptr0, mid0, col0, val0,
                              diag0, ref.particle_of_row, row_ref, SA_THETA, SA_OMEGA) is None
    h, aggs = _refresh_hierarchy(tuple(h0), aggs0, row_ref, ptr0, col0, ref.particle_of_row, *split,
                                 now.particle_of_row, row_now, SA_THETA, SA_OMEGA)
    Ap, Am, Ac, Av, Ad, _Adinv, Pc, Pv, Rp, Rr, Rv, chol = h
    assert [len(d) for d in Ad] == [now.m] + [len(d) for d in h0[4][1:]]

    def dense(level):
        p, c, v, d = Ap[level], Ac[level], Av[level], Ad[level]
        n = len(d)
        assert all(c[k] < i for i in range(n) for k in range(p[i], Am[level][i]))
        assert all(c[k] > i for i in range(n) for k in range(Am[level][i], p[i + 1]))
        r = np.repeat(np.arange(n), np.diff(p[: n + 1]))
        return (sp.csr_matrix((v[: p[n]], (r, c[: p[n]])), shape=(n, n)) + sp.diags(d)).toarray()

    def prolongator(pc, pv, n, nc):
        return sp.csr_matrix((pv.ravel(), (np.repeat(np.arange(n), pc.shape[1]), pc.ravel())), shape=(n, nc)).toarray()

    kept = row_ref[now.particle_of_row]  # the rows that were there keep their aggregate
    assert np.array_equal(aggs[0][kept >= 0], aggs0[0][kept[kept >= 0]])
    for level in range(len(Pc)):
        a = dense(level)
        n, nc = a.shape[0], len(Ad[level + 1])
        if level > 0:
            assert np.array_equal(aggs[level], aggs0[level])
        p = prolongator(Pc[level], Pv[level], n, nc)
        pc, pv = _prolongator(Ap[level], Ac[level], Av[level], Ad[level], aggs[level], nc, SA_OMEGA)
        assert np.abs(p - prolongator(pc, pv, n, nc)).max() <= 1e-14
        expected = p.T @ a @ p
        got = dense(level + 1)
        scale = np.abs(expected).max()
        assert np.abs(got - expected).max() <= 1e-12 * scale, level
        assert np.abs(got - got.T).max() <= 1e-12 * scale
        r = sp.csr_matrix((Rv[level], Rr[level], Rp[level]), shape=(nc, n)).toarray()
        assert np.array_equal(r, p.T)
    last = len(Ap) - 1
    factor = _dense_cholesky(Ap[last], Ac[last], Av[last], Ad[last])
    assert np.abs(chol - factor).max() <= 1e-12 * np.abs(factor).max()
