"""Higher-order Laplacian (HL) of the PPE and higher-order source (HS) with error compensation (ECS).

HL, Khayyer & Gotoh (2010), Appl. Ocean Res. 32, 124-131: the Laplacian is the
divergence of the gradient of the kernel sum, which replaces w_ij by the Laplacian of the kernel,
for w = r_e/r - 1 in two dimensions

    lap w(r) = w'' + (D0 - 1) w'/r = (3 - D0) r_e / r^3 = r_e / r^3,
    <lap p>_i = c_HL sum_j (p_j - p_i) r_e / |r_ij|^3.

HS, Khayyer & Gotoh (2009), Coastal Eng. J. 51, 71-92: the source is the
time derivative of the PND, taken analytically instead of by (n* - n0)/dt,

    Dn_i/Dt = sum_j (dw/dr)(dr_ij/dt) = -sum_j r_e (r_ij . u_ij) / |r_ij|^3,
    <div u>_i = -(1/n0) Dn_i/Dt = c_HS sum_j r_e (r_ij . u_ij) / |r_ij|^3,

with r_ij = r_j - r_i, u_ij = u_j - u_i, and the PPE div((1/rho) grad p)_i = <div u*>_i / dt.

Normalisation. The papers write c_HL = c_HS = 1/n0. Summed over the square lattice at
r_e = 2.1 d0 that is 0.71 of the exact Laplacian of x^2 and 1.42 of the exact divergence of
(x, 0) (tests/unit/test_higher_order.py checks these numbers), so the pair would solve for
about twice the pressure the projection needs. Here both take the lattice normalisation the
standard Laplacian takes through lambda (eq. 8), with kappa = sum_lattice r_e / r:

    c_HL = 2 D0 / kappa  (exact on quadratic fields),   c_HS = D0 / kappa  (exact on linear fields),

so HL is consistent with HS and with the gradient (exact on linear fields) on the lattice.

ECS, Khayyer & Gotoh (2011), J. Comput. Phys. 230, 3093-3118: the PPE
source gets an error-compensating part built from the state at the start of the step (time
level k), with coefficients that vanish where the PND and its rate are exact:

    b_i = -<div u*>_i / dt + alpha_i (-<div u>^k_i) / dt + beta_i (n^k_i - n0) / (n0 dt^2),
    alpha_i = |n^k_i - n0| / n0,   beta_i = |dt <div u>^k_i|,

in the negated form A p = b of :mod:`mps.ppe.assembly` (b > 0 where the fluid is compressed).

PND restoring term (*config* ``scheme_options.hs_pnd_term``). HS and ECS drive the rate of the
PND to zero but restore the PND itself only through beta, which vanishes where the fluid is at
rest: measured, the still tank compresses to n/n0 = 1.056 in 2 s (surface 1.6 cm low, lowest
row 0.94 rho g h). ``relaxation`` adds the PND error as a divergence to be removed over a fixed
physical time tau (scheme option ``pnd_relaxation_time``, in units of sqrt(d0 / g)):

    b_i += (n*_i - n0) / (n0 dt tau),

the PND term of the mixed source of Tanaka & Masunaga (2010), gamma (n* - n0)/(n0 dt^2), with
gamma = dt / tau instead of a constant gamma: its pressure response then does not grow as the
time step shrinks.
"""

import math

import numpy as np
from numba import njit, prange

from mps import KIND_DUMMY
from mps.weight import R2_MARGIN, R_MIN_FRACTION, weight


def hl_lattice_sum(re_d0: float) -> float:
    """kappa = sum over the lattice neighbours within r_e of r_e / r (= sum r^2 (r_e / r^3),
    dimensionless)."""
    k = math.ceil(re_d0) + 1
    s = 0.0
    for i in range(-k, k + 1):
        for j in range(-k, k + 1):
            if i == 0 and j == 0:
                continue
            r = math.hypot(i, j)
            if r < re_d0:
                s += re_d0 / r
    return s


