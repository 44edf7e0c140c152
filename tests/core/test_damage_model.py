"""Damage kernels (sphcore.physics.fracture.damage): principal stress, activation, growth, cap, pressure."""

import typing

import numpy as np
import pytest

from sphcore.physics.fracture import damage as dm
from sphcore.physics.fracture.grady_kipp import GROWTH_LAW, GradyKipp

K, MU, RHO = 26.7e9, 22.7e9, 2700.0


def random_symmetric(rng, kind):
    """Random symmetric 3x3 with eigenvalues: generic, a repeated pair (smallest or largest), all equal."""
    lam = np.sort(rng.normal(size=3))
    if kind == "pair_low":
        lam[0] = lam[1]
    elif kind == "pair_high":
        lam[2] = lam[1]
    elif kind == "triple":
        lam[:] = lam[0]
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    a = q @ np.diag(lam) @ q.T
    return 0.5 * (a + a.T) * 10.0 ** rng.uniform(-2, 10)


@pytest.mark.parametrize("kind", ["generic", "pair_low", "pair_high", "triple"])
def test_max_principal_stress_3d_matches_eigvalsh(kind):
    rng = np.random.default_rng(42)
    for _ in range(400):
        a = random_symmetric(rng, kind)
        ref = np.linalg.eigvalsh(a)
        got = dm.max_principal_stress_3d(a[0, 0], a[0, 1], a[0, 2], a[1, 1], a[1, 2], a[2, 2])
        assert abs(got - ref[-1]) <= 1e-10 * np.abs(ref).max()


#: the damaged stress (Pa) of particle 81076 at step 36 of the 1.0 mm basalt impact (113,408 particles): the
#: leading edge of the stress wave's numerical precursor. Unscaled, the deflation's cross products of this
#: tensor (|sigma|^4 ~ 1e-328) underflowed to zero and the division by their norm raised ZeroDivisionError
#: inside the parallel particle loop (issue #16).
PRECURSOR = np.array([
    [9.4930605096872922e-83, -9.3231051038860863e-83, 1.9652017863501681e-82],
    [-9.3231051038860863e-83, 1.0496878911262839e-82, 1.8648093948883657e-82],
    [1.9652017863501681e-82, 1.8648093948883657e-82, -1.9989939420950126e-82],
])


def _upper(a):
    return a[0, 0], a[0, 1], a[0, 2], a[1, 1], a[1, 2], a[2, 2]


def test_max_principal_stress_3d_of_the_wave_precursor():
    ref = np.linalg.eigvalsh(PRECURSOR * 1e82)[-1] * 1e-82
    assert abs(dm.max_principal_stress_3d(*_upper(PRECURSOR)) - ref) <= 2e-15 * abs(ref)


@pytest.mark.parametrize("kind", ["generic", "pair_low", "pair_high", "triple"])
def test_max_principal_stress_3d_at_every_scale(kind):
    """Homogeneous of degree 1 from 1e-300 to 1e300 (tiny precursor stresses to overflow-sized ones).

    Measured 2026-12-16: at most 1.05e-15 max|lambda| over 50 pair_high matrices a decade; the
    unscaled deflation raised ZeroDivisionError for 1e-160 <= |sigma| <= 1e-80 and 1e80 <= |sigma| <= 1e155."""
    rng = np.random.default_rng(11)
    for exponent in range(-300, 301, 10):
        for _ in range(10):
            a = random_symmetric(rng, kind)
            a /= np.abs(a).max()
            lam = np.linalg.eigvalsh(a)
            got = dm.max_principal_stress_3d(*_upper(a * 10.0**exponent)) / 10.0**exponent
            assert abs(got - lam[-1]) <= 4e-15 * np.abs(lam).max(), (exponent, got, lam)


def test_max_principal_stress_3d_diagonal_and_1d_2d():
    assert dm.max_principal_stress_3d(-1.0, 0.0, 0.0, 3.0, 0.0, 2.0) == 3.0
    assert dm.max_principal_stress_1d(-5.0) == -5.0
    rng = np.random.default_rng(1)
    for _ in range(200):
        sxx, sxy, syy, szz = rng.normal(size=4) * 1e8
        ref = max(np.linalg.eigvalsh(np.array([[sxx, sxy], [sxy, syy]]))[-1], szz)
        assert dm.max_principal_stress_2d(sxx, sxy, syy, szz) == pytest.approx(ref, rel=1e-12, abs=1e-4)
    assert dm.max_principal_stress_2d(1.0, 0.0, 1.0, 1.0) == 1.0


