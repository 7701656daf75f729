"""The two single-phase variants of docs/model.md §7 (paper section 4): scenes and initial particles.

Both replace the landslide by a water column released at t = 0:

* the single-phase scene is the multiphase scene with its solid regions removed plus a
  ``rectangle`` liquid region x in [x0, x0 + W], z in [0, H] standing on the still water with its
  landward face at the reference point of the column placement (:data:`PLACEMENTS`,
  docs/model.md §7.4): ``still_water`` at the shoreline (x0 = 0, the default), ``still_water_toe``
  above the toe of the slope (:func:`single_phase_scene`); the lattice fill of :mod:`mps.geometry` then gives the
  particles of variant ``flat`` (the column sites are the lattice sites whose centres lie
  strictly inside the rectangle, so the column holds ~ W H / d0^2 particles);
* variant ``bed`` adds every sediment particle of the multiphase run at t = 1.70 s, frozen, as
  wall particles (:func:`freeze_bed`):

  - classification (the rule :mod:`mps.geometry` uses for the tank, restated for an irregular
    set): the PND of each frozen particle is taken over the solid ground only (frozen
    particles and the tank's wall and dummy particles, r_e = re_pnd). A frozen particle with
    ``n < wall_pnd_ratio x n0`` lies at the surface of the ground: it touches (or may touch)
    fluid and carries pressure (kind ``wall``); the buried rest, ``n >= wall_pnd_ratio x n0``,
    only completes the PND (kind ``dummy``). The default ratio is the free-surface beta of
    eq. (15), 0.97: on a square lattice it marks exactly the first layer under a flat
    surface (n/n0 = 0.68), never the second (0.99);
  - water removal: a liquid particle closer than ``overlap_d0 x d0`` to a frozen particle is
    removed before the start. The distance is chosen by :func:`overlap_scan`, the PND n/n0 of
    the water left next to the frozen bed for each candidate distance: too small leaves water
    squeezed against the bed (n/n0 > 1, a pressure spike at the start), too large leaves a gap
    (n/n0 < beta: water wrongly flagged as free surface). ``"auto"`` (:func:`choose_overlap`) takes the
    candidate whose near-bed water has the smallest RMS of n/n0 - 1 (docs/pipeline.md gives
    the values measured).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import yaml
from scipy.spatial import cKDTree

from mps import KIND_DUMMY, KIND_LIQUID, KIND_SOLID, KIND_WALL
from mps.geometry import Particles
from mps.weight import lattice_constants

VARIANTS = ("flat", "bed")
# column placement (docs/model.md §7.4): the layout reference point of the column's landward face
PLACEMENTS = {"still_water": "shoreline", "still_water_toe": "toe"}
PLACEMENT_TEXT = {"still_water": "at the shoreline", "still_water_toe": "on the still water above the toe"}
MAX_START_PND_RATIO = 1.1  # no water next to the frozen bed starts squeezed above this x n0

# where each particle of a single-phase initial set comes from (the ``source`` variable)
SOURCE_NAMES = ("still_water", "column", "tank_wall", "frozen_bed")
SRC_WATER, SRC_COLUMN, SRC_TANK, SRC_FROZEN = range(4)


def column_x0(scene: dict, placement: str = "still_water") -> float:
    """x of the column's landward face for ``placement`` (docs/model.md §7.4): the layout's
    reference point named by :data:`PLACEMENTS`."""
    from mps.layouts import build_layout

    if placement not in PLACEMENTS:
        raise ValueError(f"column placement {placement!r}: must be one of {sorted(PLACEMENTS)}")
    refs = build_layout(scene["layout"]).reference_points
    point = PLACEMENTS[placement]
    if point not in refs:
        raise ValueError(f"column placement {placement!r} needs the reference point {point!r}; the layout "
                         f"{scene['layout'].get('type')!r} has {sorted(refs)}")
    return float(refs[point])


def single_phase_scene(scene: dict, width_m: float, height_m: float, variant: str,
                       overrides: dict | None = None, x0_m: float | None = None,
                       placement: str = "still_water") -> dict:
    """docs/model.md §7.1: the multiphase (resolved) scene without solid, plus the water column.

    The column is x in [x0, x0 + W], z in [0, H], x0 = ``x0_m`` if given, else the reference point
    of ``placement`` (:func:`column_x0`). ``overrides`` are dotted scene keys (``{"t_end": 2.0}``)
    applied after the change; the result is validated and resolved by
    :func:`mps.scene.validate_scene`.
    """
    from mps.scene import apply_overrides, validate_scene

    if variant not in VARIANTS:
        raise ValueError(f"variant {variant!r}: must be one of {VARIANTS}")
    if not (width_m > 0 and height_m > 0):
        raise ValueError(f"column W = {width_m} m, H = {height_m} m: both must be positive")
    x0 = column_x0(scene, placement) if x0_m is None else x0_m
    s = copy.deepcopy(scene)
    s["fluid"] = [r for r in s["fluid"] if r["phase"] != "solid"]
    s["fluid"].append({"phase": "liquid", "rectangle": {"x_m": [x0, x0 + width_m], "z_m": [0.0, height_m]}})
    s["name"] = f"{scene['name']}_single_{variant}"
    s["description"] = (f"single-phase variant '{variant}' of {scene['name']} (docs/model.md §7): water column "
                        f"W = {width_m:.4f} m x H = {height_m:.4f} m {PLACEMENT_TEXT[placement]}")
    # values as flow YAML, which apply_overrides parses (JSON's 1e-06 would be a YAML string)
    items = [f"{k}={yaml.safe_dump(v, default_flow_style=True).removesuffix(chr(10) + '...' + chr(10)).strip()}"
             for k, v in sorted((overrides or {}).items())]
    return validate_scene(apply_overrides(s, items))


def column_mask(p: Particles, width_m: float, height_m: float, x0_m: float = 0.0) -> np.ndarray:
    """Liquid particles of the column region (strictly inside, as the lattice fill takes it)."""
    return ((p.kind == KIND_LIQUID) & (p.x > x0_m) & (p.x < x0_m + width_m)
            & (p.z > 0.0) & (p.z < height_m))


def sources_of(p: Particles, width_m: float, height_m: float, x0_m: float = 0.0) -> np.ndarray:
    """``source`` flags (SOURCE_NAMES) of a flat-variant particle set."""
    src = np.full(len(p), SRC_WATER, dtype=np.int8)
    src[p.kind > KIND_SOLID] = SRC_TANK
    src[column_mask(p, width_m, height_m, x0_m)] = SRC_COLUMN
    return src


def pnd(points: np.ndarray, others: np.ndarray, re: float, exclude_self: bool) -> np.ndarray:
    """eq. (10): n_i = sum_j w(r_ij), w = re/r - 1 for r < re, of ``points`` over ``others``."""
    tree = cKDTree(others)
    out = np.zeros(len(points))
    for i, nbrs in enumerate(tree.query_ball_point(points, re)):
        if not nbrs:
            continue
        out[i] = _pnd_of_distances(np.hypot(*(others[nbrs] - points[i]).T), re, exclude_self)
    return out


def _pnd_of_distances(r: np.ndarray, re: float, exclude_self: bool) -> float:
    """eq. (10) of one point from its neighbours' distances ``r`` (in the order given)."""
    r = r[r > (1e-9 * re if exclude_self else -1.0)]
    r = np.maximum(r, 1e-6 * re)
    return np.sum(re / r[r < re] - 1.0)


