"""The PPE solvers by name (``SOLVERS``, the scene key solver.method) and the one a stepper calls
(:func:`make_solver`).

State: ``solve_sa_cg`` rebuilds the AMG hierarchy every solve and carries nothing from one solve
to the next except reusable memory (``keep_freed_heap``). The stepper's
:class:`mps.ppe.amg_reuse.SACGSolver` (default ``reuse = SA_REUSE = 8``) caches the hierarchy
across steps while it stays cheap and refreshes it where the free surface changed; its
``reset()`` drops it (call it at restart points).
"""

from __future__ import annotations

import numpy as np

from mps.ppe.amg_reuse import SA_REUSE, SACGSolver
from mps.ppe.amg_setup import SA_MAX_COARSE, SA_OMEGA, SA_THETA, build_hierarchy, keep_freed_heap
from mps.ppe.assembly import PPESystem
from mps.ppe.formats import split_arrays
from mps.ppe.krylov import AMG_PCG, _ic_pcg
from mps.ppe.reference import solve_amg_cg, solve_scipy_cg


def _ic_solve(system: PPESystem, x0, rtol, max_iterations, precondition, tau):
    x = np.array(x0, dtype=np.float64, copy=True)
    if system.m == 0:
        return x, 0, 0.0
    ptr, mid, col, val, diag = split_arrays(system)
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


def solve_sa_cg(system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int,
                theta: float = SA_THETA, omega: float = SA_OMEGA, max_coarse: int = SA_MAX_COARSE,
                smoother: str = "gauss_seidel"):
    """CG preconditioned by a smoothed-aggregation AMG V(1,1)-cycle with Gauss-Seidel
    smoothing (or ``smoother`` = "l1_jacobi"), all in numba; the hierarchy is rebuilt every
    call (the matrix changes every step). See :func:`mps.ppe.amg_setup.build_hierarchy`,
    :func:`mps.ppe.amg_cycle._vcycle`, :data:`mps.ppe.krylov.AMG_PCG`."""
    keep_freed_heap()
    x = np.array(x0, dtype=np.float64, copy=True)
    if system.m == 0:
        return x, 0, 0.0
    ptr, mid, col, val, diag = split_arrays(system)
    h, _aggregates = build_hierarchy(ptr, mid, col, val, diag, theta, omega, max_coarse, 12)
    it, res = AMG_PCG[smoother](h, system.b, x, rtol, max_iterations)
    return x, int(it), float(res)


def solve_sa_cg_jacobi(system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int):
    """``solve_sa_cg`` with l1-Jacobi smoothing (:func:`mps.ppe.amg_cycle._jacobi_vcycle`):
    every step of the V-cycle parallel over rows."""
    return solve_sa_cg(system, x0, rtol, max_iterations, smoother="l1_jacobi")


def solve_sa_cg_block(system: PPESystem, x0: np.ndarray, rtol: float, max_iterations: int):
    """``solve_sa_cg`` with the finest level's Gauss-Seidel sweeps in two-colour row chunks
    (:func:`mps.ppe.amg_cycle._block_vcycle`): parallel over chunks, the same bits at any
    thread count."""
    return solve_sa_cg(system, x0, rtol, max_iterations, smoother="block_gauss_seidel")


def make_solver(name: str, n_particles: int, amg_reuse_steps: int = SA_REUSE, amg_refresh: bool = True):
    """The solver a stepper calls: ``SOLVERS[name]``, except the AMG-CG methods of
    ``SA_SMOOTHER``, which get a :class:`SACGSolver` of their own (hierarchy reuse and refresh;
    its ``reset()`` drops the cache) with their smoother."""
    if name in SA_SMOOTHER:
        return SACGSolver(n_particles, reuse=amg_reuse_steps, refresh=amg_refresh, smoother=SA_SMOOTHER[name])
    return SOLVERS[name]


# AMG-CG methods by smoother
SA_SMOOTHER = {"sa_cg": "gauss_seidel", "sa_cg_jacobi": "l1_jacobi", "sa_cg_block": "block_gauss_seidel"}


SOLVERS = {
    "cg": solve_cg,
    "dic_cg": solve_dic_cg,
    "mic_cg": solve_mic_cg,
    "sa_cg": solve_sa_cg,
    "sa_cg_jacobi": solve_sa_cg_jacobi,
    "sa_cg_block": solve_sa_cg_block,
    "scipy_cg": solve_scipy_cg,
    "amg_cg": solve_amg_cg,
}
