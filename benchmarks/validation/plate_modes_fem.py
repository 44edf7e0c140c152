"""Reference periods of the Gray et al. (2001) plate from 2D plane-strain elasticity (finite elements).

Thin-plate theory (Euler-Bernoulli, the issue's reference) omits shear and rotary inertia; this computes the
first modes of the same 0.2 x 0.02 m plate (K = 3.252 MPa, mu = 0.71582 MPa, rho = 1000) with biquadratic
elements, clamped at x = 0 (the cantilever) and free-free, to separate SPH error from theory error
(docs/validation.md). Needs scikit-fem, which the project does not pin:

    python -m venv /tmp/fem && /tmp/fem/bin/pip install scikit-fem scipy && /tmp/fem/bin/python benchmarks/validation/plate_modes_fem.py
"""

import math

import numpy as np
import scipy.sparse.linalg as sla
from skfem import Basis, BilinearForm, ElementQuad2, ElementVector, MeshQuad, asm
from skfem.helpers import dot
from skfem.models.elasticity import linear_elasticity

K, MU, RHO, L, H = 3.252e6, 7.1582e5, 1000.0, 0.2, 0.02
LAM = K - 2.0 * MU / 3.0  # plane-strain Lame constant


@BilinearForm
def mass(u, v, w):
    return RHO * dot(u, v)


def periods(nx: int, ny: int, clamped: bool) -> np.ndarray:
    mesh = MeshQuad.init_tensor(np.linspace(0.0, L, nx + 1), np.linspace(-H / 2, H / 2, ny + 1))
    basis = Basis(mesh, ElementVector(ElementQuad2()), intorder=4)
    A, M = asm(linear_elasticity(LAM, MU), basis), asm(mass, basis)
    if clamped:
        free = basis.complement_dofs(basis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all())
        w2 = sla.eigsh(A[free][:, free], k=2, M=M[free][:, free], sigma=0.0)[0]
    else:  # three rigid-body modes first
        w2 = sla.eigsh(A, k=5, M=M, sigma=-1.0)[0][3:]
    return 2.0 * math.pi / np.sqrt(np.sort(np.abs(w2)))


if __name__ == "__main__":
    E = 9 * K * MU / (3 * K + MU)
    nu = (3 * K - 2 * MU) / (2 * (3 * K + MU))
    for name, beta, clamped in (("cantilever", 1.87510407, True), ("free-free", 4.73004074, False)):
        thin = 2 * math.pi / math.sqrt(E * H * H * (beta / L) ** 4 / (12 * RHO * (1 - nu * nu)))
        for nx, ny in ((80, 8), (160, 16)):
            T = periods(nx, ny, clamped)[0]
            print(f"{name:10s} {nx:3d}x{ny:2d} elements: T1 = {T:.5f} s; thin plate {thin:.5f} s ({T / thin - 1:+.2%})")
