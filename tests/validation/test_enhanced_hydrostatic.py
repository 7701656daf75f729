"""Still tank (config/scenes/hydrostatic.yaml) with the ``enhanced`` scheme over the time step.

Protocol of tests/validation/test_hydrostatic.py: d0 = 0.01, 2 s at rest, the mean pressure of
the lowest liquid row (liquid centred below d0) in the 51 snapshots of the last second (every
0.02 s) against rho g (h - d0/2); noise = std/mean of those 51 row means. The step is set by
alpha_dt: ``time.dt_max_s = 0.002`` as in the stability study (config/config.yaml, section
``stability``), so eq. (4) governs wherever v_max > alpha_dt d0 / 0.002.

Asserted: the mean within 2% at every alpha_dt in {0.025, 0.05, 0.1, 0.2}; the noise below 0.03
at every alpha_dt and at 0.025 at most 1.5 times the noise at 0.2 plus 0.01 (a bound on growth,
not a claim of none: measured 0.016 at 0.025 against 0.007 at 0.2, where ``paper`` goes from
0.17 at 0.1 to 0.34 at 0.025); at the scene's own step the noise at most half of the ``paper``
scheme's. Measured: means 1.009 / 1.008 / 1.008 / 1.008 and noise 0.016 / 0.007 / 0.007 /
0.007 for alpha_dt = 0.025 / 0.05 / 0.1 / 0.2; at the scene's step (dt_max = 1 ms) 1.005 with
noise 0.014 against ``paper``'s 1.012 with 0.109 (docs/notes/enhanced_scheme.md).
With ``time.steps_to_output: even`` (equal steps up to each output instead of the last one or
two cut) the growth from alpha_dt 0.2 to 0.025 falls from 2.4x to 1.3x (medians over seeds 1-3,
asserted below). No particle leaves the tank. About 1,000-1,100 steps of 1,000 particles per run.
"""

from __future__ import annotations

import numpy as np
import pytest

from mps import KIND_LIQUID
from tests.conftest import G, assert_conserved, simulate

DEPTH = 0.2
RHO = 1000.0
D0 = 0.01
ALPHAS = (0.025, 0.05, 0.1, 0.2)
TIMES = [0.0] + [round(1.0 + 0.02 * k, 2) for k in range(51)]


def _row_pressure(scheme: str, extra: list[str]):
    sim = simulate("hydrostatic", [f"d0={D0}", f"scheme={scheme}", f"output.snapshot_times_s={TIMES}"] + extra)
    snap_t = np.asarray(sim.snapshot_times)
    liquid = sim.state.kind == KIND_LIQUID
    z_snap, p_snap = np.asarray(sim.snapshots["z"]), np.asarray(sim.snapshots["p"])
    last = np.nonzero(snap_t >= 1.0 - 1e-9)[0]
    assert len(last) == 51
    p_row = np.array([p_snap[k][liquid & (z_snap[k] < D0)].mean() for k in last])
    ref = RHO * G * (DEPTH - 0.5 * D0)
    assert_conserved(sim.diagnostics, sim.counts)
    return p_row.mean() / ref, p_row.std() / p_row.mean(), len(sim.diagnostics["dt"])


@pytest.fixture(scope="module")
def by_alpha():
    out = {}
    for alpha in ALPHAS:
        out[alpha] = _row_pressure("enhanced", [f"time.alpha_dt={alpha}", "time.dt_max_s=0.002",
                                                "gauges.interval_s=0.02"])
        mean, noise, steps = out[alpha]
        print(f"enhanced still tank, alpha_dt = {alpha}: lowest row {mean:.3f} of rho g (h - d0/2), "
              f"noise {noise:.3f}, {steps} steps")
    return out


@pytest.mark.slow
@pytest.mark.parametrize("alpha", ALPHAS)
def test_enhanced_bottom_pressure_within_2_percent(by_alpha, alpha):
    mean, _, _ = by_alpha[alpha]
    assert mean == pytest.approx(1.0, abs=0.02)


@pytest.mark.slow
def test_enhanced_noise_does_not_grow_as_the_step_shrinks(by_alpha):
    noise = {a: v[1] for a, v in by_alpha.items()}
    assert max(noise.values()) < 0.03
    assert noise[0.025] <= 1.5 * noise[0.2] + 0.01
    assert noise[0.05] <= 1.5 * noise[0.2] + 0.01


@pytest.mark.slow
def test_enhanced_noise_at_most_half_of_paper_at_the_scene_step():
    mean_e, noise_e, _ = _row_pressure("enhanced", [])
    mean_p, noise_p, _ = _row_pressure("paper", [])
    print(f"scene step: enhanced {mean_e:.3f} (noise {noise_e:.3f}), paper {mean_p:.3f} (noise {noise_p:.3f})")
    assert noise_e <= 0.5 * noise_p


SEEDS = (1, 2, 3)


@pytest.fixture(scope="module")
def over_seeds():
    """(mean, noise) per (time.steps_to_output, alpha_dt, seed), the starts moved by at most
    1e-3 d0. At alpha_dt = 0.2 the step is dt_max = 2 ms throughout, which divides the output
    interval, so ``even`` takes the steps of ``halve`` bit for bit: one run serves both (run
    for seed 1 as well, and checked, in the test below)."""
    out = {}
    for seed in SEEDS:
        start = ["time.dt_max_s=0.002", "gauges.interval_s=0.02", "start.jitter_d0=0.001", f"start.seed={seed}"]
        runs = (("halve", 0.025), ("even", 0.025), ("halve", 0.2)) + ((("even", 0.2),) if seed == 1 else ())
        for mode, alpha in runs:
            mean, noise, steps = _row_pressure("enhanced", start + [f"time.alpha_dt={alpha}",
                                                                    f"time.steps_to_output={mode}"])
            out[mode, alpha, seed] = (mean, noise)
            print(f"enhanced still tank, seed {seed}, {mode}, alpha_dt = {alpha}: lowest row {mean:.3f}, "
                  f"noise {noise:.4f}, {steps} steps")
        out.setdefault(("even", 0.2, seed), out["halve", 0.2, seed])
    return out


@pytest.mark.slow
def test_even_takes_the_steps_of_halve_where_the_step_divides_the_output_interval(over_seeds):
    assert over_seeds["even", 0.2, 1] == over_seeds["halve", 0.2, 1]


@pytest.mark.slow
def test_even_steps_to_output_keep_the_noise_from_growing_as_the_step_shrinks(over_seeds):
    """With ``halve`` the last steps before every output are cut to 0.5-1 dt and the recorded
    pressure answers the cut (PND relaxation ~ 1/dt); ``even`` splits the time left equally.
    Measured medians over seeds 1-3: noise 0.0181 (``halve``) and 0.0099 (``even``) at
    alpha_dt = 0.025 against 0.0076 at 0.2; ``halve`` grows 2.4x, ``even`` 1.3x."""
    def median(mode, alpha):
        return float(np.median([over_seeds[mode, alpha, seed][1] for seed in SEEDS]))

    assert median("even", 0.025) <= 1.6 * median("even", 0.2)
    assert median("even", 0.025) <= 0.75 * median("halve", 0.025)
    for seed in SEEDS:
        assert over_seeds["even", 0.025, seed][0] == pytest.approx(1.0, abs=0.02)
