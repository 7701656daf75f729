"""PPE matrix properties and every solver in mps.ppe.SOLVERS on a real assembled system."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from mps import KIND_DUMMY
from mps.ppe import SOLVERS, PPEAssembler, PPESystem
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
    particle_number_density(nl.order, s.x, s.z, s.kind, nl.nbr, nl.count, prm.re_pnd, n)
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
    from mps.ppe.formats import _half_width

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
    from mps.ppe.amg_cycle import _gs_backward_dot_halves
    from mps.ppe.formats import _ell_halves, split_arrays
    from mps.ppe.parallel import partial_sums, spmv_dot_halves

    sysm, _ = system
    ptr, mid, col, val, diag = split_arrays(sysm)
    m = len(diag)
    assert np.mean(np.maximum(mid - ptr[:-1], ptr[1:] - mid) > 6) > 0.05
    v = np.random.default_rng(3).standard_normal(m)
    outs, sweeps = [], []
    for w in (4, 6, 9, 16):
        halves = [np.empty((m, w), dtype=np.int32), np.empty((m, w)), np.empty((m, w), dtype=np.int32),
                  np.empty((m, w))]
        _ell_halves(ptr, mid, col, val, w, *halves)
        out = np.empty(m)
        dot = spmv_dot_halves(*halves, ptr, mid, col, val, diag, v, out, partial_sums(m))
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
    R = P^T; the levels shrink. Checks the branch-free, row-parallel accumulation of
    ``mps.ppe.galerkin.galerkin``."""
    import scipy.sparse as sp

    from mps.ppe.amg_setup import SA_OMEGA, SA_THETA, build_hierarchy
    from mps.ppe.formats import split_arrays

    sysm, _ = system
    ptr, mid, col, val, diag = split_arrays(sysm)
    # a coarsest level of <= 8 rows, so this small system (d0 = 0.01) gets several levels
    h, _aggregates = build_hierarchy(ptr, mid, col, val, diag, SA_THETA, SA_OMEGA, 8, 12)
    levels, transfers = h.levels, h.transfers
    assert len(levels) >= 3, [len(a.diag) for a in levels]
    assert len(transfers) == len(levels) - 1

    def dense(level):
        a = levels[level]
        p, c, v, d = a.ptr, a.col, a.val, a.diag
        n = len(d)
        rows = np.repeat(np.arange(n), np.diff(p[: n + 1]))
        return sp.csr_matrix((v[: p[n]], (rows, c[: p[n]])), shape=(n, n)) + sp.diags(d)

    for level in range(len(levels) - 1):
        a = dense(level)
        n, nc = a.shape[0], len(levels[level + 1].diag)
        assert nc < 0.5 * n
        assert np.array_equal(levels[level].dinv, 1.0 / levels[level].diag)
        t = transfers[level]
        pc, pv = t.pcol, t.pval
        p = sp.csr_matrix((pv.ravel(), (np.repeat(np.arange(n), pc.shape[1]), pc.ravel())), shape=(n, nc))
        expected = (p.T @ a @ p).toarray()
        got = dense(level + 1).toarray()
        scale = np.abs(expected).max()
        assert np.abs(got - expected).max() <= 1e-12 * scale
        assert np.abs(got - got.T).max() <= 1e-12 * scale
        assert (np.diag(got) > 0).all()
        r = sp.csr_matrix((t.rval, t.rrow, t.rptr), shape=(nc, n)).toarray()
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

    from mps.ppe.amg_reuse import _refresh_hierarchy, _row_map
    from mps.ppe.amg_setup import SA_OMEGA, SA_THETA, _dense_cholesky, _prolongator, build_hierarchy
    from mps.ppe.formats import split_arrays

    sysm, s = system
    rows = np.random.default_rng(7).permutation(sysm.m)[:24]
    ref, now = _without_rows(sysm, rows[:12]), _without_rows(sysm, rows[12:])
    ptr0, mid0, col0, val0, diag0 = (a.copy() for a in split_arrays(ref))
    h0, aggs0 = build_hierarchy(ptr0, mid0, col0, val0, diag0, SA_THETA, SA_OMEGA, 8, 12)
    assert len(h0.levels) >= 3, [len(a.diag) for a in h0.levels]
    row_ref, row_now = _row_map(ref.particle_of_row, s.n), _row_map(now.particle_of_row, s.n)
    split = split_arrays(now)
    assert _refresh_hierarchy(h0, aggs0, row_ref, ptr0, col0, ref.particle_of_row, ptr0, mid0, col0, val0,
                              diag0, ref.particle_of_row, row_ref, SA_THETA, SA_OMEGA) is None
    h, aggs = _refresh_hierarchy(h0, aggs0, row_ref, ptr0, col0, ref.particle_of_row, *split,
                                 now.particle_of_row, row_now, SA_THETA, SA_OMEGA)
    levels, transfers, chol = h.levels, h.transfers, h.coarse_factor
    assert [len(a.diag) for a in levels] == [now.m] + [len(a.diag) for a in h0.levels[1:]]

    def dense(level):
        a = levels[level]
        p, m, c, v, d = a.ptr, a.mid, a.col, a.val, a.diag
        n = len(d)
        assert all(c[k] < i for i in range(n) for k in range(p[i], m[i]))
        assert all(c[k] > i for i in range(n) for k in range(m[i], p[i + 1]))
        r = np.repeat(np.arange(n), np.diff(p[: n + 1]))
        return (sp.csr_matrix((v[: p[n]], (r, c[: p[n]])), shape=(n, n)) + sp.diags(d)).toarray()

    def prolongator(pc, pv, n, nc):
        return sp.csr_matrix((pv.ravel(), (np.repeat(np.arange(n), pc.shape[1]), pc.ravel())), shape=(n, nc)).toarray()

    kept = row_ref[now.particle_of_row]  # the rows that were there keep their aggregate
    assert np.array_equal(aggs[0][kept >= 0], aggs0[0][kept[kept >= 0]])
    for level in range(len(transfers)):
        a = dense(level)
        n, nc = a.shape[0], len(levels[level + 1].diag)
        if level > 0:
            assert np.array_equal(aggs[level], aggs0[level])
        t = transfers[level]
        p = prolongator(t.pcol, t.pval, n, nc)
        lv = levels[level]
        pc, pv = _prolongator(lv.ptr, lv.col, lv.val, lv.diag, aggs[level], nc, SA_OMEGA)
        assert np.abs(p - prolongator(pc, pv, n, nc)).max() <= 1e-14
        expected = p.T @ a @ p
        got = dense(level + 1)
        scale = np.abs(expected).max()
        assert np.abs(got - expected).max() <= 1e-12 * scale, level
        assert np.abs(got - got.T).max() <= 1e-12 * scale
        r = sp.csr_matrix((t.rval, t.rrow, t.rptr), shape=(nc, n)).toarray()
        assert np.array_equal(r, p.T)
        assert np.array_equal(lv.dinv, 1.0 / lv.diag)
    last = levels[len(levels) - 1]
    factor = _dense_cholesky(last.ptr, last.col, last.val, last.diag)
    assert np.abs(chol - factor).max() <= 1e-12 * np.abs(factor).max()


