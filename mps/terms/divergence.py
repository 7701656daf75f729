"""Velocity divergence (MPS divergence operator, Koshizuka & Oka 1996):

    <div u>_i = (D0 / n0) sum_{j != i} (u_j - u_i) . r_ij / |r_ij|^2 w(|r_ij|),   r_e = re_pnd,

over every neighbour (walls and dummies have u = 0). Used by the mixed source term of
Tanaka & Masunaga (2010) in the ``stabilized`` scheme; the ``paper`` scheme never calls it.
"""

import numpy as np
from numba import njit, prange

from mps import KIND_DUMMY
from mps.weight import weight


@njit(cache=True, parallel=True)
def velocity_divergence(visit, x, z, u, w, kind, nbr, count, re, div_coef, out):
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        if kind[i] == KIND_DUMMY:
            out[i] = 0.0
            continue
        s = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            dx = x[j] - x[i]
            dz = z[j] - z[i]
            r2 = dx * dx + dz * dz
            wij = weight(np.sqrt(r2), re)
            if wij > 0.0:
                s += ((u[j] - u[i]) * dx + (w[j] - w[i]) * dz) * wij / r2
        out[i] = div_coef * s
