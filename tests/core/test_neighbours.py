"""Cell-list neighbour search (sphcore.neighbours) against brute force, as exact sets."""

import numpy as np
import pytest

from sphcore.neighbours import MAX_CELLS_PER_PARTICLE, build_cells, grid_for, grid_h, neighbour_lists

def bounds(periodic=None):
    """(lo[3], hi[3]) for grid_for from {axis: (lo, hi)}, or (lo, hi) for x alone."""
    lo, hi = np.zeros(3), np.zeros(3)
    if periodic is not None:
        for a, (l_, h_) in (periodic.items() if isinstance(periodic, dict) else {0: periodic}.items()):
            lo[a], hi[a] = l_, h_
    return lo, hi


NO_PERIODIC = bounds()


def grid(x, radius, periodic_lo, periodic_hi):
    """grid_for with every particle narrow."""
    return grid_for(x, np.zeros(len(x)), 0.0, radius, periodic_lo, periodic_hi)


def brute_force(x, radius, periodic=None):
    """Rows of j != i with |x_i - x_j| < radius (minimum image along each periodic axis)."""
    d = x[:, None, :] - x[None, :, :]
    lo, hi = bounds(periodic)
    for a in range(x.shape[1]):
        if hi[a] > lo[a]:
            length = hi[a] - lo[a]
            da = d[:, :, a]
            da = np.where(da > 0.5 * length, da - length, da)
            da = np.where(da < -0.5 * length, da + length, da)
            d[:, :, a] = da
    r2 = np.sum(d * d, axis=2)
    np.fill_diagonal(r2, np.inf)
    return [set(np.nonzero(row < radius * radius)[0].tolist()) for row in r2]


def cell_rows(x, radius, periodic=None):
    off, nb = neighbour_lists(np.ascontiguousarray(x, dtype=np.float64), radius, *bounds(periodic))
    assert off.shape == (len(x) + 1,) and off[0] == 0 and off[-1] == len(nb)
    rows = []
    for i in range(len(x)):
        row = nb[off[i] : off[i + 1]]
        assert np.all(np.diff(row) > 0), "rows must be sorted and free of duplicates"
        rows.append(set(row.tolist()))
    return rows


def assert_same(x, radius, periodic=None):
    got = cell_rows(x, radius, periodic)
    want = brute_force(x, radius, periodic)
    bad = [i for i in range(len(x)) if got[i] != want[i]]
    assert not bad, f"{len(bad)} rows differ, e.g. i={bad[0]}: missing {want[bad[0]] - got[bad[0]]}, extra {got[bad[0]] - want[bad[0]]}"
    return sum(len(r) for r in want)


def clustered(rng, dim, n_clusters, per, spread, box):
    centres = rng.uniform(0.0, box, size=(n_clusters, dim))
    return np.concatenate([c + rng.normal(0.0, spread, size=(per, dim)) for c in centres])


@pytest.mark.parametrize("dim", (1, 2, 3))
def test_uniform_random_cloud(dim):
    rng = np.random.default_rng(10 + dim)
    n = 1500
    x = rng.uniform(-1.0, 2.0, size=(n, dim))
    radius = 3.0 * (3.0 / n ** (1.0 / dim))  # a few tens of neighbours
    assert assert_same(x, radius) > 5 * n


@pytest.mark.parametrize("dim", (1, 2, 3))
def test_clustered_cloud_with_duplicates(dim):
    rng = np.random.default_rng(20 + dim)
    x = clustered(rng, dim, n_clusters=8, per=150, spread=0.02, box=1.0)
    x = np.concatenate([x, x[:25]])  # coincident points are neighbours (r = 0 < radius)
    radius = 0.05
    assert assert_same(x, radius) > 0
    got = cell_rows(x, radius)
    n0 = len(x) - 25
    assert all(n0 + k in got[k] for k in range(25))


@pytest.mark.parametrize("dim", (1, 2, 3))
def test_far_apart_points_coarsen_the_grid(dim):
    """Two tight clusters plus stragglers far away: the grid must be coarsened (size > radius)."""
    rng = np.random.default_rng(30 + dim)
    a = clustered(rng, dim, 1, 300, 0.01, 0.0)
    b = clustered(rng, dim, 1, 300, 0.01, 0.0) + 1e5
    far = rng.uniform(-1e6, 1e6, size=(40, dim))
    pair = np.array([[3e5] * dim, [3e5 + 0.01] + [3e5] * (dim - 1)])  # an isolated close pair
    x = np.concatenate([a, b, far, pair])
    radius = 0.02
    lo, size, ncell = grid(x, radius, *NO_PERIODIC)
    assert size[0] > 1e3 * radius, "coarsening path not taken"
    assert int(np.prod(ncell)) <= 2**dim * (MAX_CELLS_PER_PARTICLE * len(x) + 64)  # memory stays O(N)
    assert_same(x, radius)
    got = cell_rows(x, radius)
    assert got[len(x) - 1] == {len(x) - 2}


