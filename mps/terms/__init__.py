"""Physical terms, one file each: a thin ``@njit`` loop over pure pointwise functions.

Every kernel takes arrays and scalars only, writes into preallocated outputs, never raises,
allocates or does I/O. Pair loops run over the neighbour list and filter by their own r_e.
"""
