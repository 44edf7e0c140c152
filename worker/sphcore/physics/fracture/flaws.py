"""Weibull flaw distribution of Benz & Asphaug (1995), dealt as in miluphcuda's ``weibullit``.

A brittle body of measure V (m^dim) with Weibull parameters k (m^-dim) and m carries
n(eps) = k V eps^m flaws with activation threshold below eps (Grady & Kipp 1980; B&A95).
Inverting for the j-th weakest flaw gives the thresholds

    eps_j = (j / (k V))^(1/m),   j = 1, 2, ...   (miluphcuda weibullit.c:520)

For a body of N_b particles, n_f = int(N_b ln N_b) flaws are dealt, each to a uniformly random
particle (repeats allowed), then each particle still without a flaw gets one more flaw, j
continuing past n_f (miluphcuda ``test_cases/nakamura/input/weibullit.c``; Spheral
``weibullFlawDistributionBenzAsphaug.cc`` deals the same thresholds). N ln N draws leave on
average about one particle empty (coupon collector), and give each particle ~ln N_b flaws.

The table is padded: row i holds particle i's thresholds sorted ascending, then +inf.
Memory: N x n_max x 8 bytes (1e6 particles, n_max ~ 35: ~280 MB), so ``max_per_particle``
bounds it. A cap keeps each particle's ``max_per_particle`` weakest flaws and drops (and
counts) the rest; miluphcuda's ``-M`` instead redraws the particle for such a flaw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class FlawTable:
    """Per-particle activation thresholds (padded layout read by the SPH loop).

    thresholds: (N, n_max) float64, row i ascending over its first n_flaws[i] entries, +inf after.
    n_flaws:    (N,) int32, flaws of particle i (0 for particles of bodies without flaws).
    n_max:      row width actually used (max flaws of any particle, at most the cap).
    capped:     number of flaws dropped by the cap (0 without a cap).
    """

    thresholds: np.ndarray
    n_flaws: np.ndarray
    n_max: int
    capped: int


def weibull_threshold(j: np.ndarray | float, volume: float, k: float, m: float) -> np.ndarray:
    """eps_j = (j / (k V))^(1/m) (B&A95; miluphcuda weibullit.c), j counted from 1."""
    return np.power(np.asarray(j, dtype=np.float64) / (k * volume), 1.0 / m)


def deal_flaws(
    body_index: np.ndarray,
    volume: float,
    k: float,
    m: float,
    n_particles_total: int,
    rng: np.random.Generator,
    max_per_particle: int | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Deal the flaws of one body (global particle indices ``body_index``).

    Returns ``(particle, slot, thresholds, counts, dropped)``, flaws in j order: flaw f sits on
    ``particle[f]`` at position ``slot[f]`` of its row, its rank among that particle's flaws
    (thresholds grow with j, so rows filled by slot are sorted). ``counts`` is the
    (n_particles_total,) int64 number of flaws kept per particle (zero outside the body) and
    ``dropped`` the number removed by the cap.
    """
    body_index = np.asarray(body_index, dtype=np.int64)
    n_body = body_index.size
    if n_body == 0:
        empty = np.empty(0, dtype=np.int64)
        return empty, empty, np.empty(0), np.zeros(n_particles_total, dtype=np.int64), 0
    n_random = int(n_body * np.log(n_body))
    owner = rng.integers(0, n_body, size=n_random, dtype=np.int64)  # local index, flaw j = f + 1
    received = np.bincount(owner, minlength=n_body)
    empty_particles = np.flatnonzero(received == 0)
    empty_particles = empty_particles[rng.permutation(empty_particles.size)]
    owner = np.concatenate([owner, empty_particles])
    received[empty_particles] = 1

    slot = _rank_on_owner(owner, n_body)
    j = np.arange(1, owner.size + 1, dtype=np.float64)
    dropped = 0
    if max_per_particle is not None:
        keep = slot < max_per_particle
        dropped = int(owner.size - np.count_nonzero(keep))
        if dropped:
            owner, slot, j = owner[keep], slot[keep], j[keep]
        np.minimum(received, max_per_particle, out=received)
    counts = np.zeros(n_particles_total, dtype=np.int64)
    counts[body_index] = received
    return body_index[owner], slot, weibull_threshold(j, volume, k, m), counts, dropped


@njit(cache=True)
def _rank_on_owner(owner: np.ndarray, n_owners: int) -> np.ndarray:
    """slot[f] = number of flaws before f (in j order) on the same particle: O(n), no sort."""
    seen = np.zeros(n_owners, dtype=np.int64)
    slot = np.empty(owner.size, dtype=np.int64)
    for f in range(owner.size):
        slot[f] = seen[owner[f]]
        seen[owner[f]] += 1
    return slot


#: flaws drawn per block by the streaming dealer (32 MB of int64/float64 temporaries at most)
BLOCK = 1 << 20


@njit(cache=True)
def _count_block(owner, received):
    for f in range(owner.size):
        received[owner[f]] += 1


