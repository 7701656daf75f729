"""mps.variants: the single-phase scenes and particles of docs/model.md §7."""

import numpy as np
import pytest

from mps import KIND_DUMMY, KIND_LIQUID, KIND_SOLID, KIND_WALL
from mps.errors import SceneError
from mps.geometry import Particles, build_particles
from mps.model import re_max_of_scene
from mps.scene import load_scene
from mps.variants import (
    SRC_COLUMN,
    SRC_FROZEN,
    SRC_TANK,
    SRC_WATER,
    choose_overlap,
    classify_frozen,
    freeze_bed,
    overlap_scan,
    pnd,
    single_phase_scene,
    sources_of,
    water_pnd_near_bed,
)
from mps.weight import lattice_constants

D0 = 0.025


@pytest.fixture(scope="module")
def landslide():
    return load_scene("config/scenes/landslide.yaml", [f"d0={D0}"])


@pytest.fixture(scope="module")
def flat(landslide):
    scene = single_phase_scene(landslide, 0.3, 0.15, "flat")
    p, _, _ = build_particles(scene, re_max_of_scene(scene))
    return scene, p, sources_of(p, 0.3, 0.15)


def test_single_scene_drops_solid_and_adds_the_column(landslide, flat):
    scene, p, src = flat
    assert all(r["phase"] == "liquid" for r in scene["fluid"])
    assert {"phase": "liquid", "rectangle": {"x_m": [0.0, 0.3], "z_m": [0.0, 0.15]}} in scene["fluid"]
    assert not np.any(p.kind == KIND_SOLID)
    assert scene["d0"] == D0 and scene["layout"] == landslide["layout"]


def test_single_scenes_keep_the_multiphase_scheme():
    """The single-phase variants run the multiphase scene's scheme and its options, so one key
    (multiphase.set: {scheme: ...}) switches the whole main chain."""
    scene = load_scene("config/scenes/landslide.yaml", [f"d0={D0}", "scheme=enhanced",
                                                        "scheme_options.gradient_form=cmps"])
    for variant in ("flat", "bed"):
        s = single_phase_scene(scene, 0.3, 0.15, variant)
        assert s["scheme"] == "enhanced" and s["scheme_options"] == scene["scheme_options"]
        assert s["scheme_options"]["gradient_form"] == "cmps"


def test_column_is_lattice_inside_rectangle(flat):
    _, p, src = flat
    col = src == SRC_COLUMN
    assert np.count_nonzero(col) == round(0.3 / D0) * round(0.15 / D0)  # 12 x 6 sites
    assert p.x[col].min() == pytest.approx(0.5 * D0) and p.z[col].min() == pytest.approx(0.5 * D0)
    assert np.all(p.kind[src == SRC_TANK] >= KIND_WALL)
    assert np.all(p.z[src == SRC_WATER] < 0)


def test_overrides_are_applied_and_validated(landslide):
    s = single_phase_scene(landslide, 0.3, 0.15, "bed", {"t_end": 2.0, "output.snapshot_times_s": [0.0, 1.0, 2.0],
                                                         "physics.liquid.kinematic_viscosity_m2_s": 1e-6})
    assert s["t_end"] == 2.0 and s["physics"]["liquid"]["kinematic_viscosity_m2_s"] == 1e-6
    with pytest.raises(SceneError, match="snapshot_times_s"):  # the scene's snapshots reach 3 s
        single_phase_scene(landslide, 0.3, 0.15, "bed", {"t_end": 2.0})
    with pytest.raises(ValueError):
        single_phase_scene(landslide, 0.3, 0.15, "other")
    with pytest.raises(ValueError):
        single_phase_scene(landslide, 0.0, 0.15, "flat")


def test_pnd_of_interior_lattice_site_is_n0():
    ii, jj = np.meshgrid(np.arange(-5, 6), np.arange(-5, 6))
    pts = np.column_stack([ii.ravel(), jj.ravel()]) * D0
    n = pnd(np.zeros((1, 2)), pts, 2.1 * D0, exclude_self=True)
    assert n[0] == pytest.approx(lattice_constants(2.1, D0).n0)


