"""Lattice fill: PND next to the 10-degree slope, wall layer count, particle counts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mps import KIND_DUMMY, KIND_LIQUID, KIND_SOLID, KIND_WALL
from mps.geometry import build_particles, distance_to_polyline, wall_layers
from mps.model import re_max_of_scene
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
    particle_number_density(p.x, p.z, p.kind, nl.nbr, nl.count, c.re, n)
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


@pytest.mark.parametrize("re_max", [2.1, 3.1, 4.0])
def test_wall_layer_count_covers_largest_radius(re_max):
    assert wall_layers(re_max) == math.ceil(re_max + 0.5)
    # on the box floor of the hydrostatic tank: that many rows of wall + dummy below z = 0
    d0 = 0.01
    scene = load_scene(scene_path("hydrostatic"), [f"d0={d0}"])
    p, _, _ = build_particles(scene, re_max)
    walls = (p.kind == KIND_WALL) | (p.kind == KIND_DUMMY)
    column = walls & (np.abs(p.x - 0.205) < 1e-9)
    assert column.sum() == wall_layers(re_max)
    assert np.all(p.z[column] < 0)
    # only the row touching fluid carries pressure
    assert np.sum(column & (p.kind == KIND_WALL)) == 1
    # the wall is thicker than the radius: every fluid site sees a full kernel (SPEC section 1)
    assert wall_layers(re_max) * d0 > re_max * d0 + 0.5 * d0 - 1e-12


def test_scene_uses_layers_of_its_largest_radius():
    # viscous scene: r_e = 3.1 d0 for the Laplacian -> 4 layers (GUIDE: at least 4 for 3.1 d0)
    scene = load_scene(scene_path("hydrostatic"))
    assert re_max_of_scene(scene) == 3.1
    assert wall_layers(re_max_of_scene(scene)) == 4


def test_particle_counts_landslide_d0_0_01():
    _, p, _ = _landslide(0.01)
    counts = {"liquid": int(np.sum(p.kind == KIND_LIQUID)), "solid": int(np.sum(p.kind == KIND_SOLID))}
    print(counts, p.counts())
    # regression check: exact counts of the lattice fill at d0 = 0.01
    assert counts == {"liquid": 11123, "solid": 1000}
    # SPEC section 2: ~11,100 liquid and ~1,000 solid particles (within 10%)
    assert abs(counts["liquid"] / 11100 - 1) < 0.10
    assert abs(counts["solid"] / 1000 - 1) < 0.10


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
    from mps.geometry import points_in_polygon

    wet = points_in_polygon(p.x, p.z, layout.wet)
    assert np.all(wet[p.kind <= KIND_SOLID])
    assert not np.any(wet[p.kind >= KIND_WALL])
    # liquid fills up to the still water level z = 0, the solid block stands on the slope
    assert p.z[p.kind == KIND_LIQUID].max() < 0
    solid = p.kind == KIND_SOLID
    assert p.x[solid].min() > -0.2 and p.x[solid].max() < 0.0
