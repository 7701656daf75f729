"""The conjugate-gradient loop of every numba solver.

Its vector updates and matrix products run parallel over rows (:mod:`mps.ppe.parallel`), every
dot product summed in fixed blocks of rows, so the iterates are the same bits at any thread
count; the preconditioners' triangular sweeps (Gauss-Seidel, incomplete Cholesky) are serial,
except the finest level's two-colour block Gauss-Seidel (``block_gauss_seidel``).

Every solver takes (system, x0, rtol, max_iterations) and returns (x, iterations, residual) with
residual = |b - A x| / |b|, the TRUE relative residual (recomputed from x once at the end; CG
restarts from x if its recursive residual has drifted). Choice by measurement:
benchmarks/bench_solvers.py.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import overload

from mps.ppe.amg_cycle import (
    BlockVCycle,
    JacobiVCycle,
    VCycle,
    _amg_work,
    _block_vcycle,
    _chunks,
    _jacobi_vcycle,
    _l1_inverses,
    _vcycle,
)
from mps.ppe.formats import ELL_WIDTH, EllHalves, EllHead, _ell_head
from mps.ppe.incomplete_cholesky import IncompleteCholesky, _mic_apply_dot, _mic_factor
from mps.ppe.parallel import (
    cg_update,
    copy_dot,
    direction_update,
    dot,
    n_blocks,
    residual,
    spmv_dot_ell,
    spmv_dot_halves,
)


def _is(numba_type, cls) -> bool:
    """Whether a numba type is that of the NamedTuple class ``cls``."""
    return isinstance(numba_type, types.BaseNamedTuple) and numba_type.instance_class is cls


def _operator_dot(operator, v, out, part):
    """out = A v, returns v . out (summed in the fixed blocks of :mod:`mps.ppe.parallel`, with
    the partial-sum array ``part``); ``operator`` is an :class:`EllHead` (``spmv_dot_ell``) or
    the :class:`EllHalves` of the AMG's finest level (``spmv_dot_halves``). Jitted code only."""
    raise NotImplementedError("_operator_dot is resolved at numba compile time (see its overload)")


@overload(_operator_dot)
def _operator_dot_kind(operator, v, out, part):
    if _is(operator, EllHead):
        def head(operator, v, out, part):
            a = operator
            return spmv_dot_ell(a.ecol, a.evals, a.ptr, a.col, a.val, a.diag, v, out, part)
        return head
    if _is(operator, EllHalves):
        def halves(operator, v, out, part):
            a = operator
            return spmv_dot_halves(a.lcol, a.lval, a.ucol, a.uval, a.ptr, a.mid, a.col, a.val, a.diag, v, out, part)
        return halves
    return None


def _precondition_dot(preconditioner, r, z, part):
    """z = M^-1 r, returns r . z; ``preconditioner`` = () (none: z = r, the dot in fixed blocks,
    ``copy_dot``), an :class:`IncompleteCholesky` (MIC(0)/DIC(0), ``_mic_apply_dot``), a
    :class:`VCycle` (Gauss-Seidel, ``_vcycle``), a :class:`JacobiVCycle` (l1-Jacobi,
    ``_jacobi_vcycle``) or a :class:`BlockVCycle` (two-colour block Gauss-Seidel,
    ``_block_vcycle``). Jitted code only."""
    raise NotImplementedError("_precondition_dot is resolved at numba compile time (see its overload)")