def test_frozen_lattice_block_surface_is_wall_interior_dummy():
    ii, jj = np.meshgrid(np.arange(0, 10), np.arange(0, 10), indexing="ij")
    fx, fz = (ii.ravel() + 0.5) * D0, (jj.ravel() + 0.5) * D0
    kinds = classify_frozen(fx, fz, np.empty(0), np.empty(0), D0, 2.1, 0.97)
    edge = (ii.ravel() == 0) | (ii.ravel() == 9) | (jj.ravel() == 0) | (jj.ravel() == 9)
    assert np.all(kinds[edge] == KIND_WALL)
    # second layer and deeper: dummy (n/n0 = 0.99 there on the lattice), except next to corners
    deep = (ii.ravel() >= 2) & (ii.ravel() <= 7) & (jj.ravel() >= 2) & (jj.ravel() <= 7)
    assert np.all(kinds[deep] == KIND_DUMMY)


def _frozen_mound():
    # a rough mound of frozen sediment on the slope just offshore of the shoreline, off-lattice
    rng = np.random.default_rng(0)
    ii, jj = np.meshgrid(np.arange(0, 12), np.arange(0, 4), indexing="ij")
    x = 0.05 + ii.ravel() * D0 + rng.normal(0, 0.1 * D0, ii.size)
    z = -0.5 * x * np.tan(np.radians(10)) - 0.02 + jj.ravel() * D0 * 0.9 + rng.normal(0, 0.1 * D0, ii.size)
    return x, z


def test_freeze_bed_adds_walls_and_removes_overlapping_water(flat):
    _, p, src = flat
    fx, fz = _frozen_mound()
    v = freeze_bed(p, src, fx, fz, D0, overlap_d0=0.7)
    frozen = v.source == SRC_FROZEN
    assert np.count_nonzero(frozen) == len(fx)
    assert set(np.unique(v.particles.kind[frozen])) <= {KIND_WALL, KIND_DUMMY}
    liquid = v.particles.kind == KIND_LIQUID
    assert np.count_nonzero(liquid) == np.count_nonzero(p.kind == KIND_LIQUID) - v.removed_water - v.removed_column
    assert v.removed_water > 0
    # no water left closer than the overlap distance to frozen sediment
    lx, lz = v.particles.x[liquid], v.particles.z[liquid]
    d = np.hypot(lx[:, None] - fx[None, :], lz[:, None] - fz[None, :]).min(axis=1)
    assert d.min() >= 0.7 * D0
    # fluid first, then walls, then dummies
    assert np.all(np.diff(v.particles.kind) >= 0)


def test_overlap_scan_pnd_falls_with_distance_and_choice_is_a_candidate(flat):
    _, p, src = flat
    fx, fz = _frozen_mound()
    cands = [0.5, 0.7, 0.9, 1.1]
    scan = overlap_scan(p, src, fx, fz, D0, cands)
    means = [r["mean_ratio"] for r in scan]
    assert all(a >= b for a, b in zip(means, means[1:], strict=False))  # more removed -> emptier
    assert choose_overlap(scan) in cands
    chosen = min(scan, key=lambda r: r["rms_deviation"])["overlap_d0"]
    assert choose_overlap(scan) == chosen


def test_water_pnd_near_bed_is_n0_for_a_lattice_bed():
    # water lattice over a frozen lattice block: the water touching it sees the interior lattice
    ii, jj = np.meshgrid(np.arange(0, 20), np.arange(-30, 0), indexing="ij")
    x, z = (ii.ravel() + 0.5) * D0, (jj.ravel() + 0.5) * D0
    frozen = z < -0.5
    kind = np.where(frozen, KIND_WALL, KIND_LIQUID).astype(np.int8)
    src = np.where(frozen, SRC_FROZEN, SRC_WATER).astype(np.int8)
    p = Particles(x, z, np.zeros_like(x), np.zeros_like(x), kind)
    r = water_pnd_near_bed(p, src, D0)
    inner = len(r) > 0
    assert inner and np.median(r) == pytest.approx(1.0)


def test_freeze_bed_leaves_no_water_squeezed_above_the_start_bound():
    """A frozen set off the lattice squeezes the water next to it; after freeze_bed no water
    near the bed starts above MAX_START_PND_RATIO n0 (the d0 = 0.01 m bed run tripped the PND
    watch in 9 steps when it did)."""
    import numpy as np

    from mps.geometry import Particles
    from mps.variants import MAX_START_PND_RATIO, SRC_FROZEN, SRC_WATER, freeze_bed, water_pnd_near_bed

    d0 = 0.01
    ii, jj = np.meshgrid(np.arange(-20, 20), np.arange(-30, 0), indexing="ij")
    x, z = ((ii + 0.5) * d0).ravel(), ((jj + 0.5) * d0).ravel()
    water = Particles(x, z, np.zeros_like(x), np.zeros_like(x), np.zeros(len(x), np.int8))
    rng = np.random.default_rng(3)
    fx = rng.uniform(-0.1, 0.1, 60)
    fz = rng.uniform(-0.25, -0.15, 60)
    v = freeze_bed(water, np.full(len(x), SRC_WATER, np.int8), fx, fz, d0, overlap_d0=0.5)
    ratio = water_pnd_near_bed(v.particles, v.source, d0)
    assert len(ratio) > 0
    assert ratio.max() <= MAX_START_PND_RATIO + 1e-12
    assert int(np.count_nonzero(v.source == SRC_FROZEN)) == 60


