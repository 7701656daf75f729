"""Long-wave celerity at twice the resolution: the scene of test_long_wave_celerity.py
(config/scenes/long_wave.yaml) at d0 = 0.005 m, h / d0 = 40; one run, start seed 1 (the first
seed, as in the ensemble); the same measurement rule (that module's docstring).

At the scene's d0 = 0.01 a single run's front scatters from 0.90 to 1.52 sqrt(g (h + a)) with the
start seed, so that test asserts the median of five. At d0 = 0.005 (the same dt_max = 1e-3 s;
the Courant limit of eq. 4 binds at 737 of seed 1's 2,668 steps) seeds 1-5 gave 0.997 / 1.013 /
0.979 / 0.987 / 0.992 (measured 2026-12-17, docs/long_wave_celerity_diagnosis.md), and with
the AMG refresh (session 11) 0.975 / 1.007 / 1.060 / 1.013 / 1.033 (median 1.013): the front
converges with resolution and the spread shrinks from 0.90-1.52 to 0.975-1.060, so one run
is held to the 5% band here (nine of the ten runs so far meet it; seed 1 gives 0.975).
The crest at the 2 m gauge stays low at this resolution too (19.4-21.2 mm against 24.1 mm in the
Boussinesq reference); that is documented there, not asserted.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import assert_conserved, simulate
from tests.validation.test_long_wave_celerity import H, _speeds

D0_FINE = 0.005
SEED = 1


@pytest.mark.slow
def test_long_wave_celerity_single_run_at_d0_5mm():
    """One run at d0 = 0.005: front speed / sqrt(g (h + a)) within 5% of 1, particles conserved."""
    sim = simulate("long_wave", [f"d0={D0_FINE}", f"start.seed={SEED}"])
    assert_conserved(sim.diagnostics, sim.counts)
    rec = sim.recorder
    front, crest, a = _speeds(np.asarray(rec.times), np.asarray(rec.eta) - H, *rec.x_abs)
    print(f"long wave, d0 = {D0_FINE}, start seed {SEED}: a = {a * 1e3:.1f} mm; front speed {front:.3f} "
          f"sqrt(g (h + a)), crest (hump centroid) {crest:.3f}; {sim.counts}")
    assert 0.005 < a < 0.05  # a long wave of the intended size was made
    assert front == pytest.approx(1.0, abs=0.05)
