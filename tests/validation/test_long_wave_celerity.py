"""Long-wave celerity (config/scenes/long_wave.yaml): speed of the leading long wave between two
gauges (x = 1 m and 2 m) against c = sqrt(g (h + a)), h = 0.2 m, a = measured crest height
(docs/model.md §9; docs/notes/long_wave.md).

The start and the level (config/scenes/long_wave.yaml): the fluid particles start off the lattice
(every one moved once by a seeded uniform +-0.1 d0, scene key start) and the gauges read the
level the particles' volume gives (gauges.rule: volume, mps.probes); on the lattice start with
the top-edge rule the front runs at 1.23 c (docs/notes/long_wave.md §3).

Resolution and ensemble: the test runs the scene at d0 = D0 = 0.005 m (h / d0 = 40; the scene's
own d0 is 0.01, the paper's), seeds SEEDS = 1-2 (the first two, not chosen by their results),
and asserts the mean front speed. One run's front time scatters with the surface noise of the
paper scheme: at the 2 m gauge the record rises early, through ~7-10 mm ahead of the crest, near
half crest height, so a run can read an early front. At d0 = 0.01 single runs scatter from 0.90
to 1.52 c and the median of seeds 1-9 (1.049) sits at the band's edge. At d0 = 0.005 the front
converges: over ten runs (seeds 1-5, each with two solvers that agree to rtol = 1e-8) the mean
is 1.006 c and the standard deviation 0.026, so the mean of two (standard error 0.018, as small
as the median of three's ~0.017 at two thirds of the cost) lies ~2.5 standard errors inside the
band; seeds 1-2 give 1.027 / 1.036 (mean 1.032). Every solve meets rtol = 1e-8, but the jittered
runs amplify tolerance-level differences, so a solver change draws new samples. The tank (3 m,
to t = 2.1 s) is long enough that its wall's reflection is back at the 2 m gauge only after the
leading hump has passed. The crests stay low (2 m gauge 19.4-21.2 mm at d0 = 0.005 against
24.1 mm in the Boussinesq reference); that is documented, not asserted (docs/notes/long_wave.md
§5).

Measurement rule (stated once): each gauge record eta(t) (every 0.01 s) is smoothed by a 0.09 s
running mean to remove the d0-scale jitter of surface particles.
The leading hump is the stretch from where the smoothed record first exceeds half of its overall
maximum until it next falls below that half; it must end a full smoothing window before the record
does (a hump cut by t_end biases every time taken from it). Its crest height a_i is the maximum of the smoothed
record over the hump; its front time is when the smoothed record first rises through a_i / 2
(linear interpolation between samples). Wave speed = (x2 - x1) / (t2 - t1) of the front times;
a = mean of the two crest heights. Tolerance 5%: the amplitude dispersion of an
a/h ~ 0.1 wave is itself ~5%, so a looser band would not tell sqrt(g h) from sqrt(g (h + a)).

Why the front and not the crest: the hump released by the column is not yet a solitary wave
between the gauges. The Boussinesq reference of the same release (tests/validation/boussinesq.py)
gives a front speed of 0.998 c but a crest (hump centroid) speed of 0.933 c - dispersion still
slows the crest - so a crest rule would fail a correct solver. The front (the steepest part of
the record, and the first to pass) is also the least sensitive to surface noise.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import G, assert_conserved, scene_path, simulate
from tests.validation.boussinesq import column_release

H = 0.2


def _smooth(eta, k=9):
    return np.convolve(eta, np.ones(k) / k, mode="same")


def _leading_hump(eta):
    """(smoothed record, first and last index of the leading hump) - see the module docstring."""
    s = _smooth(eta)
    half = 0.5 * s.max()
    lo = int(np.argmax(s > half))
    hi = lo
    while hi + 1 < len(s) and s[hi + 1] > half:
        hi += 1
    assert hi + 9 < len(s), "the leading hump is cut by t_end (or by the smoothing edge)"
    return s, lo, hi


def _front(t, eta):
    """(front time at half crest height, crest height a_i, hump centroid time) of one record."""
    s, lo, hi = _leading_hump(eta)
    a = float(s[lo:hi + 1].max())
    j = int(np.argmax(s > 0.5 * a))
    t_front = float(t[j - 1] + (0.5 * a - s[j - 1]) / (s[j] - s[j - 1]) * (t[j] - t[j - 1]))
    seg = slice(lo, hi + 1)
    return t_front, a, float(np.sum(t[seg] * s[seg]) / np.sum(s[seg]))


def _speeds(t, eta, x1, x2):
    """(front speed / c, crest-centroid speed / c, a) from the two records eta[:, 0:2]."""
    (tf1, a1, tc1), (tf2, a2, tc2) = (_front(t, eta[:, g]) for g in range(2))
    a = 0.5 * (a1 + a2)
    c = np.sqrt(G * (H + a))
    return (x2 - x1) / (tf2 - tf1) / c, (x2 - x1) / (tc2 - tc1) / c, a


def test_reference_obeys_the_front_rule_and_not_the_crest_rule():
    """The Boussinesq reference of the scene's release: front speed within 5% of c, crest speed
    not (so the front rule is the one the physics obeys at these gauges)."""
    from mps.scene import load_scene

    scene = load_scene(scene_path("long_wave"), [])
    column = scene["fluid"][0]["rectangle"]
    t, eta = column_release(column["z_m"][1] - H, column["x_m"][1], H, scene["layout"]["width_m"],
                            scene["t_end"], scene["gauges"]["x_m"])
    front, crest, a = _speeds(t, eta, *scene["gauges"]["x_m"])
    print(f"Boussinesq reference: a = {a * 1e3:.1f} mm, front {front:.3f} c, crest {crest:.3f} c")
    assert front == pytest.approx(1.0, abs=0.02)
    assert crest < 0.95


D0 = 0.005
SEEDS = (1, 2)


def _run_seed(seed: int) -> dict:
    """One run of the ensemble, reduced to what the tests read (the arrays, not the Simulation)."""
    sim = simulate("long_wave", [f"d0={D0}", f"start.seed={seed}"])
    rec = sim.recorder
    return {"times": np.asarray(rec.times), "eta": np.asarray(rec.eta), "x_abs": tuple(rec.x_abs),
            "diagnostics": {k: np.asarray(v) for k, v in sim.diagnostics.items()}, "counts": sim.counts}


@pytest.fixture(scope="module")
def long_waves():
    """The runs of SEEDS at d0 = D0, one after the other in this process (~3-3.5 min a run on
    one thread). A test process holds one core: ``make test`` runs one pytest worker per core,
    so a run started beside this one would take the other worker's core."""
    return [_run_seed(seed) for seed in SEEDS]


