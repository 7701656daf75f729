"""Blow-up watches: what the engine measures every step and when it stops a run.

A tripped watch raises :class:`BlowUp` naming the step, the time and the cause; the driver
then keeps the last state for diagnosis in a store marked ``complete = false`` and the CLI
exits non-zero. A blow-up is never written as a result.

Watches (bounds in the scene's ``checks`` section):

* ``non_finite``: NaN or Inf in any fluid position or velocity;
* ``speed``: v_max above ``max_speed_m_s`` (default 4 sqrt(2 g dz) with dz the height of the
  scene: four times the speed of a free fall over the whole tank);
* ``outside_tank``: a fluid particle beyond the walls' x range, below the lowest wall or more
  than ``headroom_m`` above the highest wall or fluid;
* ``wall_leak``: a fluid particle inside a wall deeper than its first layer;
* ``pnd``: max n*/n0 over fluid above ``max_pnd_ratio``;
* ``solver``: the PPE solver did not reach its tolerance within ``max_iterations``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from mps import KIND_SOLID


class BlowUp(RuntimeError):
    def __init__(self, step: int, time: float, cause: str, detail: str):
        self.step, self.time, self.cause, self.detail = step, time, cause, detail
        super().__init__(f"blow-up at step {step}, t = {time:.6f} s: {cause} ({detail})")


@dataclass(frozen=True)
class Bounds:
    max_speed: float
    max_pnd_ratio: float
    box: tuple[float, float, float, float]  # xmin, xmax, zmin, zmax of the tank


@njit(cache=True)
def fluid_watch(x, z, u, w, kind, n_star, n0, xmin, xmax, zmin, zmax,
                grid_x0, grid_z0, d0, layer, contained):
    """One pass over fluid particles: (finite, v_max, outside, leaks, max n*/n0).

    ``contained[k]`` receives the number of particles of kind k that are finite, inside the
    tank and not inside a wall (fixed wall and dummy particles always count): the particle
    count the conservation check follows step by step.
    """
    finite = True
    v2max = 0.0
    outside = 0
    leaks = 0
    ratio = 0.0
    nx, nz = layer.shape
    for k in range(contained.shape[0]):
        contained[k] = 0
    for i in range(x.shape[0]):
        if kind[i] > KIND_SOLID:
            contained[kind[i]] += 1
            continue
        xi, zi = x[i], z[i]
        v2 = u[i] * u[i] + w[i] * w[i]
        if not (np.isfinite(xi) and np.isfinite(zi) and np.isfinite(v2)):
            finite = False
            continue
        v2max = max(v2max, v2)
        escaped = False
        if xi < xmin or xi > xmax or zi < zmin or zi > zmax:
            outside += 1
            escaped = True
        a = int(np.floor((xi - grid_x0) / d0))
        b = int(np.floor((zi - grid_z0) / d0))
        if 0 <= a < nx and 0 <= b < nz and layer[a, b] >= 2:
            leaks += 1
            escaped = True
        if not escaped:
            contained[kind[i]] += 1
        ratio = max(ratio, n_star[i] / n0)
    return finite, np.sqrt(v2max), outside, leaks, ratio


def default_max_speed(gravity: float, height: float) -> float:
    return 4.0 * math.sqrt(2.0 * max(gravity, 1e-12) * height)
