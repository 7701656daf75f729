"""The fused mixture-viscosity + viscous-term kernel (the step's two-phase path) against the
two reference kernels it fuses, eqs. (7), (11)-(14): the same sums in the same order."""

from __future__ import annotations

import numpy as np

from mps import KIND_LIQUID, KIND_SOLID, KIND_WALL
from mps.terms.mixture import mixture_viscosity, mixture_viscous_acceleration
from mps.terms.viscosity import viscous_acceleration
from tests.conftest import neighbour_list, square_lattice

D0 = 0.01
RE = 3.1 * D0
NU = 1.0e-6


def test_fused_kernel_equals_mixture_viscosity_then_viscous_term():
    rng = np.random.default_rng(7)
    x, z, kind = square_lattice(16, D0)
    x = x + rng.uniform(-0.2, 0.2, x.shape) * D0  # disordered, as in a running flow
    z = z + rng.uniform(-0.2, 0.2, z.shape) * D0
    kind[z < 0.05] = KIND_SOLID  # a sediment layer under the water
    kind[x < 0.02] = KIND_WALL
    u, w = rng.normal(size=x.shape), rng.normal(size=x.shape)
    u[kind == KIND_WALL] = w[kind == KIND_WALL] = 0.0
    nl = neighbour_list(x, z, RE)
    lap_coef, ratio = 2.0 * 2 / (30.0 * 1e-4), 2.65
    nu_ref, au_ref, aw_ref = np.full(x.shape, NU), np.zeros(x.shape), np.zeros(x.shape)
    mixture_viscosity(nl.order, x, z, kind, nl.nbr, nl.count, RE, NU, ratio, nu_ref)
    viscous_acceleration(nl.order, x, z, u, w, kind, nl.nbr, nl.count, RE, lap_coef, nu_ref, au_ref, aw_ref)
    nu_new, au_new, aw_new = np.full(x.shape, NU), np.zeros(x.shape), np.zeros(x.shape)
    mixture_viscous_acceleration(nl.order, x, z, u, w, kind, nl.nbr, nl.count, RE, lap_coef, NU, ratio,
                                 nu_new, au_new, aw_new)
    fluid = kind <= KIND_SOLID
    assert np.array_equal(nu_ref[fluid], nu_new[fluid])
    assert np.array_equal(au_ref[fluid], au_new[fluid]) and np.array_equal(aw_ref[fluid], aw_new[fluid])
    # eq. (12) at its ends: deep in the sediment c = 1, high in the water c = 0
    deep, high = fluid & (kind == KIND_SOLID) & (z < 0.02) & (x > 0.06), fluid & (z > 0.1) & (x > 0.06)
    assert np.allclose(nu_new[deep], NU / np.sqrt(1.0 + ratio))
    assert np.allclose(nu_new[high], NU) and np.all(kind[high] == KIND_LIQUID)
