"""Terms of the ``enhanced`` scheme: mathematical properties on lattices and random clouds.

* HL Laplacian (mps.terms.higher_order) exact on quadratic fields on the lattice interior with
  the lattice normalisation; the papers' 1/n0 is 0.71 of it at r_e = 2.1 d0;
* HS divergence exact on linear velocity fields; the papers' 1/n0 is 1.42 of it;
* CMPS gradient (mps.terms.cmps): pair forces cancel (zero total momentum change) on a random
  two-density cloud; exact on linear fields with p^ = 0; zero for a linear field with the
  neighbourhood minimum as p^; the corrective matrix is exact on linear fields on a disordered
  cloud where the uncorrected operator is not;
* ECS vanishes for an exact state; DS pushes an approaching pair apart conserving momentum and
  leaves a lattice at rest untouched.
"""

from __future__ import annotations

import numpy as np
import pytest

from mps import KIND_LIQUID, KIND_WALL
from mps.model import D0_DIM
from mps.terms.cmps import cmps_gradient_pairs, neighbourhood_minimum
from mps.terms.density import PairList
from mps.terms.higher_order import ecs_source, hl_lattice_sum, hl_pair_weights, hs_divergence_pairs, hs_source
from mps.terms.stabilization import dynamic_stabilization
from mps.weight import lattice_constants
from tests.conftest import interior, neighbour_list, square_lattice

D0 = 0.01
RE_D0 = 2.1


def _pairs(x, z, kind):
    c = lattice_constants(RE_D0, D0)
    nl = neighbour_list(x, z, c.re)
    pl = PairList(len(x))
    n = np.zeros_like(x)
    pl.fill(nl.order, x, z, kind, nl.nbr, nl.count, c.re, n)
    return c, nl, pl


def _hl(x, z, kind, phi, coef):
    c, nl, pl = _pairs(x, z, kind)
    f = np.zeros_like(pl.w)
    hl_pair_weights(nl.order, x, z, pl.j, pl.w, pl.count, c.re, f)
    lap = np.zeros_like(x)
    for i in range(len(x)):
        k = pl.count[i]
        lap[i] = coef * np.sum((phi[pl.j[i, :k]] - phi[i]) * f[i, :k])
    return lap, c


def test_hl_laplacian_exact_on_quadratic_fields():
    x, z, kind = square_lattice(15, D0)
    kappa = hl_lattice_sum(RE_D0)
    inner = interior(x, z, 3 * D0)
    lap, c = _hl(x, z, kind, x**2 + z**2, 2.0 * D0_DIM / kappa)
    np.testing.assert_allclose(lap[inner], 4.0, rtol=1e-9)
    lap, _ = _hl(x, z, kind, x**2 - 3.0 * x * z + 2.0 * x, 2.0 * D0_DIM / kappa)
    np.testing.assert_allclose(lap[inner], 2.0, rtol=1e-9)
    # the papers' prefactor 1/n0 on this lattice: 0.709 of the exact Laplacian
    lap, _ = _hl(x, z, kind, x**2 + z**2, 1.0 / c.n0)
    assert lap[inner] / 4.0 == pytest.approx(kappa / (4.0 * c.n0), rel=1e-9)
    assert kappa / (4.0 * c.n0) == pytest.approx(0.709, abs=1e-3)


def test_hs_divergence_exact_on_linear_velocity():
    x, z, kind = square_lattice(15, D0)
    c, nl, pl = _pairs(x, z, kind)
    kappa = hl_lattice_sum(RE_D0)
    u = 0.3 * x - 1.2 * z + 0.1
    w = 2.0 * x + 0.5 * z
    div = np.zeros_like(x)
    hs_divergence_pairs(nl.order, x, z, u, w, kind, pl.j, pl.w, pl.count, c.re, D0_DIM / kappa, div)
    inner = interior(x, z, 3 * D0)
    np.testing.assert_allclose(div[inner], 0.8, rtol=1e-9)
    # 1/n0 instead: 1.42 of the divergence
    hs_divergence_pairs(nl.order, x, z, u, w, kind, pl.j, pl.w, pl.count, c.re, 1.0 / c.n0, div)
    np.testing.assert_allclose(div[inner] / 0.8, kappa / (D0_DIM * c.n0), rtol=1e-9)
    assert kappa / (D0_DIM * c.n0) == pytest.approx(1.417, abs=1e-3)
    # the source: compression (div < 0) gives b > 0, i.e. a positive pressure
    b = np.zeros_like(x)
    hs_source(-div, np.full_like(div, c.n0), c.n0, 1e-3, 0.0, b)
    assert np.all(b[inner] > 0.0)


