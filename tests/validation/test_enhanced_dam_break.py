"""Dam break of Koshizuka & Oka (1996) with the ``enhanced`` scheme: the surge front converges in d0.

Z = x_front / L against T = t sqrt(2 g / L), L = 0.146 m (the protocol of
tests/validation/test_dam_break_martin_moyce_1952.py). Five starts per resolution, the lattice and
four jittered ones (every particle moved once by a seeded uniform offset of at most 0.1 d0,
scene key ``start``, seeds 1-4), at d0 = 4 mm and 2 mm. The front of one start is a few
particles at T >= 2, so the median of the five is compared.

Asserted: the medians at 2 mm and 4 mm within 0.05 in Z of each other at T = 0.5, 1.0, 1.5, 2.0
and 2.5; every run conserves its particles. What remains against Martin & Moyce (a lead of about
+0.3 in Z) is the experiment's gate-opening time, which the model does not have
(docs/model.md §9). About 10 s a run at 4 mm and 65 s at 2 mm on one thread. The measured values
are in docs/notes/enhanced_scheme.md §4.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import assert_conserved
from tests.validation.test_dam_break_martin_moyce_1952 import _front

T_CHECK = (0.5, 1.0, 1.5, 2.0, 2.5)
SEEDS = (0, 1, 2, 3, 4)  # 0: the lattice start
D0S = (0.004, 0.002)


def _front_at_checks(d0: float, seed: int) -> np.ndarray:
    overrides = ["scheme=enhanced"]
    if seed:
        overrides += ["start.jitter_d0=0.1", f"start.seed={seed}"]
    T, Z, sim = _front(d0, overrides)
    assert_conserved(sim.diagnostics, sim.counts)
    return np.interp(T_CHECK, T, Z)


@pytest.fixture(scope="module")
def medians():
    out = {}
    for d0 in D0S:
        fronts = np.array([_front_at_checks(d0, seed) for seed in SEEDS])
        out[d0] = np.median(fronts, axis=0)
        print(f"enhanced dam break, d0 = {d0}: median Z over the starts at T = {T_CHECK}: "
              + " / ".join(f"{z:.3f}" for z in out[d0]))
    return out


@pytest.mark.slow
def test_enhanced_dam_break_front_converges_between_4_and_2_mm(medians):
    change = medians[0.002] - medians[0.004]
    print("Z(2 mm) - Z(4 mm), medians of five starts: " + " / ".join(f"{dz:+.3f}" for dz in change))
    for T, dz in zip(T_CHECK, change, strict=True):
        assert abs(dz) <= 0.05, f"T = {T}: the 2 mm front is {dz:+.3f} in Z from the 4 mm front"
