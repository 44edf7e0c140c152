"""Friends-of-friends fragments (sphcore.physics.fracture.fragments)."""

import numpy as np
import pytest

from sphcore.physics.fracture.fragments import find_fragments, find_fragments_brute_force


def lattice(shape, spacing=1.0):
    axes = [np.arange(s) * spacing for s in shape]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(shape))


@pytest.mark.parametrize("dim, linking_length", [(1, 0.004), (2, 0.06), (3, 0.15)])
def test_matches_brute_force_on_random_clouds(dim, linking_length):
    rng = np.random.default_rng(dim)
    for _ in range(4):
        n = 300
        x = rng.uniform(0.0, 1.0, (n, dim))
        m = rng.uniform(1.0, 2.0, n)
        v = rng.normal(size=(n, dim))
        damage = np.where(rng.uniform(size=n) < 0.2, 1.0, rng.uniform(0.0, 0.99, n))
        fast = find_fragments(x, m, v, damage, linking_length)
        ref = find_fragments_brute_force(x, m, v, damage, linking_length)
        assert 1 < fast.count < n
        assert np.array_equal(fast.labels, ref.labels)
        np.testing.assert_allclose(fast.masses, ref.masses, rtol=1e-13)
        np.testing.assert_allclose(fast.com_velocities, ref.com_velocities, rtol=1e-12, atol=1e-14)
        assert np.all(fast.labels[damage >= 1.0] == -1)


def test_two_separated_blocks():
    a = lattice((4, 4, 4))
    b = lattice((3, 3, 3)) + np.array([10.0, 0.0, 0.0])
    x = np.concatenate([a, b])
    m = np.concatenate([np.full(len(a), 2.0), np.full(len(b), 1.0)])
    v = np.concatenate([np.tile([1.0, 0.0, 0.0], (len(a), 1)), np.tile([0.0, -3.0, 0.5], (len(b), 1))])
    v[0] += [64.0, 0.0, 0.0]  # one fast particle shifts block a's COM velocity by 64 * 2 / 128 = 1
    f = find_fragments(x, m, v, np.zeros(len(x)), 1.1)
    assert f.count == 2
    np.testing.assert_allclose(f.masses, [128.0, 27.0])
    np.testing.assert_allclose(f.com_velocities, [[2.0, 0.0, 0.0], [0.0, -3.0, 0.5]])
    assert np.all(f.labels[: len(a)] == 0) and np.all(f.labels[len(a) :] == 1)
    assert f.largest_fraction == pytest.approx(128.0 / 155.0)


def test_fully_damaged_layer_splits_a_block():
    x = lattice((10, 5, 5))
    damage = np.where(x[:, 0] == 6.0, 1.0, 0.3)
    f = find_fragments(x, np.ones(len(x)), np.zeros_like(x), damage, 1.5)
    assert f.count == 2
    np.testing.assert_allclose(f.masses, [150.0, 75.0])
    assert np.all(f.labels[x[:, 0] == 6.0] == -1)
    assert np.all(f.labels[x[:, 0] < 6.0] == 0) and np.all(f.labels[x[:, 0] > 6.0] == 1)
    assert f.largest_fraction == pytest.approx(150.0 / 250.0)
    intact = find_fragments(x, np.ones(len(x)), np.zeros_like(x), np.zeros(len(x)), 1.5)
    assert intact.count == 1 and intact.largest_fraction == 1.0


def test_links_strictly_shorter_than_linking_length_and_sparse_extent():
    x = np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.4], [1.0e6, 5.0e5], [1.0e6 + 0.25, 5.0e5]])
    f = find_fragments(x, np.ones(5), np.zeros_like(x), np.zeros(5), 0.5)  # |x1 - x0| == L exactly
    assert f.count == 3
    np.testing.assert_array_equal(f.labels, [2, 0, 0, 1, 1])


def test_equal_masses_ordered_by_smallest_index():
    x = np.array([[0.0], [10.0], [10.5], [0.5]])  # fragments {0, 3} and {1, 2}
    f = find_fragments(x, np.ones(4), np.zeros_like(x), np.zeros(4), 0.6)
    np.testing.assert_array_equal(f.labels, [0, 1, 1, 0])


def test_cumulative_distribution_and_all_damaged():
    x = np.array([[0.0], [0.5], [10.0], [20.0], [30.0], [30.5], [31.0]])
    m = np.array([1.0, 1.0, 2.0, 0.5, 1.0, 1.0, 1.0])
    f = find_fragments(x, m, np.zeros_like(x), np.zeros(7), 0.6)
    mass, n_at_least = f.cumulative_distribution()
    np.testing.assert_allclose(mass, [3.0, 2.0, 2.0, 0.5])
    np.testing.assert_array_equal(n_at_least, [1, 3, 3, 4])
    none = find_fragments(x, m, np.zeros_like(x), np.ones(7), 0.6)
    assert none.count == 0 and none.largest_fraction == 0.0 and np.all(none.labels == -1)
    assert none.com_velocities.shape == (0, 1)
