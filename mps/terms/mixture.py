"""Mixture viscosity of the two-fluid model, eqs. (12)-(14) (Gotoh & Fredsoe 1999):

    c_i = sum_j delta_sj w_ij / sum_j w_ij      over liquid and solid neighbours, r_e = re_lap,
    nu_mix,i = nu / sqrt(1 + (rho_s / rho_l) c_i),

delta_sj = 1 for a solid neighbour, 0 for a liquid one (eq. 14); walls are neither and stay
out of both sums (docs/model.md §3.4). A particle with no fluid neighbour takes its own phase.
Only called when the scene has solid particles.
"""

import numpy as np
from numba import njit, prange

from mps import KIND_SOLID
from mps.weight import R2_MARGIN, weight


@njit(cache=True, parallel=True)
def mixture_viscosity(visit, x, z, kind, nbr, count, re, nu, density_ratio, nu_out):
    r2_cut = re * re * (1.0 + R2_MARGIN)
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        if kind[i] > KIND_SOLID:
            continue
        solid = 0.0
        total = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            if kind[j] > KIND_SOLID:
                continue
            r2 = (x[j] - x[i]) ** 2 + (z[j] - z[i]) ** 2
            if not r2 < r2_cut:  # w = 0 for certain (mps.weight.R2_MARGIN): adds exact zeros
                continue
            wij = weight(np.sqrt(r2), re)
            total += wij
            if kind[j] == KIND_SOLID:
                solid += wij
        c = solid / total if total > 0.0 else (1.0 if kind[i] == KIND_SOLID else 0.0)
        nu_out[i] = nu / np.sqrt(1.0 + density_ratio * c)


@njit(cache=True, parallel=True)
def mixture_viscous_acceleration(visit, x, z, u, w, kind, nbr, count, re, lap_coef, nu, density_ratio, nu_out, au, aw):
    """``mixture_viscosity`` and :func:`mps.terms.viscosity.viscous_acceleration` in one pass
    over the neighbours (both use re_lap at the same positions, and eq. 11 at particle i needs
    only its own nu_mix,i). The step calls this one; the two separate kernels are its
    reference (tests/unit/test_mixture.py):

        c_i = sum_j delta_sj w_ij / sum_j w_ij  (eqs. 13-14, liquid and solid j),
        nu_i = nu / sqrt(1 + (rho_s / rho_l) c_i)  (eq. 12),
        a_i = nu_i (2 D0 / (n0 lambda)) sum_j (u_j - u_i) w_ij  (eqs. 7, 11, every j).

    Same sums in the same order as the two kernels: bit-identical nu_out, au, aw."""
    r2_cut = re * re * (1.0 + R2_MARGIN)
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        if kind[i] > KIND_SOLID:
            continue
        solid = 0.0
        total = 0.0
        su = 0.0
        sw = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            r2 = (x[j] - x[i]) ** 2 + (z[j] - z[i]) ** 2
            if not r2 < r2_cut:  # w = 0 for certain (mps.weight.R2_MARGIN): adds exact zeros
                continue
            wij = weight(np.sqrt(r2), re)
            if kind[j] <= KIND_SOLID:  # eq. (13): fluid neighbours only
                total += wij
                if kind[j] == KIND_SOLID:
                    solid += wij
            if wij > 0.0:  # eq. (7) over every neighbour (walls and dummies: u = 0)
                su += (u[j] - u[i]) * wij
                sw += (w[j] - w[i]) * wij
        c = solid / total if total > 0.0 else (1.0 if kind[i] == KIND_SOLID else 0.0)
        nu_i = nu / np.sqrt(1.0 + density_ratio * c)
        nu_out[i] = nu_i
        au[i] = nu_i * lap_coef * su
        aw[i] = nu_i * lap_coef * sw
