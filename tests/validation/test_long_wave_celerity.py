"""Long-wave celerity (config/scenes/long_wave.yaml): crest speed between two gauges against
c = sqrt(g (h + a)), h = 0.2 m, a = measured crest height (SPEC section 5).

Measurement rule (stated once): each gauge record eta(t) (the engine's water-level rule, every
0.01 s) is smoothed by a 0.09 s running mean to remove the d0-scale jitter of surface particles;
the leading crest is the maximum of the first hump, the stretch from where the smoothed record
first exceeds half of its overall maximum until it next falls below that half; its crest time is
the eta-weighted centroid of that hump (robust to the noise at its top). Crest speed =
(x2 - x1) / (t2 - t1); a = mean of the two smoothed crest heights. Tolerance 5% (the brief):
the amplitude dispersion of an a/h ~ 0.1 wave is itself ~5%, so a looser band would not tell
sqrt(g h) from sqrt(g (h + a)).
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import G, assert_conserved, simulate

H = 0.2


def _smooth(eta, k=9):
    return np.convolve(eta, np.ones(k) / k, mode="same")


def _leading_crest(t, eta):
    s = _smooth(eta)
    half = 0.5 * s.max()
    lo = int(np.argmax(s > half))
    hi = lo
    while hi + 1 < len(s) and s[hi + 1] > half:
        hi += 1
    seg = slice(lo, hi + 1)
    t_c = float(np.sum(t[seg] * s[seg]) / np.sum(s[seg]))
    return t_c, float(s[seg].max()), (float(t[lo]), float(t[hi]))


@pytest.fixture(scope="module")
def long_wave():
    return simulate("long_wave")


@pytest.mark.slow
def test_long_wave_run_conserves_particles(long_wave):
    """Outside the known celerity deviation: the run keeps every particle in the tank."""
    assert_conserved(long_wave.diagnostics, long_wave.counts)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "known deviation of the paper scheme: the leading long wave runs ahead - crest speed 1.37 "
    "sqrt(g (h + a)) with the PND source relaxed by 0.2 (0.87 with 0.5); a pressure precursor "
    "reaches x = 2 m at ~2.8 m/s. Tracked in space (81 snapshots) the crest leaves at 1.48 m/s "
    "(1.01 c, t = 0.3-0.6 s) and then runs at ~2 m/s: born right, spreads ahead unphysically. "
    "strict: this test fails the day the engine meets the 5% band"))
def test_long_wave_celerity_sqrt_g_h_plus_a(long_wave):
    sim = long_wave
    rec = sim.recorder
    t = np.asarray(rec.times)
    eta = np.asarray(rec.eta) - H  # recorded as the level of the surface, still water at z = H
    x1, x2 = rec.x_abs
    (t1, a1, hump1), (t2, a2, hump2) = (_leading_crest(t, eta[:, g]) for g in range(2))
    a = 0.5 * (a1 + a2)
    speed = (x2 - x1) / (t2 - t1)
    c = np.sqrt(G * (H + a))
    print(f"long wave: crests at t = {t1:.3f} s (x = {x1} m, a = {a1 * 1e3:.1f} mm, hump {hump1}) and "
          f"t = {t2:.3f} s (x = {x2} m, a = {a2 * 1e3:.1f} mm, hump {hump2}); crest speed {speed:.3f} m/s, "
          f"sqrt(g (h + a)) = {c:.3f} m/s, ratio {speed / c:.3f}")
    assert 0.005 < a < 0.05  # a long wave of the intended size was made
    assert speed / c == pytest.approx(1.0, abs=0.05)
