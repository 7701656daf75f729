"""Pressure-gradient acceleration, eq. (5):

    a_i = -(D0 / n0) sum_{j != i} (1 / rho_ij) (p_j - p_i') r_ij / |r_ij|^2 w(|r_ij|)

over fluid and pressure-carrying wall neighbours within re_pnd (dummies carry no pressure).

``1/rho_ij`` (*config* ``scheme_options.gradient_density``):

* ``own`` (default): ``1/rho_i``, eq. (5) as printed ((1/rho_m) of the particle's phase).
  The force on particle i (mass rho_i d0^2) is then d0^2 (D0/n0) sum (p_j - p_i') ...,
  independent of the densities: the pair forces are equal and opposite up to p_i' - p_j';
* ``pairwise``: ``2/(rho_i + rho_j)``, the factor of the PPE Laplacian. With the p_min
  reference it biases a resting interface: the term ``(p_i - p_i') sum_j (1/rho_ij) r_ij w /
  |r_ij|^2`` no longer vanishes where the densities above and below differ (measured: top
  sediment row of a resting two-layer column at 1.22 of its hydrostatic pressure, against
  1.04 with ``own``; tests/validation/test_two_phase.py).

In one phase both are 1/rho: eq. (5) as printed.

``p_i'`` (docs/model.md §4.1, *config* ``scheme_options.gradient_reference``):

* ``neighbour_min`` (default): ``p_i' = min(p_i, min_j p_j)``, Koshizuka & Oka (1996) -
  every pair term is repulsive, which keeps the particle distribution stable;
* ``own``: ``p_i' = p_i``, eq. (5) as printed in the paper.

``pressure_gradient_pairs`` is the same loop over the PND pair list of
:func:`mps.terms.density.pnd_and_pairs` (weights kept from the PND pass, positions unchanged
since): same pairs, same order, same arithmetic, bit-identical results without a square root.
"""

import numpy as np
from numba import njit, prange

from mps import KIND_DUMMY, KIND_SOLID
from mps.weight import weight


@njit(cache=True, parallel=True)
def pressure_gradient_acceleration(visit, x, z, p, kind, rho, nbr, count, re, grad_coef, use_min, pairwise, ax, az):
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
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
                inv_rho = 2.0 / (rho[i] + rho[j]) if pairwise else 1.0 / rho[i]
                f = inv_rho * (p[j] - p_ref) * wij / r2
                sx += f * dx
                sz += f * dz
        ax[i] = -grad_coef * sx
        az[i] = -grad_coef * sz


@njit(cache=True, parallel=True)
def pressure_gradient_pairs(visit, x, z, p, kind, rho, pair_j, pair_w, pair_count, re, grad_coef, use_min, pairwise,
                            ax, az):
    """eq. (5) as ``pressure_gradient_acceleration``, over the PND pairs: ``pair_j[i, :pair_count[i]]``
    are the neighbours within re (r^2 < re^2 or w > 0) and ``pair_w`` their weights w_ij."""
    re2 = re * re
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        if kind[i] > KIND_SOLID:
            continue
        xi = x[i]
        zi = z[i]
        p_ref = p[i]
        if use_min:  # p_i' = min(p_i, min_j p_j) over non-dummy j with r_ij^2 < re^2
            for k in range(pair_count[i]):
                j = pair_j[i, k]
                if kind[j] != KIND_DUMMY and p[j] < p_ref:
                    dx = x[j] - xi
                    dz = z[j] - zi
                    if dx * dx + dz * dz < re2:
                        p_ref = p[j]
        sx = 0.0
        sz = 0.0
        for k in range(pair_count[i]):
            j = pair_j[i, k]
            wij = pair_w[i, k]
            if kind[j] == KIND_DUMMY or not wij > 0.0:
                continue
            dx = x[j] - xi
            dz = z[j] - zi
            r2 = dx * dx + dz * dz
            inv_rho = 2.0 / (rho[i] + rho[j]) if pairwise else 1.0 / rho[i]
            f = inv_rho * (p[j] - p_ref) * wij / r2  # eq. (5): (1/rho)(p_j - p_i') w_ij / r_ij^2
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

