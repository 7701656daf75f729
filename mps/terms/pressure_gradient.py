"""Pressure-gradient acceleration, eq. (5), with the pairwise density of two phases:

    a_i = -(D0 / n0) sum_{j != i} (2 / (rho_i + rho_j)) (p_j - p_i') r_ij / |r_ij|^2 w(|r_ij|)

over fluid and pressure-carrying wall neighbours within re_pnd (dummies carry no pressure).
In one phase 2/(rho_i + rho_j) = 1/rho: eq. (5) as printed. The pairwise factor keeps the
force between two particles equal and opposite and matches the PPE operator of
:mod:`mps.pressure` (div((1/rho) grad p)).

``p_i'`` (SPEC section 1, *config* ``scheme_options.gradient_reference``):

* ``neighbour_min`` (default): ``p_i' = min(p_i, min_j p_j)``, Koshizuka & Oka (1996) -
  every pair term is repulsive, which keeps the particle distribution stable;
* ``own``: ``p_i' = p_i``, eq. (5) as printed in the paper.
"""

import numpy as np
from numba import njit, prange

from mps import KIND_DUMMY, KIND_SOLID
from mps.weight import weight


@njit(cache=True, parallel=True)
def pressure_gradient_acceleration(x, z, p, kind, rho, nbr, count, re, grad_coef, use_min, ax, az):
    for i in prange(x.shape[0]):
        if kind[i] > KIND_SOLID:
            continue
        p_ref = p[i]
        if use_min:
            for k in range(count[i]):
                j = nbr[i, k]
                if kind[j] != KIND_DUMMY and p[j] < p_ref:
                    dx = x[j] - x[i]
                    dz = z[j] - z[i]
                    if dx * dx + dz * dz < re * re:
                        p_ref = p[j]
        sx = 0.0
        sz = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            if kind[j] == KIND_DUMMY:
                continue
            dx = x[j] - x[i]
            dz = z[j] - z[i]
            r2 = dx * dx + dz * dz
            wij = weight(np.sqrt(r2), re)
            if wij > 0.0:
                f = 2.0 / (rho[i] + rho[j]) * (p[j] - p_ref) * wij / r2
                sx += f * dx
                sz += f * dz
        ax[i] = -grad_coef * sx
        az[i] = -grad_coef * sz


@njit(cache=True, parallel=True)
def pressure_correction(x, z, u, w, kind, ax, az, dt):
    """Implicit-stage correction: u = u* + dt a_p, r = r* + dt^2 a_p (fluid only)."""
    for i in prange(x.shape[0]):
        if kind[i] > KIND_SOLID:
            continue
        du = dt * ax[i]
        dw = dt * az[i]
        u[i] += du
        w[i] += dw
        x[i] += dt * du
        z[i] += dt * dw
