"""Physical terms, one file each: a thin ``@njit`` loop over pure pointwise functions.

Every kernel takes arrays and scalars only, writes into preallocated outputs, never raises,
allocates or does I/O. Pair loops run over the neighbour list and filter by their own r_e.

The kernels with a neighbour loop take the particles in the order ``visit`` (``for q in
prange(n): i = visit[q]``; :func:`balanced_order`). Each particle's result is computed alone,
so the order changes no bit of it; it decides only which thread computes which particle.
"""

import numpy as np

from mps import KIND_SOLID

ORDER_BLOCK = 64  # consecutive particle indices kept together in balanced_order


def balanced_order(kind: np.ndarray, block: int = ORDER_BLOCK) -> np.ndarray:
    """The particles as the kernels' parallel loops should visit them: blocks of ``block``
    consecutive fluid indices and blocks of consecutive wall, dummy or excluded indices,
    merged so that every stretch of the order holds the two in their overall proportion.

    Why: numba gives each thread one contiguous share of a loop, and the builders put fluid
    first and walls last, so in index order the last thread got the walls, which skip the
    work (landslide at d0 = 1 cm: 7,836 fluid particles in the first half, 4,287 in the
    second). Measured on its state at t = 1 s, 2 threads, same process: viscosity 2.60 ->
    2.01 ms, pressure gradient 0.80 -> 0.62, PND and pairs 1.81 -> 1.55, collision 0.46 ->
    0.37; one thread unchanged (blocks keep the memory access sequential; the neighbour
    list's cell order balanced as well but cost up to 12% on one thread)."""
    busy = np.flatnonzero(kind <= KIND_SOLID)
    idle = np.flatnonzero(kind > KIND_SOLID)
    blocks = [busy[k:k + block] for k in range(0, len(busy), block)]
    blocks += [idle[k:k + block] for k in range(0, len(idle), block)]
    n_busy = -(-len(busy) // block)
    n_idle = len(blocks) - n_busy
    rank = np.concatenate([(np.arange(n_busy) + 0.5) / max(n_busy, 1), (np.arange(n_idle) + 0.5) / max(n_idle, 1)])
    picked = np.argsort(rank, kind="stable")
    if len(picked) == 0:
        return np.zeros(0, dtype=np.int64)
    return np.concatenate([blocks[k] for k in picked]).astype(np.int64)