def test_ecs_vanishes_for_an_exact_state_and_adds_to_compression():
    n0 = 6.5
    b = np.zeros(3)
    div_star = np.array([-0.1, -0.1, 0.0])
    n_k = np.array([n0, 1.02 * n0, n0])
    div_k = np.array([0.0, -0.2, 0.0])
    ecs_source(div_star, np.full(3, n0), n_k, div_k, n0, 1e-3, 0.0, b)
    assert b[0] == pytest.approx(0.1 / 1e-3, rel=1e-12)  # HS alone where n^k = n0, div^k = 0
    assert b[1] > b[0]  # compressed at level k and still compressing: more pressure
    assert b[2] == 0.0


def _random_cloud(seed, n_side=15, jitter=0.2):
    rng = np.random.default_rng(seed)
    x, z, kind = square_lattice(n_side, D0)
    x = x + jitter * D0 * rng.uniform(-1, 1, x.shape)
    z = z + jitter * D0 * rng.uniform(-1, 1, z.shape)
    return x, z, kind, rng


@pytest.mark.parametrize("use_min", [False, True])
def test_cmps_pair_forces_cancel(use_min):
    x, z, kind, rng = _random_cloud(3)
    rho = np.where(rng.uniform(size=x.shape) < 0.5, 1000.0, 2650.0)
    p = rng.uniform(0.0, 3000.0, x.shape)
    c, nl, pl = _pairs(x, z, kind)
    p_hat = np.zeros_like(x)
    if use_min:
        neighbourhood_minimum(nl.order, x, z, p, kind, pl.j, pl.count, c.re, p_hat)
    ax, az = np.zeros_like(x), np.zeros_like(x)
    cmps_gradient_pairs(nl.order, x, z, p, p_hat, kind, rho, pl.j, pl.w, pl.count, D0_DIM, c.n0,
                        False, 0.5, 9.81, False, True, ax, az)
    scale = np.abs(rho * ax).sum()
    assert scale > 0.0
    assert abs(np.sum(rho * ax)) < 1e-12 * scale  # sum of m_i a_i (m = rho d0^2): momentum kept
    assert abs(np.sum(rho * az)) < 1e-12 * scale
    # the standard eq. (5) with p_min does not conserve it on the same cloud
    from mps.terms.pressure_gradient import pressure_gradient_pairs
    pressure_gradient_pairs(nl.order, x, z, p, kind, rho, pl.j, pl.w, pl.count, c.re, D0_DIM / c.n0, True, False,
                            ax, az)
    assert abs(np.sum(rho * ax)) > 1e-3 * np.abs(rho * ax).sum()


def test_cmps_linear_field_zero_reference_exact_neighbour_min_zero():
    x, z, kind = square_lattice(17, D0)
    c, nl, pl = _pairs(x, z, kind)
    gx, gz = 1500.0, -9810.0
    p = 2.0e4 + gx * x + gz * z
    rho = np.full_like(x, 1000.0)
    ax, az = np.zeros_like(x), np.zeros_like(x)
    inner = interior(x, z, 5 * D0)
    cmps_gradient_pairs(nl.order, x, z, p, np.zeros_like(x), kind, rho, pl.j, pl.w, pl.count, D0_DIM, c.n0,
                        False, 0.5, 9.81, False, True, ax, az)
    np.testing.assert_allclose(ax[inner], -gx / 1000.0, rtol=1e-9)
    np.testing.assert_allclose(az[inner], -gz / 1000.0, rtol=1e-9)
    p_hat = np.zeros_like(x)
    neighbourhood_minimum(nl.order, x, z, p, kind, pl.j, pl.count, c.re, p_hat)
    cmps_gradient_pairs(nl.order, x, z, p, p_hat, kind, rho, pl.j, pl.w, pl.count, D0_DIM, c.n0,
                        False, 0.5, 9.81, False, True, ax, az)
    assert np.abs(ax[inner]).max() < 1e-9 * abs(gx) / 1000.0 * 1e3
    assert np.abs(az[inner]).max() < 1e-9 * abs(gz) / 1000.0 * 1e3