@njit(cache=True, inline="always")
def hl_weight(r, re):
    """r_e / r^3 for r < r_e, else 0 (the Laplacian of w = r_e/r - 1 in 2D)."""
    if r >= re:
        return 0.0
    if r < R_MIN_FRACTION * re:
        r = R_MIN_FRACTION * re
    return re / (r * r * r)


@njit(cache=True, parallel=True)
def hl_pair_weights(visit, x, z, pair_j, pair_w, pair_count, re, pair_f):
    """pair_f[i, k] = r_e / |r_ij|^3 for every PND pair with w_ij > 0 (0 otherwise): the
    weights of the HL Laplacian on the same pairs, for :meth:`mps.ppe.assembly.PPEAssembler.assemble_pairs`."""
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        for k in range(pair_count[i]):
            if pair_w[i, k] > 0.0:
                j = pair_j[i, k]
                pair_f[i, k] = hl_weight(np.sqrt((x[j] - x[i]) ** 2 + (z[j] - z[i]) ** 2), re)
            else:
                pair_f[i, k] = 0.0


@njit(cache=True, parallel=True)
def hs_divergence_pairs(visit, x, z, u, w, kind, pair_j, pair_w, pair_count, re, coef, out):
    """<div u>_i = c_HS sum_j r_e (r_ij . u_ij) / |r_ij|^3 over the PND pairs (all kinds of
    partner; walls and dummies have u = 0). Dummies get 0."""
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        if kind[i] == KIND_DUMMY:
            out[i] = 0.0
            continue
        s = 0.0
        for k in range(pair_count[i]):
            if not pair_w[i, k] > 0.0:
                continue
            j = pair_j[i, k]
            dx = x[j] - x[i]
            dz = z[j] - z[i]
            r = np.sqrt(dx * dx + dz * dz)
            s += ((u[j] - u[i]) * dx + (w[j] - w[i]) * dz) * hl_weight(r, re)
        out[i] = coef * s


@njit(cache=True, parallel=True)
def pnd_and_hs_divergence(visit, x, z, u, w, kind, nbr, count, re, coef, n_out, div_out):
    """n_i (eq. 10) and the HS <div u>_i at the same positions, from the neighbour list: the
    time-level-k quantities of ECS (before the explicit stage)."""
    r2_cut = re * re * (1.0 + R2_MARGIN)
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        if kind[i] == KIND_DUMMY:
            n_out[i] = 0.0
            div_out[i] = 0.0
            continue
        s = 0.0
        d = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            dx = x[j] - x[i]
            dz = z[j] - z[i]
            r2 = dx * dx + dz * dz
            if not r2 < r2_cut:
                continue
            r = np.sqrt(r2)
            wij = weight(r, re)
            if wij > 0.0:
                s += wij
                d += ((u[j] - u[i]) * dx + (w[j] - w[i]) * dz) * hl_weight(r, re)
        n_out[i] = s
        div_out[i] = coef * d


@njit(cache=True, parallel=True)
def hs_source(div_u, n_star, n0, dt, inv_tau, b):
    """HS: b_i = -<div u*>_i / dt (+ (n*_i - n0)/(n0 dt tau) with 1/tau = ``inv_tau`` > 0)."""
    for i in prange(div_u.shape[0]):
        b[i] = -div_u[i] / dt + inv_tau * (n_star[i] - n0) / (n0 * dt)


@njit(cache=True, inline="always")
def ecs_term(n_k, div_k, n0, dt):
    """The error-compensating part of b_i (Khayyer & Gotoh 2011)."""
    alpha = abs(n_k - n0) / n0
    beta = abs(dt * div_k)
    return -alpha * div_k / dt + beta * (n_k - n0) / (n0 * dt * dt)


@njit(cache=True, parallel=True)
def ecs_source(div_u, n_star, n_k, div_k, n0, dt, inv_tau, b):
    """HS + ECS: b_i = -<div u*>_i / dt + ECS_i (+ the PND relaxation as in ``hs_source``)."""
    for i in prange(div_u.shape[0]):
        b[i] = -div_u[i] / dt + ecs_term(n_k[i], div_k[i], n0, dt) + inv_tau * (n_star[i] - n0) / (n0 * dt)
