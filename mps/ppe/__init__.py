"""The pressure Poisson equation: assembly and solvers.

* :mod:`mps.ppe.assembly`             the PPE of the current state, straight into (split) CSR
* :mod:`mps.ppe.formats`              split CSR and the ELL heads the numba kernels run on
* :mod:`mps.ppe.krylov`               the conjugate-gradient loop
* :mod:`mps.ppe.parallel`             row-parallel products and fixed-block reductions (thread-count independent)
* :mod:`mps.ppe.incomplete_cholesky`  MIC(0) / DIC(0) preconditioners
* :mod:`mps.ppe.amg_setup`            smoothed-aggregation AMG hierarchy (named levels)
* :mod:`mps.ppe.galerkin`             coarse operators P^T A P and R = P^T, row-parallel (same bits at any thread count)
* :mod:`mps.ppe.amg_cycle`            the V-cycle and its smoothers (Gauss-Seidel, l1-Jacobi)
* :mod:`mps.ppe.amg_reuse`            a hierarchy kept across steps and refreshed (``SACGSolver``)
* :mod:`mps.ppe.reference`            scipy / pyamg solvers for comparison
* :mod:`mps.ppe.solvers`              the solvers by name (``SOLVERS``) and ``make_solver``
"""

from mps.ppe.amg_reuse import SA_REUSE, SACGSolver
from mps.ppe.assembly import PPEAssembler, PPESystem, number_rows, scatter_pressure
from mps.ppe.solvers import SOLVERS, make_solver

__all__ = ["SA_REUSE", "SOLVERS", "PPEAssembler", "PPESystem", "SACGSolver", "make_solver", "number_rows",
           "scatter_pressure"]
