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
