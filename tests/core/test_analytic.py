"""Analytic references: Sod (physics.md 5(e), Toro table 4.3), elastic waves, HEL, cantilever, Sedov."""

import math

import numpy as np
import pytest

from sphcore.analytic import (
    CANTILEVER_KL,
    cantilever_period,
    cantilever_velocity,
    elastic_wave,
    hugoniot_elastic_limit,
    measure_front,
    period_from_signal,
    riemann_star,
    sedov_radius,
    sedov_xi0,
    sod_exact,
    sod_l1_errors,
)

GAMMA = 1.4


# ---------------------------------------------------------------------------------------------
# Sod
def test_sod_star_state_matches_physics_table():
    w = riemann_star((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), GAMMA)
    assert w["p_star"] == pytest.approx(0.30313, abs=5e-6)
    assert w["u_star"] == pytest.approx(0.92745, abs=5e-6)
    assert w["rho_star_left"] == pytest.approx(0.42632, abs=5e-6)
    assert w["rho_star_right"] == pytest.approx(0.26557, abs=5e-6)
    assert w["right_head"] == w["right_tail"] == pytest.approx(1.75216, abs=5e-6)  # shock
    assert w["left_head"] == pytest.approx(-1.18322, abs=5e-6)
    assert w["left_tail"] == pytest.approx(-0.07027, abs=5e-6)


def test_sod_wave_positions_and_energies_at_t02():
    w = riemann_star()
    t, x0 = 0.2, 0.5
    positions = [x0 + w[k] * t for k in ("left_head", "left_tail", "contact", "right_head")]
    np.testing.assert_allclose(positions, [0.26336, 0.48595, 0.68549, 0.85043], atol=5e-6)
    eps = 1e-9
    s = sod_exact(np.array([positions[2] - eps, positions[2] + eps]), t)
    np.testing.assert_allclose(s["internal_energy"], [1.7776, 2.8535], atol=5e-5)


def test_sod_profile_is_piecewise_and_continuous_through_the_fan():
    w = riemann_star()
    t = 0.2
    head, tail = 0.5 + w["left_head"] * t, 0.5 + w["left_tail"] * t
    eps = 1e-9
    s = sod_exact(np.array([0.1, head + eps, tail - eps, 0.9]), t)
    np.testing.assert_allclose(s["density"], [1.0, 1.0, w["rho_star_left"], 0.125], rtol=1e-7)
    np.testing.assert_allclose(s["velocity"], [0.0, 0.0, w["u_star"], 0.0], atol=1e-7)
    np.testing.assert_allclose(s["pressure"], [1.0, 1.0, w["p_star"], 0.1], rtol=1e-7)
    # isentropic fan: p / rho^gamma is the left value throughout
    fan = sod_exact(np.linspace(head, tail, 50), t)
    np.testing.assert_allclose(fan["pressure"] / fan["density"] ** GAMMA, 1.0, rtol=1e-12)


def test_sod_exact_solution_conserves_mass_momentum_energy():
    """Integrals over [0, 1] at t = 0.2: mass and energy unchanged, momentum gains (p_L - p_R) t."""
    n = 2_000_000
    x = (np.arange(n) + 0.5) / n
    t = 0.2
    s = sod_exact(x, t)
    rho, u, p = s["density"], s["velocity"], s["pressure"]
    mass = rho.mean()
    momentum = (rho * u).mean()
    energy = (0.5 * rho * u**2 + p / (GAMMA - 1.0)).mean()
    assert mass == pytest.approx(0.5 * 1.0 + 0.5 * 0.125, abs=2e-6)
    assert momentum == pytest.approx((1.0 - 0.1) * t, abs=2e-6)
    assert energy == pytest.approx(0.5 * 1.0 / 0.4 + 0.5 * 0.1 / 0.4, abs=2e-6)


@pytest.mark.parametrize(
    "left, right, p_star, u_star",
    [
        ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), 0.00189, 0.0),  # Toro test 2: two rarefactions
        ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), 460.894, 19.5975),  # test 3: strong shock
        ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), 46.0950, -6.19633),  # test 4: strong shock to the left
        ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950), 1691.64, 8.68975),  # test 5: two shocks
    ],
)
def test_riemann_star_matches_toro_table_4_3(left, right, p_star, u_star):
    w = riemann_star(left, right, GAMMA)
    assert w["p_star"] == pytest.approx(p_star, rel=5e-5, abs=5e-6)
    assert w["u_star"] == pytest.approx(u_star, rel=5e-5, abs=5e-6)


def test_riemann_star_rejects_vacuum():
    with pytest.raises(ValueError, match="vacuum"):
        riemann_star((1.0, -10.0, 0.4), (1.0, 10.0, 0.4))