def test_corrective_matrix_exact_on_linear_field_of_a_disordered_cloud():
    x, z, kind, _ = _random_cloud(7, n_side=17, jitter=0.25)
    c, nl, pl = _pairs(x, z, kind)
    gx, gz = 1500.0, -9810.0
    p = 2.0e4 + gx * x + gz * z
    rho = np.full_like(x, 1000.0)
    inner = interior(x, z, 4 * D0)
    # with p^ = 0 the bracket p_i + p_j = 2 p_i + (p_j - p_i); the 2 p_i part needs sum r w/r^2 = 0,
    # which a disordered cloud does not give; the corrected operator is exact for p_j - p_i only,
    # so take a field with p_i = 0 at... instead: compare with the linear reference via p - p_i
    ax, az = np.zeros_like(x), np.zeros_like(x)
    errs = {}
    for correct in (False, True):
        for i in np.nonzero(inner)[0][:40]:
            q = p - p[i]  # p_i = 0 at the evaluation point: the bracket is exactly p_j - p_i
            cmps_gradient_pairs(nl.order, x, z, q, np.zeros_like(x), kind, rho, pl.j, pl.w, pl.count, D0_DIM, c.n0,
                                correct, 0.5, 9.81, False, True, ax, az)
            errs.setdefault(correct, []).append(max(abs(ax[i] + gx / 1000.0), abs(az[i] + gz / 1000.0)))
    assert max(errs[True]) < 1e-9 * abs(gz)
    assert max(errs[False]) > 1e-3 * abs(gz) / 1000.0


def test_ds_pushes_an_approaching_pair_apart_and_conserves_momentum():
    x = np.array([0.0, 0.6 * D0])
    z = np.array([0.0, 0.0])
    u = np.array([0.1, -0.2])
    w = np.array([0.0, 0.05])
    kind = np.full(2, KIND_LIQUID, dtype=np.int8)
    rho = np.array([1000.0, 2650.0])
    nl = neighbour_list(x, z, 2.1 * D0)
    du, dw = np.zeros(2), np.zeros(2)
    dt, dist = 1e-3, 0.9 * D0
    dynamic_stabilization(nl.order, x, z, u, w, kind, rho, nl.nbr, nl.count, dist, dt, du, dw)
    assert np.sum(rho * du) == pytest.approx(0.0, abs=1e-12)
    assert np.sum(rho * dw) == pytest.approx(0.0, abs=1e-12)
    assert du[0] < 0.0 < du[1]  # apart along the line of centres
    # after DS the pair separates at (d_DS - r)/dt: it reaches d_DS in one step
    sep = (u[1] + du[1]) - (u[0] + du[0])
    assert sep == pytest.approx((dist - 0.6 * D0) / dt, rel=1e-12)
    # a pair already separating fast enough is left alone
    u2 = np.array([-3.0, 3.0])  # separating at 6 m/s > (d_DS - r)/dt = 3 m/s
    dynamic_stabilization(nl.order, x, z, u2, np.zeros(2), kind, rho, nl.nbr, nl.count, dist, dt, du, dw)
    assert np.all(du == 0.0) and np.all(dw == 0.0)


def test_ds_leaves_a_lattice_at_rest_untouched_and_walls_do_not_move():
    x, z, kind = square_lattice(9, D0)
    kind[:9] = KIND_WALL
    nl = neighbour_list(x, z, 2.1 * D0)
    u, w = np.zeros_like(x), np.zeros_like(x)
    du, dw = np.ones_like(x), np.ones_like(x)
    dynamic_stabilization(nl.order, x, z, u, w, kind, np.full_like(x, 1000.0), nl.nbr, nl.count, 0.9 * D0, 1e-3, du, dw)
    assert np.all(du == 0.0) and np.all(dw == 0.0)


@pytest.mark.parametrize("scheme, options, limited", [("paper", [], False), ("enhanced", [], False),
                                                      ("enhanced", ["scheme_options.gradient_form=cmps"], True)])
def test_pressure_step_limit_only_for_cmps_with_zero_reference(scheme, options, limited):
    from mps.run import setup
    from mps.scene import load_scene
    from mps.step import Stepper
    from tests.conftest import scene_path

    sim = setup(load_scene(scene_path("hydrostatic"), ["d0=0.02", f"scheme={scheme}"] + options))
    st = Stepper(sim.state, sim.params, sim.bounds.box)
    sim.state.p[:] = 0.0
    assert st.max_dt(sim.state) == float("inf")  # no pressure yet: no limit
    sim.state.p[0] = 1960.0
    if limited:
        c_p = sim.params.scheme.pressure_courant
        assert st.max_dt(sim.state) == pytest.approx(c_p * 0.02 / np.sqrt(1960.0 / 1000.0), rel=1e-12)
    else:
        assert st.max_dt(sim.state) == float("inf")
