"""The fast paths of the step against their reference kernels, and the cross-step cache of the
sa_cg solver: the PND pair list gives the same numbers bit for bit, a reused AMG hierarchy
still meets rtol, and ``reset()`` makes a run resumed from a copied state identical to an
uninterrupted one."""

from __future__ import annotations

import copy
import time

import numpy as np
import pytest

from mps.model import courant_dt
from mps.ppe import PPEAssembler, SACGSolver
from mps.ppe.formats import HALF_ELL_WIDTH, split_arrays
from mps.run import setup
from mps.scene import load_scene
from mps.step import Stepper
from mps.terms.density import PairList, particle_number_density
from mps.terms.pressure_gradient import pressure_gradient_acceleration, pressure_gradient_pairs
from mps.terms.source import pnd_source
from mps.terms.surface import surface_by_pnd
from tests.conftest import assert_same_arrays, scene_path


def _advance(stepper, s, prm, steps):
    fluid = s.kind <= 1
    for _ in range(steps):
        v_max = float(np.sqrt((s.u[fluid] ** 2 + s.w[fluid] ** 2).max()))
        stepper.step(s, courant_dt(v_max, prm))


@pytest.fixture(scope="module")
def moving():
    """The dam break at d0 = 8 mm after 60 steps (moving, with a free surface)."""
    sim = setup(load_scene(scene_path("dam_break"), ["d0=0.008"]))
    s, prm = sim.state, sim.params
    st = Stepper(s, prm, sim.bounds.box)
    _advance(st, s, prm, 60)
    st.neighbors.ensure_valid(s.x, s.z)
    return s, prm, st


def test_pair_list_gives_the_reference_pnd_ppe_and_gradient_bit_for_bit(moving):
    s, prm, st = moving
    nl = st.neighbors
    n_ref = np.empty(s.n)
    particle_number_density(nl.order, s.x, s.z, s.kind, nl.nbr, nl.count, prm.re_pnd, n_ref)
    pl = PairList(s.n, nl.nbr.shape[1])
    n_new = np.empty(s.n)
    pl.fill(nl.order, s.x, s.z, s.kind, nl.nbr, nl.count, prm.re_pnd, n_new)
    assert np.array_equal(n_ref, n_new)
    surf = np.zeros(s.n, dtype=np.bool_)
    surface_by_pnd(n_ref, s.kind, prm.beta * prm.n0, surf)
    b = np.empty(s.n)
    pnd_source(n_ref, prm.n0, 1.0e-4, 0.2, b)
    ref = PPEAssembler(s.n).assemble(s.x, s.z, s.kind, s.rho, b, surf, nl.nbr, nl.count, prm.re_pnd,
                                     prm.lap_coef_pnd)
    ref_split = [a.copy() for a in split_arrays(ref)]
    direct = PPEAssembler(s.n).assemble_pairs(s.kind, s.rho, b, surf, pl.j, pl.w, pl.count, prm.lap_coef_pnd)
    # assembled straight into split CSR: the same arrays
    for a_ref, a_new in zip(ref_split, split_arrays(direct), strict=True):
        assert np.array_equal(a_ref, a_new)
    assert np.array_equal(direct.b, ref.b) and np.array_equal(direct.particle_of_row, ref.particle_of_row)
    assert abs(direct.to_scipy() - ref.to_scipy()).max() == 0.0  # its CSR, built on demand
    for use_min in (True, False):
        for pairwise in (True, False):
            a_ref = np.zeros((2, s.n))
            a_new = np.zeros((2, s.n))
            pressure_gradient_acceleration(nl.order, s.x, s.z, s.p, s.kind, s.rho, nl.nbr, nl.count, prm.re_pnd,
                                           prm.grad_coef, use_min, pairwise, a_ref[0], a_ref[1])
            pressure_gradient_pairs(nl.order, s.x, s.z, s.p, s.kind, s.rho, pl.j, pl.w, pl.count, prm.re_pnd,
                                    prm.grad_coef, use_min, pairwise, a_new[0], a_new[1])
            assert np.array_equal(a_ref, a_new)


