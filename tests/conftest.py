"""Shared fixtures: a session-scoped scratch directory, scene runners and small lattices.

Simulations in tests run single-threaded and coarse (the whole suite must stay well under
15 minutes on 2 cores); set ``NUMBA_NUM_THREADS=1`` when running the suite. ``make test`` runs
it in two workers (``-n 2 --dist loadfile --no-loadscope-reorder``, longest files first:
SLOW_FILES_FIRST): a test file, and so its module fixtures, stays on one worker, and a test
must not assume it has the machine to itself.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SCENES = REPO / "config" / "scenes"
REFERENCE = REPO / "reference"
G = 9.81


# The longest files first (serial, warm numba cache: the enhanced long wave's fifteen runs at
# d0 = 0.01 and one at 0.005, ~11.5 min; the long-wave runs, two at d0 = 0.005 one after the other in its worker,
# ~3 min each; the pipeline with its targets animations, sensitivity and readings ~7 min, the
# enhanced dam break's ten runs ~6 min, the ensemble target ~4.5 min, studies ~3 min, restart
# ~60 s, cli ~35 s, two-phase ~30 s; the other files take seconds; the pipeline files
# run snakemake with one core, so a worker is one process at a time). `make test`'s
# two workers (--dist loadfile --no-loadscope-reorder) take files in this order: the long-wave
# files hold one worker each, then the rest, and the short files fill in at the end
# instead of one long file running alone while the other worker idles.
SLOW_FILES_FIRST = (
    "tests/validation/test_enhanced_long_wave.py",
    "tests/validation/test_long_wave_celerity.py",
    "tests/pipeline/test_pipeline.py",
    "tests/validation/test_enhanced_dam_break.py",
    "tests/pipeline/test_ensemble.py",
    "tests/pipeline/test_studies.py",
    "tests/integration/test_restart.py",
    "tests/integration/test_cli.py",
    "tests/validation/test_two_phase.py",
    "tests/integration/test_bad_config.py",
    "tests/integration/test_export.py",
    "tests/integration/test_exclusion_restart.py",
    "tests/validation/test_enhanced_hydrostatic.py",
    "tests/integration/test_paraview.py",
)


def pytest_collection_modifyitems(config, items):
    """Order the collected tests so that SLOW_FILES_FIRST come first, in that order (a stable
    sort: the tests of a file, and the other files, keep their order)."""
    rank = {path: k for k, path in enumerate(SLOW_FILES_FIRST)}
    items.sort(key=lambda item: rank.get(item.nodeid.split("::")[0], len(rank)))


@pytest.fixture(scope="session")
def session_tmp(tmp_path_factory) -> Path:
    """One scratch directory shared by every test of the session (stores, logs)."""
    return tmp_path_factory.mktemp("mps_session")


def scene_path(name: str) -> Path:
    return SCENES / (name if name.endswith(".yaml") else f"{name}.yaml")


def simulate(name: str, overrides: list[str] | None = None):
    """Load a scene with ``--set``-style overrides and run it in memory; returns the Simulation
    (``sim.recorder`` gauges, ``sim.snapshots``, ``sim.diagnostics``, ``sim.state``)."""
    from mps.run import run, setup
    from mps.scene import load_scene

    sim = setup(load_scene(scene_path(name), overrides or []))
    run(sim, log=None)
    return sim


def assert_conserved(diagnostics, counts: dict[str, int], allow_excluded: bool = False) -> None:
    """Containment: at every step each kind keeps its initial count, inside the tank and
    outside walls or excluded (left the tank: ``excluded_<kind>``), so nothing disappears
    unaccounted; no particle is inside a wall; and, unless ``allow_excluded``, nothing was
    excluded (:func:`assert_nothing_excluded`: a validation case that loses a particle fails).

    ``diagnostics``: ``sim.diagnostics`` (lists) or a store's diagnostics group; ``counts``:
    the particle counts by kind of the run (``sim.counts``, root attr ``particle_counts``).
    """
    steps = len(np.asarray(diagnostics["dt"]))
    assert steps > 0
    for kind, n in counts.items():
        series = np.asarray(diagnostics[f"count_{kind}"])
        assert len(series) == steps
        key = f"excluded_{kind}"
        excluded = np.asarray(diagnostics[key]) if key in diagnostics else np.zeros(steps, dtype=np.int64)
        total = series + excluded
        assert np.all(total == n), f"{kind}: contained + excluded left {n} at some step (min {total.min()})"
    if not allow_excluded:
        assert_nothing_excluded(diagnostics)
    assert int(np.max(np.asarray(diagnostics["wall_leaks"]))) == 0, "a particle crossed a wall"


def assert_nothing_excluded(diagnostics) -> None:
    """No fluid particle left the tank during the run (diagnostics ``outside_tank``, and
    ``excluded_liquid`` / ``excluded_solid`` where recorded)."""
    assert int(np.max(np.asarray(diagnostics["outside_tank"]))) == 0, "a particle left the tank"
    for key in ("excluded_liquid", "excluded_solid"):
        if key in diagnostics:
            assert int(np.max(np.asarray(diagnostics[key]))) == 0, f"{key}: a particle left the tank"


def assert_same_arrays(a: Path, b: Path, groups=("gauges", "snapshots", "diagnostics")) -> None:
    """Every array of ``groups`` of store ``a`` equals that of store ``b``, bit for bit (same
    variables, dtypes and shapes; NaN equal to NaN)."""
    from mps.store import open_group

    for group in groups:
        da, db = open_group(a, group), open_group(b, group)
        assert sorted(da.variables) == sorted(db.variables), group
        for name in da.variables:
            va, vb = da[name].values, db[name].values
            assert va.dtype == vb.dtype and va.shape == vb.shape, (group, name, va.shape, vb.shape)
            assert np.array_equal(va, vb, equal_nan=va.dtype.kind == "f"), f"{group}/{name} differs"


@pytest.fixture(scope="session")
def run_scene():
    """The :func:`simulate` helper as a fixture."""
    return simulate


def run_cli(*args: str, cwd: Path = REPO, timeout: float = 600) -> subprocess.CompletedProcess:
    """``python -m mps ARGS`` in a subprocess (single numba thread); returns the completed process."""
    env = dict(os.environ, NUMBA_NUM_THREADS=os.environ.get("NUMBA_NUM_THREADS", "1"))
    return subprocess.run([sys.executable, "-m", "mps", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)


def square_lattice(n_side: int, d0: float):
    """An ``n_side x n_side`` block of liquid particles on the lattice ((i + 1/2) d0, (j + 1/2) d0)."""
    from mps import KIND_LIQUID

    ii, jj = np.meshgrid(np.arange(n_side), np.arange(n_side), indexing="ij")
    x = ((ii + 0.5) * d0).ravel()
    z = ((jj + 0.5) * d0).ravel()
    kind = np.full(x.shape, KIND_LIQUID, dtype=np.int8)
    return x, z, kind


def neighbour_list(x: np.ndarray, z: np.ndarray, radius: float, skin: float = 0.0, capacity: int = 48):
    """A built :class:`mps.neighbors.NeighborList` over the bounding box of the points."""
    from mps.neighbors import NeighborList

    pad = 1e-9 + radius
    box = (float(x.min()) - pad, float(x.max()) + pad, float(z.min()) - pad, float(z.max()) + pad)
    nl = NeighborList(len(x), radius, skin=skin, box=box, capacity=capacity)
    nl.build(x, z)
    return nl


def interior(x: np.ndarray, z: np.ndarray, margin: float) -> np.ndarray:
    """Particles at least ``margin`` from the edges of the block (full neighbourhoods)."""
    return ((x - x.min() >= margin) & (x.max() - x >= margin) & (z - z.min() >= margin)
            & (z.max() - z >= margin))


SHORT_RUN = ["d0=0.02", "t_end=0.05", "output.snapshot_times_s=[0.0,0.02,0.05]"]


@pytest.fixture(scope="session")
def short_store(session_tmp):
    """A short dam break (d0 = 0.02, t_end = 0.05 s) written by the CLI: (store path, overrides, proc)."""
    out = session_tmp / "short_dam_break.zarr"
    args = ["run", str(scene_path("dam_break")), "--out", str(out), "--quiet"]
    for item in SHORT_RUN:
        args += ["--set", item]
    proc = run_cli(*args)
    assert proc.returncode == 0, proc.stderr
    return out, list(SHORT_RUN), proc
