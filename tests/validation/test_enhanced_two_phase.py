"""Two-layer tank (config/scenes/two_layer.yaml) with the ``enhanced`` scheme: each sediment row
within 3% of the layered rho g dz.

Protocol of tests/validation/test_two_phase.py (top and bottom sediment rows, 501 snapshots over
the last second). Measured: top 0.983 (noise 0.019), bottom 1.007 (noise 0.009);
``paper`` 1.034 (0.158) and 1.027 (0.076) (docs/notes/enhanced_scheme.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from mps import KIND_SOLID
from mps.run import run_to_store
from mps.scene import load_scene
from mps.store import open_group, root_attrs
from tests.conftest import G, assert_conserved


@pytest.mark.slow
def test_enhanced_two_layer_within_3_percent(tmp_path):
    times = [0.0] + [round(1.0 + 0.002 * i, 3) for i in range(501)]
    store = tmp_path / "two_layer.zarr"
    run_to_store(load_scene("config/scenes/two_layer.yaml", ["scheme=enhanced", f"output.snapshot_times_s={times}"]),
                 store, log=None)
    snaps = open_group(store, "snapshots")
    kind = snaps.kind.values
    d0 = 0.01
    z0 = snaps.z.values[0]
    rows = {"top": (kind == KIND_SOLID) & (np.abs(z0 - (0.1 - d0 / 2)) < 1e-4),
            "bottom": (kind == KIND_SOLID) & (np.abs(z0 - d0 / 2) < 1e-4)}
    assert rows["top"].sum() == rows["bottom"].sum() == 40

    def layered(zz):
        return np.where(zz > 0.1, 1000 * G * (0.2 - zz), 1000 * G * 0.1 + 2650 * G * (0.1 - zz))

    for name, sel in rows.items():
        r = np.array([snaps.p.values[t][sel].mean() / layered(snaps.z.values[t][sel]).mean()
                      for t in range(1, len(snaps.time))])
        print(f"enhanced two-layer, {name} sediment row: {r.mean():.3f} of layered rho g dz, "
              f"noise {r.std() / r.mean():.3f}")
        assert abs(r.mean() - 1.0) < 0.03, name
    assert_conserved(open_group(store, "diagnostics"), root_attrs(store)["particle_counts"])
