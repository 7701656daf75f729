"""MPS operators on a full square lattice: Laplacian (eq. 7) exact on quadratic fields,
pressure gradient (eq. 5) exact on linear fields.

Why exact: on a lattice symmetric under x -> -x, z -> -z and x <-> z, for phi = |r|^2
sum_j (phi_j - phi_i) w_ij = sum_j |r_ij|^2 w_ij + 2 r_i . sum_j r_ij w_ij = lambda0 n0 (eq. 8),
so (2 D0 / (n0 lambda0)) * lambda0 n0 = 2 D0 = 4 (the Laplacian of x^2 + z^2) when lambda0 comes
from the same lattice; for phi = x^2 the x <-> z symmetry halves the sum: exactly 2. For a linear
p = G . r, sum_j (G . r_ij) r_ij w_ij / |r_ij|^2 = G n0 / D0, so -(D0/n0)(1/rho) sum = -G/rho,
and the p_min reference adds (p_i - p_min) sum_j r_ij w / r^2 = 0 by symmetry. Tolerances are
round-off (1e-9 relative).
"""

from __future__ import annotations

import numpy as np
import pytest

from mps.model import D0_DIM
from mps.terms.density import particle_number_density
from mps.terms.pressure_gradient import pressure_gradient_acceleration
from mps.terms.viscosity import viscous_acceleration
from mps.weight import lattice_constants
from tests.conftest import interior, neighbour_list, square_lattice

D0 = 0.01


def _laplacian(field_u, field_w, re_d0):
    x, z, kind = square_lattice(17, D0)
    c = lattice_constants(re_d0, D0)
    nl = neighbour_list(x, z, c.re)
    u, w = field_u(x, z), field_w(x, z)
    au, aw = np.zeros_like(x), np.zeros_like(x)
    lap_coef = 2.0 * D0_DIM / (c.lambda0 * c.n0)
    viscous_acceleration(nl.order, x, z, u, w, kind, nl.nbr, nl.count, c.re, lap_coef, np.ones_like(x), au, aw)
    inner = interior(x, z, np.ceil(re_d0) * D0)
    assert inner.sum() >= 25
    return au[inner], aw[inner], x[inner], z[inner], c, nl


@pytest.mark.parametrize("re_d0", [2.1, 3.1])
def test_laplacian_exact_on_r_squared(re_d0):
    # nu = 1: a = <lap u>. u = x^2 + z^2 (lap = 4), w = x^2 (lap = 2)
    au, aw, *_ = _laplacian(lambda x, z: x**2 + z**2, lambda x, z: x**2, re_d0)
    np.testing.assert_allclose(au, 4.0, rtol=1e-9)
    np.testing.assert_allclose(aw, 2.0, rtol=1e-9)


@pytest.mark.parametrize("re_d0", [2.1, 3.1])
def test_laplacian_of_linear_and_constant_fields_is_zero(re_d0):
    au, aw, *_ = _laplacian(lambda x, z: 3.0 * x - 2.0 * z + 1.0, lambda x, z: np.full_like(x, 5.0), re_d0)
    # |lap| of a linear field: round-off only; scale 2 D0/(n0 lambda0) * |phi| ~ 1e5 * 1e-15
    assert np.abs(au).max() < 1e-7
    assert np.abs(aw).max() < 1e-7


def test_laplacian_with_lambda_of_another_radius_is_not_exact():
    # Exactness needs lambda0 from the same lattice and radius: the check above can fail. With
    # lambda0 of r_e = 3.1 d0 in a 2.1 d0 sum, <lap |r|^2> misses 4 by more than 10%.
    x, z, kind = square_lattice(17, D0)
    c21, c31 = lattice_constants(2.1, D0), lattice_constants(3.1, D0)
    nl = neighbour_list(x, z, c21.re)
    u = x**2 + z**2
    au, aw = np.zeros_like(x), np.zeros_like(x)
    wrong = 2.0 * D0_DIM / (c31.lambda0 * c21.n0)
    viscous_acceleration(nl.order, x, z, u, u, kind, nl.nbr, nl.count, c21.re, wrong, np.ones_like(x), au, aw)
    inner = interior(x, z, 3 * D0)
    assert np.all(np.abs(au[inner] / 4.0 - 1.0) > 0.1)


def test_pnd_of_lattice_interior_equals_n0():
    x, z, kind = square_lattice(13, D0)
    c = lattice_constants(2.1, D0)
    nl = neighbour_list(x, z, c.re)
    n = np.zeros_like(x)
    particle_number_density(nl.order, x, z, kind, nl.nbr, nl.count, c.re, n)
    inner = interior(x, z, 3 * D0)
    np.testing.assert_allclose(n[inner], c.n0, rtol=1e-12)
    edge = ~interior(x, z, 0.5 * D0)
    assert np.all(n[edge] < 0.97 * c.n0)  # edge particles would be flagged free surface (eq. 15)


@pytest.mark.parametrize("use_min", [False, True])
@pytest.mark.parametrize("rho", [1000.0, 2650.0])
def test_pressure_gradient_exact_on_linear_field(use_min, rho):
    x, z, kind = square_lattice(15, D0)
    c = lattice_constants(2.1, D0)
    nl = neighbour_list(x, z, c.re)
    gx, gz = 1500.0, -9810.0  # grad p [Pa/m]
    p = 2.0e4 + gx * x + gz * z
    dens = np.full_like(x, rho)
    ax, az = np.zeros_like(x), np.zeros_like(x)
    pressure_gradient_acceleration(nl.order, x, z, p, kind, dens, nl.nbr, nl.count, c.re, D0_DIM / c.n0, use_min,
                                   False, ax, az)
    inner = interior(x, z, 3 * D0)
    # a = -grad p / rho (eq. 5): round-off tolerance
    np.testing.assert_allclose(ax[inner], -gx / rho, rtol=1e-9)
    np.testing.assert_allclose(az[inner], -gz / rho, rtol=1e-9)
    # the hydrostatic case: p = rho g (h - z) gives a = +g upward, which cancels gravity
    p = rho * 9.81 * (1.0 - z)
    pressure_gradient_acceleration(nl.order, x, z, p, kind, dens, nl.nbr, nl.count, c.re, D0_DIM / c.n0, use_min,
                                   False, ax, az)
    np.testing.assert_allclose(az[inner], 9.81, rtol=1e-9)
    assert np.abs(ax[inner]).max() < 1e-9
