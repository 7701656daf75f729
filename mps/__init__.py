"""MPS: a two-phase (solid-liquid) Moving Particle Semi-implicit simulator.

The package is organised as PySPH/Oceananigans-style layers:

* :mod:`mps.scene`      scene YAML -> validated, frozen :class:`~mps.scene.Scene`
* :mod:`mps.layouts`    named tank layouts (walls, wet region, bed line) from scene data
* :mod:`mps.geometry`   lattice fill of walls, dummy layers and fluid regions
* :mod:`mps.state`      struct-of-arrays particle state
* :mod:`mps.neighbors`  cell-list neighbour search
* :mod:`mps.terms`      one file per physical term (numba kernels)
* :mod:`mps.pressure`   PPE assembly (CSR) and solvers
* :mod:`mps.schemes`    named schemes = choices of terms
* :mod:`mps.step`       the one place that states the order of a time step
* :mod:`mps.probes`     gauges and diagnostics
* :mod:`mps.checks`     blow-up watches
* :mod:`mps.store`      the Zarr store contract
* :mod:`mps.run`        the driver (time loop, output schedule)
"""

__version__ = "0.1.0"

KIND_LIQUID = 0
KIND_SOLID = 1
KIND_WALL = 2
KIND_DUMMY = 3
KIND_NAMES = ("liquid", "solid", "wall", "dummy")
