"""Free-surface detection, eq. (15): particle i is on the surface if n*_i < beta n0.

Applied to every particle that can carry pressure (fluid and the wall layer touching fluid);
a surface particle gets the Dirichlet condition p = 0 in the PPE.
"""

from numba import njit, prange

from mps import KIND_DUMMY


@njit(cache=True, parallel=True)
def surface_by_pnd(n_star, kind, threshold, is_surface):
    for i in prange(n_star.shape[0]):
        is_surface[i] = kind[i] != KIND_DUMMY and n_star[i] < threshold


@njit(cache=True, parallel=True)
def surface_by_pnd_and_count(visit, x, z, n_star, kind, nbr, count, re, threshold, count_threshold, is_surface):
    """Two criteria: n*_i < beta n0 AND fewer than ``count_threshold`` neighbours within re.

    An interior particle whose PND dips in a disordered neighbourhood still has its full
    set of neighbours and is not flagged (cf. Tanaka & Masunaga 2010; Lee et al. 2011).
    ``count_threshold`` = 0.85 N0 with N0 the neighbour count of the lattice (12 for 2.1 d0).
    """
    re2 = re * re
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        flagged = kind[i] != KIND_DUMMY and n_star[i] < threshold
        if flagged:
            c = 0
            for k in range(count[i]):
                j = nbr[i, k]
                if (x[j] - x[i]) ** 2 + (z[j] - z[i]) ** 2 < re2:
                    c += 1
            flagged = c < count_threshold
        is_surface[i] = flagged