def test_pair_list_too_narrow_widens_and_gives_the_same_pairs(moving):
    """A fill that overflows the list's width is redone at the neighbour list's width: PND,
    counts and every stored pair bit for bit those of a list that was wide from the start."""
    s, prm, st = moving
    nl = st.neighbors
    wide, narrow = PairList(s.n, nl.nbr.shape[1]), PairList(s.n, 4)
    n_wide, n_narrow = np.empty(s.n), np.empty(s.n)
    wide.fill(nl.order, s.x, s.z, s.kind, nl.nbr, nl.count, prm.re_pnd, n_wide)
    narrow.fill(nl.order, s.x, s.z, s.kind, nl.nbr, nl.count, prm.re_pnd, n_narrow)
    assert wide.count.max() > 4 and narrow.widenings == 1 and wide.widenings == 0
    assert narrow.j.shape == nl.nbr.shape
    assert np.array_equal(n_wide, n_narrow) and np.array_equal(wide.count, narrow.count)
    for i in range(s.n):
        c = wide.count[i]
        assert np.array_equal(wide.j[i, :c], narrow.j[i, :c]) and np.array_equal(wide.w[i, :c], narrow.w[i, :c])
    default = PairList(s.n)  # the stepper's width holds these pairs without widening
    default.fill(nl.order, s.x, s.z, s.kind, nl.nbr, nl.count, prm.re_pnd, n_narrow)
    assert default.widenings == 0 and np.array_equal(default.count, wide.count)


def _pnd_ppe(s, prm, nl, order):
    pl = PairList(s.n, nl.nbr.shape[1])
    n_star = np.empty(s.n)
    pl.fill(nl.order, s.x, s.z, s.kind, nl.nbr, nl.count, prm.re_pnd, n_star)
    surf = np.zeros(s.n, dtype=np.bool_)
    surface_by_pnd(n_star, s.kind, prm.beta * prm.n0, surf)
    b = np.empty(s.n)
    pnd_source(n_star, prm.n0, 1.0e-4, 0.2, b)
    return PPEAssembler(s.n).assemble_pairs(s.kind, s.rho, b, surf, pl.j, pl.w, pl.count, prm.lap_coef_pnd,
                                            row_order=order)


def _fraction_in_ell_halves(system):
    ptr, mid = split_arrays(system)[:2]
    lower, upper = mid - ptr[:-1], ptr[1:] - mid
    return float(np.mean((lower <= HALF_ELL_WIDTH) & (upper <= HALF_ELL_WIDTH)))


def test_ppe_rows_in_cell_order_are_a_permutation_of_the_index_ordered_system(moving):
    """The stepper numbers PPE rows in the neighbour list's cell order (number_rows): the same
    system as numbered by particle index, with rows and columns permuted."""
    s, prm, st = moving
    nl = st.neighbors
    assert sorted(nl.order.tolist()) == list(range(s.n))  # a permutation of the particles
    by_index = _pnd_ppe(s, prm, nl, None)
    ordered = _pnd_ppe(s, prm, nl, nl.order)
    row_in_index = {int(q): r for r, q in enumerate(by_index.particle_of_row)}
    assert sorted(row_in_index) == sorted(ordered.particle_of_row.tolist())
    perm = np.array([row_in_index[int(q)] for q in ordered.particle_of_row])
    assert abs(ordered.to_scipy() - by_index.to_scipy()[perm][:, perm]).max() == 0.0
    assert np.array_equal(ordered.b, by_index.b[perm])


def test_cell_ordered_landslide_rows_fit_the_ell_halves():
    """Why the rows follow the cell order: on the landslide (d0 = 0.025, after 200 steps) the
    rows numbered by particle index split their entries unevenly below/above the diagonal
    (measured: 73% within HALF_ELL_WIDTH on both sides), in cell order 98% are."""
    sim = setup(load_scene(scene_path("landslide"), ["d0=0.025"]))
    s, prm = sim.state, sim.params
    st = Stepper(s, prm, sim.bounds.box)
    _advance(st, s, prm, 200)
    nl = st.neighbors
    nl.ensure_valid(s.x, s.z)
    by_index = _fraction_in_ell_halves(_pnd_ppe(s, prm, nl, None))
    ordered = _fraction_in_ell_halves(_pnd_ppe(s, prm, nl, nl.order))
    assert ordered >= 0.95 and ordered > by_index + 0.1, (by_index, ordered)


