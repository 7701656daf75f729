"""Probes recorded during a run: water-level gauges, sediment interface, surge front.

Water-level rule (SPEC section 2; documented in the README):

1. take every particle (liquid, solid, wall, dummy) whose centre lies within
   ``band_halfwidth_d0 * d0`` of the gauge x;
2. sort them by z and walk up from the lowest one - the bed is wall, so the walk starts in
   the ground - for as long as consecutive centres are at most ``gap_d0 * d0`` apart: this is
   the connected column standing on the bed;
3. the water level eta is the upper edge (centre + d0/2) of the top particle of that column
   if it is fluid (liquid or solid); NaN if the column ends in wall (dry gauge).

A droplet or a jet above the surface is separated from the column by a gap and is not the
surface. At rest with the still water level at z = 0 the rule gives eta = 0 exactly.

Interface rule (two-phase runs): the same walk over wall and solid particles only (liquid
ignored); the interface is the upper edge of the top solid particle of the connected
wall + solid column, NaN if no solid particle stands on the bed there.

Surge front (optional): ``x_front`` = max over fluid particles with z below a height of
(x + d0/2), the leading edge of the front particle.
"""

from __future__ import annotations

import numpy as np

from mps import KIND_SOLID


def _column_top(zs: np.ndarray, gap: float) -> int:
    """Index (into the sorted arrays) of the top of the connected column from the bottom."""
    if len(zs) == 0:
        return -1
    breaks = np.nonzero(np.diff(zs) > gap)[0]
    return int(breaks[0]) if len(breaks) else len(zs) - 1


def water_level(x, z, kind, x_gauge: float, half_band: float, gap: float, d0: float) -> float:
    sel = np.abs(x - x_gauge) <= half_band
    zs = z[sel]
    order = np.argsort(zs, kind="stable")
    zs = zs[order]
    fluid = kind[sel][order] <= KIND_SOLID
    top = _column_top(zs, gap)
    if top < 0 or not fluid[top]:
        return np.nan
    return float(zs[top] + 0.5 * d0)


def interface_level(x, z, kind, x_gauge: float, half_band: float, gap: float, d0: float) -> float:
    sel = (np.abs(x - x_gauge) <= half_band) & (kind > 0)  # walls, dummies and solids (not liquid)
    zs = z[sel]
    order = np.argsort(zs, kind="stable")
    zs = zs[order]
    solid = kind[sel][order] == KIND_SOLID
    top = _column_top(zs, gap)
    if top < 0 or not solid[top]:
        return np.nan
    return float(zs[top] + 0.5 * d0)


def surge_front(x, z, kind, below_z: float, d0: float) -> float:
    sel = (kind <= KIND_SOLID) & (z < below_z)
    if not np.any(sel):
        return np.nan
    return float(x[sel].max() + 0.5 * d0)


class GaugeRecorder:
    """Samples the probes at fixed times and keeps the records in memory."""

    def __init__(self, gauges: dict, d0: float, origin_x: float, has_solid: bool):
        self.x_rel = np.asarray(gauges["x_m"], dtype=float)
        self.x_abs = self.x_rel + origin_x
        self.half_band = gauges["band_halfwidth_d0"] * d0
        self.gap = gauges["gap_d0"] * d0
        self.d0 = d0
        self.front_below = gauges.get("front_below_z_m")
        self.has_solid = has_solid
        self.times: list[float] = []
        self.eta: list[np.ndarray] = []
        self.interface: list[np.ndarray] = []
        self.front: list[float] = []

    def sample(self, t: float, x, z, kind) -> None:
        self.times.append(t)
        self.eta.append(np.array([water_level(x, z, kind, xg, self.half_band, self.gap, self.d0)
                                  for xg in self.x_abs]))
        if self.has_solid:
            self.interface.append(np.array([interface_level(x, z, kind, xg, self.half_band, self.gap, self.d0)
                                            for xg in self.x_abs]))
        if self.front_below is not None:
            self.front.append(surge_front(x, z, kind, self.front_below, self.d0))