def classify_frozen(fx: np.ndarray, fz: np.ndarray, ground_x: np.ndarray, ground_z: np.ndarray,
                    d0: float, re_pnd_d0: float, wall_pnd_ratio: float) -> np.ndarray:
    """Kinds (wall or dummy) of frozen particles: wall where the ground's PND is below ratio n0."""
    n0 = lattice_constants(re_pnd_d0, d0).n0
    pts = np.column_stack([fx, fz])
    ground = np.vstack([pts, np.column_stack([ground_x, ground_z])])
    n = pnd(pts, ground, re_pnd_d0 * d0, exclude_self=True)
    return np.where(n < wall_pnd_ratio * n0, KIND_WALL, KIND_DUMMY).astype(np.int8)


@dataclass(frozen=True)
class BedVariant:
    particles: Particles
    source: np.ndarray  # SOURCE_NAMES flags
    removed_water: int
    removed_column: int


def freeze_bed(flat: Particles, source: np.ndarray, fx: np.ndarray, fz: np.ndarray, d0: float,
               overlap_d0: float, re_pnd_d0: float = 2.1, wall_pnd_ratio: float = 0.97,
               max_pnd_ratio: float = MAX_START_PND_RATIO) -> BedVariant:
    """docs/model.md §7.3, variant ``bed``: add the frozen sediment as walls; remove water overlapping it
    (closer than ``overlap_d0`` d0, then any water still squeezed above ``max_pnd_ratio``)."""
    fx, fz = np.asarray(fx, float), np.asarray(fz, float)
    tank = flat.kind > KIND_SOLID
    kinds = classify_frozen(fx, fz, flat.x[tank], flat.z[tank], d0, re_pnd_d0, wall_pnd_ratio)
    near = distance_to_set(flat.x, flat.z, fx, fz) < overlap_d0 * d0
    drop = near & (flat.kind == KIND_LIQUID)
    drop |= _squeezed(flat, ~drop, fx, fz, d0, re_pnd_d0, max_pnd_ratio)
    keep = ~drop
    zeros = np.zeros(len(fx))
    frozen = Particles(fx, fz, zeros, zeros.copy(), kinds)
    kept = flat.select(keep)
    # order: fluid first, then walls, then dummies (the order mps.geometry uses)
    allp = Particles.concat([kept, frozen])
    src = np.concatenate([source[keep], np.full(len(fx), SRC_FROZEN, np.int8)])
    order = np.argsort(allp.kind, kind="stable")
    return BedVariant(allp.select(order), src[order], int(np.count_nonzero(drop & (source == SRC_WATER))),
                      int(np.count_nonzero(drop & (source == SRC_COLUMN))))


