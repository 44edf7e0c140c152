"""Fragment identification: friends-of-friends over the particles that are not fully damaged.

Two particles with D < 1 belong to one fragment when a chain of such particles joins them with
every link shorter than the linking length (as miluphcuda ``utils/postprocessing/
identify_fragments.py`` and Spheral ``identifyFragments.py`` do; the linking length is usually
about the smoothing length). Particles with D >= 1 are debris and carry label -1.

The fast path is O(N): a hashed cell list of cell size ~L (any extent, no dense grid), a
half-shell sweep over neighbouring cells, and union-find that always links the larger root
under the smaller one, so every fragment's root is its smallest particle index whatever order
the pairs are visited in. Fragments are numbered by mass, descending (ties: smallest index).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class Fragments:
    """labels (N,) int64 (-1: D >= 1), count, masses (descending), com_velocities (count, dim)
    in the same order, largest_fraction = masses[0] / total input mass."""

    labels: np.ndarray
    count: int
    masses: np.ndarray
    com_velocities: np.ndarray
    largest_fraction: float

    def cumulative_distribution(self) -> tuple[np.ndarray, np.ndarray]:
        """(m, N(>=m)): each fragment mass, descending, and how many fragments weigh at least that."""
        n_at_least = np.searchsorted(-self.masses, -self.masses, side="right").astype(np.int64)
        return self.masses.copy(), n_at_least


def find_fragments(
    position: np.ndarray, mass: np.ndarray, velocity: np.ndarray, damage: np.ndarray, linking_length: float
) -> Fragments:
    """Friends-of-friends fragments of the particles with D < 1 (links strictly shorter than L)."""
    position, mass, velocity, damage = _check(position, mass, velocity, damage, linking_length)
    intact = np.flatnonzero(damage < 1.0)
    root = _friends_of_friends(np.ascontiguousarray(position[intact]), float(linking_length))
    is_root = root == np.arange(intact.size)
    component = (np.cumsum(is_root) - 1)[root]
    return _assemble(intact, component, int(np.count_nonzero(is_root)), mass, velocity)


def find_fragments_brute_force(
    position: np.ndarray, mass: np.ndarray, velocity: np.ndarray, damage: np.ndarray, linking_length: float
) -> Fragments:
    """O(N^2) numpy reference for ``find_fragments`` (tests only): all pair distances, then a
    breadth-first search started from each unvisited particle in index order."""
    position, mass, velocity, damage = _check(position, mass, velocity, damage, linking_length)
    intact = np.flatnonzero(damage < 1.0)
    x = position[intact]
    linked = np.sum((x[:, None, :] - x[None, :, :]) ** 2, axis=-1) < linking_length**2
    component = np.full(intact.size, -1, dtype=np.int64)
    count = 0
    for start in range(intact.size):
        if component[start] >= 0:
            continue
        component[start] = count
        frontier = np.array([start])
        while frontier.size:
            reached = np.flatnonzero(linked[frontier].any(axis=0) & (component < 0))
            component[reached] = count
            frontier = reached
        count += 1
    return _assemble(intact, component, count, mass, velocity)


def _check(position, mass, velocity, damage, linking_length):
    position = np.asarray(position, dtype=np.float64)
    mass = np.asarray(mass, dtype=np.float64)
    velocity = np.asarray(velocity, dtype=np.float64)
    damage = np.asarray(damage, dtype=np.float64)
    if position.ndim != 2 or position.shape[1] not in (1, 2, 3):
        raise ValueError("position must have shape (N, dim), dim in 1..3")
    n = position.shape[0]
    if mass.shape != (n,) or damage.shape != (n,) or velocity.shape != position.shape:
        raise ValueError("mass, damage must be (N,) and velocity (N, dim) like position")
    if not linking_length > 0.0:
        raise ValueError("linking_length must be positive")
    return position, mass, velocity, damage


def _assemble(intact, component, count, mass, velocity) -> Fragments:
    """Order components (numbered by smallest member) by mass, descending, and sum their momenta."""
    m = mass[intact]
    masses = np.bincount(component, weights=m, minlength=count)
    momentum = np.stack(
        [np.bincount(component, weights=m * velocity[intact, d], minlength=count) for d in range(velocity.shape[1])],
        axis=1,
    ).reshape(count, velocity.shape[1])
    order = np.argsort(-masses, kind="stable")
    rank = np.empty(count, dtype=np.int64)
    rank[order] = np.arange(count)
    labels = np.full(mass.size, -1, dtype=np.int64)
    labels[intact] = rank[component]
    masses = masses[order]
    total = mass.sum()
    largest = float(masses[0] / total) if count and total > 0.0 else 0.0
    return Fragments(labels, count, masses, momentum[order] / masses[:, None], largest)


@njit(cache=True, fastmath=False)
def _find(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]  # path halving
        a = parent[a]
    return a


@njit(cache=True, fastmath=False)
def _union(parent, a, b):
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra < rb:
        parent[rb] = ra
    elif rb < ra:
        parent[ra] = rb


@njit(cache=True, fastmath=False)
def _cell_slot(keys, cell_id, cx, cy, cz, mask):
    """Open-addressing slot of cell (cx, cy, cz): its own slot, or the empty slot where it belongs."""
    h = ((cx * 73856093) ^ (cy * 19349663) ^ (cz * 83492791)) & mask
    while cell_id[h] >= 0 and not (keys[h, 0] == cx and keys[h, 1] == cy and keys[h, 2] == cz):
        h = (h + 1) & mask
    return h


@njit(cache=True, fastmath=False)
def _linked_pairs(x, member, first, last_a, start_b, last_b, limit2, parent, same_cell):
    """Link the pairs closer than sqrt(limit2) between two cells' slot ranges (within one if same_cell)."""
    dim = x.shape[1]
    for a in range(first, last_a):
        b0 = a + 1 if same_cell else start_b
        for b in range(b0, last_b):
            r2 = 0.0
            for d in range(dim):
                dx = x[a, d] - x[b, d]
                r2 += dx * dx
            if r2 < limit2:
                _union(parent, member[a], member[b])