@njit(cache=True)
def _fill_block(table, seen, body_index, owner, thresholds, cap):
    """Write one block of flaws (j order) into their owners' rows; returns the number dropped by ``cap``."""
    dropped = 0
    for f in range(owner.size):
        o = owner[f]
        k = seen[o]
        seen[o] = k + 1
        if k < cap:
            table[body_index[o], k] = thresholds[f]
        else:
            dropped += 1
    return dropped


def make_flaw_table(
    bodies: list[tuple[np.ndarray, float, float, float]],
    n_particles: int,
    dim: int,
    seed: int,
    max_per_particle: int | None = None,
) -> FlawTable:
    """Build the padded flaw table for all brittle bodies.

    ``bodies``: one ``(particle indices, V [m^dim], k [m^-dim], m)`` per body with flaws; the
    index sets must be disjoint. Bodies are dealt in list order from one ``PCG64(seed)`` stream,
    so a seed gives one table (no threads involved).

    The table is the one ``deal_flaws`` gives, bit for bit, but dealt in two streaming passes of
    ``BLOCK`` flaws so that no N ln N-sized temporary exists: pass 1 draws the owners and counts
    them (row widths, empty particles), pass 2 replays the same draws from the saved generator
    state and writes each flaw straight into its row. Memory: the table plus O(N + BLOCK).
    """
    if dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim}")
    if max_per_particle is not None and max_per_particle < 1:
        raise ValueError("max_per_particle must be >= 1")
    rng = np.random.Generator(np.random.PCG64(seed))
    owned = np.zeros(n_particles, dtype=bool)
    checked = []
    for index, volume, k, m in bodies:
        index = np.asarray(index, dtype=np.int64)
        if index.size and (index.min() < 0 or index.max() >= n_particles):
            raise ValueError("body particle index out of range")
        if np.any(owned[index]) or np.unique(index).size != index.size:
            raise ValueError("bodies with flaws must have disjoint particle index sets")
        if not (volume > 0.0 and k > 0.0 and m > 0.0):
            raise ValueError("body measure V, Weibull k and m must be positive")
        owned[index] = True
        checked.append((index, volume, k, m))
    del owned

    # pass 1: counts per particle and the empty particles' order (the draws are replayed in pass 2)
    n_flaws = np.zeros(n_particles, dtype=np.int32)
    plans = []
    for index, volume, k, m in checked:
        n_body = index.size
        if n_body == 0:
            continue
        n_random = int(n_body * np.log(n_body))
        state = rng.bit_generator.state
        received = np.zeros(n_body, dtype=np.int64)
        for f0 in range(0, n_random, BLOCK):
            _count_block(rng.integers(0, n_body, size=min(BLOCK, n_random - f0), dtype=np.int64), received)
        empty_particles = np.flatnonzero(received == 0)
        empty_particles = empty_particles[rng.permutation(empty_particles.size)]
        received[empty_particles] = 1
        if max_per_particle is not None:
            np.minimum(received, max_per_particle, out=received)
        n_flaws[index] = received.astype(np.int32)
        plans.append((index, volume, k, m, n_random, state, empty_particles))
        del received
    n_max = int(n_flaws.max()) if n_particles else 0

    # pass 2: replay the draws into the table (rows fill in j order, so they are sorted)
    table = np.full((n_particles, n_max), np.inf)
    cap = max_per_particle if max_per_particle is not None else n_max + 1
    dropped = 0
    after = rng.bit_generator.state
    for index, volume, k, m, n_random, state, empty_particles in plans:
        rng.bit_generator.state = state
        seen = np.zeros(index.size, dtype=np.int64)
        for f0 in range(0, n_random, BLOCK):
            owner = rng.integers(0, index.size, size=min(BLOCK, n_random - f0), dtype=np.int64)
            j = np.arange(f0 + 1, f0 + owner.size + 1, dtype=np.float64)
            dropped += _fill_block(table, seen, index, owner, weibull_threshold(j, volume, k, m), cap)
        j = np.arange(n_random + 1, n_random + empty_particles.size + 1, dtype=np.float64)
        dropped += _fill_block(table, seen, index, empty_particles, weibull_threshold(j, volume, k, m), cap)
    rng.bit_generator.state = after
    return FlawTable(table, n_flaws, n_max, dropped)


def make_flaw_table_reference(
    bodies: list[tuple[np.ndarray, float, float, float]],
    n_particles: int,
    dim: int,
    seed: int,
    max_per_particle: int | None = None,
) -> FlawTable:
    """The table from ``deal_flaws`` in one piece (holds all N ln N flaws at once; tests compare with it)."""
    rng = np.random.Generator(np.random.PCG64(seed))
    dealt = [deal_flaws(np.asarray(index, dtype=np.int64), volume, k, m, n_particles, rng, max_per_particle)
             for index, volume, k, m in bodies]
    n_flaws = np.zeros(n_particles, dtype=np.int32)
    for _, _, _, counts, _ in dealt:
        n_flaws += counts.astype(np.int32)
    n_max = int(n_flaws.max()) if n_particles else 0
    table = np.full((n_particles, n_max), np.inf)
    for particle, slot, thresholds, _, _ in dealt:
        table[particle, slot] = thresholds
    return FlawTable(table, n_flaws, n_max, sum(d[4] for d in dealt))
