"""Viscous acceleration, eqs. (7) and (11): nu_i <lap u>_i with the MPS Laplacian

    <lap u>_i = (2 D0 / (n0 lambda)) sum_{j != i} (u_j - u_i) w(|r_ij|),   r_e = re_lap,

summed over every neighbour: fluid of both phases (eq. 11: lap u_l + lap u_s together) and
walls/dummies, whose velocity is zero (approximate no-slip, docs/model.md §3.4). ``nu`` is per
particle: the liquid viscosity in a one-phase scene, the mixture viscosity of eq. (12) where
there is a solid phase (:mod:`mps.terms.mixture`). Koshizuka & Oka (1996).

Pairs with |r_ij|^2 clearly beyond re^2 have w = 0 and are skipped before the square root
(same sums, bit for bit: they added exact zeros).
"""

import numpy as np
from numba import njit, prange

from mps import KIND_SOLID
from mps.weight import R2_MARGIN, weight


@njit(cache=True, parallel=True)
def viscous_acceleration(visit, x, z, u, w, kind, nbr, count, re, lap_coef, nu, au, aw):
    r2_cut = re * re * (1.0 + R2_MARGIN)
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        if kind[i] > KIND_SOLID:
            continue
        su = 0.0
        sw = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            r2 = (x[j] - x[i]) ** 2 + (z[j] - z[i]) ** 2
            if not r2 < r2_cut:  # w(r) = 0 for certain
                continue
            wij = weight(np.sqrt(r2), re)
            if wij > 0.0:
                su += (u[j] - u[i]) * wij
                sw += (w[j] - w[i]) * wij
        au[i] = nu[i] * lap_coef * su
        aw[i] = nu[i] * lap_coef * sw
