"""Two-phase validation: the solid-liquid model and the landslide scene (docs/model.md §2-5).

* two-layer hydrostatic: sediment under water at rest, each layer's rho g dz;
* consistency: with rho_s = rho_l the two-phase code is the one-phase dam break at the mixture
  viscosity, bit for bit;
* the landslide scene at a CI resolution runs to t = 3 s with no watch tripped.
"""

from __future__ import annotations

import numpy as np
import pytest

from mps import KIND_LIQUID, KIND_SOLID
from mps.run import run_to_store
from mps.scene import load_scene
from mps.store import open_group, root_attrs
from tests.conftest import assert_conserved

G = 9.81


def _run(tmp_path, scene_file, name, overrides):
    out = tmp_path / f"{name}.zarr"
    run_to_store(load_scene(scene_file, overrides), out, log=None)
    return out


@pytest.mark.slow
def test_two_layer_hydrostatic_layered_rho_g_dz(tmp_path):
    """Sediment (2650 kg/m^3) 0.1 m thick under 0.1 m of water, 2 s at rest, d0 = 0.01 m.

    Pressure of the top sediment row (just below the interface) and of the bottom sediment
    row, averaged over the last second, within 5% of the layered sums rho_l g h_l +
    rho_s g (0.1 - z). Sampled every 0.002 s (501 snapshots, ~every second step): the
    pressure noise (std/mean 0.15-0.18 for the top row) decorrelates within a few steps, so
    dense sampling is what makes the mean a stable number. Sampled every 0.02 s the top-row
    mean scattered over 1.033-1.063 across runs differing only at solver-tolerance level
    (rtol 0.7e-8 / 1.4e-8, AMG reuse 1-3); sampled every 0.002 s, over 1.027-1.040 (steps
    land on snapshot times, so the step there is at most 0.002 s). Measured: top 1.03-1.05,
    bottom 1.03 - standard MPS over-predicts the top row by ~4%, so its margin to
    the band is thin.
    """
    times = [0.0] + [round(1.0 + 0.002 * i, 3) for i in range(501)]
    store = _run(tmp_path, "config/scenes/two_layer.yaml", "two_layer",
                 [f"output.snapshot_times_s={times}"])
    snaps = open_group(store, "snapshots")
    kind = snaps.kind.values
    d0 = 0.01
    z_initial = snaps.z.values[0]
    top = (kind == KIND_SOLID) & (np.abs(z_initial - (0.1 - d0 / 2)) < 1e-4)
    bottom = (kind == KIND_SOLID) & (np.abs(z_initial - d0 / 2) < 1e-4)
    assert top.sum() == bottom.sum() == 40

    def layered(zz):
        return np.where(zz > 0.1, 1000 * G * (0.2 - zz), 1000 * G * 0.1 + 2650 * G * (0.1 - zz))

    ratios = {"top": [], "bottom": []}
    for t in range(1, len(snaps.time)):
        z, p = snaps.z.values[t], snaps.p.values[t]
        for name, rows in (("top", top), ("bottom", bottom)):
            ratios[name].append(p[rows].mean() / layered(z[rows]).mean())
    for name, r in ratios.items():
        r = np.asarray(r)
        print(f"{name} sediment row: mean {r.mean():.3f} of layered rho g dz, noise std/mean {r.std() / r.mean():.3f}")
        assert abs(r.mean() - 1.0) < 0.05, name
    assert_conserved(open_group(store, "diagnostics"), root_attrs(store)["particle_counts"])


@pytest.mark.parametrize("scheme", ["paper", "enhanced"])
def test_equal_densities_reproduce_single_phase_dam_break(tmp_path, scheme):
    """With rho_s = rho_l, the dam-break column declared solid (concentration and mixture
    viscosity, two-phase PPE, gradient and stabilization) is the one-phase dam break at the
    mixture viscosity, bit for bit to t = 0.4 s: gauges, step sizes, iterations and the final
    positions, velocities and pressures. In an all-solid column c = 1 (eq. 13), so eq. (12) gives
    nu_mix = nu / sqrt(1 + rho_s / rho_l) = nu / sqrt(2), and every density factor of the
    two-phase terms is 1 / rho_l; any term that treated the phases differently beyond that
    would show as a difference. Against the one-phase run at nu itself the fronts differ by the
    viscosity alone (measured at d0 = 0.008: 0.28 d0 with paper, 1.09 d0 with enhanced as the
    tip reaches the far wall), which is the model, not the two-phase discretisation."""
    d0 = 0.008
    nu_mix = 1.0e-6 / np.sqrt(1.0 + 1000.0 / 1000.0)  # eq. (12) at c = 1, rho_s = rho_l
    common = [f"d0={d0}", "t_end=0.4", "output.snapshot_times_s=[0.0, 0.4]", f"scheme={scheme}"]
    one = _run(tmp_path, "config/scenes/dam_break.yaml", "one",
               common + [f"physics.liquid.kinematic_viscosity_m2_s={float(nu_mix)!r}"])
    two = _run(tmp_path, "config/scenes/dam_break.yaml", "two",
               common + ["fluid.0.phase=solid", "physics.solid.density_kg_m3=1000"])
    counts = root_attrs(two)["particle_counts"]
    assert counts["solid"] > 0 and counts.get("liquid", 0) == 0
    for group, names in (("gauges", ("x_front", "eta")), ("diagnostics", ("dt", "iterations"))):
        a, b = open_group(one, group), open_group(two, group)
        for name in names:
            assert a[name].shape == b[name].shape and a[name].shape[0] > 0, (group, name)
            assert np.array_equal(a[name].values, b[name].values, equal_nan=True), (group, name)
    a, b = open_group(one, "snapshots"), open_group(two, "snapshots")
    assert np.all(b.kind.values[-1][a.kind.values[-1] == KIND_LIQUID] == KIND_SOLID)
    for name in ("x", "z", "u", "w", "p"):
        assert np.array_equal(a[name].values[-1], b[name].values[-1]), name
    for store in (one, two):
        assert_conserved(open_group(store, "diagnostics"), root_attrs(store)["particle_counts"])


@pytest.mark.slow
def test_landslide_ci_resolution_runs_to_3s_without_tripping_a_watch(tmp_path):
    """The paper's landslide at d0 = 0.025 m to t = 3 s: the store is complete (no watch
    tripped), counts by kind are constant (kinds never change), no particle left the tank or
    crossed a wall at any step, and both gauges recorded a wave."""
    store = _run(tmp_path, "config/scenes/landslide.yaml", "landslide", ["d0=0.025"])
    attrs = root_attrs(store)
    assert attrs["complete"] is True
    counts = attrs["particle_counts"]
    snaps = open_group(store, "snapshots")
    kind = snaps.kind.values
    assert int((kind == KIND_SOLID).sum()) == counts["solid"] > 0
    assert int((kind == KIND_LIQUID).sum()) == counts["liquid"] > 0
    diag = open_group(store, "diagnostics")
    assert float(diag.time.values[-1]) == pytest.approx(3.0)
    assert_conserved(diag, counts)
    gauges = open_group(store, "gauges")
    eta = gauges.eta.values
    assert np.all(np.isfinite(eta)), "a gauge went dry or lost the surface"
    assert np.all(eta.max(axis=1) > 0.02), "no wave at a gauge"
    assert "interface" in gauges
