"""Dynamic stabilization (DS) of the particle distribution, after Tsuruta, Khayyer & Gotoh
(2013), Comput. Fluids 92, 158-172.

DS replaces the collision model: a pair of fluid particles closer than the DS distance d_DS
whose relative motion would keep it closer than d_DS over the next step exchanges a
momentum-conserving impulse (reduced mass m_i m_j / (m_i + m_j)) just large enough that the
pair separates to d_DS in one step:

    e_ij = r_ij / |r_ij|,   v_ij = (u_j - u_i) . e_ij  (separation rate),
    dv_ij = max(0, (d_DS - |r_ij|) / dt - v_ij)           for |r_ij| < d_DS,
    du_i = -(m_j / (m_i + m_j)) dv_ij e_ij,   du_j = +(m_i / (m_i + m_j)) dv_ij e_ij,

(m = rho: the particle volume is d0^2 in both phases), and r_i <- r_i + dt du_i. A wall or
dummy partner is infinitely heavy (du_i = -dv_ij e_ij). The closed form above is written from
the conditions the DS paper states (act only on pairs closer than d_DS, only as much as keeps
them from approaching closer, conserve momentum) and was not checked against its equations.

Unlike the collision model (alpha_c = 0.5 d0, restitution 0.2, approaching pairs only), DS
acts up to ``ds_distance`` d0 (scheme option) and also pushes apart a close pair at rest: on a
lattice at rest no pair is closer than d0 >= d_DS and nothing happens. The contributions of all
pairs are summed from the same velocities (Jacobi), so the result does not depend on the order
of the pairs and the pair impulses cancel exactly.
"""

import numpy as np
from numba import njit, prange

from mps import KIND_SOLID


@njit(cache=True, inline="always")
def ds_velocity_jump(dx, dz, du, dw, distance, dt):
    """dv_ij >= 0 of the pair with r_ij = (dx, dz), u_j - u_i = (du, dw), and |r_ij| (0, r if
    the pair needs nothing)."""
    r2 = dx * dx + dz * dz
    if not (r2 < distance * distance and r2 > 0.0):
        return 0.0, 0.0
    r = np.sqrt(r2)
    separation = (du * dx + dw * dz) / r
    jump = (distance - r) / dt - separation
    if jump > 0.0:
        return jump, r
    return 0.0, r


@njit(cache=True, parallel=True)
def dynamic_stabilization(visit, x, z, u, w, kind, rho, nbr, count, distance, dt, du_out, dw_out):
    """du_out, dw_out = sum over pairs of the DS velocity changes of fluid particle i (0 for
    walls and dummies); apply with :func:`mps.terms.collision.apply_collision`."""
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        du_out[i] = 0.0
        dw_out[i] = 0.0
        if kind[i] > KIND_SOLID:
            continue
        for k in range(count[i]):
            j = nbr[i, k]
            dx = x[j] - x[i]
            dz = z[j] - z[i]
            jump, r = ds_velocity_jump(dx, dz, u[j] - u[i], w[j] - w[i], distance, dt)
            if jump > 0.0:
                share = 1.0 if kind[j] > KIND_SOLID else rho[j] / (rho[i] + rho[j])
                du_out[i] -= share * jump * dx / r
                dw_out[i] -= share * jump * dz / r
