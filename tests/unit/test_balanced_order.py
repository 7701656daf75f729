"""The order in which the kernels' parallel loops take the particles (mps.terms.balanced_order):
it shares the fluid evenly along the loop, and it changes no bit of a run."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from mps import KIND_DUMMY, KIND_LIQUID, KIND_SOLID, KIND_WALL
from mps.model import courant_dt
from mps.run import setup
from mps.scene import load_scene
from mps.step import Stepper
from mps.terms import ORDER_BLOCK, balanced_order
from tests.conftest import scene_path


def test_balanced_order_is_a_permutation_with_the_fluid_in_every_stretch():
    kind = np.concatenate([np.full(9000, KIND_LIQUID), np.full(1000, KIND_SOLID), np.full(900, KIND_WALL),
                           np.full(2600, KIND_DUMMY)]).astype(np.int8)
    order = balanced_order(kind)
    assert np.array_equal(np.sort(order), np.arange(len(kind)))
    share = np.mean(kind <= KIND_SOLID)
    for parts in (2, 3, 4, 8):  # the contiguous shares of that many threads
        for piece in np.array_split(order, parts):
            assert abs(np.mean(kind[piece] <= KIND_SOLID) - share) * len(piece) <= ORDER_BLOCK
    runs = np.flatnonzero(np.diff(order) != 1)  # blocks of consecutive indices stay together
    assert len(runs) < 2 * len(kind) / ORDER_BLOCK + 2
    assert len(balanced_order(np.zeros(0, dtype=np.int8))) == 0
    assert np.array_equal(balanced_order(np.full(5, KIND_WALL, dtype=np.int8)), np.arange(5))


@pytest.mark.parametrize("scheme", ["paper", "enhanced"])
def test_the_visiting_order_changes_no_bit_of_a_run(scheme):
    """The landslide at d0 = 0.03, 120 steps, with the kernels' visiting order replaced by a random
    permutation: every array of the state is the same bits as with the balanced order."""
    sim = setup(load_scene(scene_path("landslide"), ["d0=0.03", f"scheme={scheme}"]))
    s, prm = sim.state, sim.params
    s_other = copy.deepcopy(s)
    runs = []
    for state, order in ((s, None), (s_other, np.random.default_rng(3).permutation(s.n))):
        st = Stepper(state, prm, sim.bounds.box)
        if order is not None:
            st.visit = order.astype(np.int64)
        fluid = state.kind <= KIND_SOLID
        for _ in range(120):
            st.step(state, courant_dt(float(np.sqrt((state.u[fluid] ** 2 + state.w[fluid] ** 2).max())), prm))
        runs.append(state)
    assert runs[0].time > 0.0
    for name in ("x", "z", "u", "w", "p", "n_star", "is_surface"):
        assert np.array_equal(getattr(runs[0], name), getattr(runs[1], name)), name