@pytest.mark.parametrize("dim", (1, 2, 3))
def test_lattice_at_exactly_the_radius_is_excluded(dim):
    """Neighbours are strictly closer than the radius; a lattice of spacing = radius sees none
    along the axes, and diagonal lattice pairs only if closer."""
    radius = 0.5
    g = np.arange(6) * radius
    x = np.stack([c.ravel() for c in np.meshgrid(*([g] * dim), indexing="ij")], axis=1)
    assert assert_same(x, radius) == 0
    assert assert_same(x, radius * 1.5) > 0  # now the axis neighbours (and 2D/3D diagonals) count


def test_single_particle_has_no_neighbours():
    off, nb = neighbour_lists(np.zeros((1, 2)), 1.0, *NO_PERIODIC)
    assert off.tolist() == [0, 0] and nb.size == 0


@pytest.mark.parametrize("radius", [0.013, 0.05, 0.1, 0.25, 0.34, 0.45])
def test_periodic_1d_minimum_image(radius):
    """1D periodic [lo, hi): distances across the seam count; radius up to 0.45 L (one-cell case)."""
    rng = np.random.default_rng(int(radius * 1000))
    lo, hi = -0.3, 0.7
    x = rng.uniform(lo, hi, size=(600, 1))
    x[:3, 0] = [lo, hi - 1e-9, lo + 0.5 * radius]  # points at and near the seam
    total = assert_same(x, radius, (lo, hi))
    assert total > 0
    got = cell_rows(x, radius, (lo, hi))
    assert 1 in got[0] and 0 in got[1]  # across the seam: distance 1e-9
    # and without the periodic domain the seam pair is far apart
    assert 1 not in cell_rows(x, radius)[0]


def test_periodic_cell_count_matches_domain():
    lo, hi = 0.0, 1.0
    x = np.linspace(lo, hi, 50, endpoint=False)[:, None]
    glo, size, ncell = grid(x, 0.125, *bounds((lo, hi)))
    assert glo[0] == lo and ncell[0] == 8 and size[0] * ncell[0] == pytest.approx(hi - lo)
    glo, size, ncell = grid(x, 0.1, *bounds((lo, hi)))  # 1.0 // 0.1 == 9.0 in floating point: 9 cells
    assert size[0] >= 0.1 and ncell[0] in (9, 10) and size[0] * ncell[0] == pytest.approx(hi - lo)
    glo, size, ncell = grid(x, 0.4, *bounds((lo, hi)))  # fewer than 3 cells: one cell
    assert ncell[0] == 1


@pytest.mark.parametrize("dim,periodic", [
    (2, {1: (-0.2, 0.5)}), (2, {0: (0.0, 1.0), 1: (-0.2, 0.5)}), (3, {1: (0.0, 0.3), 2: (-0.1, 0.9)}),
    (3, {0: (0.0, 1.0), 1: (0.0, 0.3), 2: (-0.1, 0.9)}), (3, {2: (0.0, 0.12)}),
])
def test_periodic_axes_in_2d_and_3d(dim, periodic):
    """Any set of periodic axes: minimum-image pairs across every seam (0.12 along z: the one-cell case)."""
    rng = np.random.default_rng(60 + dim + len(periodic))
    lo, hi = bounds(periodic)
    span_lo = np.where(hi > lo, lo, 0.0)[:dim]
    span_hi = np.where(hi > lo, hi, 1.0)[:dim]
    x = rng.uniform(span_lo, span_hi, size=(800, dim))
    x[0], x[1] = span_lo, np.where(hi[:dim] > lo[:dim], span_hi - 1e-9, span_lo)  # a pair across every seam
    assert assert_same(x, 0.05, periodic) > 0
    assert 1 in cell_rows(x, 0.05, periodic)[0]
    assert 1 not in cell_rows(x, 0.05)[0]


