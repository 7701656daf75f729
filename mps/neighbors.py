"""Cell-list neighbour search into fixed-capacity lists with an overflow flag.

``build(x, z, radius, ...)`` fills ``nbr[i, :count[i]]`` with every j != i closer than
``radius``. The list is built with a skin (radius = largest r_e + skin) and stays valid while
no particle has moved more than skin/2 since the build (:class:`NeighborList` tracks that);
kernels filter pairs by their own r_e. Capacity is fixed; on overflow the Python side doubles
it and rebuilds (never inside jitted code).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True)
def _bin(x, z, xmin, zmin, cell, nx, nz, cell_of, cell_start, cell_items):
    n = x.shape[0]
    ncell = nx * nz
    for c in range(ncell + 1):
        cell_start[c] = 0
    for i in range(n):
        cx = int((x[i] - xmin) / cell)
        cz = int((z[i] - zmin) / cell)
        cx = min(max(cx, 0), nx - 1)  # particles outside the box are clamped; the
        cz = min(max(cz, 0), nz - 1)  # outside-tank watch stops such a run anyway
        c = cx * nz + cz
        cell_of[i] = c
        cell_start[c + 1] += 1
    for c in range(ncell):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:ncell].copy()
    for i in range(n):
        c = cell_of[i]
        cell_items[fill[c]] = i
        fill[c] += 1


@njit(cache=True, parallel=True)
def _search(x, z, radius, nx, nz, cell_of, cell_start, cell_items, nbr, count):
    n = x.shape[0]
    cap = nbr.shape[1]
    r2max = radius * radius
    overflow = 0
    for i in prange(n):
        c = cell_of[i]
        cx = c // nz
        cz = c - cx * nz
        k = 0
        for ax in range(max(cx - 1, 0), min(cx + 2, nx)):
            for az in range(max(cz - 1, 0), min(cz + 2, nz)):
                cc = ax * nz + az
                for s in range(cell_start[cc], cell_start[cc + 1]):
                    j = cell_items[s]
                    if j == i:
                        continue
                    dx = x[j] - x[i]
                    dz = z[j] - z[i]
                    if dx * dx + dz * dz < r2max:
                        if k < cap:
                            nbr[i, k] = j
                        k += 1
        count[i] = k
        if k > cap:
            overflow = max(overflow, k)
    return overflow


@njit(cache=True, parallel=True)
def max_displacement(x, z, x_ref, z_ref):
    n = x.shape[0]
    m = 0.0
    for i in prange(n):
        dx = x[i] - x_ref[i]
        dz = z[i] - z_ref[i]
        m = max(m, dx * dx + dz * dz)
    return np.sqrt(m)


class NeighborList:
    """Verlet-style list: rebuilt when the largest displacement exceeds skin/2."""

    def __init__(self, n: int, radius: float, skin: float, box: tuple[float, float, float, float],
                 capacity: int = 48):
        self.radius = radius  # largest interaction radius served [m]
        self.skin = skin
        self.list_radius = radius + skin
        xmin, xmax, zmin, zmax = box
        self.xmin, self.zmin = xmin, zmin
        self.cell = self.list_radius
        self.nx = max(1, int(np.ceil((xmax - xmin) / self.cell)))
        self.nz = max(1, int(np.ceil((zmax - zmin) / self.cell)))
        self.cell_of = np.empty(n, dtype=np.int64)
        self.cell_start = np.empty(self.nx * self.nz + 1, dtype=np.int64)
        self.cell_items = np.empty(n, dtype=np.int64)
        self.nbr = np.empty((n, capacity), dtype=np.int32)
        self.count = np.zeros(n, dtype=np.int32)
        self.x_ref = np.empty(n)
        self.z_ref = np.empty(n)
        self.builds = 0
        self.stale = True  # no list yet

    def build(self, x: np.ndarray, z: np.ndarray) -> None:
        _bin(x, z, self.xmin, self.zmin, self.cell, self.nx, self.nz, self.cell_of, self.cell_start,
             self.cell_items)
        while True:
            need = _search(x, z, self.list_radius, self.nx, self.nz, self.cell_of, self.cell_start,
                           self.cell_items, self.nbr, self.count)
            if need == 0:
                break
            self.nbr = np.empty((len(x), int(need * 1.25) + 8), dtype=np.int32)
        self.x_ref[:] = x
        self.z_ref[:] = z
        self.builds += 1
        self.stale = False

    def ensure_valid(self, x: np.ndarray, z: np.ndarray) -> None:
        """Rebuild if any particle moved more than skin/2 since the last build."""
        if self.stale or max_displacement(x, z, self.x_ref, self.z_ref) > 0.5 * self.skin:
            self.build(x, z)
