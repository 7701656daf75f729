"""The PPE solver methods a scene may name (``solver.method``), as plain data.

Scene validation checks ``solver.method`` against :data:`SOLVER_METHODS` without importing the
solvers themselves (numba kernels, compiled on first call); the implementations are
:data:`mps.ppe.solvers.SOLVERS`, and tests/unit/test_structure.py asserts that both name the
same methods.
"""

SOLVER_METHODS = ("amg_cg", "cg", "dic_cg", "mic_cg", "sa_cg", "sa_cg_block", "sa_cg_jacobi", "scipy_cg")
