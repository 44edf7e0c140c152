"""First bending period of the Gray et al. (2001) plate from the *linearised* SPH operators (no time stepping).

About the undeformed lattice the semi-discrete solid equations are linear in the displacement u:
sigma_i = K div_i(u) I + 2 mu dev(sym(grad_i u)) and m_i a_i = sum_j V_i V_j (sigma_i g_ij - sigma_j g_ji),
with g_ij the per-pair gradient weights of the scheme (grad_i u = sum_j (u_j - u_i) (x) g_ij V_j). The lowest
eigenvalue of -a(u) over the free particles is omega^2 of the discrete first mode: the period the time-domain
run measures, to within its integration and amplitude errors, in a second instead of minutes. Artificial
viscosity, artificial stress and XSPH do not enter at linear order (the first damps, the other two are
quadratic in the state or move only positions).

    .venv/bin/pip install scipy   # not pinned by the project, like plate_modes_fem.py's scikit-fem
    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/validation/plate_modes_linear.py clamped|free [DX ...] [--gradient none|first|quadratic]
        [--continuity standard|corrected] [--min-shepard S] [--spectrum] [--check-code] [--crossing]

--spectrum also prints the highest frequency and the fastest growth rate (imaginary part of sqrt(eigenvalue))
of the dense operator: a symmetric operator (same weights in the stress divergence, the velocity gradient and
the density rate) has none. --check-code compares this script's velocity gradient and density rate with the
generated loop's (clamped example, random velocities): the largest difference relative to the largest value.
--crossing measures the operator's period the way plate_modes_sph.py does (4 x the first zero crossing of the
tip velocity after the beam-mode start), by modal superposition (dense, 2 mm in a minute).
"""

import argparse
import math

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from scipy.spatial import cKDTree

from sphcore.analytic import CANTILEVER_KL, cantilever_period
from sphcore.corrections import QUAD_MIN_SHEPARD
from sphcore.kernels import KERNELS, cubic_spline_dwdq, cubic_spline_w
from sphcore.particles import cantilever_mode

K, MU, RHO, L, H, CLAMP = 3.252e6, 7.1582e5, 1000.0, 0.2, 0.02, 0.048
FREE_KL = 4.73004074  # first root of cos(b) cosh(b) = 1: k L of the first free-free mode
SIGMA = KERNELS["cubic_spline"].sigma[2]


def lattice(dx, clamped):
    ny = int(round(H / dx))
    y = -H / 2 + (np.arange(ny) + 0.5) * dx
    if clamped:
        xs = np.arange(-int(round(CLAMP / dx)), int(round(L / dx))) + 0.5
    else:
        xs = np.arange(int(round(L / dx))) + 0.5 - L / dx / 2
    X, Y = np.meshgrid(xs * dx, y, indexing="ij")
    pos = np.column_stack([X.ravel(), Y.ravel()])
    fixed = pos[:, 0] < 0 if clamped else np.zeros(len(pos), bool)
    return pos, fixed


def pair_weights(pos, dx, hdx, gradient, min_shepard=QUAD_MIN_SHEPARD):
    """Per-pair gradient weights g_ij (without V_j) of the scheme, the pair list and the divergence weights."""
    h = hdx * dx
    sigma = SIGMA / (h * h)
    V = dx * dx
    tree = cKDTree(pos)
    pr = np.array(sorted(tree.query_pairs(2 * h)))
    I = np.concatenate([pr[:, 0], pr[:, 1]])
    J = np.concatenate([pr[:, 1], pr[:, 0]])
    d = pos[J] - pos[I]  # x_j - x_i
    r = np.linalg.norm(d, axis=1)
    w = sigma * np.vectorize(cubic_spline_w)(r / h)
    gradw = -(d / r[:, None]) * (sigma * np.vectorize(cubic_spline_dwdq)(r / h) / h)[:, None]  # grad_i W_ij
    n = len(pos)
    if gradient == "none":
        return I, J, gradw, gradw
    # Bonet & Lok: M_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij (symmetric), g = M_i^-1 grad W
    M = np.zeros((n, 2, 2))
    np.add.at(M, I, V * d[:, :, None] * gradw[:, None, :])
    if gradient == "first":
        g = np.einsum("pab,pb->pa", np.linalg.inv(M)[I], gradw)
        return I, J, g, gradw
    # quadratic: test functions psi = (grad W, W q / h^2), unknowns (grad f, Hessian) with basis p = (d, q),
    # q = (dx^2/2, dx dy, dy^2/2); the 1/h^2 only scales the rows (sphcore.corrections does the same)
    q = np.column_stack([d[:, 0] ** 2 / 2, d[:, 0] * d[:, 1], d[:, 1] ** 2 / 2])
    psi = np.column_stack([gradw, w[:, None] * q / h**2])
    p = np.column_stack([d, q])
    Mq = np.zeros((n, 5, 5))
    np.add.at(Mq, I, V * psi[:, :, None] * p[:, None, :])
    A = np.linalg.inv(Mq)[:, :2, :]
    # edges and corners (Shepard sum below min_shepard; sphcore.corrections.QUAD_MIN_SHEPARD) keep first order
    shep = V * (sigma * cubic_spline_w(0.0) + np.bincount(I, weights=w, minlength=n))
    low = shep < min_shepard
    A[low] = 0.0
    A[low, :, :2] = np.linalg.inv(Mq[low, :2, :2])
    g = np.einsum("pak,pk->pa", A[I], psi)
    return I, J, g, gradw


