"""Pair terms of the generated right-hand side against a hand-evaluated pair.

Two particles of a 3D scene, one pair: the rates the compiled ``evaluate`` returns are compared with the
formulas of docs/physics.md evaluated here by hand, with a cubic-spline gradient written out independently of
sphcore.kernels: the Jaumann stress rate (§4), Monaghan's artificial viscosity (§7), the Monaghan-Gray
artificial stress (§7) and the damage-reduced stress sigma = -P_hat I + (1 - D) S (§9) in the momentum sum (§3).

Every test runs the one plan that has all four terms (elastic strength, Grady-Kipp fracture, Monaghan viscosity,
Monaghan-Gray artificial stress on all pairs): a compile per term would cost ~30 s each on a cold cache. Each test
isolates its term by the state instead (S = 0 and p = 0 leave neither stress nor artificial stress, D = 0 leaves
the stress undamaged, v = 0 leaves no viscosity) and compares the whole rate, so a term that leaks into another
test's state fails that test too."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphcore.runner import setup
from sphcore.schema import Scenario

DX = 1.0e-3
H = 1.3 * DX
RHO0 = 2700.0
K = 2.0e10
MU = 1.5e10


ALPHA, BETA, EPS_AS = 1.0, 2.0, 0.3


def pair():
    """A 3D scene (fixed h = 1.3 DX) whose particles 0 and 1 are one DX apart along x and the others 10 DX from
    every particle: one interacting pair. Rates not evaluated. One plan for every test of this file."""
    mat = {"density": RHO0, "eos": {"kind": "linear", "bulk_modulus": K},
           "strength": {"kind": "elastic", "shear_modulus": MU},
           "fracture": {"kind": "grady_kipp", "weibull_k": 1e30, "weibull_m": 9.0}}
    sc = Scenario.model_validate({
        "name": "pair", "dim": 3, "materials": {"rock": mat},
        "bodies": [{"name": "b", "material": "rock", "shape": {"kind": "box", "min": [0, 0, 0], "max": [2 * DX, 2 * DX, 2 * DX]}}],
        "physics": {"artificial_viscosity": {"kind": "monaghan", "alpha": ALPHA, "beta": BETA},
                    "artificial_stress": {"kind": "monaghan_gray", "epsilon": EPS_AS, "n": 4, "pairs": "all"}},
        "resolution": {"dx": DX, "h_over_dx": 1.3}, "time": {"t_end": 1e-6}, "output": {"snapshot_interval": 1e-6},
    })
    sim = setup(sc)
    x = sim.arrays["x"]
    x[0], x[1] = (0.0, 0.0, 0.0), (DX, 0.0, 0.0)
    for k in range(2, sim.n):
        x[k] = (10.0 * k * DX, 50.0 * DX, 0.0)
    return sim


def grad_w(xi, xj, h=H):
    """grad_i W(x_i - x_j, h) of the 3D cubic spline: sigma/h^4 dw/dq (x_i - x_j)/r, sigma = 1/pi."""
    d = np.asarray(xi) - np.asarray(xj)
    r = float(np.linalg.norm(d))
    q = r / h
    dw = -3.0 * q + 2.25 * q * q if q < 1.0 else (-0.75 * (2.0 - q) ** 2 if q < 2.0 else 0.0)
    return (1.0 / math.pi) / h**4 * dw * d / r


def w(r, h=H):
    q = r / h
    return (1.0 / math.pi) / h**3 * (1.0 - 1.5 * q * q + 0.75 * q**3 if q < 1.0 else 0.25 * (2.0 - q) ** 3)


def _principal_artificial_stress(sigma, rho, eps=EPS_AS):
    lam, vec = np.linalg.eigh(sigma)
    r = np.where(lam > 0, -eps * lam / rho**2, 0.0)
    return (vec * r) @ vec.T


def _stress_sum(a, sig, R, fn):
    """m_j (sigma_i / rho_i^2 + sigma_j / rho_j^2 + f^n (R_i + R_j)) . grad_i W for i = 0, j = 1 (§3, §7): the
    stress and artificial-stress parts of dv_0/dt (the viscosity's is zero for v = 0)."""
    gw = grad_w(a["x"][0], a["x"][1])
    m = a["m"][1]
    return m * (sig[0] / a["rho"][0] ** 2 + sig[1] / a["rho"][1] ** 2) @ gw, m * fn * (R[0] + R[1]) @ gw


def test_jaumann_stress_rate_of_a_pair():
    """dS/dt = 2 mu (d - tr d / 3 I) + W S - S W with L_i = -(m_j/rho_j) v_ij (x) grad_i W_ij, for both particles
    (undamaged; the approaching pair's viscosity and the artificial stress act on dv/dt, not on dS/dt)."""
    sim = pair()
    a = sim.arrays
    a["v"][0] = [3.0, -2.0, 1.5]
    a["v"][1] = [-1.0, 0.5, 4.0]
    S0 = np.array([[2.0, 0.7, -0.4], [0.7, -1.1, 0.3], [-0.4, 0.3, -0.9]]) * 1e7
    a["S"][0] = S0
    a["S"][1] = -0.5 * S0
    sim.evaluate()
    assert np.abs(a["dmg"]).max() == 0.0
    for i, j in ((0, 1), (1, 0)):
        gw = grad_w(a["x"][i], a["x"][j])
        L = -(a["m"][j] / a["rho"][j]) * np.outer(a["v"][i] - a["v"][j], gw)
        d, W = 0.5 * (L + L.T), 0.5 * (L - L.T)
        S = a["S"][i]
        expected = 2 * MU * (d - np.trace(d) / 3 * np.eye(3)) + W @ S - S @ W
        assert np.allclose(a["gradv"][i], L, rtol=1e-12, atol=0)
        assert np.abs(a["dSdt"][i] - expected).max() <= 1e-12 * np.abs(expected).max()
        # the rotation term is 1e6 times the tolerance: a wrong sign or a missing term fails
        assert np.abs(W @ S - S @ W).max() > 1e-6 * np.abs(expected).max()


def test_artificial_viscosity_of_an_approaching_pair():
    """Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij, mu_ij = h v_ij . x_ij / (r^2 + eta^2 h^2):
    dv_i/dt = -m_j Pi_ij grad_i W, de_i/dt = m_j Pi_ij v_ij . grad_i W / 2 (pressure 0 at rho0, S = 0: no
    stress, so no artificial stress either; the whole rate is the viscosity's)."""
    sim = pair()
    a = sim.arrays
    a["v"][0] = [150.0, 20.0, 0.0]
    a["v"][1] = [-150.0, 0.0, -10.0]
    sim.evaluate()
    i, j = (0, 1) if a["x"][0, 0] < a["x"][1, 0] else (1, 0)
    assert np.abs(a["p"]).max() == 0.0 and np.abs(a["S"]).max() == 0.0 and np.abs(a["R"]).max() == 0.0
    xij, vij = a["x"][i] - a["x"][j], a["v"][i] - a["v"][j]
    assert xij @ vij < 0
    c = math.sqrt(K / RHO0)
    mu = H * (vij @ xij) / (xij @ xij + 0.01 * H * H)
    pi = (-ALPHA * c * mu + BETA * mu * mu) / RHO0
    gw = grad_w(a["x"][i], a["x"][j])
    m = a["m"][j]
    assert a["dvdt"][i] == pytest.approx(-m * pi * gw, rel=1e-12, abs=1e-12 * np.abs(m * pi * gw).max())
    assert a["dvdt"][j] == pytest.approx(m * pi * gw, rel=1e-12, abs=1e-12 * np.abs(m * pi * gw).max())
    assert a["dedt"][i] == pytest.approx(0.5 * m * pi * (vij @ gw), rel=1e-12)
    assert a["dedt"][i] > 0  # viscosity heats


def test_artificial_stress_of_a_stretched_pair():
    """The pair term m_j f^n (R_i + R_j) . grad_i W, f = W(r)/W(dx), R = -eps sigma+/rho^2 in the principal
    frame (Monaghan 2000), on top of the stress term m_j (sigma_i/rho_i^2 + sigma_j/rho_j^2) . grad_i W
    (undamaged, at rest: no viscosity). At f^n = 3.2 the artificial-stress part nearly cancels the tensile stress:
    it is 9.8 times the whole rate (measured), so the 1e-9 tolerance on the rate holds it to 1e-10 of itself and a
    missing or wrong term fails (the sum's error is 2.6e-14)."""
    S0 = np.array([[3.0, 1.0, 0.0], [1.0, -1.0, 0.5], [0.0, 0.5, -2.0]]) * 1e7
    sim = pair()
    a = sim.arrays
    a["x"][1] = a["x"][0] + (a["x"][1] - a["x"][0]) * 0.8  # closer than the initial spacing: f > 1
    a["S"][0], a["S"][1] = S0, 0.5 * S0
    sim.evaluate()
    assert np.abs(a["dmg"]).max() == 0.0 and np.abs(a["v"]).max() == 0.0
    sig = [a["S"][k] - a["p"][k] * np.eye(3) for k in (0, 1)]
    R = [_principal_artificial_stress(sig[k], a["rho"][k]) for k in (0, 1)]
    for k in (0, 1):
        assert np.allclose(a["R"][k], R[k], rtol=1e-10, atol=1e-12 * np.abs(R[k]).max())
    r = float(np.linalg.norm(a["x"][0] - a["x"][1]))
    fn = (w(r) / w(DX)) ** 4
    stress, art = _stress_sum(a, sig, R, fn)
    expected = stress + art
    got = a["dvdt"][0]
    assert fn > 1.5 and np.abs(got - expected).max() <= 1e-9 * np.abs(expected).max()
    assert np.abs(art).max() > 0.1 * np.abs(expected).max()


def test_damage_reduced_stress_in_the_momentum_sum():
    """sigma = -P_hat I + (1 - D) S with P_hat = (1 - D) p in tension (Benz & Asphaug 1995):
    dv_i/dt = m_j (sigma_i / rho_i^2 + sigma_j / rho_j^2 + f^n (R_i + R_j)) . grad_i W, the artificial stress R
    (f = 1 at the initial spacing) taken from the same damaged sigma; at rest, so no viscosity."""
    sim = pair()
    a = sim.arrays
    a["rho"][:] = 0.999 * RHO0  # stretched: p < 0
    S0 = np.array([[1.0, 0.4, -0.2], [0.4, -0.6, 0.1], [-0.2, 0.1, -0.4]]) * 1e7
    a["S"][0], a["S"][1] = S0, -S0
    damage = np.array([0.5, 0.2])
    a["dmg"][:2] = damage ** (1.0 / 3.0)
    sim.evaluate()
    assert (a["p"][:2] < 0).all()
    r = float(np.linalg.norm(a["x"][0] - a["x"][1]))
    fn = (w(r) / w(DX)) ** 4

    def rate(D):
        sig = [-(1 - D[k]) * a["p"][k] * np.eye(3) + (1 - D[k]) * a["S"][k] for k in (0, 1)]
        R = [_principal_artificial_stress(sig[k], a["rho"][k]) for k in (0, 1)]
        return sum(_stress_sum(a, sig, R, fn))

    expected = rate(damage)
    assert np.abs(a["dvdt"][0] - expected).max() <= 1e-12 * np.abs(expected).max()
    undamaged = rate(np.zeros(2))
    assert np.abs(undamaged - expected).max() > 0.1 * np.abs(expected).max()