def _squeezed(flat: Particles, kept: np.ndarray, fx: np.ndarray, fz: np.ndarray, d0: float,
              re_pnd_d0: float, max_ratio: float) -> np.ndarray:
    """Liquid particles to remove so that no water near the frozen bed starts above max_ratio n0.

    The irregular frozen set and the water lattice overlap: at d0 = 0.01 m the best overlap
    distance (0.7 d0) still left near-bed water at n/n0 up to 1.50, and the run tripped the
    PND watch (n/n0 > 2) within 9 steps. The most squeezed particle is removed one at a time
    (each removal relieves its neighbours) until none exceeds ``max_ratio``.

    Each candidate's n is eq. (10) over the water still kept and the frozen set, its neighbours
    summed in the order of their index (as :func:`pnd` sums them); a removal recomputes only
    the candidates within r_e of the removed particle, the others' sums are unchanged.
    """
    n0 = lattice_constants(re_pnd_d0, d0).n0
    re = re_pnd_d0 * d0
    drop = np.zeros(len(flat.x), dtype=bool)
    cand = np.nonzero(kept & (flat.kind == KIND_LIQUID) & (distance_to_set(flat.x, flat.z, fx, fz) < re))[0]
    if len(cand) == 0:
        return drop
    water = np.flatnonzero(kept)
    pts = np.vstack([np.column_stack([flat.x[water], flat.z[water]]), np.column_stack([fx, fz])])
    owner = np.concatenate([water, np.full(len(fx), -1)])  # particle of each point (-1: frozen)
    xz = np.column_stack([flat.x[cand], flat.z[cand]])
    neighbours = [np.asarray(nb, dtype=np.int64) for nb in cKDTree(pts).query_ball_point(xz, re)]  # sorted
    distances = [np.hypot(*(pts[nb] - xz[k]).T) for k, nb in enumerate(neighbours)]
    reaches: dict[int, list[int]] = {}  # water particle -> the candidates it is a neighbour of
    for k, nb in enumerate(neighbours):
        for i in owner[nb]:
            if i >= 0:
                reaches.setdefault(int(i), []).append(k)

    def ratio_of(k: int) -> float:
        alive = owner[neighbours[k]]
        alive = (alive < 0) | ~drop[np.maximum(alive, 0)]
        return _pnd_of_distances(distances[k][alive], re, exclude_self=True) / n0

    ratio = np.array([ratio_of(k) for k in range(len(cand))])
    while True:
        worst = int(np.argmax(ratio))  # the first of equal maxima, as over the live candidates
        if ratio[worst] == -np.inf or ratio[worst] <= max_ratio:
            return drop
        removed = int(cand[worst])
        drop[removed] = True
        ratio[worst] = -np.inf
        for k in reaches.get(removed, ()):
            if not drop[cand[k]]:
                ratio[k] = ratio_of(k)