def test_column_placement_at_the_shoreline_or_above_the_toe(landslide):
    """docs/model.md §7.4: still_water puts the column's landward face at the shoreline (the
    default, the scene of before), still_water_toe at the toe x = h / tan 10°; both on z = 0."""
    from mps.variants import PLACEMENTS, column_x0

    x_toe = 0.2 / np.tan(np.radians(10.0))
    assert column_x0(landslide, "still_water") == 0.0
    assert column_x0(landslide, "still_water_toe") == pytest.approx(x_toe)
    default = single_phase_scene(landslide, 0.3, 0.15, "flat")
    assert single_phase_scene(landslide, 0.3, 0.15, "flat", placement="still_water") == default
    assert default["description"].endswith("at the shoreline")
    toe = single_phase_scene(landslide, 0.3, 0.15, "flat", placement="still_water_toe")
    x0 = column_x0(landslide, "still_water_toe")
    assert toe["fluid"][-1] == {"phase": "liquid", "rectangle": {"x_m": [x0, x0 + 0.3], "z_m": [0.0, 0.15]}}
    p, _, _ = build_particles(toe, re_max_of_scene(toe))
    src = sources_of(p, 0.3, 0.15, x0)
    col = src == SRC_COLUMN
    assert np.count_nonzero(col) == round(0.3 / D0) * round(0.15 / D0)
    assert p.x[col].min() > x_toe and p.x[col].max() < x_toe + 0.3 and p.z[col].min() > 0
    assert np.count_nonzero(sources_of(p, 0.3, 0.15) == SRC_COLUMN) == 0  # no column at the shoreline
    assert set(PLACEMENTS) == {"still_water", "still_water_toe"}
    with pytest.raises(ValueError, match="placement 'bed_up'"):
        single_phase_scene(landslide, 0.3, 0.15, "flat", placement="bed_up")
    box = load_scene("config/scenes/dam_break.yaml")
    with pytest.raises(ValueError, match="reference point 'toe'"):
        column_x0(box, "still_water_toe")


def test_squeezed_removals_are_those_of_recomputing_every_pnd_after_each():
    """``_squeezed`` recomputes only the candidates next to a removed particle; it must remove
    exactly the particles that recomputing eq. (10) for every candidate
    after each removal (with :func:`pnd`) removes."""
    from mps.variants import MAX_START_PND_RATIO, _squeezed, distance_to_set

    d0 = 0.01
    re = 2.1 * d0
    ii, jj = np.meshgrid(np.arange(-20, 20), np.arange(-30, 0), indexing="ij")
    x, z = ((ii + 0.5) * d0).ravel(), ((jj + 0.5) * d0).ravel()
    water = Particles(x, z, np.zeros_like(x), np.zeros_like(x), np.zeros(len(x), np.int8))
    rng = np.random.default_rng(5)
    fx, fz = rng.uniform(-0.12, 0.12, 90), rng.uniform(-0.26, -0.12, 90)
    kept = distance_to_set(x, z, fx, fz) >= 0.4 * d0
    n0 = lattice_constants(2.1, d0).n0
    cand = np.nonzero(kept & (distance_to_set(x, z, fx, fz) < re))[0]
    expected = np.zeros(len(x), dtype=bool)
    while True:
        alive = kept & ~expected
        pts = np.vstack([np.column_stack([x[alive], z[alive]]), np.column_stack([fx, fz])])
        live = cand[~expected[cand]]
        ratio = pnd(np.column_stack([x[live], z[live]]), pts, re, exclude_self=True) / n0
        if ratio.max() <= MAX_START_PND_RATIO:
            break
        expected[live[int(np.argmax(ratio))]] = True
    got = _squeezed(water, kept, fx, fz, d0, 2.1, MAX_START_PND_RATIO)
    assert np.count_nonzero(expected) > 5
    assert np.array_equal(got, expected)
