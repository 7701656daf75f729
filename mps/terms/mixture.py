"""Mixture viscosity of the two-fluid model, eqs. (12)-(14) (Gotoh & Fredsoe 1999):

    c_i = sum_j delta_sj w_ij / sum_j w_ij      over liquid and solid neighbours, r_e = re_lap,
    nu_mix,i = nu / sqrt(1 + (rho_s / rho_l) c_i),

delta_sj = 1 for a solid neighbour, 0 for a liquid one (eq. 14); walls are neither and stay
out of both sums (SPEC section 1). A particle with no fluid neighbour takes its own phase.
Only called when the scene has solid particles.
"""

import numpy as np
from numba import njit, prange

from mps import KIND_SOLID
from mps.weight import R2_MARGIN, weight


@njit(cache=True, parallel=True)
def mixture_viscosity(x, z, kind, nbr, count, re, nu, density_ratio, nu_out):
    r2_cut = re * re * (1.0 + R2_MARGIN)
    for i in prange(x.shape[0]):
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
