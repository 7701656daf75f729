"""Particle number density, eq. (10): n_i = sum_{j != i} w(|r_ij|), r_e = re_pnd.

Summed over every neighbour (liquid, solid, wall and dummy): the dummy layers exist to
complete this sum next to walls. Dummies themselves need no PND (they get no pressure).

``pnd_and_pairs`` computes the same sum and, in the same pass, keeps the pairs within re_pnd
with their weights (a per-step "PND pair list"): the positions do not change between the PND
and the pressure gradient, so the free-surface count, the PPE assembly and eq. (5) reuse
these weights instead of filtering the full neighbour list (radius re_max + skin, ~35
entries against ~12 within 2.1 d0) and taking a square root per pair again. The sums visit
the same neighbours in the same order with the same weights: the results are bit-identical.
"""

import numpy as np
from numba import njit, prange

from mps import KIND_DUMMY
from mps.weight import R2_MARGIN, weight


@njit(cache=True, parallel=True)
def particle_number_density(visit, x, z, kind, nbr, count, re, n_out):
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        if kind[i] == KIND_DUMMY:
            n_out[i] = 0.0
            continue
        s = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            s += weight(np.sqrt((x[j] - x[i]) ** 2 + (z[j] - z[i]) ** 2), re)
        n_out[i] = s


@njit(cache=True, parallel=True)
def pnd_and_pairs(visit, x, z, kind, nbr, count, re, n_out, pair_j, pair_w, pair_count):
    """eq. (10) n_i = sum_j w(|r_ij|) as ``particle_number_density``, plus the pair list of
    particle i: ``pair_j[i, :pair_count[i]]`` the neighbours with w_ij > 0 or |r_ij|^2 < re^2
    (neighbour-list order), ``pair_w`` their weights w_ij (eq. 9). Dummies get n = 0 and no
    pairs. ``pair_count[i]`` counts every pair even past the columns of ``pair_j``/``pair_w``
    (those are not stored): a count above the width means the list overflowed and must be
    refilled wider (:class:`PairList` does). n is complete either way."""
    re2 = re * re
    r2_cut = re2 * (1.0 + R2_MARGIN)
    width = pair_j.shape[1]
    for q in prange(visit.shape[0]):  # the threads' shares: mps.terms.balanced_order
        i = visit[q]
        if kind[i] == KIND_DUMMY:
            n_out[i] = 0.0
            pair_count[i] = 0
            continue
        s = 0.0
        m = 0
        xi = x[i]
        zi = z[i]
        for k in range(count[i]):
            j = nbr[i, k]
            r2 = (x[j] - xi) ** 2 + (z[j] - zi) ** 2
            if r2 < r2_cut:  # beyond: w = 0 exactly, and s + 0.0 == s
                wij = weight(np.sqrt(r2), re)
                s += wij
                if wij > 0.0 or r2 < re2:
                    if m < width:
                        pair_j[i, m] = j
                        pair_w[i, m] = wij
                    m += 1
        n_out[i] = s
        pair_count[i] = m


PAIR_WIDTH = 24  # columns of a pair list at first: 12 pairs within 2.1 d0 on the lattice, 14-15
# at most in the dam break. The PPE assembly streams these rows; with the neighbour list's 48
# columns the arrays (576 bytes per particle) leave the cache at 70k particles: measured there,
# 1 thread, width 48 -> 24: split sizes 3.38 -> 0.87 ms, fill 7.09 -> 2.69 ms (at 18k: no change)


class PairList:
    """Buffers of :func:`pnd_and_pairs`. Refilled from scratch every step, after the
    explicit stage: nothing in them is carried from one step to the next. ``width`` columns
    at first; a fill that overflows them is repeated once with the neighbour list's width
    (pairs are a subset of the neighbours, so that one cannot overflow): the same values in
    the same order, so the results do not depend on the width."""

    def __init__(self, n: int, width: int = PAIR_WIDTH):
        self.j = np.empty((n, width), dtype=np.int32)
        self.w = np.empty((n, width))
        self.count = np.zeros(n, dtype=np.int32)
        self.widenings = 0  # fills that overflowed (diagnostics)

    def fill(self, visit, x, z, kind, nbr, count, re, n_out) -> None:
        """n_out = PND (eq. 10) and the pairs within re, from the neighbour list (nbr, count;
        ``visit``: :func:`mps.terms.balanced_order`)."""
        pnd_and_pairs(visit, x, z, kind, nbr, count, re, n_out, self.j, self.w, self.count)
        if self.count.max(initial=0) > self.j.shape[1]:
            self.widenings += 1
            self.j = np.empty(nbr.shape, dtype=np.int32)
            self.w = np.empty(nbr.shape)
            pnd_and_pairs(visit, x, z, kind, nbr, count, re, n_out, self.j, self.w, self.count)
