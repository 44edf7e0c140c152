"""The per-particle stress functions (strength.hypoelastic, artificial_stress.tensile), compiled for each
dimension as the generated loop compiles them, against the tensor formulas of docs/physics.md §3–§5, §7, §9
written out with numpy (the out-of-plane components below 3D made explicit: plane strain in 2D, uniaxial strain
in 1D). Random tensors; the tolerances are a few ulps of the largest term."""

from __future__ import annotations

import numpy as np
import pytest

from sphcore.jit import compiled
from sphcore.physics.artificial_stress import tensile
from sphcore.physics.strength import hypoelastic

RNG = np.random.default_rng(17)
MU = 3.0e10


def random_state(dim: int, n: int = 5):
    """n particles' deviatoric stress (traceless in 3D, its implied S_zz making it so below) and velocity gradient."""
    S = RNG.normal(0.0, 1.0e8, (n, dim, dim))
    S = 0.5 * (S + S.transpose(0, 2, 1))
    if dim == 3:
        S -= np.trace(S, axis1=1, axis2=2)[:, None, None] / 3.0 * np.eye(3)
    if dim == 1:
        S[:] = RNG.normal(0.0, 1.0e8, (n, 1, 1))
    L = RNG.normal(0.0, 1.0e4, (n, dim, dim))
    return S, L


def full_deviator(S, dim):
    """The 3x3 deviator a plan of dimension ``dim`` stands for."""
    out = np.zeros((3, 3))
    out[:dim, :dim] = S
    if dim == 2:
        out[2, 2] = -(S[0, 0] + S[1, 1])
    elif dim == 1:
        out[1, 1] = out[2, 2] = -0.5 * S[0, 0]
    return out


def full_gradient(L, dim):
    out = np.zeros((3, 3))
    out[:dim, :dim] = L
    return out


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_jaumann_rate_is_hooke_plus_w_s_minus_s_w(dim):
    S, L = random_state(dim)
    f = compiled(hypoelastic, DIM=dim)
    dSdt = np.full_like(S, np.nan)
    for i in range(len(S)):
        f.deviatoric_stress_rate(i, MU, L, S, dSdt)
        d = 0.5 * (L[i] + L[i].T)
        w = 0.5 * (L[i] - L[i].T)
        want = 2.0 * MU * (d - np.trace(d) / 3.0 * np.eye(dim)) + w @ S[i] - S[i] @ w
        assert np.allclose(dSdt[i], want, rtol=0.0, atol=1e-12 * np.abs(want).max())


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_second_invariant_and_equivalent_strain_rate_count_the_implied_components(dim):
    S, L = random_state(dim)
    f = compiled(hypoelastic, DIM=dim)
    for i in range(len(S)):
        s3 = full_deviator(S[i], dim)
        assert f.second_invariant(i, S) == pytest.approx(0.5 * np.sum(s3 * s3), rel=1e-14)
        d = 0.5 * (L[i] + L[i].T)
        dev = full_gradient(d, dim) - np.trace(d) / 3.0 * np.eye(3)
        assert f.equivalent_strain_rate(i, L) == pytest.approx(np.sqrt(2.0 / 3.0 * np.sum(dev * dev)), rel=1e-14)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_damaged_stress_and_its_largest_principal_value(dim):
    """tau = V^2 (-P_hat I + (1 - D) S) and sigma_max = the largest eigenvalue of the full 3x3 damaged stress."""
    S, _ = random_state(dim)
    f = compiled(hypoelastic, DIM=dim)
    tau = np.zeros_like(S)
    for i in range(len(S)):
        p_hat, fs, vol2 = 4.0e7 * (i - 2), 1.0 - 0.2 * i, 1.0e-9
        f.pair_force_stress(i, p_hat, fs, vol2, S, tau)
        sigma = fs * full_deviator(S[i], dim) - p_hat * np.eye(3)
        assert np.allclose(tau[i], vol2 * sigma[:dim, :dim], rtol=1e-15, atol=0.0)
        assert f.largest_principal_stress(i, p_hat, fs, S) == pytest.approx(np.linalg.eigvalsh(sigma)[-1], rel=1e-12)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_tensile_correction_keeps_the_tensile_principal_values(dim):
    """R = -eps sum_{l > 0} l v v^T / rho^2 over the in-plane principal frame (Monaghan 2000)."""
    S, _ = random_state(dim)
    f = compiled(tensile, DIM=dim)
    R = np.full_like(S, np.nan)
    eps, inv_rho2 = 0.3, 1.0 / 2700.0**2
    for i in range(len(S)):
        p_hat = 3.0e7 * (i - 2)
        f.tensile_correction(i, eps, inv_rho2, p_hat, 1.0, S, R)
        lam, vec = np.linalg.eigh(S[i] - p_hat * np.eye(dim))
        want = (vec * np.where(lam > 0.0, -eps * lam * inv_rho2, 0.0)) @ vec.T
        assert np.allclose(R[i], want, rtol=0.0, atol=1e-12 * max(np.abs(lam).max() * eps * inv_rho2, 1e-300))


def test_scale_deviatoric_stress_is_the_radial_return():
    S, _ = random_state(3)
    f = compiled(hypoelastic, DIM=3)
    before = S.copy()
    f.scale_deviatoric_stress(1, 0.25, S)
    assert np.array_equal(S[1], 0.25 * before[1]) and np.array_equal(np.delete(S, 1, 0), np.delete(before, 1, 0))


def test_dim_is_bound_per_plan_not_shared():
    """compiled(..., DIM=2) and DIM=3 are separate dispatchers: the 2D one reads no third row."""
    assert compiled(hypoelastic, DIM=2) is compiled(hypoelastic, DIM=2)
    assert compiled(hypoelastic, DIM=2) is not compiled(hypoelastic, DIM=3)
    S = np.zeros((1, 2, 2))
    S[0] = [[1.0, 2.0], [2.0, -3.0]]
    assert compiled(hypoelastic, DIM=2).second_invariant(0, S) == pytest.approx(0.5 * (1 + 9 + 4 + 8))