# one test per run: while the ensemble runs, more than two tests of this file are pending, so
# `make test`'s scheduler (pytest-xdist loadfile) queues no second file behind it on this worker
@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_long_wave_run_conserves_particles(long_waves, seed):
    """The run of this seed keeps every particle in the tank."""
    run = long_waves[SEEDS.index(seed)]
    assert_conserved(run["diagnostics"], run["counts"])


@pytest.mark.slow
def test_long_wave_celerity_sqrt_g_h_plus_a(long_waves):
    """Mean over the seeds (d0 = 0.005) of the front speed / sqrt(g (h + a)) within 5% of 1."""
    fronts, amplitudes = [], []
    for seed, run in zip(SEEDS, long_waves, strict=True):
        eta = run["eta"] - H  # recorded as the level of the surface, still water at z = H
        front, crest, a = _speeds(run["times"], eta, *run["x_abs"])
        print(f"long wave, d0 = {D0}, start seed {seed}: a = {a * 1e3:.1f} mm; "
              f"front speed {front:.3f} sqrt(g (h + a)), crest (hump centroid) {crest:.3f}")
        fronts.append(front)
        amplitudes.append(a)
    front, a = float(np.mean(fronts)), float(np.mean(amplitudes))
    print(f"mean of {len(SEEDS)}: a = {a * 1e3:.1f} mm, front {front:.3f} sqrt(g (h + a)) "
          f"(single runs {min(fronts):.3f}-{max(fronts):.3f})")
    assert 0.005 < a < 0.05  # a long wave of the intended size was made
    assert front == pytest.approx(1.0, abs=0.05)
