"""The per-particle term of Monaghan's artificial stress, R_i = -eps sigma+_i / rho_i^2 (docs/physics.md §7).

Plain Python over the state arrays and a particle index i, compiled for the generated ``particle_update``
(``sphcore.jit.compiled(tensile, DIM=plan.dim)``). Its own module, apart from the slot's hooks in
``monaghan_gray``, because it calls the numba eigen-solvers of ``sphcore.tensors`` and the API process reads
``monaghan_gray.Params`` without importing numba.
"""

from __future__ import annotations

from sphcore.physics.strength.hypoelastic import damaged_stress
from sphcore.tensors import principal_2, principal_frame_3

#: the plan's dimension, bound per plan by sphcore.jit.compiled
DIM = 3
#: inlined into the generated loops at Numba IR level: called instead, the 3D stress-rate pass takes 2.3x the
#: time of the same arithmetic written into the loop body (benchmarks/ab_modules.py, 8000 particles)
JIT_OPTIONS = {"inline": "always"}


def tensile_correction(i, epsilon, inv_rho2, p_hat, shear_factor, S, R):
    """R_i = -eps sigma+_i / rho_i^2 in the principal frame of the particle's damaged stress: each tensile
    principal value l > 0 gives -eps l / rho^2 along its axis, compressive ones nothing (Monaghan 2000; Gray et
    al. 2001; docs/physics.md §7)."""
    if DIM == 1:
        sxx = damaged_stress(i, 0, 0, p_hat, shear_factor, S)
        R[i, 0, 0] = -epsilon * sxx * inv_rho2 if sxx > 0.0 else 0.0
    elif DIM == 2:  # R = r1 I + (r0 - r1) P, P the projector onto the l0 axis
        l0, l1, p00, p01 = principal_2(damaged_stress(i, 0, 0, p_hat, shear_factor, S),
                                       damaged_stress(i, 0, 1, p_hat, shear_factor, S),
                                       damaged_stress(i, 1, 1, p_hat, shear_factor, S))
        r0 = -epsilon * l0 * inv_rho2 if l0 > 0.0 else 0.0
        r1 = -epsilon * l1 * inv_rho2 if l1 > 0.0 else 0.0
        R[i, 0, 0] = r1 + (r0 - r1) * p00
        R[i, 1, 1] = r0 - (r0 - r1) * p00
        R[i, 0, 1] = (r0 - r1) * p01
        R[i, 1, 0] = R[i, 0, 1]
    else:  # R = sum_c r_c v_c v_c^T over the eigenvectors v_c
        lam, vec = principal_frame_3(damaged_stress(i, 0, 0, p_hat, shear_factor, S),
                                     damaged_stress(i, 0, 1, p_hat, shear_factor, S),
                                     damaged_stress(i, 0, 2, p_hat, shear_factor, S),
                                     damaged_stress(i, 1, 1, p_hat, shear_factor, S),
                                     damaged_stress(i, 1, 2, p_hat, shear_factor, S),
                                     damaged_stress(i, 2, 2, p_hat, shear_factor, S))
        r0 = -epsilon * lam[0] * inv_rho2 if lam[0] > 0.0 else 0.0
        r1 = -epsilon * lam[1] * inv_rho2 if lam[1] > 0.0 else 0.0
        r2 = -epsilon * lam[2] * inv_rho2 if lam[2] > 0.0 else 0.0
        for a in range(3):
            for b in range(3):
                R[i, a, b] = r0 * vec[a, 0] * vec[b, 0] + r1 * vec[a, 1] * vec[b, 1] + r2 * vec[a, 2] * vec[b, 2]