def _lattice_system(n_side: int = 60, seed: int = 5):
    """The PPE of an ``n_side``^2 lattice block whose outer ring is free surface (p = 0), with a
    random right-hand side: more rows than one reduction block (mps.ppe.parallel)."""
    from mps.weight import lattice_constants

    d0 = 0.01
    x, z, kind = square_lattice(n_side, d0)
    c = lattice_constants(2.1, d0)
    nl = neighbour_list(x, z, c.re)
    surf = ~interior(x, z, 0.6 * d0)
    b = np.random.default_rng(seed).standard_normal(len(x))
    return PPEAssembler(len(x)).assemble(x, z, kind, np.full_like(x, 1000.0), b, surf, nl.nbr, nl.count, c.re,
                                         4.0 / (c.lambda0 * c.n0))


def test_fixed_block_reductions_sum_each_block_in_row_order_then_the_blocks_in_order():
    """A dot product of several blocks equals the sequential sum, in double precision, of each
    block of REDUCTION_BLOCK rows in row order and then of the block sums in block order; a
    vector of one block sums exactly as one serial loop."""
    from mps.ppe.parallel import REDUCTION_BLOCK, cg_update, dot, partial_sums

    rng = np.random.default_rng(11)
    n = 3 * REDUCTION_BLOCK + 17
    a, b = rng.standard_normal(n), rng.standard_normal(n)

    def serial(lo, hi):
        s = 0.0
        for i in range(lo, hi):
            s += float(a[i]) * float(b[i])
        return s

    expected = 0.0
    for lo in range(0, n, REDUCTION_BLOCK):
        expected += serial(lo, min(n, lo + REDUCTION_BLOCK))
    assert dot(a, b, partial_sums(n)) == expected
    assert expected != serial(0, n)  # the blocks do change the rounding here: the test can tell
    m = REDUCTION_BLOCK - 3
    assert dot(a[:m], b[:m], partial_sums(m)) == serial(0, m)
    x, r, q, aq = (rng.standard_normal(n) for _ in range(4))
    x0, r0 = x.copy(), r.copy()
    rr = cg_update(x, r, q, aq, 0.3, partial_sums(n))
    assert np.array_equal(x, x0 + 0.3 * q) and np.array_equal(r, r0 - 0.3 * aq)
    a, b = r, r
    expected = 0.0
    for lo in range(0, n, REDUCTION_BLOCK):
        expected += serial(lo, min(n, lo + REDUCTION_BLOCK))
    assert rr == expected


