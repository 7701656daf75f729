"""Dam break of Koshizuka & Oka (1996) against Martin & Moyce (1952), n^2 = 2 (H = 2L).

Z = x_front / L against T = t sqrt(2 g / L), L = 0.146 m, reference/martin_moyce_1952_n2.csv.

Band (docs/model.md §9): standard MPS codes run AHEAD of the experiment by
dZ = +0.16..+0.35 for T = 1..3 at any resolution (no wall friction, no gate-opening time in the
model; Koshizuka & Oka's own figure shows the same lead). We assert -0.10 <= dZ <= +0.45 at
T = 1.0..2.5: the documented lead plus ~0.1 margin for the 0.02 scatter of the digitised data and
for coarse CI resolution, and not behind the experiment by more than 0.1. At T = 0.5 the front
has barely moved: |dZ| <= 0.1. Measured (paper scheme):
d0 = 0.008: dZ = +0.01, +0.23, +0.28, +0.28, +0.32 at T = 0.5, 1.0, 1.5, 2.0, 2.5;
d0 = 0.006: dZ = +0.02, +0.23, +0.28, +0.28, +0.30.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tests.conftest import REFERENCE, G, assert_conserved, simulate

L = 0.146
T_CHECK = [1.0, 1.5, 2.0, 2.5]


def _reference():
    ref = pd.read_csv(REFERENCE / "martin_moyce_1952_n2.csv", comment="#")
    return ref["T"].to_numpy(), ref["Z"].to_numpy()


def _front(d0, overrides=()):
    """The surge front Z(T) of the dam break at d0 (scene overrides appended), and the run."""
    t_end = 2.8 / np.sqrt(2 * G / L)  # T up to 2.8
    sim = simulate("dam_break", [f"d0={d0}", f"t_end={t_end:.4f}", "output.snapshot_times_s=[]", *overrides])
    rec = sim.recorder
    T = np.asarray(rec.times) * np.sqrt(2 * G / L)
    Z = np.asarray(rec.front) / L
    assert np.all(np.isfinite(Z))
    return T, Z, sim


@pytest.fixture(scope="module")
def fronts():
    return {d0: _front(d0) for d0 in (0.008, 0.006)}


@pytest.mark.slow
@pytest.mark.parametrize("d0", [0.008, 0.006])
def test_dam_break_surge_front_martin_moyce_1952(fronts, d0):
    T, Z, sim = fronts[d0]
    T_ref, Z_ref = _reference()
    assert Z[0] == pytest.approx(1.0, abs=0.5 * d0 / L + 1e-9)  # front at the column face at t = 0
    assert np.all(np.diff(Z) >= -0.5 * d0 / L)  # the front never runs back (by more than d0/2)
    dz = {Tq: float(np.interp(Tq, T, Z) - np.interp(Tq, T_ref, Z_ref)) for Tq in [0.5] + T_CHECK}
    print(f"dam break d0 = {d0}: " + ", ".join(f"T={k}: dZ={v:+.3f}" for k, v in dz.items()))
    assert abs(dz[0.5]) <= 0.10
    for Tq in T_CHECK:
        assert -0.10 <= dz[Tq] <= 0.45, f"T = {Tq}: dZ = {dz[Tq]:+.3f} outside [-0.10, +0.45]"
    assert_conserved(sim.diagnostics, sim.counts)


@pytest.mark.slow
def test_dam_break_front_converges_with_resolution(fronts):
    """Z(T) at d0 = 0.008 and 0.006 agree within 0.05 (about 1.5 d0 / L) at T = 1..2.5."""
    (T1, Z1, _), (T2, Z2, _) = fronts[0.008], fronts[0.006]
    for Tq in T_CHECK:
        assert abs(np.interp(Tq, T1, Z1) - np.interp(Tq, T2, Z2)) <= 0.05