@overload(_precondition_dot)
def _precondition_dot_kind(preconditioner, r, z, part):
    if _is(preconditioner, IncompleteCholesky):
        def mic(preconditioner, r, z, part):
            m = preconditioner
            return _mic_apply_dot(m.ptr, m.mid, m.col, m.val, m.dinv, r, m.work, z)
        return mic
    if _is(preconditioner, VCycle):
        def vcycle(preconditioner, r, z, part):
            return _vcycle(preconditioner.hierarchy, preconditioner.fine, preconditioner.work, r, z)
        return vcycle
    if _is(preconditioner, BlockVCycle):
        def block_vcycle(preconditioner, r, z, part):
            m = preconditioner
            return _block_vcycle(m.hierarchy, m.fine, m.work, m.bounds, m.crossing, r, z, part)
        return block_vcycle
    if _is(preconditioner, JacobiVCycle):
        def jacobi_vcycle(preconditioner, r, z, part):
            m = preconditioner
            return _jacobi_vcycle(m.hierarchy, m.fine, m.work, m.l1inv, r, z, part)
        return jacobi_vcycle
    if isinstance(preconditioner, types.BaseTuple) and len(preconditioner) == 0:
        def identity(preconditioner, r, z, part):
            return copy_dot(r, z, part)
        return identity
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
    part = np.empty(max(n_blocks(n), 1))  # the partial sums of every reduction
    bb = dot(b, b, part)
    if bb == 0.0:
        x[:] = 0.0
        return 0, 0.0
    tol2 = rtol * rtol * bb
    it = 0
    while True:  # restarts only if the recursive residual drifted from the true one
        rr = residual(ptr, col, val, diag, b, x, r, part)
        if rr <= tol2 or it >= maxiter or not np.isfinite(rr):
            return it, np.sqrt(rr / bb)
        rz = _precondition_dot(preconditioner, r, z, part)
        for i in range(n):  # q = z (an element loop: a slice assignment compiles numba's shape-error path)
            q[i] = z[i]
        while it < maxiter:
            it += 1
            qaq = _operator_dot(operator, q, aq, part)
            if not qaq > 0.0:  # breakdown (A not SPD, or NaN): leave to the true residual
                break
            alpha = rz / qaq
            rr = cg_update(x, r, q, aq, alpha, part)
            if rr <= tol2:
                break
            rz_new = _precondition_dot(preconditioner, r, z, part)
            if rz == 0.0:
                break
            beta = rz_new / rz
            rz = rz_new
            direction_update(q, z, beta)


@njit(cache=True)
def _ic_pcg(ptr, mid, col, val, diag, b, x, rtol, maxiter, precondition, tau):
    """``_pcg`` with the rows' heads in ELL form (``_ell_head``), optionally preconditioned by
    MIC(0)/DIC(0) (``_mic_factor``)."""
    n = b.shape[0]
    ecol = np.empty((n, ELL_WIDTH), dtype=np.int32)
    evals = np.empty((n, ELL_WIDTH))
    _ell_head(ptr, col, val, ELL_WIDTH, ecol, evals)
    operator = EllHead(ecol, evals, ptr, col, val, diag)
    if not precondition:
        return _pcg(operator, (), ptr, col, val, diag, b, x, rtol, maxiter)
    dinv = np.empty(n)
    _mic_factor(ptr, mid, col, val, diag, tau, dinv)
    return _pcg(operator, IncompleteCholesky(ptr, mid, col, val, dinv, np.empty(n)), ptr, col, val, diag, b, x,
                rtol, maxiter)


@njit(cache=True)
def _amg_pcg_gauss_seidel(hierarchy, b, x, rtol, maxiter):
    """``_pcg`` preconditioned by an AMG V-cycle of a :class:`mps.ppe.amg_setup.Hierarchy` with
    serial Gauss-Seidel sweeps (``_vcycle``), the finest level in ELL halves for both the
    V-cycle's sweeps and the CG's products."""
    fine, work = _amg_work(hierarchy.levels)
    a0 = hierarchy.levels[0]
    return _pcg(fine, VCycle(hierarchy, fine, work), a0.ptr, a0.col, a0.val, a0.diag, b, x, rtol, maxiter)


@njit(cache=True)
def _amg_pcg_l1_jacobi(hierarchy, b, x, rtol, maxiter):
    """``_amg_pcg_gauss_seidel`` with l1-Jacobi sweeps (``_jacobi_vcycle``)."""
    fine, work = _amg_work(hierarchy.levels)
    a0 = hierarchy.levels[0]
    pre = JacobiVCycle(hierarchy, fine, work, _l1_inverses(hierarchy.levels))
    return _pcg(fine, pre, a0.ptr, a0.col, a0.val, a0.diag, b, x, rtol, maxiter)


@njit(cache=True)
def _amg_pcg_block_gauss_seidel(hierarchy, b, x, rtol, maxiter):
    """``_amg_pcg_gauss_seidel`` with two-colour block Gauss-Seidel on the finest level
    (``_block_vcycle``)."""
    fine, work = _amg_work(hierarchy.levels)
    a0 = hierarchy.levels[0]
    pre = BlockVCycle(hierarchy, fine, work, *_chunks(a0.ptr, a0.col, a0.diag.shape[0]))
    return _pcg(fine, pre, a0.ptr, a0.col, a0.val, a0.diag, b, x, rtol, maxiter)


# the V-cycle's smoothers, each its own jitted loop: a run compiles only the one it names
AMG_PCG = {"gauss_seidel": _amg_pcg_gauss_seidel, "l1_jacobi": _amg_pcg_l1_jacobi,
           "block_gauss_seidel": _amg_pcg_block_gauss_seidel}
SMOOTHERS = tuple(AMG_PCG)
