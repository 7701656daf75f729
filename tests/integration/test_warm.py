"""``python -m mps warm``: the two processes compile what a run then calls, not something else.

The solve is compiled from argument types alone (``_solve_types``), so these tests check that
those are the types of a hierarchy the solver really builds, that the solve then adds no
signature, and, on a cold numba cache, that runs after the warm-up save nothing new to it.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
from numba import typeof

from mps.ppe.krylov import AMG_PCG
from mps.warm import SMOOTHER, _compile_set_up, _compile_solve, _lattice_system, _solve_types
from tests.conftest import REPO, SCENES


def test_lattice_system_is_the_split_csr_of_the_laplacian():
    surface = np.zeros(6 * 5, dtype=bool)
    surface[4::5] = True
    system = _lattice_system(6, 5, surface)
    ptr, mid, col, val, diag = system.split
    m = system.m
    assert m == 24 and ptr.dtype == mid.dtype == col.dtype == np.int32
    dense = np.diag(diag)
    for r in range(m):
        cols = col[ptr[r]:ptr[r + 1]]
        assert np.all(np.diff(cols) > 0) and np.all(cols[: mid[r] - ptr[r]] < r) and np.all(cols[mid[r] - ptr[r]:] > r)
        dense[r, cols] = val[ptr[r]:ptr[r + 1]]
    assert np.array_equal(dense, dense.T)
    assert np.linalg.eigvalsh(dense).min() > 0.0  # the Dirichlet top row makes it SPD
    assert np.array_equal(system.particle_of_row, np.flatnonzero(~surface))


def test_set_up_builds_refreshes_and_its_hierarchy_has_the_solve_types():
    solver, system = _compile_set_up()
    assert (solver.builds, solver.refreshes) == (1, 1)
    assert len(solver._h.levels) >= 3
    hierarchy, b, x, rtol, maxiter = _solve_types()
    assert typeof(solver._h) == hierarchy
    assert typeof(system.b) == b and typeof(np.zeros(system.m)) == x


def test_the_solve_compiled_from_types_is_the_one_a_solve_calls():
    _compile_solve(SMOOTHER)
    dispatcher = AMG_PCG[SMOOTHER]
    signatures = list(dispatcher.signatures)
    solver, system = _compile_set_up()
    x, iterations, residual = solver(system, np.zeros(system.m), 1e-8, 200)
    assert residual <= 1e-8 and 0 < iterations < 30
    assert list(dispatcher.signatures) == signatures  # no new specialisation was compiled


def test_runs_after_warm_on_a_cold_cache_compile_nothing(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), PYTHONPATH=str(REPO))
    warm = subprocess.run([sys.executable, "-m", "mps", "warm"], cwd=REPO, env=env, capture_output=True, text=True)
    assert warm.returncode == 0, warm.stderr[-3000:]
    saved = list((tmp_path / "numba").rglob("*.nbi"))
    assert len(saved) > 50  # the engine's kernels went into the fresh cache
    for scene, sets, threads in (("landslide", ["d0=0.03", "t_end=0.03"], "2"),
                                 ("dam_break", ["d0=0.015", "t_end=0.03"], "1")):
        args = [sys.executable, "-m", "mps", "run", str(SCENES / f"{scene}.yaml"), "--out",
                str(tmp_path / f"{scene}.zarr"), "--quiet", "--set", "output.snapshot_times_s=[0.03]"]
        args += [a for s in sets for a in ("--set", s)]
        res = subprocess.run(args, cwd=REPO, env=dict(env, NUMBA_DEBUG_CACHE="1", NUMBA_NUM_THREADS=threads),
                             capture_output=True, text=True)
        assert res.returncode == 0, res.stderr[-3000:]
        new = [line for line in (res.stdout + res.stderr).splitlines() if "data saved" in line]
        assert not new, f"{scene}: compiled after the warm-up: {new[:5]}"
