"""The per-step containment counts of :func:`mps.checks.fluid_watch`."""

from __future__ import annotations

import numpy as np
import pytest

from mps import KIND_DUMMY, KIND_EXCLUDED, KIND_LIQUID, KIND_SOLID, KIND_WALL
from mps.checks import fluid_watch
from tests.conftest import assert_conserved

D0 = 0.01


def _watch(x, z, kind):
    n = len(x)
    layer = np.zeros((10, 10), dtype=np.int8)
    layer[0, :] = 2  # a wall two layers deep along x in [0, d0)
    contained = np.full(4, -1, dtype=np.int64)
    leaving = np.full(n, -1, dtype=np.int64)
    out = fluid_watch(np.asarray(x, float), np.asarray(z, float), np.zeros(n), np.zeros(n),
                      np.asarray(kind, np.int8), np.ones(n), 1.0, 0.0, 0.1, 0.0, 0.1, 0.0, 0.0, D0, layer,
                      contained, leaving)
    return out, contained, leaving


def test_counts_by_kind_drop_for_escaped_and_leaked_particles():
    kind = [KIND_LIQUID, KIND_LIQUID, KIND_LIQUID, KIND_SOLID, KIND_SOLID, KIND_WALL, KIND_DUMMY, KIND_EXCLUDED]
    x = [0.05, 0.5, 0.005, 0.05, 0.06, 0.0, -0.01, 0.9]  # liquid 1 outside the box, liquid 2 in the wall
    z = [0.05, 0.05, 0.05, 0.02, 0.02, 0.0, 0.0, 0.05]  # the last one excluded before: counted nowhere
    (finite, _, outside, leaks, _), contained, leaving = _watch(x, z, kind)
    assert finite and outside == 1 and leaks == 1
    assert leaving[0] == 1  # the particle to exclude; a leak never is
    assert list(contained) == [1, 2, 1, 1]


def test_assert_conserved_fails_on_a_lost_particle():
    diag = {"dt": [1e-3] * 3, "count_liquid": [5, 5, 4], "count_solid": [0, 0, 0],
            "outside_tank": [0, 0, 1], "wall_leaks": [0, 0, 0]}
    with pytest.raises(AssertionError, match="liquid"):
        assert_conserved(diag, {"liquid": 5, "solid": 0})
    diag["count_liquid"][-1] = 5
    with pytest.raises(AssertionError, match="left the tank"):
        assert_conserved(diag, {"liquid": 5, "solid": 0})


def test_interior_surface_counts_flagged_fluid_with_a_full_neighbourhood():
    """A deep particle flagged free surface counts; a flagged particle of the top row (about
    half its neighbours) and a flagged wall particle do not; nothing flagged, nothing counted."""
    from mps.checks import interior_surface_count
    from mps.neighbors import NeighborList
    from mps.run import setup
    from mps.scene import load_scene
    from mps.schemes import SURFACE_COUNT_RATIO
    from mps.terms.density import PairList
    from tests.conftest import scene_path

    sim = setup(load_scene(scene_path("hydrostatic"), ["d0=0.02"]))
    s, prm = sim.state, sim.params
    nl = NeighborList(s.n, prm.re_max, skin=0.5 * prm.d0, box=sim.bounds.box, lattice=prm.d0)
    nl.ensure_valid(s.x, s.z)
    pairs = PairList(s.n)
    pairs.fill(nl.order, s.x, s.z, s.kind, nl.nbr, nl.count, prm.re_pnd, s.n_star)
    full = SURFACE_COUNT_RATIO * prm.neighbours0
    liquid = np.nonzero(s.kind == KIND_LIQUID)[0]
    flags = np.zeros(s.n, dtype=np.bool_)
    assert interior_surface_count(s.kind, flags, pairs.count, full) == 0
    centre = np.abs(s.x[liquid] - np.median(s.x[liquid])) + np.abs(s.z[liquid] - np.median(s.z[liquid]))
    deep = liquid[np.argmin(centre)]
    top = liquid[np.argmax(s.z[liquid])]
    wall = np.nonzero(s.kind == KIND_WALL)[0][0]
    flags[[deep, top, wall]] = True
    assert pairs.count[deep] == prm.neighbours0 and pairs.count[top] < full
    assert interior_surface_count(s.kind, flags, pairs.count, full) == 1
