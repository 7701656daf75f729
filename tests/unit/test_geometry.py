"""Lattice fill: PND next to the 10-degree slope, wall layer count, particle counts."""

from __future__ import annotations

import numpy as np
import pytest

from mps import KIND_DUMMY, KIND_LIQUID, KIND_SOLID, KIND_WALL
from mps.geometry import build_particles, wall_layers
from mps.model import re_max_of_scene
from mps.polygon import distance_to_polyline
from mps.scene import load_scene
from mps.terms.density import particle_number_density
from mps.weight import lattice_constants
from tests.conftest import neighbour_list, scene_path


def _landslide(d0):
    scene = load_scene(scene_path("landslide"), [f"d0={d0}"])
    particles, grid, layout = build_particles(scene, re_max_of_scene(scene))
    return scene, particles, layout


@pytest.mark.parametrize("d0", [0.02, 0.01])
def test_pnd_next_to_slope_matches_bulk_landslide(d0):
    """Fluid within 3 d0 of the slope wall and below the surface layer (z < -2.5 d0) has
    n/n0 within 3% of 1 (the engine's PND kernel, r_e = 2.1 d0, on the initial particles)."""
    scene, p, layout = _landslide(d0)
    c = lattice_constants(scene["kernel"]["re_pnd"], d0)
    nl = neighbour_list(p.x, p.z, c.re)
    n = np.zeros(len(p))
    particle_number_density(nl.order, p.x, p.z, p.kind, nl.nbr, nl.count, c.re, n)
    x_toe = layout.reference_points["toe"]
    fluid = p.kind <= KIND_SOLID
    slope = np.array([[layout.wall[1, 0], layout.wall[1, 1]], [layout.wall[2, 0], layout.wall[2, 1]]])
    assert slope[1, 0] == pytest.approx(x_toe)
    near = fluid & (distance_to_polyline(p.x, p.z, slope) <= 3 * d0) & (p.z < -2.5 * d0) & (p.x < x_toe)
    assert near.sum() >= 20
    ratio = n[near] / c.n0
    print(f"d0 = {d0}: {near.sum()} particles next to the slope, n/n0 in [{ratio.min():.4f}, {ratio.max():.4f}]")
    assert np.all(np.abs(ratio - 1.0) <= 0.03)
    # and the bulk away from every wall and the surface is exactly n0
    far = fluid & (distance_to_polyline(p.x, p.z, layout.wall) > 3 * d0) & (p.z < -2.5 * d0)
    np.testing.assert_allclose(n[far] / c.n0, 1.0, rtol=1e-12)


@pytest.mark.parametrize(("re_max", "layers"), [(2.1, 3), (3.1, 4), (4.0, 5)])
def test_wall_layer_count_covers_largest_radius(re_max, layers):
    """ceil(re_max + 1/2) layers: a fluid centre half a spacing above the wall line still has
    its whole kernel inside wall sites (re_max + 1/2 <= layers)."""
    assert wall_layers(re_max) == layers
    assert layers - 1 < re_max + 0.5 <= layers  # the fewest layers that cover the kernel
    # on the box floor of the hydrostatic tank: that many rows of wall + dummy below z = 0
    d0 = 0.01
    scene = load_scene(scene_path("hydrostatic"), [f"d0={d0}"])
    p, _, _ = build_particles(scene, re_max)
    walls = (p.kind == KIND_WALL) | (p.kind == KIND_DUMMY)
    column = walls & (np.abs(p.x - 0.205) < 1e-9)
    assert column.sum() == layers
    np.testing.assert_allclose(np.sort(p.z[column]), -(np.arange(layers, 0, -1) - 0.5) * d0, atol=1e-12)
    # only the row touching fluid (z = -d0/2) carries pressure
    assert np.sum(column & (p.kind == KIND_WALL)) == 1
    assert p.z[column & (p.kind == KIND_WALL)][0] == pytest.approx(-0.5 * d0)


def test_scene_uses_layers_of_its_largest_radius():
    # viscous scene: r_e = 3.1 d0 for the Laplacian -> 4 layers (docs/model.md §4.7: ceil(3.1 + 1/2))
    scene = load_scene(scene_path("hydrostatic"))
    assert re_max_of_scene(scene) == 3.1
    assert wall_layers(re_max_of_scene(scene)) == 4


def test_particle_counts_landslide_d0_0_01():
    """The lattice fixes every count. The sediment block (above_bed, 0.2 m wide, 0.5 m high) holds
    (0.2 / d0) columns of (0.5 / d0) sites each, wherever the slope cuts them; the liquid below the
    still water level and the staircase walls along the slope are counts of the fill at d0 = 0.01
    (docs/model.md §5: 11,123 liquid, 1,000 solid, 925 wall and 2,625 dummy)."""
    scene, p, _ = _landslide(0.01)
    block = next(r["above_bed"] for r in scene["fluid"] if r["phase"] == "solid")
    width, height = block["x_m"][1] - block["x_m"][0], block["height_m"]
    assert round(width / 0.01) * round(height / 0.01) == 1000
    assert p.counts() == {"liquid": 11123, "solid": 1000, "wall": 925, "dummy": 2625}
    # one column of the block: exactly height / d0 sites above the bed
    solid = p.kind == KIND_SOLID
    columns, per_column = np.unique(np.round(p.x[solid] / 0.01, 6), return_counts=True)
    assert len(columns) == round(width / 0.01) and np.all(per_column == round(height / 0.01))


def test_fill_is_one_lattice_and_fluid_inside_the_tank():
    _, p, layout = _landslide(0.02)
    d0 = 0.02
    # every particle on the lattice ((i + 1/2) d0, (j + 1/2) d0)
    for coord in (p.x, p.z):
        frac = coord / d0 - 0.5
        np.testing.assert_allclose(frac, np.round(frac), atol=1e-9)
    # no two particles share a site
    keys = np.floor(p.x / d0).astype(np.int64) * 100000 + np.floor(p.z / d0).astype(np.int64)
    assert len(np.unique(keys)) == len(p)
    # fluid is inside the wet polygon, walls are outside
    from mps.polygon import points_in_polygon

    wet = points_in_polygon(p.x, p.z, layout.wet)
    assert np.all(wet[p.kind <= KIND_SOLID])
    assert not np.any(wet[p.kind >= KIND_WALL])
    # liquid fills up to the still water level z = 0, the solid block stands on the slope
    assert p.z[p.kind == KIND_LIQUID].max() < 0
    solid = p.kind == KIND_SOLID
    assert p.x[solid].min() > -0.2 and p.x[solid].max() < 0.0
