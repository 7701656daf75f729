"""Long wave (config/scenes/long_wave.yaml) with the ``enhanced`` scheme at the scene's own
d0 = 0.01 m, over fifteen starts (seeds 1-15), and one start at d0 = 0.005.

Protocol and measurement rule of tests/validation/test_long_wave_celerity.py (front time at half
the leading hump's crest height, 0.09 s running mean, front speed between the 1 m and 2 m gauges
against c = sqrt(g (h + a))). The crest of each gauge is the leading hump's height a_i against
the same statistic of the Boussinesq reference of the same release
(tests/validation/boussinesq.py).

The front at this d0 is chaotic at round-off level: a change of ``solver.rtol`` from 1e-8 to
0.8e-8 moves one start's front by 2-5%. A per-start bound would test those bits, not the scheme,
so the statistics of the fifteen starts are asserted: the median front within 5% of c and its
10-90% band within 10%; the median crest at 1 m and at 2 m within 10% of the reference's and
every start's within 20%. The ``paper`` scheme at this d0 scatters from 0.90 to 1.52 c over
seeds 1-9 (which is why its test runs d0 = 0.005) and fails the band. About 35 s a run on one
thread (2,100 steps of 6,150 liquid particles). The measured values are in
docs/notes/enhanced_scheme.md §3.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import assert_conserved, scene_path, simulate
from tests.validation.boussinesq import column_release
from tests.validation.test_long_wave_celerity import H, _front, _speeds

SEEDS = tuple(range(1, 16))


@pytest.fixture(scope="module")
def reference_crests():
    from mps.scene import load_scene

    scene = load_scene(scene_path("long_wave"), [])
    column = scene["fluid"][0]["rectangle"]
    t, eta = column_release(column["z_m"][1] - H, column["x_m"][1], H, scene["layout"]["width_m"],
                            scene["t_end"], scene["gauges"]["x_m"])
    return [_front(t, eta[:, g])[1] for g in range(2)]


def _start(reference_crests, seed, d0=0.01):
    """One start: [front speed / c, crest at 1 m / the reference's, crest at 2 m / the reference's]."""
    sim = simulate("long_wave", ["scheme=enhanced", f"d0={d0}", f"start.seed={seed}"])
    assert_conserved(sim.diagnostics, sim.counts)
    rec = sim.recorder
    t, eta = np.asarray(rec.times), np.asarray(rec.eta) - H
    front, _, a = _speeds(t, eta, *rec.x_abs)
    crests = [_front(t, eta[:, g])[1] / reference_crests[g] for g in range(2)]
    print(f"enhanced long wave, d0 = {d0}, seed {seed}: a = {a * 1e3:.1f} mm, front {front:.3f} "
          f"sqrt(g (h + a)), crests {crests[0]:.3f} / {crests[1]:.3f} of the Boussinesq reference")
    return [front, *crests]


@pytest.fixture(scope="module")
def starts(reference_crests):
    """Per seed: the front speed / c and the crest at each gauge / the reference's."""
    return np.array([_start(reference_crests, seed) for seed in SEEDS])


def _summary(values):
    low, high = np.quantile(values, [0.1, 0.9])
    return f"{np.median(values):.3f} [{low:.3f}, {high:.3f}]"


@pytest.mark.slow
def test_enhanced_long_wave_front_median_and_band(starts):
    front = starts[:, 0]
    print(f"front / sqrt(g (h + a)) over seeds 1-15: {_summary(front)} (median [10%, 90%])")
    assert np.median(front) == pytest.approx(1.0, abs=0.05)
    assert np.all(np.abs(np.quantile(front, [0.1, 0.9]) - 1.0) <= 0.10)


@pytest.mark.slow
@pytest.mark.parametrize("gauge", (0, 1))
def test_enhanced_long_wave_crests_against_boussinesq(starts, gauge):
    crest = starts[:, 1 + gauge]
    where = ("1 m", "2 m")[gauge]
    print(f"crest at {where} / Boussinesq over seeds 1-15: {_summary(crest)}, lowest {crest.min():.3f}")
    assert np.median(crest) == pytest.approx(1.0, abs=0.10)
    assert np.all(np.abs(crest - 1.0) <= 0.20), f"seeds {[SEEDS[k] for k in np.flatnonzero(np.abs(crest - 1) > 0.2)]}"


FINE_D0 = 0.005
FINE_SEED = 1


@pytest.mark.slow
def test_enhanced_long_wave_within_10_percent_at_half_the_spacing(reference_crests):
    """At d0 = 0.005 (h/d0 = 40) one start's crests at 1 m and 2 m within 10% of the Boussinesq
    reference and its front within 10% of c (~2.5 min on one thread). Over seeds 1-15 at this
    d0 the crests lie at 1.012-1.057 / 0.965-1.027 of the reference and the fronts at
    0.991-1.059 c (so a 5% bound on one start's front would test its bits: seed 11 is at 1.059),
    against 2 m crests down to 0.847 at d0 = 0.01; the ``paper`` scheme's 2 m crest at
    d0 = 0.005 is 0.871 / 0.828 of it (seeds 1 / 2), outside the band."""
    front, *crests = _start(reference_crests, FINE_SEED, FINE_D0)
    assert np.all(np.abs(np.array(crests) - 1.0) <= 0.10)
    assert front == pytest.approx(1.0, abs=0.10)
