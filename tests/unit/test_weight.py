"""Weight function (eq. 9) and lattice constants n0 (eq. 10), lambda0 (eq. 8)."""

from __future__ import annotations

import numpy as np
import pytest

from mps.weight import lattice_constants, weight


def _lattice_sums(re_d0: float):
    """Independent brute-force sum over a large square lattice (numpy, no shared code)."""
    k = np.arange(-10, 11)
    i, j = np.meshgrid(k, k, indexing="ij")
    r = np.hypot(i, j).ravel()
    r = r[(r > 0) & (r < re_d0)]
    w = re_d0 / r - 1.0
    return w.sum(), (w * r**2).sum() / w.sum(), len(r)


@pytest.mark.parametrize("re_d0", [2.1, 3.1])
@pytest.mark.parametrize("d0", [0.004, 0.01, 0.025])
def test_n0_lambda0_equal_an_independent_lattice_sum(re_d0, d0):
    n0, lam, _ = _lattice_sums(re_d0)
    c = lattice_constants(re_d0, d0)
    # n0 is dimensionless (w = re/r - 1 does not depend on d0); lambda0 scales with d0^2.
    # Same sums in a different order: agreement to round-off (1e-12 relative).
    assert c.n0 == pytest.approx(n0, rel=1e-12)
    assert c.lambda0 == pytest.approx(lam * d0**2, rel=1e-12)
    assert c.re == pytest.approx(re_d0 * d0, rel=1e-15)


def test_n0_lambda0_published_values_re_2_1():
    # Known values for r_e = 2.1 d0 on a square lattice (12 neighbours):
    # n0 = 6.5397, lambda0 / d0^2 = 1.3884 (4 decimals as published).
    c = lattice_constants(2.1, 1.0)
    assert c.n0 == pytest.approx(6.5397, abs=5e-5)
    assert c.lambda0 == pytest.approx(1.3884, abs=5e-5)
    assert _lattice_sums(2.1)[2] == 12


def test_n0_re_3_1_neighbour_count_and_value():
    # r_e = 3.1 d0 reaches 28 lattice neighbours (r = 1, sqrt2, 2, sqrt5, sqrt8, 3); independent sum.
    n0, lam, count = _lattice_sums(3.1)
    assert count == 28
    assert lattice_constants(3.1, 1.0).n0 == pytest.approx(n0, rel=1e-12)
    assert n0 > lattice_constants(2.1, 1.0).n0


def test_weight_function_eq9():
    re = 0.021
    for r in [0.001, 0.01, 0.02, 0.0209999]:
        assert weight(r, re) == pytest.approx(re / r - 1.0, rel=1e-14)
    assert weight(re, re) == 0.0  # compact support: zero at and beyond r_e
    assert weight(2 * re, re) == 0.0
    # coincident particles: huge but finite (clamped), never a division by zero
    w0 = weight(0.0, re)
    assert np.isfinite(w0) and w0 > 1e5