def distance_to_set(x: np.ndarray, z: np.ndarray, sx: np.ndarray, sz: np.ndarray) -> np.ndarray:
    """Distance of each (x, z) to the nearest point of the set (sx, sz); inf for an empty set."""
    if len(sx) == 0:
        return np.full(len(x), np.inf)
    d, _ = cKDTree(np.column_stack([sx, sz])).query(np.column_stack([x, z]))
    return d


def water_pnd_near_bed(p: Particles, source: np.ndarray, d0: float, re_pnd_d0: float = 2.1,
                       near_d0: float = 2.0) -> np.ndarray:
    """n/n0 (eq. 10 over all particles) of the liquid within ``near_d0`` d0 of the frozen bed.

    Only liquid particles whose whole r_e neighbourhood lies below z = 0 (the still water, not
    its free surface) count, so a low value means a gap at the bed, not the free surface.
    """
    n0 = lattice_constants(re_pnd_d0, d0).n0
    re = re_pnd_d0 * d0
    frozen = source == SRC_FROZEN
    liquid = p.kind == KIND_LIQUID
    d = distance_to_set(p.x, p.z, p.x[frozen], p.z[frozen])
    sel = liquid & (d < near_d0 * d0) & (p.z < -re)
    pts = np.column_stack([p.x, p.z])
    return pnd(pts[sel], pts, re, exclude_self=True) / n0


def overlap_scan(flat: Particles, source: np.ndarray, fx: np.ndarray, fz: np.ndarray, d0: float,
                 candidates_d0: list[float], re_pnd_d0: float = 2.1, wall_pnd_ratio: float = 0.97,
                 beta: float = 0.97) -> list[dict]:
    """For each candidate overlap distance: statistics of n/n0 of the water next to the bed."""
    rows = []
    for c in candidates_d0:
        v = freeze_bed(flat, source, fx, fz, d0, c, re_pnd_d0, wall_pnd_ratio)
        r = water_pnd_near_bed(v.particles, v.source, d0, re_pnd_d0)
        rows.append({
            "overlap_d0": float(c),
            "removed": v.removed_water + v.removed_column,
            "n_near_bed": int(len(r)),
            "mean_ratio": float(r.mean()) if len(r) else np.nan,
            "rms_deviation": float(np.sqrt(np.mean((r - 1.0) ** 2))) if len(r) else np.nan,
            "min_ratio": float(r.min()) if len(r) else np.nan,
            "max_ratio": float(r.max()) if len(r) else np.nan,
            "below_beta": float(np.mean(r < beta)) if len(r) else np.nan,
        })
    return rows


def choose_overlap(scan: list[dict]) -> float:
    """The candidate whose near-bed water has the smallest RMS of n/n0 - 1 (ties: the smaller).

    The RMS penalises both failure modes at once: water squeezed against the bed (n/n0 > 1)
    and gaps (n/n0 < 1).
    """
    ok = [r for r in scan if np.isfinite(r["rms_deviation"])]
    if not ok:
        raise ValueError("overlap scan: no water next to the frozen bed for any candidate distance")
    return min(ok, key=lambda r: (r["rms_deviation"], r["overlap_d0"]))["overlap_d0"]