@pytest.mark.parametrize("cycle", ["gauss_seidel", "l1_jacobi", "block_gauss_seidel"])
def test_vcycle_is_symmetric_positive_definite(system, cycle):
    """The V-cycle B preconditions CG only if it is SPD: y . B x = x . B y (to rounding) and
    x . B x > 0, for the Gauss-Seidel, the l1-Jacobi and the two-colour block Gauss-Seidel
    smoother, on a hierarchy of several levels."""
    from mps.ppe.amg_cycle import _amg_work, _block_vcycle, _chunks, _jacobi_vcycle, _l1_inverses, _vcycle
    from mps.ppe.amg_setup import SA_OMEGA, SA_THETA, build_hierarchy
    from mps.ppe.formats import split_arrays
    from mps.ppe.parallel import partial_sums

    sysm, _ = system
    h, _ = build_hierarchy(*split_arrays(sysm), SA_THETA, SA_OMEGA, 8, 12)
    assert len(h.levels) >= 3
    fine, work = _amg_work(h.levels)
    l1inv = _l1_inverses(h.levels)
    rng = np.random.default_rng(2)
    u, v = rng.standard_normal(sysm.m), rng.standard_normal(sysm.m)

    def apply(r):
        z = np.zeros(sysm.m)
        if cycle == "gauss_seidel":
            rz = _vcycle(h, fine, work, r, z)
        elif cycle == "block_gauss_seidel":
            a0 = h.levels[0]
            rz = _block_vcycle(h, fine, work, *_chunks(a0.ptr, a0.col, sysm.m), r, z, partial_sums(sysm.m))
        else:
            rz = _jacobi_vcycle(h, fine, work, l1inv, r, z, partial_sums(sysm.m))
        assert rz == pytest.approx(float(r @ z), rel=1e-12)
        return z

    bu, bv = apply(u), apply(v)
    assert abs(v @ bu - u @ bv) <= 1e-12 * np.linalg.norm(u) * np.linalg.norm(bv)
    assert u @ bu > 0 and v @ bv > 0
    for l in range(len(h.levels)):  # the l1 diagonal: a_ii + sum_j |a_ij|
        a = h.levels[l]
        rows = np.repeat(np.arange(len(a.diag)), np.diff(a.ptr[: len(a.diag) + 1]))
        l1 = a.diag + np.bincount(rows, weights=np.abs(a.val[: a.ptr[len(a.diag)]]), minlength=len(a.diag))
        np.testing.assert_allclose(l1inv[l], 1.0 / l1, rtol=1e-14)


def test_solves_are_bit_for_bit_the_same_on_one_and_two_threads():
    """Every numba solver gives the same bits at 1 and 2 numba threads on a system of several
    reduction blocks (fixed-block sums, mps.ppe.parallel): run in a process with two threads."""
    code = """
import numba, numpy as np
from tests.unit.test_pressure import _lattice_system
from mps.ppe import SOLVERS
from mps.ppe.parallel import REDUCTION_BLOCK
sysm = _lattice_system()
assert sysm.m > 3 * REDUCTION_BLOCK, sysm.m
for name in ("cg", "mic_cg", "sa_cg", "sa_cg_jacobi", "sa_cg_block"):
    out = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        out.append(SOLVERS[name](sysm, np.zeros(sysm.m), 1e-8, 5000))
    (x1, it1, r1), (x2, it2, r2) = out
    assert it1 > 0 and r1 <= 1e-8 * (1 + 1e-9), (name, it1, r1)
    assert np.array_equal(x1, x2) and it1 == it2 and r1 == r2, name
print("same")
"""
    import os
    import subprocess
    import sys

    from tests.conftest import REPO

    env = dict(os.environ, NUMBA_NUM_THREADS="2")
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0 and proc.stdout.strip() == "same", proc.stderr


