"""Per-particle physics every hypoelastic strength model shares (docs/physics.md §3–§5, §9).

The stress the pair force sees, Hooke's law with the Jaumann rate, the equivalent strain rate, the second
invariant J2 that the yield surfaces read and the radial return's scaling. Plain Python over the state arrays
and a particle index i; the generated loops call these compiled (``sphcore.jit.compiled(hypoelastic,
DIM=plan.dim)``), with ``DIM`` a compile-time constant, so that the loops over tensor components unroll and the
branches on the dimension fold away.

Below 3D the out-of-plane components are implied: plane strain in 2D (S_zz = -(S_xx + S_yy)), uniaxial strain
in 1D (S_yy = S_zz = -S_xx / 2).
"""

from __future__ import annotations

import math

from sphcore.physics.fracture.damage import max_principal_stress_2d, max_principal_stress_3d

#: the plan's dimension, bound per plan by sphcore.jit.compiled
DIM = 3
#: inlined into the generated loops at Numba IR level: called instead, the 3D stress-rate pass takes 2.3x the
#: time of the same arithmetic written into the loop body (benchmarks/ab_modules.py, 8000 particles)
JIT_OPTIONS = {"inline": "always"}


def damaged_stress(i, a, b, p_hat, shear_factor, S):
    """sigma_ab = -P_hat delta_ab + (1 - D) S_ab (Benz & Asphaug 1995): ``p_hat`` is the pressure the fracture
    model leaves (its tensile part reduced by 1 - D), ``shear_factor`` 1 - D where damage acts on shear, else 1."""
    if a == b:
        return shear_factor * S[i, a, b] - p_hat
    return shear_factor * S[i, a, b]


def out_of_plane_stress(i, p_hat, shear_factor, S):
    """sigma_zz below 3D, from the implied S_zz: plane strain in 2D, uniaxial strain in 1D."""
    if DIM == 2:
        return -shear_factor * (S[i, 0, 0] + S[i, 1, 1]) - p_hat
    return -0.5 * shear_factor * S[i, 0, 0] - p_hat


def pair_force_stress(i, p_hat, shear_factor, volume2, S, tau):
    """tau_i = V_i^2 sigma_i, the particle's factor of Hu & Adams' (2006) pair force (docs/physics.md §3)."""
    for a in range(DIM):
        for b in range(DIM):
            tau[i, a, b] = damaged_stress(i, a, b, p_hat, shear_factor, S) * volume2


def largest_principal_stress(i, p_hat, shear_factor, S):
    """sigma_max, the largest principal value of the damaged stress, the out-of-plane sigma_zz included below 3D:
    the tension that activates flaws (docs/physics.md §9)."""
    if DIM == 1:
        return max(damaged_stress(i, 0, 0, p_hat, shear_factor, S), out_of_plane_stress(i, p_hat, shear_factor, S))
    if DIM == 2:
        return max_principal_stress_2d(damaged_stress(i, 0, 0, p_hat, shear_factor, S),
                                       damaged_stress(i, 0, 1, p_hat, shear_factor, S),
                                       damaged_stress(i, 1, 1, p_hat, shear_factor, S),
                                       out_of_plane_stress(i, p_hat, shear_factor, S))
    return max_principal_stress_3d(damaged_stress(i, 0, 0, p_hat, shear_factor, S),
                                   damaged_stress(i, 0, 1, p_hat, shear_factor, S),
                                   damaged_stress(i, 0, 2, p_hat, shear_factor, S),
                                   damaged_stress(i, 1, 1, p_hat, shear_factor, S),
                                   damaged_stress(i, 1, 2, p_hat, shear_factor, S),
                                   damaged_stress(i, 2, 2, p_hat, shear_factor, S))


def deviatoric_stress_rate(i, mu, gradv, S, dSdt):
    """Hooke's law with the Jaumann rate (Libersky et al. 1993; docs/physics.md §4):

        dS/dt = 2 mu (d - tr(d)/3 I) + W S - S W,  d = (L + L^T)/2,  W = (L - L^T)/2,  L = grad v.

    In (W S - S W)_ab = sum_c W_ac S_cb - S_ac W_cb the terms with W_aa = 0 are left out; the upper triangle is
    computed and mirrored. (Every loop runs over the whole range(DIM), which numba unrolls: a triangular
    ``range(a, DIM)`` is not, and made the 3D pass 4.5x slower.)"""
    mu2 = 2.0 * mu
    trace = 0.0
    for a in range(DIM):
        trace += gradv[i, a, a]
    third = trace / 3.0
    for a in range(DIM):
        for b in range(DIM):
            if b >= a:
                strain_rate = 0.5 * (gradv[i, a, b] + gradv[i, b, a])
                rate = mu2 * (strain_rate - third) if a == b else mu2 * strain_rate
                for c in range(DIM):
                    if c != a:
                        rate += 0.5 * (gradv[i, a, c] - gradv[i, c, a]) * S[i, c, b]
                    if c != b:
                        rate -= S[i, a, c] * (0.5 * (gradv[i, c, b] - gradv[i, b, c]))
                dSdt[i, a, b] = rate
                dSdt[i, b, a] = rate


def equivalent_strain_rate(i, gradv):
    """sqrt(2/3 dev(eps_dot) : dev(eps_dot)), eps_dot = (L + L^T)/2, the Johnson-Cook rate (docs/physics.md §5);
    below 3D each implied out-of-plane diagonal contributes (-tr/3)^2."""
    trace = 0.0
    for a in range(DIM):
        trace += gradv[i, a, a]
    third = trace / 3.0
    total = 0.0
    for a in range(DIM):
        for b in range(DIM):
            dev = 0.5 * (gradv[i, a, b] + gradv[i, b, a])
            if a == b:
                dev -= third
            total += dev * dev
    for _ in range(3 - DIM):
        total += third * third
    return math.sqrt(2.0 / 3.0 * total)


def second_invariant(i, S):
    """J2 = S:S / 2 with the implied out-of-plane components (docs/physics.md §5)."""
    if DIM == 1:
        return 0.75 * S[i, 0, 0] * S[i, 0, 0]
    if DIM == 2:
        szz = -(S[i, 0, 0] + S[i, 1, 1])
        return 0.5 * (S[i, 0, 0] ** 2 + S[i, 1, 1] ** 2 + szz * szz + 2.0 * S[i, 0, 1] ** 2)
    total = 0.0
    for a in range(3):
        for b in range(3):
            total += S[i, a, b] ** 2
    return 0.5 * total


def scale_deviatoric_stress(i, factor, S):
    """S <- f S: the radial return onto the yield surface (docs/physics.md §5)."""
    for a in range(DIM):
        for b in range(DIM):
            S[i, a, b] *= factor
