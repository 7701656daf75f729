"""Particle collision model of the standard MPS reference code (Koshizuka lab):

fluid particles i, j closer than ``alpha_c d0`` (alpha_c = 0.5) and approaching each other
exchange the impulse of an inelastic collision with restitution e (0.2):

    J = (1 + e) (m_i m_j / (m_i + m_j)) max(0, -(u_j - u_i) . r_ij / |r_ij|),
    u_i <- u_i - (J / m_i) r_ij / |r_ij|,   r_i <- r_i + dt (u_i_new - u_i_old),

with m = rho (the particle volume is d0^2 for both phases). Walls and dummies do not move
but take part as infinitely heavy partners (m_j -> inf: the factor tends to m_i). It keeps
pairs from clustering after the explicit stage, before the PND is evaluated.
"""

import numpy as np
from numba import njit, prange

from mps import KIND_SOLID

COLLISION_DISTANCE_D0 = 0.5  # alpha_c: pairs closer than this * d0 collide
RESTITUTION = 0.2  # coefficient of restitution e


@njit(cache=True, parallel=True)
def collision_impulse(visit, x, z, u, w, kind, rho, nbr, count, distance, restitution, du, dw):
    d2max = distance * distance
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        du[i] = 0.0
        dw[i] = 0.0
        if kind[i] > KIND_SOLID:
            continue
        for k in range(count[i]):
            j = nbr[i, k]
            dx = x[j] - x[i]
            dz = z[j] - z[i]
            d2 = dx * dx + dz * dz
            if d2 < d2max and d2 > 0.0:
                d = np.sqrt(d2)
                approach = -((u[j] - u[i]) * dx + (w[j] - w[i]) * dz) / d
                if approach > 0.0:
                    if kind[j] > KIND_SOLID:
                        reduced = rho[i]
                    else:
                        reduced = rho[i] * rho[j] / (rho[i] + rho[j])
                    impulse = (1.0 + restitution) * reduced * approach / rho[i]
                    du[i] -= impulse * dx / d
                    dw[i] -= impulse * dz / d


@njit(cache=True, parallel=True)
def apply_collision(x, z, u, w, kind, du, dw, dt):
    for i in prange(x.shape[0]):
        if kind[i] > KIND_SOLID:
            continue
        u[i] += du[i]
        w[i] += dw[i]
        x[i] += dt * du[i]
        z[i] += dt * dw[i]