def test_sod_l1_errors_window_and_norm():
    x = np.linspace(0.0, 1.0, 1001)
    t = 0.2
    s = sod_exact(x, t)
    exact = sod_l1_errors(x, s["density"], s["velocity"], s["pressure"], t)
    assert exact["density"] == exact["velocity"] == exact["pressure"] == 0.0
    assert exact["n"] == int(np.count_nonzero((x >= 0.1) & (x <= 0.9)))
    # a density error of 0.01 inside the window and a large one outside (ignored)
    rho = s["density"] + np.where((x >= 0.1) & (x <= 0.9), 0.01, 5.0)
    err = sod_l1_errors(x, rho, s["velocity"], s["pressure"], t)
    assert err["density"] == pytest.approx(0.01, rel=1e-9)
    wide = sod_l1_errors(x, rho, s["velocity"], s["pressure"], t, window=(0.0, 1.0))
    assert wide["density"] > 0.5


# ---------------------------------------------------------------------------------------------
# elastic waves, HEL (basalt: K = 26.7 GPa, mu = 22.7 GPa, rho = 2700)
def test_elastic_wave_basalt():
    w = elastic_wave(26.7e9, 22.7e9, 2700.0, 10.0)
    assert w["c_L"] == pytest.approx(4593.0, abs=0.5)
    assert w["stress"] == pytest.approx(2700.0 * w["c_L"] * 10.0, rel=1e-14)


def test_hugoniot_elastic_limit_basalt():
    K, mu, Y0 = 26.7e9, 22.7e9, 3.5e9
    hel = hugoniot_elastic_limit(K, mu, Y0)
    assert hel == pytest.approx(4.39e9, abs=5e6)
    nu = (3 * K - 2 * mu) / (2 * (3 * K + mu))
    assert hel == pytest.approx(Y0 * (1 - nu) / (1 - 2 * nu), rel=1e-12)


@pytest.mark.parametrize("direction", [1, -1])
def test_measure_front_on_a_smoothed_step(direction):
    x = np.linspace(0.0, 1.0, 401)
    front, amp, base, width = 0.37 if direction > 0 else 0.63, -2.5, 0.1, 0.01
    q = base + amp * 0.5 * (1.0 - np.tanh(direction * (x - front) / width))
    m = measure_front(x, q, direction=direction)
    assert m["position"] == pytest.approx(front, abs=1e-4)
    assert m["amplitude"] == pytest.approx(amp, rel=1e-6)


# ---------------------------------------------------------------------------------------------
# cantilever plate
def test_cantilever_root_and_reference_period():
    assert 1.0 + math.cos(CANTILEVER_KL) * math.cosh(CANTILEVER_KL) == pytest.approx(0.0, abs=1e-13)
    T = cantilever_period(E=2.0e6, nu=0.3975, rho=1000.0, H=0.02, L=0.2)
    assert T == pytest.approx(0.25403, abs=5e-6)
    assert abs(T - 0.2541) < 1e-4  # physics.md 5(a), quoted to four digits


def test_cantilever_velocity_shape():
    L, Vf, c0 = 0.2, 0.05, 57.03
    x = np.array([-0.01, 0.0, 0.1, L])
    v = cantilever_velocity(x, L, Vf, c0)
    assert v[0] == 0.0 and v[1] == pytest.approx(0.0, abs=1e-15)
    assert v[3] == pytest.approx(Vf * c0, rel=1e-12)
    assert 0.0 < v[2] < v[3]


def test_period_from_signal():
    T = 0.2540
    t = np.linspace(0.0, 1.0, 801)
    y = 0.01 * np.sin(2 * np.pi * t / T + 0.3) * np.exp(-0.1 * t)
    assert period_from_signal(t, y) == pytest.approx(T, rel=1e-4)
    with pytest.raises(ValueError):
        period_from_signal(t[:50], y[:50])


# ---------------------------------------------------------------------------------------------
# Sedov-Taylor
@pytest.mark.parametrize(
    "dim, gamma, xi0",
    [(3, 1.4, 1.033), (2, 1.4, 1.004), (3, 5.0 / 3.0, 1.1517)],  # Taylor 1950; Sedov 1959
)
def test_sedov_xi0(dim, gamma, xi0):
    assert sedov_xi0(dim, gamma) == pytest.approx(xi0, abs=1e-3)


def test_sedov_xi0_converged_in_steps():
    assert sedov_xi0(1, 1.4, n_steps=2000) == pytest.approx(sedov_xi0(1, 1.4, n_steps=8000), rel=1e-6)


def test_sedov_radius_scaling():
    r1 = sedov_radius(1.0, 1.0, 1.0, dim=3)
    assert r1 == pytest.approx(sedov_xi0(3, 1.4), rel=1e-14)
    assert sedov_radius(1.0, 1.0, 2.0, dim=3) / r1 == pytest.approx(2.0 ** 0.4, rel=1e-12)
    assert sedov_radius(32.0, 1.0, 1.0, dim=3) / r1 == pytest.approx(2.0, rel=1e-12)