@pytest.mark.parametrize("dim", (1, 2, 3))
def test_build_cells_is_a_counting_sort(dim):
    rng = np.random.default_rng(40 + dim)
    x = rng.uniform(0.0, 1.0, size=(500, dim))
    lo, size, ncell = grid(x, 0.1, *NO_PERIODIC)
    start, order, cell_of = build_cells(x, np.zeros(len(x)), 0.0, lo, size, ncell)
    assert sorted(order.tolist()) == list(range(len(x)))
    assert start[0] == 0 and start[-1] == len(x) and np.all(np.diff(start) >= 0)
    for c in range(int(np.prod(ncell))):
        members = order[start[c] : start[c + 1]]
        assert np.all(cell_of[members] == c)
    # the cell of a particle holds its position
    k = np.floor((x - lo[:dim]) / size[:dim]).astype(int)
    stride = np.cumprod(np.concatenate([[1], ncell[: dim - 1]]))
    assert np.array_equal(cell_of, k @ stride)


@pytest.mark.parametrize("dim", (2, 3))
def test_cell_count_is_order_n_for_a_collinear_cloud(dim):
    rng = np.random.default_rng(50 + dim)
    n = 100
    x = np.zeros((n, dim))
    x[:, 0] = rng.uniform(0.0, 1e6, n)
    lo, size, ncell = grid(x, 1e-3, *NO_PERIODIC)
    assert int(np.prod(ncell)) <= 2**dim * (MAX_CELLS_PER_PARTICLE * n + 64), ncell


def test_in_place_reorder_equals_a_gather():
    """Simulation.reorder permutes every per-particle array in place; the result is arr[order]."""
    from sphcore.neighbours import build_cells as bc
    from sphcore.runner import _cycles, _permute_rows

    rng = np.random.default_rng(4)
    x = rng.random((5000, 3))
    lo, size, nc = grid(x, 0.05, *NO_PERIODIC)
    _, order, _ = bc(x, np.zeros(len(x)), 0.0, lo, size, nc)
    seq, first = _cycles(order)
    for arr in (rng.random((5000, 3)), rng.random(5000), rng.integers(0, 9, 5000), rng.random((5000, 3, 3)), rng.random(5000) > 0.5):
        want = arr[order]
        _permute_rows(arr.reshape(5000, -1), seq, first)
        assert np.array_equal(arr, want)


def test_grid_h_is_the_largest_h_unless_it_exceeds_the_wide_ratio_of_the_mean():
    h = np.array([1.0, 1.0, 1.0, 1.2])
    assert grid_h(h, 1.5) == 1.2  # largest 1.2 <= 1.5 x mean 1.05
    h[3] = 4.0  # mean 1.75: the cut 2.625 is below the largest
    assert grid_h(h, 1.5) == pytest.approx(1.5 * 1.75)
    assert grid_h(h, np.inf) == 4.0
    h[0] = np.nan  # a NaN h (the guards report it) leaves the largest finite h
    assert grid_h(h, 1.5) == 4.0


@pytest.mark.parametrize("dim", (2, 3))
def test_wide_particles_sit_after_the_last_cell_and_leave_the_box(dim):
    """Particles with h > hcut are in no cell: the extra range start[ncells]..start[ncells+1] holds them sorted by
    x_0, and the grid's box spans the narrow particles only; each cell's particles stay in index order."""
    rng = np.random.default_rng(60 + dim)
    x = rng.uniform(0.0, 1.0, size=(400, dim))
    h = np.full(400, 0.01)
    wide = rng.random(400) < 0.1
    h[wide] = 0.05
    x[np.flatnonzero(wide)[0]] = 50.0  # a wide particle far away does not stretch the grid
    lo, size, ncell = grid_for(x, h, 0.02, 0.1, *NO_PERIODIC)
    assert np.all(lo[:dim] == x[~wide].min(axis=0)) and np.all(ncell[:dim] <= 11)
    start, order, cell_of = build_cells(x, h, 0.02, lo, size, ncell)
    total = int(np.prod(ncell))
    assert len(start) == total + 2 and start[-1] == len(x)
    w = np.flatnonzero(wide)
    assert order[start[total]:].tolist() == w[np.argsort(x[w, 0], kind="stable")].tolist()
    assert np.all(cell_of[wide] == total) and np.all(cell_of[~wide] < total)
    for c in range(total):
        members = order[start[c]:start[c + 1]]
        assert np.all(cell_of[members] == c) and np.all(np.diff(members) > 0)