@njit(cache=True, fastmath=False)
def _friends_of_friends(position, linking_length):
    """Root (smallest member index) of each particle's friends-of-friends group."""
    n, dim = position.shape
    parent = np.arange(n)
    if n == 0:
        return parent
    # cells a little wider than L, so rounding in (x - lo) / size cannot separate a linked pair by two cells
    size = linking_length * (1.0 + 1e-12) + 1e-15 * np.abs(position).max()
    cell = np.zeros((n, 3), dtype=np.int64)
    for d in range(dim):
        lo = position[:, d].min()
        if (position[:, d].max() - lo) / size > 2.0**60:
            raise ValueError("linking length too small for the extent of the cloud")
        for i in range(n):
            cell[i, d] = np.int64(np.floor((position[i, d] - lo) / size))
    n_slots = 1
    while n_slots < 2 * n:
        n_slots *= 2
    mask = n_slots - 1
    keys = np.empty((n_slots, 3), dtype=np.int64)
    cell_id = np.full(n_slots, -1, dtype=np.int64)
    particle_cell = np.empty(n, dtype=np.int64)
    n_cells = 0
    for i in range(n):
        h = _cell_slot(keys, cell_id, cell[i, 0], cell[i, 1], cell[i, 2], mask)
        if cell_id[h] < 0:
            keys[h] = cell[i]
            cell_id[h] = n_cells
            n_cells += 1
        particle_cell[i] = cell_id[h]
    # particles sorted by cell (counting sort), coordinates copied in that order for locality
    start = np.zeros(n_cells + 1, dtype=np.int64)
    for i in range(n):
        start[particle_cell[i] + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    member = np.empty(n, dtype=np.int64)
    coord = np.empty((n_cells, 3), dtype=np.int64)
    for i in range(n):
        c = particle_cell[i]
        member[fill[c]] = i
        fill[c] += 1
        coord[c] = cell[i]
    x = np.empty((n, dim))
    for s in range(n):
        x[s] = position[member[s]]
    # half shell: the offsets lexicographically after (0, 0, 0) within the used dimensions
    offsets = np.zeros((13, 3), dtype=np.int64)
    n_offsets = 0
    for ox in range(-1, 2):
        for oy in range(-1, 2) if dim > 1 else range(0, 1):
            for oz in range(-1, 2) if dim > 2 else range(0, 1):
                if ox > 0 or (ox == 0 and (oy > 0 or (oy == 0 and oz > 0))):
                    offsets[n_offsets, 0] = ox
                    offsets[n_offsets, 1] = oy
                    offsets[n_offsets, 2] = oz
                    n_offsets += 1
    limit2 = linking_length * linking_length
    for c in range(n_cells):
        _linked_pairs(x, member, start[c], start[c + 1], 0, start[c + 1], limit2, parent, True)
        for o in range(n_offsets):
            nx = coord[c, 0] + offsets[o, 0]
            ny = coord[c, 1] + offsets[o, 1]
            nz = coord[c, 2] + offsets[o, 2]
            nc = cell_id[_cell_slot(keys, cell_id, nx, ny, nz, mask)]
            if nc >= 0:
                _linked_pairs(x, member, start[c], start[c + 1], start[nc], start[nc + 1], limit2, parent, False)
    for i in range(n):
        parent[i] = _find(parent, i)
    return parent
