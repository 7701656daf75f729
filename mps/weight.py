"""Weight function (eq. 9) and the lattice constants n0 and lambda (eqs. 8, 10).

``n0`` and ``lambda0`` are computed from the initial square lattice of spacing d0 (never
hard-coded): the sums of eq. 10 and eq. 8 over the lattice neighbours of an interior site.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

# distances below this fraction of r_e are clamped: coincident particles give a huge but
# finite weight, which the PND watch reports, instead of a division by zero
R_MIN_FRACTION = 1.0e-6
# a pair with r^2 >= re^2 (1 + R2_MARGIN) has w(r) = 0 for certain (sqrt is correctly rounded,
# so sqrt(r^2) >= re there): kernels may skip it before taking the square root. The margin is
# far above rounding, so pairs within rounding of re still go through weight() exactly.
R2_MARGIN = 1.0e-9


@njit(cache=True, inline="always")
def weight(r, re):
    """eq. (9): w(r) = re/r - 1 for r <= re, else 0."""
    if r >= re:
        return 0.0
    if r < R_MIN_FRACTION * re:
        r = R_MIN_FRACTION * re
    return re / r - 1.0


@dataclass(frozen=True)
class LatticeConstants:
    """n0 (eq. 10) and lambda0 (eq. 8) of an interior lattice site for radius re (in metres)."""

    re: float
    n0: float
    lambda0: float
    neighbours0: int  # count of lattice neighbours within re


def lattice_constants(re_d0: float, d0: float) -> LatticeConstants:
    """Sum eqs. (8) and (10) over the square lattice around one interior site."""
    re = re_d0 * d0
    k = math.ceil(re_d0) + 1
    n0 = 0.0
    lam_num = 0.0
    neighbours = 0
    for i in range(-k, k + 1):
        for j in range(-k, k + 1):
            if i == 0 and j == 0:
                continue
            r = math.hypot(i, j) * d0
            if r < re:
                wij = re / r - 1.0
                n0 += wij
                neighbours += 1
                lam_num += wij * r * r
    return LatticeConstants(re=re, n0=n0, lambda0=lam_num / n0, neighbours0=neighbours)
