"""Momentum-conserving pressure gradient (CMPS) and its corrective matrix.

CMPS, Khayyer & Gotoh (2008), Coastal Eng. 55, 236-250 (the antisymmetric form of the
gradient of Koshizuka et al.):

    <grad p>_i = (D0 / n0) sum_{j != i} [(p_i + p_j) - (p^_i + p^_j)] r_ij / |r_ij|^2 w_ij,
    p^_i = min(p_i, min_j p_j)   (neighbours within r_e, as the ``neighbour_min`` reference),

a_i = -(1/rho_i) <grad p>_i. The bracket is symmetric in i and j and r_ij antisymmetric, so
the force on i from j, rho_i d0^2 a_i|_j, is minus the force on j from i: the pressure forces
of a pair cancel and linear momentum is conserved exactly (also with two densities, because the
force is d0^2 (D0/n0) [...] r_ij w / |r_ij|^2 whatever rho_i, rho_j are). On a symmetric
lattice the constant part of the bracket drops out, so the operator is exact on linear fields.

Corrective matrix, Khayyer & Gotoh (2011), J. Comput. Phys. 230, 3093-3118
(after Randles & Libersky 1996): D0 I is replaced by C_i = M_i^{-1} with

    M_i = (1/n0) sum_j w_ij r_ij (x) r_ij / |r_ij|^2,

which restores exactness on linear fields for a disordered neighbourhood. The sum in M_i runs
over the same (non-dummy) neighbours as the gradient. On the lattice M = I / D0, C = D0 I: the
uncorrected operator. Where M_i is near singular (free surface, splashes) C_i is not defined
well; there the uncorrected D0 I is used: when det(M_i) < ``min_det`` det(I/D0) (scheme option
``correction_min_det``). Where M_i is anisotropic, at a free surface, C_i amplifies the
(repulsive-only) gradient along the normal; measured, the landslide at d0 = 0.014 then threw a
sediment particle landward over the watch headroom at t = 0.74 s with min_det = 0.5.
With the correction the pair forces no longer cancel exactly (C_i != C_j).

The reference p^ (*config* ``scheme_options.cmps_reference``):

* ``neighbour_min``: p^ as printed. For a linear field p = G . r on a lattice the
  neighbourhood minimum is p^_j = p_j - c with the same c for every particle, so the bracket
  is the constant 2c and the sum vanishes by symmetry: the operator returns zero for a uniform
  gradient (tests/unit/test_enhanced_terms.py); measured, the still tank loses particles over
  the wall within 2 s;
* ``zero``: p^ = 0, the bracket is p_i + p_j, the symmetric form of SPH. The pair forces still
  cancel, the sum is exact on linear fields on the lattice (sum_j p_i r_ij w / r^2 = 0), and
  with p >= 0 (``negative_pressure: clamp``) every pair force is repulsive.

Walls carry pressure and take part as partners j (their p^ from their own neighbourhood).
Dummies carry no PPE pressure. With p^ = 0 a missing partner is not neutral: the bracket
p_i + p_j of the pairs below a particle next to the floor is part of what holds it up, so
skipping the dummy layers (as eq. 5 does) changes the balance at the floor (measured with the
CMPS gradient and the PND relaxation of mps.terms.higher_order: the still tank's lowest row at
1.034-1.038 of rho g h skipping them, 1.018 with the extrapolation below). With
``dummy_pressure`` a dummy partner j takes the hydrostatic extrapolation from particle i,

    p_j = max(0, p_i + rho_i g (z_i - z_j)),

(the wall condition dp/dn = rho g . n of a fluid at rest, as for wall particles of Adami, Hu &
Adams 2012, J. Comput. Phys. 231, 7057-7075, without the wall acceleration); its p^_j = 0.
Walls and dummies do not move, so momentum among the fluid particles is still exchanged in
equal and opposite pairs.
"""

from numba import njit, prange

from mps import KIND_DUMMY, KIND_SOLID


@njit(cache=True, parallel=True)
def neighbourhood_minimum(visit, x, z, p, kind, pair_j, pair_count, re, p_hat):
    """p^_i = min(p_i, min_j p_j) over non-dummy pairs with |r_ij|^2 < re^2 (every non-dummy i:
    fluid and pressure walls); dummies get p^ = 0 (never read)."""
    re2 = re * re
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        if kind[i] == KIND_DUMMY:
            p_hat[i] = 0.0
            continue
        m = p[i]
        for k in range(pair_count[i]):
            j = pair_j[i, k]
            if kind[j] != KIND_DUMMY and p[j] < m:
                if (x[j] - x[i]) ** 2 + (z[j] - z[i]) ** 2 < re2:
                    m = p[j]
        p_hat[i] = m


@njit(cache=True, inline="always")
def _inverse_2x2(mxx, mxz, mzz, min_det):
    """(cxx, cxz, czz, ok): the inverse of the symmetric [[mxx, mxz], [mxz, mzz]], ok = False
    when its determinant is below ``min_det``."""
    det = mxx * mzz - mxz * mxz
    if not det >= min_det:
        return 0.0, 0.0, 0.0, False
    return mzz / det, -mxz / det, mxx / det, True


@njit(cache=True, parallel=True)
def cmps_gradient_pairs(visit, x, z, p, p_hat, kind, rho, pair_j, pair_w, pair_count, dim, n0, correct,
                        min_det_fraction, gravity, dummy_pressure, symmetric, ax, az):
    """a_i = -(1/rho_i) <grad p>_i of CMPS (Khayyer & Gotoh 2008) over the PND pair
    list (``pair_w`` = w_ij, r_e = re_pnd), fluid particles only; with ``correct`` the
    corrective matrix C_i of Khayyer & Gotoh (2011) replaces D0 where det M_i is large enough.
    ``dummy_pressure``: dummies are partners with the hydrostatic extrapolation of p_i (|g| =
    ``gravity``, along -z); else they are skipped."""
    min_det = min_det_fraction / (dim * dim)
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        if kind[i] > KIND_SOLID:
            continue
        xi = x[i]
        zi = z[i]
        base = p[i] - p_hat[i] if symmetric else -p_hat[i]
        sx = 0.0
        sz = 0.0
        mxx = 0.0
        mxz = 0.0
        mzz = 0.0
        for k in range(pair_count[i]):
            j = pair_j[i, k]
            wij = pair_w[i, k]
            if not wij > 0.0:
                continue
            dx = x[j] - xi
            dz = z[j] - zi
            if kind[j] == KIND_DUMMY:
                if not (dummy_pressure and symmetric):
                    continue
                qj = max(0.0, p[i] - rho[i] * gravity * dz)
            elif symmetric:
                qj = p[j] - p_hat[j]
            else:
                qj = p[j]
            r2 = dx * dx + dz * dz
            f = (base + qj) * wij / r2
            sx += f * dx
            sz += f * dz
            if correct:
                g = wij / r2
                mxx += g * dx * dx
                mxz += g * dx * dz
                mzz += g * dz * dz
        inv = 1.0 / (rho[i] * n0)
        if correct:
            cxx, cxz, czz, ok = _inverse_2x2(mxx / n0, mxz / n0, mzz / n0, min_det)
            if ok:
                ax[i] = -inv * (cxx * sx + cxz * sz)
                az[i] = -inv * (cxz * sx + czz * sz)
                continue
        ax[i] = -inv * dim * sx
        az[i] = -inv * dim * sz