def operator(dx, clamped=True, hdx=1.3, gradient="first", continuity="standard", min_shepard=QUAD_MIN_SHEPARD):
    """(A, positions, fixed mask): u'' = -A u over the free particles' displacements [u_x..., u_y...]."""
    pos, fixed = lattice(dx, clamped)
    n = len(pos)
    V = dx * dx
    I, J, g, gradw = pair_weights(pos, dx, hdx, gradient, min_shepard)
    # grad u (per particle, 4 comps a,b -> 2a+b) as a sparse operator on u = [ux, uy]
    rows, cols, vals = [], [], []
    for a in range(2):
        for b in range(2):
            k = 4 * I + 2 * a + b
            rows += [k, k]
            cols += [a * n + J, a * n + I]
            vals += [V * g[:, b], -V * g[:, b]]
    G = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(4 * n, 2 * n))
    gd = g if continuity == "corrected" else gradw
    rows, cols, vals = [], [], []
    for a in range(2):
        rows += [I, I]
        cols += [a * n + J, a * n + I]
        vals += [V * gd[:, a], -V * gd[:, a]]
    Dv = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, 2 * n))
    # sigma components xx, xy, yy (3 per particle: 3i + c)
    e = [G[k::4] for k in range(4)]  # e[2a+b] rows for all particles
    exx, exy, eyx, eyy = e
    tr3 = (exx + eyy) / 3.0
    p = -K * Dv
    sxx = -p + 2 * MU * (exx - tr3)
    syy = -p + 2 * MU * (eyy - tr3)
    sxy = MU * (exy + eyx)
    # force: m a_i = sum_j V^2 (sigma_i g_ij - sigma_j g_ji); pair list holds both orders, g_ji is the
    # weight of the reversed pair.
    key = I.astype(np.int64) * n + J
    order = np.argsort(key)
    rev = order[np.searchsorted(key[order], J.astype(np.int64) * n + I)]
    gji = g[rev]
    comp = {(0, 0): sxx, (0, 1): sxy, (1, 0): sxy, (1, 1): syy}
    f = V * V / (RHO * V)
    Fa = []
    for a in range(2):
        acc = None
        for b in range(2):
            Si = sp.csr_matrix((f * g[:, b], (I, I)), shape=(n, n))  # sum_j g_ij^b sigma_i
            Sj = sp.csr_matrix((-f * gji[:, b], (I, J)), shape=(n, n))
            t = (Si + Sj) @ comp[(a, b)]
            acc = t if acc is None else acc + t
        Fa.append(acc)
    A = -sp.vstack(Fa).tocsr()  # u'' = -A u
    free = np.concatenate([~fixed, ~fixed])
    return A[free][:, free], pos, fixed


def period(A, pos, fixed, clamped):
    """First bending period of the discrete operator ``A`` and the overlap of its mode with the beam's."""
    vals, vecs = sla.eigs(A, k=12, sigma=-1.0, which="LM")
    # the first bending mode: the eigenvector closest to the beam's mode shape (spurious near-zero-energy
    # modes of an uncorrected scheme can lie below it)
    xf = pos[~fixed, 0]
    target = np.concatenate([np.zeros(len(xf)), beam_shape(xf, clamped)])
    overlap = np.abs(target @ vecs) / (np.linalg.norm(target) * np.linalg.norm(vecs, axis=0))
    k = int(np.argmax(overlap))
    return 2 * math.pi / math.sqrt(vals[k].real), float(overlap[k])


def beam_shape(x, clamped):
    """Euler-Bernoulli first mode (any scale): clamped at x = 0 or free-free about x = 0."""
    if clamped:
        return cantilever_mode(x, L)
    b = FREE_KL / L
    xi = x + L / 2
    s = (math.cosh(b * L) - math.cos(b * L)) / (math.sinh(b * L) - math.sin(b * L))
    return np.cosh(b * xi) + np.cos(b * xi) - s * (np.sinh(b * xi) + np.sin(b * xi))


