"""Particle number density, eq. (10): n_i = sum_{j != i} w(|r_ij|), r_e = re_pnd.

Summed over every neighbour (liquid, solid, wall and dummy): the dummy layers exist to
complete this sum next to walls. Dummies themselves need no PND (they get no pressure).
"""

import numpy as np
from numba import njit, prange

from mps import KIND_DUMMY
from mps.weight import weight


@njit(cache=True, parallel=True)
def particle_number_density(x, z, kind, nbr, count, re, n_out):
    for i in prange(x.shape[0]):
        if kind[i] == KIND_DUMMY:
            n_out[i] = 0.0
            continue
        s = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            s += weight(np.sqrt((x[j] - x[i]) ** 2 + (z[j] - z[i]) ** 2), re)
        n_out[i] = s