def test_count_active_is_strictly_below():
    rng = np.random.default_rng(3)
    row = np.full(12, np.inf)
    row[:9] = np.sort(rng.uniform(1e-4, 1e-3, 9))
    for strain in np.concatenate([rng.uniform(0.0, 1.2e-3, 50), row[:9], [0.0, -1.0]]):
        assert dm.count_active(row, 9, strain) == np.searchsorted(row[:9], strain, side="left")
    assert dm.count_active(row, 0, 1.0) == 0


def test_local_strain_limits():
    e = dm.youngs_modulus(K, MU)
    assert dm.local_strain(1e7, 0.5, e) == pytest.approx(2e7 / e, rel=1e-15)
    assert dm.local_strain(-1e7, 0.5, e) == 0.0
    assert dm.local_strain(1e7, 1.0, e) > 1e100
    assert dm.local_strain(-1e7, 1.0, e) == 0.0


def test_growth_laws_match_schema():
    names = typing.get_args(GradyKipp.model_fields["growth_law"].annotation)
    assert sorted(GROWTH_LAW) == sorted(names)
    assert sorted(GROWTH_LAW.values()) == [0, 1, 2]
    assert np.isnan(dm.damage_rate(1, 2, 1.0, 1.0, 3))  # no raise: a non-finite damage the guard names


def test_crack_speed_and_cap():
    c_l = np.sqrt((K + 4.0 * MU / 3.0) / RHO)
    assert dm.crack_speed(K, MU, 0.0, RHO, 0.4) == pytest.approx(0.4 * c_l, rel=1e-15)
    assert dm.crack_speed(K, MU, 1.0, RHO, 0.4) == pytest.approx(0.4 * np.sqrt(K / RHO), rel=1e-15)
    assert dm.damage_cap(3, 0, 3) == 0.0
    assert dm.damage_cap(4, 16, 2) == pytest.approx(0.5, rel=1e-15)
    assert dm.damage_cap(16, 16, 3) == 1.0


def test_damaged_pressure_reduces_tension_only():
    assert dm.damaged_pressure(-4.0e6, 0.25) == -3.0e6
    assert dm.damaged_pressure(4.0e6, 0.25) == 4.0e6
    assert dm.damaged_pressure(-4.0e6, 1.0) == 0.0


def integrate_constant_strain(row, n_flaws, strain, dim, law, support_radius, dt, steps):
    """Explicit Euler for d = D^(1/dim) at a fixed total strain: sigma_max = (1-D) E strain."""
    e = dm.youngs_modulus(K, MU)
    c_g = dm.crack_speed(K, MU, 0.0, RHO, 0.4)  # frozen: the analytic law assumes a constant c_g
    d, n_active_max, history = 0.0, 0, []
    for _ in range(steps):
        damage = d**dim
        sigma_max = (1.0 - damage) * e * strain
        n_active = dm.count_active(row, n_flaws, dm.local_strain(sigma_max, damage, e))
        n_active_max = max(n_active_max, n_active)
        d += dt * dm.damage_rate(n_active, n_flaws, c_g, support_radius, law)
        d = min(d, dm.damage_cap(n_active_max, n_flaws, dim))
        history.append(d)
    return np.array(history), c_g


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("law", ["benz_asphaug", "fraction", "cube_root"])
def test_constant_tensile_strain_follows_analytic_growth(dim, law):
    n_flaws, n_active = 8, 3
    row = np.full(10, np.inf)
    row[:n_flaws] = 1e-4 * np.arange(1, n_flaws + 1)
    strain, support_radius = 3.5e-4, 2.0e-3
    c_g = dm.crack_speed(K, MU, 0.0, RHO, 0.4)
    weight = {"benz_asphaug": n_active, "fraction": n_active / n_flaws, "cube_root": n_active ** (1 / 3)}[law]
    rate = weight * c_g / support_radius
    cap = (n_active / n_flaws) ** (1.0 / dim)
    dt = cap / rate / 200.3
    history, _ = integrate_constant_strain(row, n_flaws, strain, dim, GROWTH_LAW[law], support_radius, dt, 400)
    t = dt * np.arange(1, 401)
    np.testing.assert_allclose(history, np.minimum(rate * t, cap), rtol=1e-12)
    assert history[-1] ** dim == pytest.approx(n_active / n_flaws, rel=1e-12)


def test_no_growth_in_compression_or_below_threshold():
    row = np.array([1e-4, 2e-4, np.inf])
    for strain in (-3e-4, 0.5e-4):
        history, _ = integrate_constant_strain(row, 2, strain, 3, 0, 1e-3, 1e-7, 50)
        assert np.all(history == 0.0)
