"""Cell-list neighbour search, O(N).

Particles are binned into a dense grid of cubic cells of side >= the largest interaction radius and
sorted by cell with a counting sort.  A gather loop then visits the 3^D cells around each particle.
The grid is enlarged (never the cutoff reduced) when the particles' bounding box would need more
than ``4 N`` cells, so memory stays O(N) when bodies fly apart.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def grid_for(x, radius, periodic_lo, periodic_hi):
    """Grid origin, cell size and cell counts (3 entries; unused dims have 1 cell).

    In 1D with a periodic domain [lo, hi) the grid spans exactly the domain.
    """
    n, dim = x.shape
    lo = np.zeros(3)
    hi = np.zeros(3)
    for d in range(dim):
        lo[d] = x[0, d]
        hi[d] = x[0, d]
    for i in range(n):
        for d in range(dim):
            v = x[i, d]
            if v < lo[d]:
                lo[d] = v
            if v > hi[d]:
                hi[d] = v
    ncell = np.ones(3, dtype=np.int64)
    if periodic_hi > periodic_lo:
        length = periodic_hi - periodic_lo
        lo[0] = periodic_lo
        nc = int(length // radius)
        if nc < 3:
            nc = 1  # every particle sees every other: fall back to one cell
        ncell[0] = nc
        return lo, length / nc, ncell
    size = radius
    limit = 4.0 * n + 64
    while True:  # enlarge cells until the dense grid has O(N) cells
        total = 1.0
        for d in range(dim):
            total *= float(int((hi[d] - lo[d]) / size) + 1)
        if total <= limit:
            break
        size *= 1.0 + max(0.1, (total / limit) ** (1.0 / dim) - 1.0)
    for d in range(dim):
        ncell[d] = int((hi[d] - lo[d]) / size) + 1
    return lo, size, ncell


@njit(cache=True)
def build_cells(x, lo, size, ncell):
    """Counting sort of particles by cell: returns (cell_start[ncells+1], order[n], cell_of[n])."""
    n, dim = x.shape
    total = ncell[0] * ncell[1] * ncell[2]
    cell_of = np.empty(n, dtype=np.int64)
    counts = np.zeros(total + 1, dtype=np.int64)
    for i in range(n):
        c = 0
        stride = 1
        for d in range(dim):
            k = int((x[i, d] - lo[d]) / size)
            if k < 0:
                k = 0
            if k >= ncell[d]:
                k = ncell[d] - 1
            c += k * stride
            stride *= ncell[d]
        cell_of[i] = c
        counts[c + 1] += 1
    for c in range(total):
        counts[c + 1] += counts[c]
    start = counts.copy()
    order = np.empty(n, dtype=np.int64)
    fill = counts[:-1].copy()
    for i in range(n):
        c = cell_of[i]
        order[fill[c]] = i
        fill[c] += 1
    return start, order, cell_of


@njit(cache=True)
def neighbour_lists(x, radius, periodic_lo, periodic_hi):
    """All pairs closer than ``radius`` per particle (testing and analysis; the solver gathers in place).

    Returns (offsets[n+1], neighbours[...]) in CSR form, each row sorted.
    """
    n, dim = x.shape
    lo, size, ncell = grid_for(x, radius, periodic_lo, periodic_hi)
    start, order, cell_of = build_cells(x, lo, size, ncell)
    periodic = periodic_hi > periodic_lo
    length = periodic_hi - periodic_lo
    counts = np.zeros(n + 1, dtype=np.int64)
    out = []
    r2max = radius * radius
    for i in range(n):
        ci = np.zeros(3, dtype=np.int64)
        rem = cell_of[i]
        for d in range(dim):
            ci[d] = rem % ncell[d]
            rem //= ncell[d]
        row = []
        for oz in range(-1 if dim > 2 else 0, 2 if dim > 2 else 1):
            for oy in range(-1 if dim > 1 else 0, 2 if dim > 1 else 1):
                for ox in range(-1, 2):
                    cx = ci[0] + ox
                    if periodic:
                        if ncell[0] == 1 and ox != 0:
                            continue
                        cx = cx % ncell[0]
                    elif cx < 0 or cx >= ncell[0]:
                        continue
                    cy = ci[1] + oy
                    cz = ci[2] + oz
                    if cy < 0 or cy >= ncell[1] or cz < 0 or cz >= ncell[2]:
                        continue
                    c = cx + ncell[0] * (cy + ncell[1] * cz)
                    for k in range(start[c], start[c + 1]):
                        j = order[k]
                        if j == i:
                            continue
                        r2 = 0.0
                        for d in range(dim):
                            dx = x[i, d] - x[j, d]
                            if periodic and d == 0:
                                if dx > 0.5 * length:
                                    dx -= length
                                elif dx < -0.5 * length:
                                    dx += length
                            r2 += dx * dx
                        if r2 < r2max:
                            row.append(j)
        row.sort()
        counts[i + 1] = counts[i] + len(row)
        for j in row:
            out.append(j)
    nb = np.empty(len(out), dtype=np.int64)
    for k in range(len(out)):
        nb[k] = out[k]
    return counts, nb
