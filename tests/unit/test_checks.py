"""The per-step containment counts of :func:`mps.checks.fluid_watch` (issue #6)."""

from __future__ import annotations

import numpy as np
import pytest

from mps import KIND_DUMMY, KIND_LIQUID, KIND_SOLID, KIND_WALL
from mps.checks import fluid_watch
from tests.conftest import assert_conserved

D0 = 0.01


def _watch(x, z, kind):
    n = len(x)
    layer = np.zeros((10, 10), dtype=np.int8)
    layer[0, :] = 2  # a wall two layers deep along x in [0, d0)
    contained = np.full(4, -1, dtype=np.int64)
    out = fluid_watch(np.asarray(x, float), np.asarray(z, float), np.zeros(n), np.zeros(n),
                      np.asarray(kind, np.int8), np.ones(n), 1.0, 0.0, 0.1, 0.0, 0.1, 0.0, 0.0, D0, layer,
                      contained)
    return out, contained


def test_counts_by_kind_drop_for_escaped_and_leaked_particles():
    kind = [KIND_LIQUID, KIND_LIQUID, KIND_LIQUID, KIND_SOLID, KIND_SOLID, KIND_WALL, KIND_DUMMY]
    x = [0.05, 0.5, 0.005, 0.05, 0.06, 0.0, -0.01]  # liquid 2 outside the box, liquid 3 in the wall
    z = [0.05, 0.05, 0.05, 0.02, 0.02, 0.0, 0.0]
    (finite, _, outside, leaks, _), contained = _watch(x, z, kind)
    assert finite and outside == 1 and leaks == 1
    assert list(contained) == [1, 2, 1, 1]


def test_assert_conserved_fails_on_a_lost_particle():
    diag = {"dt": [1e-3] * 3, "count_liquid": [5, 5, 4], "count_solid": [0, 0, 0],
            "outside_tank": [0, 0, 1], "wall_leaks": [0, 0, 0]}
    with pytest.raises(AssertionError, match="liquid"):
        assert_conserved(diag, {"liquid": 5, "solid": 0})
    diag["count_liquid"][-1] = 5
    with pytest.raises(AssertionError, match="left the tank"):
        assert_conserved(diag, {"liquid": 5, "solid": 0})
