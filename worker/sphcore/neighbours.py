"""Cell-list neighbour search, O(N).

Particles are binned into a dense grid of cubic cells of side >= the kernel support times the h the grid
serves (``grid_h``) and sorted by cell with a counting sort.  A pair loop then visits the 3^D cells around
each particle.  The grid is enlarged (never the cutoff reduced) when the binned particles' bounding box
would need more than ``MAX_CELLS_PER_PARTICLE`` N cells, so memory stays O(N) when bodies fly apart.

Where a few particles have a much larger h than the rest (the expanding ejecta of an impact), a grid sized
by the largest h would make every particle scan many times its neighbours.  Plans whose pair loops can
take them (``sphcore.codegen.wide_split``) bin only the particles with h <= the grid's h ("narrow") and
keep the others ("wide") in a list after the last cell, which a pass of their own searches with a stencil
as wide as their h needs.
"""

from __future__ import annotations

import numpy as np
from numba import njit


#: the dense grid's cap: at most this many cells per particle (8 bytes each) before the cells are enlarged
MAX_CELLS_PER_PARTICLE = 16
#: particles with h above this multiple of the mean h are wide (when the largest h exceeds it)
WIDE_H = 1.1


@njit(cache=True)
def grid_h(h, wide_ratio):
    """The h the cell grid serves: the largest h, or ``wide_ratio`` times the mean h where the largest is above
    that (``wide_ratio = inf``: always the largest, every particle narrow)."""
    hmax = 0.0
    hsum = 0.0
    for i in range(h.size):
        hsum += h[i]
        if h[i] > hmax:
            hmax = h[i]
    cut = wide_ratio * hsum / max(h.size, 1)
    return cut if cut < hmax else hmax  # a NaN h (the guards report it) leaves the largest finite h


