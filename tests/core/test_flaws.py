"""Weibull flaw table (sphcore.physics.fracture.flaws): thresholds, dealing, layout, cap, reproducibility."""

import numpy as np
import pytest

from sphcore.physics.fracture.damage import youngs_modulus
from sphcore.physics.fracture.flaws import make_flaw_table, weibull_threshold

K_BASALT, M_BASALT = 5e34, 8.5


def eps_formula(j, volume, k, m):
    """eps_j = (j / (k V))^(1/m), written out independently of the module."""
    return (np.asarray(j, dtype=float) / (k * volume)) ** (1.0 / m)


def body_thresholds(table, index):
    rows = table.thresholds[index]
    return np.sort(rows[np.isfinite(rows)])


def test_thresholds_are_the_weibull_sequence():
    n, volume = 2000, 3.0e-5
    table = make_flaw_table([(np.arange(n), volume, K_BASALT, M_BASALT)], n, 3, seed=7)
    got = body_thresholds(table, np.arange(n))
    n_total = int(table.n_flaws.sum())
    assert got.size == n_total >= int(n * np.log(n))
    np.testing.assert_allclose(got, eps_formula(np.arange(1, n_total + 1), volume, K_BASALT, M_BASALT), rtol=1e-14)


def test_mean_flaws_per_particle_is_ln_n():
    n = 20_000
    table = make_flaw_table([(np.arange(n), 1.0, 1e20, 6.0)], n, 3, seed=1)
    assert table.n_flaws.mean() == pytest.approx(np.log(n), rel=0.02)


def test_rows_sorted_padded_and_every_particle_flawed():
    n = 5000
    table = make_flaw_table([(np.arange(n), 1.0, 1e20, 6.0)], n, 2, seed=3)
    assert table.thresholds.shape == (n, table.n_max)
    assert table.n_max == table.n_flaws.max() and table.capped == 0
    assert table.n_flaws.dtype == np.int32 and table.n_flaws.min() >= 1
    for row, count in zip(table.thresholds, table.n_flaws):
        assert np.all(np.diff(row[:count]) > 0.0)
        assert np.all(np.isfinite(row[:count])) and np.all(np.isinf(row[count:]))


def test_small_bodies_fill_empty_particles_past_n_f():
    """N_b = 1, 2, 3 get int(N_b ln N_b) = 0, 1, 3 random flaws; the empty particles get j = n_f + 1, ..."""
    sizes = [1, 2, 3, 7]
    starts = np.cumsum([0] + sizes)
    bodies = [(np.arange(a, b), 1.0, 1e10, 4.0) for a, b in zip(starts[:-1], starts[1:])]
    for seed in range(20):
        table = make_flaw_table(bodies, int(starts[-1]), 1, seed=seed)
        assert table.n_flaws.min() >= 1
        assert np.array_equal(np.isfinite(table.thresholds).sum(axis=1), table.n_flaws)
        for index, *_ in bodies:
            got = body_thresholds(table, index)
            np.testing.assert_allclose(got, eps_formula(np.arange(1, got.size + 1), 1.0, 1e10, 4.0), rtol=1e-14)
        assert table.n_flaws[0] == 1


def test_seed_reproducible():
    bodies = [(np.arange(3000), 2.0, 1e18, 9.0)]
    a = make_flaw_table(bodies, 3000, 3, seed=11)
    b = make_flaw_table(bodies, 3000, 3, seed=11)
    c = make_flaw_table(bodies, 3000, 3, seed=12)
    assert np.array_equal(a.thresholds, b.thresholds) and np.array_equal(a.n_flaws, b.n_flaws)
    assert not np.array_equal(a.n_flaws, c.n_flaws)


def test_particles_outside_flawed_bodies_have_none():
    n = 3000
    first, second = np.arange(0, 1000), np.arange(2000, 3000)
    table = make_flaw_table([(first, 1.0e-4, K_BASALT, M_BASALT), (second, 2.0e-4, 4e35, 9.0)], n, 3, seed=5)
    assert np.all(table.n_flaws[1000:2000] == 0) and np.all(np.isinf(table.thresholds[1000:2000]))
    for index, volume, k, m in ((first, 1.0e-4, K_BASALT, M_BASALT), (second, 2.0e-4, 4e35, 9.0)):
        got = body_thresholds(table, index)
        assert table.n_flaws[index].min() >= 1
        np.testing.assert_allclose(got, eps_formula(np.arange(1, got.size + 1), volume, k, m), rtol=1e-14)


def test_cap_keeps_the_weakest_flaws_and_reports_the_dropped():
    n, cap = 2000, 5
    bodies = [(np.arange(n), 1.0, 1e20, 6.0)]
    full = make_flaw_table(bodies, n, 3, seed=2)
    capped = make_flaw_table(bodies, n, 3, seed=2, max_per_particle=cap)
    assert full.n_max > cap and capped.n_max == cap
    assert capped.capped == int(np.maximum(full.n_flaws - cap, 0).sum()) > 0
    assert np.array_equal(capped.n_flaws, np.minimum(full.n_flaws, cap))
    assert np.array_equal(capped.thresholds, full.thresholds[:, :cap])


def test_overlapping_bodies_rejected():
    with pytest.raises(ValueError):
        make_flaw_table([(np.arange(10), 1.0, 1.0, 1.0), (np.arange(5, 15), 1.0, 1.0, 1.0)], 20, 3, seed=0)


def test_nakamura_target_thresholds():
    """physics.md section 1.2: R = 3 cm basalt sphere, k = 5e34 m^-3, m = 8.5."""
    volume = 4.0 / 3.0 * np.pi * 0.03**3
    assert volume == pytest.approx(1.131e-4, rel=1e-3)
    n = 9.05e5
    eps_min, eps_max = weibull_threshold(np.array([1.0, int(n * np.log(n))]), volume, K_BASALT, M_BASALT)
    assert eps_min == pytest.approx(2.41e-4, rel=3e-3)
    assert eps_max == pytest.approx(1.65e-3, rel=3e-3)
    assert youngs_modulus(26.7e9, 22.7e9) * eps_min == pytest.approx(12.8e6, rel=5e-3)


@pytest.mark.parametrize("cap", [None, 4])
def test_streaming_dealer_gives_the_one_piece_table(monkeypatch, cap):
    """Blocks of a few hundred flaws (replayed from the saved generator state) give the table of
    deal_flaws bit for bit: the same thresholds, counts, width and dropped count."""
    import sphcore.physics.fracture.flaws as flaws

    monkeypatch.setattr(flaws, "BLOCK", 333)
    bodies = [(np.arange(0, 1500), 1.0e-4, K_BASALT, M_BASALT), (np.arange(2000, 2003), 1.0, 1.0, 1.0),
              (np.arange(2500, 4000), 2.0e-4, 4e35, 9.0)]
    for seed in (0, 5):
        a = flaws.make_flaw_table(bodies, 4000, 3, seed=seed, max_per_particle=cap)
        b = flaws.make_flaw_table_reference(bodies, 4000, 3, seed=seed, max_per_particle=cap)
        assert np.array_equal(a.thresholds, b.thresholds) and np.array_equal(a.n_flaws, b.n_flaws)
        assert (a.n_max, a.capped) == (b.n_max, b.capped)
        assert (a.capped > 0) == (cap is not None)