def check_code(dx, gradient):
    """Relative differences of gradv and drho/dt between this model and the generated loop (random v)."""
    from plate_modes_sph import scene
    from sphcore.runner import setup

    order = "2" if gradient == "quadratic" else "1"
    sim = setup(scene(dx, False, {"alpha": "0", "beta": "0", "artificial_stress": "0", "order": order}))
    a = sim.arrays
    pos, _ = lattice(dx, True)
    idx = cKDTree(pos).query(a["x"])[1]  # code particle -> model particle
    a["v"][:] = np.random.default_rng(1).normal(size=a["v"].shape)
    sim.evaluate()
    I, J, g, gradw = pair_weights(pos, dx, 1.3, gradient)
    v = np.zeros((len(pos), 2))
    v[idx] = a["v"]
    V = dx * dx
    grad = np.zeros((len(pos), 2, 2))
    np.add.at(grad, I, V * (v[J] - v[I])[:, :, None] * g[:, None, :])
    gd = g if gradient == "quadratic" else gradw  # order 2 takes -rho tr L, order 1 the continuity sum
    div = np.zeros(len(pos))
    np.add.at(div, I, V * np.sum((v[J] - v[I]) * gd, axis=1))
    drho = -RHO * div[idx]
    return (np.abs(a["gradv"] - grad[idx]).max() / np.abs(grad).max(),
            np.abs(a["drhodt"] - drho).max() / np.abs(drho).max())


def quarter_crossing_period(A, pos, fixed, clamped):
    """4 x the first zero crossing of the mean tip velocity for the time-domain start (v_y = beam mode, u = 0),
    by modal superposition of the dense operator: what plate_modes_sph.py measures, without time stepping,
    viscosity or artificial stress. Growing modes (a non-symmetric operator) are left out of the start."""
    import scipy.linalg as la

    lam, vecs = la.eig(A.toarray())
    om = np.sqrt(lam.astype(complex))
    xf = pos[~fixed]
    nf = len(xf)
    coef = la.solve(vecs, np.concatenate([np.zeros(nf), beam_shape(xf[:, 0], clamped)]))
    coef[np.abs(om.imag) > 1.0] = 0.0
    tip = np.concatenate([np.zeros(nf, bool), xf[:, 0] > xf[:, 0].max() - 1e-9])
    tipv = vecs[tip].mean(axis=0) * coef
    T0 = theory(clamped)
    t = np.linspace(0.15, 0.35, 2001) * T0
    v = np.real(np.cos(np.outer(t, om)) @ tipv)
    k = int(np.nonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0][0])
    return 4.0 * (t[k] + (t[k + 1] - t[k]) * v[k] / (v[k] - v[k + 1]))


def theory(clamped):
    """Thin-plate period; the free-free mode is the clamped formula's at the length with the same k."""
    E = 9 * K * MU / (3 * K + MU)
    nu = (3 * K - 2 * MU) / (2 * (3 * K + MU))
    return cantilever_period(E, nu, RHO, H, L if clamped else L * CANTILEVER_KL / FREE_KL)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("case", choices=["clamped", "free"])
    ap.add_argument("dx", nargs="*", type=float, default=[0.004, 0.002, 0.001])
    ap.add_argument("--gradient", default="first", choices=["none", "first", "quadratic"])
    ap.add_argument("--continuity", default="standard", choices=["standard", "corrected"])
    ap.add_argument("--h-over-dx", type=float, default=1.3)
    ap.add_argument("--min-shepard", type=float, default=QUAD_MIN_SHEPARD)
    ap.add_argument("--spectrum", action="store_true")
    ap.add_argument("--check-code", action="store_true")
    ap.add_argument("--crossing", action="store_true")
    a = ap.parse_args()
    T0 = theory(a.case == "clamped")
    for dx in a.dx:
        A, pos, fixed = operator(dx, a.case == "clamped", a.h_over_dx, a.gradient, a.continuity, a.min_shepard)
        T, ov = period(A, pos, fixed, a.case == "clamped")
        print(f"{a.case} dx={dx:g} n={len(pos)} gradient={a.gradient} continuity={a.continuity}: T = {T:.5f} s, "
              f"{T / T0 - 1:+.2%} vs thin plate (overlap with the beam mode {ov:.3f})")
        if a.spectrum:
            lam = np.linalg.eigvals(A.toarray()).astype(complex)
            print(f"    highest frequency {np.sqrt(lam).real.max():.4g} rad/s, fastest growth {np.abs(np.sqrt(lam).imag).max():.3g} 1/s")
        if a.crossing:
            Tc = quarter_crossing_period(A, pos, fixed, a.case == "clamped")
            print(f"    as the time domain measures it (4 x first tip-velocity crossing): {Tc / T0 - 1:+.2%}")
        if a.check_code:
            eg, er = check_code(dx, a.gradient)
            print(f"    against the generated loop: velocity gradient {eg:.1e}, density rate {er:.1e} (relative)")