@njit(cache=True)
def grid_for(x, h, hcut, radius, periodic_lo, periodic_hi):
    """Grid origin, cell sizes and cell counts (3 entries each; unused dims have 1 cell) for the narrow particles
    (h <= hcut; at least one).

    Axis d is periodic on [periodic_lo[d], periodic_hi[d]) where periodic_hi[d] > periodic_lo[d]: its cells
    span exactly that domain (one cell where fewer than 3 would fit). The other axes share one cell size, at
    least ``radius``, enlarged until the dense grid has O(N) cells.
    """
    n, dim = x.shape
    lo = np.zeros(3)
    hi = np.zeros(3)
    for d in range(dim):
        lo[d] = np.inf
        hi[d] = -np.inf
    for i in range(n):
        if h[i] > hcut:
            continue
        for d in range(dim):
            v = x[i, d]
            if v < lo[d]:
                lo[d] = v
            if v > hi[d]:
                hi[d] = v
    ncell = np.ones(3, dtype=np.int64)
    size = np.full(3, radius)
    fixed = 1.0  # cells of the periodic axes
    free = 0
    for d in range(dim):
        if periodic_hi[d] > periodic_lo[d]:
            length = periodic_hi[d] - periodic_lo[d]
            lo[d] = periodic_lo[d]
            nc = int(length // radius)
            if nc < 3:
                nc = 1  # every particle sees every other along d: fall back to one cell
            ncell[d] = nc
            size[d] = length / nc
            fixed *= nc
        else:
            free += 1
    if free == 0:
        return lo, size, ncell
    s = radius
    limit = MAX_CELLS_PER_PARTICLE * n + 64.0
    while True:
        total = fixed
        for d in range(dim):
            if not periodic_hi[d] > periodic_lo[d]:
                total *= float(int((hi[d] - lo[d]) / s) + 1)
        if total <= limit:
            break
        s *= 1.0 + max(0.1, (total / limit) ** (1.0 / free) - 1.0)
    for d in range(dim):
        if not periodic_hi[d] > periodic_lo[d]:
            ncell[d] = int((hi[d] - lo[d]) / s) + 1
            size[d] = s
    return lo, size, ncell


@njit(cache=True)
def build_cells(x, h, hcut, lo, size, ncell):
    """Counting sort of particles by cell: returns (cell_start[ncells+2], order[n], cell_of[n]), each cell's
    particles in index order.

    The wide particles (h > hcut) take the extra range cell_start[ncells] .. cell_start[ncells+1], sorted by
    their first coordinate (ties in index order), with cell_of = ncells.  One array of cell counts: filled
    from the back, each cell's end pointer ends at the cell's start."""
    n, dim = x.shape
    total = ncell[0] * ncell[1] * ncell[2]
    cell_of = np.empty(n, dtype=np.int64)
    start = np.zeros(total + 2, dtype=np.int64)
    for i in range(n):
        if h[i] > hcut:
            cell_of[i] = total
            start[total] += 1
            continue
        c = 0
        stride = 1
        for d in range(dim):
            k = int((x[i, d] - lo[d]) / size[d])
            if k < 0:
                k = 0
            if k >= ncell[d]:
                k = ncell[d] - 1
            c += k * stride
            stride *= ncell[d]
        cell_of[i] = c
        start[c] += 1
    for c in range(total):  # start[c] = end of cell c
        start[c + 1] += start[c]
    start[total + 1] = n
    order = np.empty(n, dtype=np.int64)
    for i in range(n - 1, -1, -1):
        c = cell_of[i]
        start[c] -= 1
        order[start[c]] = i
    w0 = start[total]
    if w0 < n:
        key = np.empty(n - w0)
        for k in range(n - w0):
            key[k] = x[order[w0 + k], 0]
        order[w0:] = order[w0:][np.argsort(key, kind="mergesort")]
    return start, order, cell_of


@njit(cache=True)
def cell_grid(x, h, wide_ratio, support, periodic_lo, periodic_hi):
    """The grid the pair passes take, as the generated ``rhs`` builds it (names in sphcore.codegen.GRID_ARRAYS):
    (start, order, cell_of, ncell, lo, size) for cells of side >= ``support`` times ``grid_h(h, wide_ratio)``."""
    hcut = grid_h(h, wide_ratio)
    lo, size, ncell = grid_for(x, h, hcut, support * hcut, periodic_lo, periodic_hi)
    start, order, cell_of = build_cells(x, h, hcut, lo, size, ncell)
    return start, order, cell_of, ncell, lo, size


@njit(cache=True)
def neighbour_lists(x, radius, periodic_lo, periodic_hi):
    """All pairs closer than ``radius`` per particle (testing and analysis; the solver gathers in place);
    ``periodic_lo``/``periodic_hi`` as in :func:`grid_for`.

    Returns (offsets[n+1], neighbours[...]) in CSR form, each row sorted.
    """
    n, dim = x.shape
    h = np.zeros(n)  # every particle narrow
    lo, size, ncell = grid_for(x, h, 0.0, radius, periodic_lo, periodic_hi)
    start, order, cell_of = build_cells(x, h, 0.0, lo, size, ncell)
    counts = np.zeros(n + 1, dtype=np.int64)
    out = []
    r2max = radius * radius
    span = np.ones(3, dtype=np.int64)  # offsets -1..1 along the axes in use
    for d in range(dim):
        span[d] = 3
    for i in range(n):
        ci = np.zeros(3, dtype=np.int64)
        rem = cell_of[i]
        for d in range(dim):
            ci[d] = rem % ncell[d]
            rem //= ncell[d]
        row = []
        for o in range(span[0] * span[1] * span[2]):
            off = (o % span[0], (o // span[0]) % span[1], o // (span[0] * span[1]))
            c = 0
            stride = 1
            skip = False
            for d in range(3):
                k = ci[d] + (off[d] - 1 if span[d] == 3 else 0)
                if periodic_hi[d] > periodic_lo[d]:
                    if ncell[d] == 1 and k != ci[d]:
                        skip = True
                    k = k % ncell[d]
                elif k < 0 or k >= ncell[d]:
                    skip = True
                c += k * stride
                stride *= ncell[d]
            if skip:
                continue
            for kk in range(start[c], start[c + 1]):
                j = order[kk]
                if j == i:
                    continue
                r2 = 0.0
                for d in range(dim):
                    dx = x[i, d] - x[j, d]
                    if periodic_hi[d] > periodic_lo[d]:
                        length = periodic_hi[d] - periodic_lo[d]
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