@pytest.mark.parametrize("smoother", ["gauss_seidel", "l1_jacobi", "block_gauss_seidel"])
def test_reused_hierarchy_meets_rtol_and_reset_rebuilds(moving, smoother):
    s, prm, st = moving
    assert isinstance(st.solve, SACGSolver)
    solver = SACGSolver(s.n, reuse=3, smoother=smoother)
    systems = []
    for _ in range(3):  # three consecutive steps' systems
        captured = {}
        orig = st.solve

        def capture(system, x0, rtol, maxit, orig=orig, captured=captured):
            captured["sys"] = copy.deepcopy(system)
            captured["x0"] = x0.copy()
            return orig(system, x0, rtol, maxit)

        st.solve = capture
        _advance(st, s, prm, 1)
        st.solve = orig
        systems.append((captured["sys"], captured["x0"]))
    wall = 0.0
    for system, x0 in systems:
        t = time.perf_counter()
        x, it, res = solver(system, x0, 1e-8, 500)
        wall += time.perf_counter() - t
        assert res <= 1e-8 * (1 + 1e-9)
        assert solver.builds == 1  # solves 1 and 2 reused the hierarchy of solve 0
        r = system.b - system.to_scipy() @ x
        assert np.linalg.norm(r) <= 1.01e-8 * np.linalg.norm(system.b)
    # the solver's own clock (benchmarks/bench_step.py): one build, two kept hierarchies, three
    # CG runs, all inside the solves' wall time
    parts = solver.seconds
    assert min(parts["build"], parts["kept"], parts["pcg"]) > 0.0, parts
    assert sum(parts.values()) <= wall, (parts, wall)
    system, x0 = systems[2]
    solver.reset()
    x_reset, it_reset, _ = solver(system, x0, 1e-8, 500)
    x_fresh, it_fresh, _ = SACGSolver(s.n, reuse=3, smoother=smoother)(system, x0, 1e-8, 500)
    assert solver.builds == 2
    assert it_reset == it_fresh and np.array_equal(x_reset, x_fresh)


def test_make_solver_gives_each_amg_method_its_smoother():
    from mps.ppe import make_solver

    assert make_solver("sa_cg", 10).smoother == "gauss_seidel"  # the default
    jacobi = make_solver("sa_cg_jacobi", 10, amg_reuse_steps=3, amg_refresh=False)
    assert isinstance(jacobi, SACGSolver) and jacobi.smoother == "l1_jacobi"
    assert jacobi.reuse == 3 and not jacobi.refresh
    assert make_solver("sa_cg_block", 10).smoother == "block_gauss_seidel"
    with pytest.raises(ValueError, match="smoother = 'chebyshev': must be one of"):
        SACGSolver(10, smoother="chebyshev")


class _Killed(BaseException):
    """Stands in for SIGKILL in-process (passes every ``except Exception``)."""


def test_resumed_run_with_hierarchy_reuse_matches_uninterrupted_run(tmp_path, monkeypatch):
    """solver.amg_reuse_steps = 3 carries the AMG hierarchy across steps; the stepper drops it
    at every checkpoint (Stepper.reset_caches), as a resumed stepper starts without one. A run
    stopped after its second checkpoint and resumed ends with the arrays of an uninterrupted
    run; without the reset it would not."""
    from mps.checkpoint import Checkpoints
    from mps.run import run_to_store

    scene = load_scene(scene_path("dam_break"), ["d0=0.01", "t_end=0.2", "solver.amg_reuse_steps=3",
                                                 "output.checkpoint_interval_s=0.02",
                                                 "output.snapshot_times_s=[0.1,0.2]"])
    ref = run_to_store(scene, tmp_path / "ref.zarr", log=None)
    assert ref.stepper.solve.reuse == 3 and ref.stepper.solve.builds < ref.state.step

    real_save = Checkpoints.save

    def save_then_die(self, *args, **kwargs):
        path = real_save(self, *args, **kwargs)
        if self.written == 2:
            raise _Killed
        return path

    monkeypatch.setattr(Checkpoints, "save", save_then_die)
    with pytest.raises(_Killed):
        run_to_store(scene, tmp_path / "b.zarr", log=None)
    monkeypatch.setattr(Checkpoints, "save", real_save)
    resumed = run_to_store(scene, tmp_path / "b.zarr", log=None)
    assert resumed.resumed_from["time"] == pytest.approx(0.04)

    monkeypatch.setattr(Stepper, "reset_caches", lambda self: None)
    no_reset = run_to_store(scene, tmp_path / "c.zarr", log=None)
    for name in ("x", "z", "u", "w", "p"):
        assert np.array_equal(getattr(ref.state, name), getattr(resumed.state, name)), name
    assert not np.array_equal(ref.state.p, no_reset.state.p), "the reset made no difference: test is void"
    assert_same_arrays(tmp_path / "ref.zarr", tmp_path / "b.zarr")