def test_block_gauss_seidel_is_gauss_seidel_in_the_two_colour_order():
    """The two-colour block sweeps (mps.ppe.amg_cycle) equal serial Gauss-Seidel in the row
    order pi = (even chunks, odd chunks), forward from zero and backward (reverse of pi) from
    the result, and the restriction after the forward sweep gathers r = f - A x, on a system
    of several chunks; a chunk is at least CHUNK_BANDWIDTHS bandwidths and a row couples to
    its chunk and the two beside it only, crossing rows flagged."""
    from mps.ppe.amg_cycle import (
        CHUNK_BANDWIDTHS,
        _amg_work,
        _block_gs_backward_dot,
        _block_gs_forward_zero,
        _block_restrict_gather,
        _chunks,
    )
    from mps.ppe.amg_setup import SA_OMEGA, SA_THETA, build_hierarchy
    from mps.ppe.formats import split_arrays
    from mps.ppe.parallel import REDUCTION_BLOCK, partial_sums

    sysm = _lattice_system(n_side=80)
    h, _ = build_hierarchy(*split_arrays(sysm), SA_THETA, SA_OMEGA, 8, 12)
    fine, work = _amg_work(h.levels)
    a0, t0 = h.levels[0], h.transfers[0]
    m = sysm.m
    bounds, crossing = _chunks(a0.ptr, a0.col, m)
    a = sysm.to_scipy().tocsr()
    coo = a.tocoo()
    off = coo.row != coo.col
    bandwidth = int(np.max(np.abs(coo.row[off] - coo.col[off])))
    size = max(REDUCTION_BLOCK, CHUNK_BANDWIDTHS * (bandwidth + 1))
    assert bounds[0] == 0 and bounds[-1] == m and len(bounds) - 1 == -(-m // size) >= 4
    chunk = np.searchsorted(bounds, np.arange(m), side="right") - 1
    assert np.all(np.abs(chunk[coo.row] - chunk[coo.col]) <= 1)  # a row couples to the chunks beside it only
    across = np.zeros(m, dtype=bool)
    np.logical_or.at(across, coo.row, chunk[coo.row] != chunk[coo.col])
    assert np.array_equal(crossing.astype(bool), across) and 0 < across.mean() < 0.5
    order = np.concatenate([np.arange(bounds[k], bounds[k + 1]) for k in [*range(0, len(bounds) - 1, 2),
                                                                           *range(1, len(bounds) - 1, 2)]])
    diag = a.diagonal()
    f = np.random.default_rng(3).standard_normal(m)

    def serial_sweep(x, rows):
        for i in rows:
            lo, hi = a.indptr[i], a.indptr[i + 1]
            cols, vals = a.indices[lo:hi], a.data[lo:hi]
            keep = cols != i
            x[i] = (f[i] - vals[keep] @ x[cols[keep]]) / diag[i]
        return x

    def close(x, expected):
        np.testing.assert_allclose(x, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())

    halves = (fine.lcol, fine.lval, fine.ucol, fine.uval, fine.ptr, fine.mid, fine.col, fine.val)
    x = np.full(m, np.nan)
    _block_gs_forward_zero(*halves, a0.dinv, f, x, bounds, crossing)
    expected = serial_sweep(np.zeros(m), order)
    close(x, expected)
    fc = np.empty(h.levels[1].diag.shape[0])
    _block_restrict_gather(*halves, fine.diag, f, x, crossing, t0.rptr, t0.rrow, t0.rval, work[0].res, fc)
    close(work[0].res, f - a @ x)
    rows = np.repeat(np.arange(len(fc)), np.diff(t0.rptr))
    close(fc, np.bincount(rows, weights=t0.rval * (f - a @ x)[t0.rrow], minlength=len(fc)))
    fx = _block_gs_backward_dot(*halves, a0.dinv, f, x, bounds, partial_sums(m))
    expected = serial_sweep(expected, order[::-1])
    close(x, expected)
    assert fx == pytest.approx(float(f @ x), rel=1e-12)
