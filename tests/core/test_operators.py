"""SPH operators on analytic fields, through the real generated loop (runner.setup + Simulation.evaluate).

What "exact" means on a lattice.  For a linear field v = A x the SPH sums reduce to lattice moments:

    gradv_i = -sum_j V_j (v_i - v_j) (x) grad_i W_ij = A M,   M = sum_j V_j (x_j - x_i) (x) grad_i W_ij,

and by the cubic symmetry of an interior lattice point M = c I.  c is NOT 1: the continuum integral is
exactly I, the lattice sum is not (cubic spline, h = 1.3 dx: c = 1.0105 in 2D, 0.9935 in 3D; the
deviation is the kernel's Fourier transform at the reciprocal lattice vectors, it does not shrink
with dx at fixed h/dx).  So the honest statements are

* gradv = c A, drho/dt = -c rho tr(A) to round-off (1e-12 |A|), with c computed here from
  sphcore.kernels independently of the generated loop, and
* gradv = A within |c - 1| (1.1 % in 2D, 0.7 % in 3D); 1e-6 is not attainable without correction.

With the Randles-Libersky correction gradv <- gradv M_i^-1 the result is A for every particle,
surface included, to round-off.  The same moment governs the pressure gradient: for p = p0 + g.x on a
uniform-density lattice, dv/dt = -c g / rho exactly, so the 1 % target holds where |c - 1| < 1 %
(2D h = 1.5 dx: c = 1.0067) and is missed by 0.05 % at 2D h = 1.3 dx (c = 1.0105).
"""

import itertools
import math

import numpy as np
import pytest

from sphcore.kernels import KERNELS
from sphcore.runner import setup
from sphcore.schema import Scenario

KERNEL = KERNELS["cubic_spline"]
RHO0, K_BULK = 1000.0, 1e9
ELASTIC = {"density": RHO0, "eos": {"kind": "linear", "bulk_modulus": K_BULK}, "strength": {"kind": "elastic", "shear_modulus": 1e9}}
GAS = {"density": 1.0, "eos": {"kind": "ideal_gas", "gamma": 1.4}}
A_MAT = {
    2: np.array([[0.3, -0.7], [1.1, 0.2]]),
    3: np.array([[0.3, -0.7, 0.25], [1.1, 0.2, -0.4], [-0.5, 0.9, -0.15]]),
}
#: The uncorrected 3D elastic box runs the plan of tests/core/test_pair_terms.py (elastic strength, Grady-Kipp
#: fracture, Monaghan viscosity, Monaghan-Gray artificial stress): one cold 3D compile fewer for the suite. Those
#: terms touch neither gradv nor drho/dt of the linear field, nor any rate of a body at rest under uniform
#: compression (no viscosity at v = 0, no artificial stress without tension, D = 0), so the checks are the
#: plain operator's as before.
ALL_TERMS_3D = (
    {**ELASTIC, "fracture": {"kind": "grady_kipp", "weibull_k": 1e30, "weibull_m": 9.0}},
    {"artificial_viscosity": {"kind": "monaghan", "alpha": 1.0, "beta": 2.0},
     "artificial_stress": {"kind": "monaghan_gray", "pairs": "all"}},
)
N_SIDE = {2: 16, 3: 12}
ROUND_OFF = 1e-12  # relative; the sums have < 100 terms of size |A| (measured error 3e-15)


def lattice_moment(dim, h_over_dx):
    """c = sum_j V_j (x_j - x_i)_0 (grad_i W_ij)_0 over a full lattice (dx = 1, V = 1)."""
    h = h_over_dx
    m = int(math.ceil(KERNEL.support * h)) + 1
    c = 0.0
    for idx in itertools.product(range(-m, m + 1), repeat=dim):
        d = np.array(idx, float)  # x_j - x_i
        r = float(np.linalg.norm(d))
        if 0.0 < r < KERNEL.support * h:
            c += d[0] * KERNEL.dwdr(r / h, h, dim) * (-d[0] / r)
    return c


def box_scene(dim, material, *, correction=False, h_over_dx=1.3, n=None, body=None, physics=None):
    n = n or N_SIDE[dim]
    b = {"name": "box", "material": "m", "shape": {"kind": "box", "min": [0.0] * dim, "max": [1.0] * dim}}
    b.update(body or {})
    return Scenario.model_validate(
        {
            "dim": dim,
            "materials": {"m": material},
            "bodies": [b],
            "physics": {"artificial_viscosity": {"kind": "none"}, **(physics or {}), "velocity_gradient_correction": correction},
            "resolution": {"dx": 1.0 / n, "h_over_dx": h_over_dx, "kernel": "cubic_spline"},
            "time": {"t_end": 1e-3},
            "output": {"snapshot_interval": 1e-3},
        }
    )


def interior(sim):
    """Particles farther than the kernel support from the outermost lattice layer (full neighbourhoods)."""
    x = sim.arrays["x"]
    reach = KERNEL.support * sim.arrays["h"].max()
    mask = np.all((x - x.min(axis=0) > reach) & (x.max(axis=0) - x > reach), axis=1)
    assert mask.sum() >= 16
    return mask


def plain_elastic_box(dim):
    """The uncorrected elastic box: in 3D on the plan of ALL_TERMS_3D."""
    return box_scene(dim, ELASTIC) if dim == 2 else box_scene(dim, ALL_TERMS_3D[0], physics=ALL_TERMS_3D[1])


def with_linear_velocity(sc, A):
    sim = setup(sc)
    x = sim.arrays["x"]
    sim.arrays["v"][:] = x @ A.T
    sim.evaluate()
    return sim


# ---------------------------------------------------------------------------------------------
def test_lattice_moment_values():
    """The constants quoted in the module docstring (and why 1e-6 cannot hold uncorrected)."""
    assert lattice_moment(2, 1.3) == pytest.approx(1.010543, abs=2e-6)
    assert lattice_moment(3, 1.3) == pytest.approx(0.993484, abs=2e-6)
    assert lattice_moment(2, 1.5) == pytest.approx(1.006725, abs=2e-6)


@pytest.mark.parametrize("dim", (2, 3))
def test_velocity_gradient_and_continuity_of_a_linear_field(dim):
    A = A_MAT[dim]
    norm = np.linalg.norm(A)
    sim = with_linear_velocity(plain_elastic_box(dim), A)
    inn = interior(sim)
    c = lattice_moment(dim, 1.3)
    g = sim.arrays["gradv"]
    # exact lattice structure: gradv = c A in the interior
    assert np.max(np.abs(g[inn] - c * A)) < ROUND_OFF * norm
    # accuracy against the continuum: |c - 1| = 1.05 % (2D), 0.65 % (3D)
    tol = {2: 1.1e-2, 3: 7e-3}[dim]
    assert np.max(np.abs(g[inn] - A)) < tol * norm
    assert np.max(np.abs(g[inn] - A)) > 1e-3 * norm  # ... and not better: the lattice error is real
    # continuity: drho/dt = -rho tr(A) (times c)
    want = -RHO0 * np.trace(A)
    assert np.allclose(sim.arrays["drhodt"][inn], c * want, rtol=ROUND_OFF, atol=0)
    assert np.allclose(sim.arrays["drhodt"][inn], want, rtol=tol, atol=0)
    # the surface is first-order wrong without the correction (missing neighbours)
    assert np.max(np.abs(g[~inn] - A)) > 0.1 * norm


@pytest.mark.parametrize("dim", (2, 3))
def test_corrected_velocity_gradient_exact_for_every_particle(dim):
    A = A_MAT[dim]
    sim = with_linear_velocity(box_scene(dim, ELASTIC, correction=True), A)
    g = sim.arrays["gradv"]
    err = np.max(np.abs(g - A[None]), axis=(1, 2))
    assert np.max(err) < 1e-12 * np.linalg.norm(A), f"worst particle {np.argmax(err)} at {sim.arrays['x'][np.argmax(err)]}"
    # the stress rate sees it: dS/dt = 2 mu dev(sym A) + spin terms (S = 0 here)
    eps = 0.5 * (A + A.T)
    dev = eps - np.trace(A) / 3.0 * np.eye(dim)
    assert np.allclose(sim.arrays["dSdt"], 2.0e9 * dev[None], rtol=0, atol=1e-12 * 2e9 * np.linalg.norm(A))


@pytest.mark.parametrize("dim", (2, 3))
def test_gradient_of_a_constant_pressure_vanishes_in_the_interior(dim):
    """v = 0, uniform compressed rho: p0 = K (rho/rho0 - 1) = 2e7 Pa everywhere."""
    sim = setup(plain_elastic_box(dim))
    sim.arrays["rho"][:] = 1.02 * RHO0
    sim.arrays["v"][:] = 0.0
    sim.evaluate()
    for extra in ("R", "dmg"):  # the 3D plan's artificial stress and damage are inert here
        assert extra not in sim.arrays or np.max(np.abs(sim.arrays[extra])) == 0.0
    p0 = K_BULK * 0.02
    assert np.allclose(sim.arrays["p"], p0, rtol=1e-12)
    h = sim.arrays["h"][0]
    scale = p0 / (1.02 * RHO0 * h)
    a = sim.arrays["dvdt"]
    inn = interior(sim)
    assert np.max(np.abs(a[inn])) < 1e-12 * scale  # measured 2e-15
    assert np.max(np.abs(sim.arrays["drhodt"])) == 0.0 and np.max(np.abs(sim.arrays["dedt"])) == 0.0
    # the free surface is pushed outwards at O(p0 / (rho h)): the check above is not vacuous
    x = sim.arrays["x"]
    outward = np.sum(a * (x - x.mean(axis=0)), axis=1)
    surf = ~inn
    assert np.max(np.linalg.norm(a[surf], axis=1)) > 0.1 * scale
    assert np.all(outward[surf] >= -1e-10 * scale)


@pytest.mark.parametrize("h_over_dx, within_1_percent", [(1.5, True), (1.3, False)])
def test_fluid_linear_pressure_gradient(h_over_dx, within_1_percent):
    """Fluid plan (ideal gas, no strength): p = p0 + g.x through e at uniform rho; dv/dt = -grad p / rho."""
    sc = box_scene(2, GAS, h_over_dx=h_over_dx, n=20, body={"internal_energy": 1.0})
    sim = setup(sc)
    assert sim.plan.strength is False and "gradv" not in sim.arrays
    rho = 1.0
    p0, g = 1.0e5, np.array([3.0e3, -2.0e3])
    x = sim.arrays["x"]
    sim.arrays["e"][:] = (p0 + x @ g) / (0.4 * rho)
    sim.evaluate()
    assert np.allclose(sim.arrays["p"], p0 + x @ g, rtol=1e-12)
    inn = interior(sim)
    a = sim.arrays["dvdt"][inn]
    want = -g / rho
    c = lattice_moment(2, h_over_dx)
    assert np.max(np.abs(a - c * want)) < 1e-9 * np.linalg.norm(want)
    rel = np.max(np.linalg.norm(a - want, axis=1)) / np.linalg.norm(want)
    assert (rel < 0.01) == within_1_percent, rel
    assert rel < 0.011


def _stress_box(kgc: bool):
    from sphcore.runner import setup
    from sphcore.schema import Scenario

    sc = Scenario.model_validate({
        "dim": 2,
        "materials": {"m": {"density": 1000.0, "eos": {"kind": "linear", "bulk_modulus": 1e9},
                            "strength": {"kind": "elastic", "shear_modulus": 1e9}}},
        "bodies": [{"name": "b", "material": "m", "shape": {"kind": "box", "min": [0.0, 0.0], "max": [0.1, 0.05]}}],
        "physics": {"artificial_viscosity": {"kind": "none"}, "kernel_gradient_correction": kgc},
        "resolution": {"dx": 0.0025}, "time": {"t_end": 1e-3}, "output": {"snapshot_interval": 1e-3},
    })
    sim = setup(sc)
    a = sim.arrays
    x = a["x"]
    a["S"][:, 0, 1] = a["S"][:, 1, 0] = 1e6 * x[:, 0] / 0.1  # d(sigma_xy)/dx = 1e7 Pa/m
    a["v"][:, 1] = 3.0 * np.sin(40.0 * x[:, 0])
    sim.evaluate()
    reach = 2 * 2.0 * 1.3 * 0.0025  # two supports: the pair term also uses the neighbours' M_j
    inner = np.all((x > reach) & (x < np.array([0.1, 0.05]) - reach), axis=1)
    return a, inner


def test_kernel_gradient_correction_makes_the_stress_divergence_linear_exact():
    """Bonet & Lok (1999): with M_i^-1 grad W the interior force of a linear stress field is exact
    (without it the cubic-spline lattice factor 1.0105 shows), and momentum and energy still balance."""
    a, inner = _stress_box(kgc=True)
    expected = 1e7 / 1000.0
    np.testing.assert_allclose(a["dvdt"][inner, 1], expected, rtol=1e-9)
    b, _ = _stress_box(kgc=False)
    assert abs(np.mean(b["dvdt"][inner, 1]) / expected - 1.0) > 5e-3
    m = a["m"]
    force = np.sum(m[:, None] * a["dvdt"], axis=0)
    assert np.all(np.abs(force) < 1e-12 * np.sum(m * np.abs(a["dvdt"][:, 1])))
    power = np.sum(m * np.sum(a["v"] * a["dvdt"], axis=1)) + np.sum(m * a["dedt"])
    assert abs(power) < 1e-12 * np.sum(m * np.abs(a["dedt"]))


def _quadratic_box(dim, order, n=10):
    """An elastic box with a quadratic velocity field and a linear shear stress, every correction on."""
    sc = Scenario.model_validate({
        "dim": dim,
        "materials": {"m": ELASTIC},
        "bodies": [{"name": "b", "material": "m", "shape": {"kind": "box", "min": [0.0] * dim, "max": [1.0] * dim}}],
        "physics": {"artificial_viscosity": {"kind": "none"}, "kernel_gradient_correction": True, "correction_order": order},
        "resolution": {"dx": 1.0 / n}, "time": {"t_end": 1e-3}, "output": {"snapshot_interval": 1e-3},
    })
    sim = setup(sc)
    a = sim.arrays
    x = a["x"]
    rng = np.random.default_rng(3)
    lin = rng.normal(size=(dim, dim))
    hess = rng.normal(size=(dim, dim, dim))
    hess = 0.5 * (hess + hess.transpose(0, 2, 1))  # v_a = lin_ab x_b + 1/2 x.hess_a.x
    a["v"][:] = x @ lin.T + 0.5 * np.einsum("abc,ib,ic->ia", hess, x, x)
    want = lin[None] + np.einsum("abc,ic->iab", hess, x)
    a["S"][:, 0, 1] = a["S"][:, 1, 0] = 1e6 * x[:, 0]  # d(sigma_xy)/dx = 1e6 Pa/m
    sim.evaluate()
    return a, want


def _shepard(x, h):
    """sum_j V_j W_ij, self included, on the unit-box lattice (uniform V)."""
    n, dim = x.shape
    V = 1.0 / n
    r = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    w = np.array([KERNEL.w(q, h, dim) for q in (r / h).ravel()]).reshape(r.shape)
    return V * w.sum(axis=1)


@pytest.mark.parametrize("dim", [2, 3])
def test_quadratic_correction_gives_the_exact_gradient_of_a_quadratic_field_at_faces(dim):
    """physics.correction_order = 2 solves the gradient with the Hessian: exact for quadratic velocity fields
    in the interior and on faces, where the first-order (Bonet & Lok) weights are off by O(h); edges and
    corners (Shepard sum < 2/3) keep the first-order weights, exactly."""
    from sphcore.corrections import QUAD_MIN_SHEPARD

    a, want = _quadratic_box(dim, 2, n=10 if dim == 2 else 7)
    b, _ = _quadratic_box(dim, 1, n=10 if dim == 2 else 7)
    scale = np.abs(want).max()
    x = a["x"]
    quad = _shepard(x, a["h"][0]) >= QUAD_MIN_SHEPARD
    faces = np.sum((x < x.min(axis=0) + 1e-9) | (x > x.max(axis=0) - 1e-9), axis=1) == 1
    assert np.all(quad[faces | (np.sum((x < x.min(axis=0) + 1e-9) | (x > x.max(axis=0) - 1e-9), axis=1) == 0)])
    assert np.abs(a["gradv"][quad] - want[quad]).max() < 1e-9 * scale
    assert np.abs(b["gradv"][faces] - want[faces]).max() > 1e-2 * scale  # the surface bias the second order removes
    np.testing.assert_allclose(a["gradv"][~quad], b["gradv"][~quad], rtol=0, atol=1e-9 * scale)
    assert (~quad).sum() >= 2**dim  # at least the corners fall back


def test_quadratic_correction_keeps_momentum_and_energy_and_the_interior_force():
    """The pair force sigma_i G_ij - sigma_j G_ji is antisymmetric and paired with the velocity gradient, so
    total momentum and energy rates vanish to round-off; in the lattice interior the weights are Bonet & Lok's
    and a linear stress field gives its exact divergence."""
    a, _ = _quadratic_box(2, 2, n=20)
    m, x = a["m"], a["x"]
    force = np.sum(m[:, None] * a["dvdt"], axis=0)
    assert np.all(np.abs(force) < 1e-12 * np.sum(m[:, None] * np.abs(a["dvdt"])))
    power = np.sum(m * np.sum(a["v"] * a["dvdt"], axis=1)) + np.sum(m * a["dedt"])
    assert abs(power) < 1e-12 * np.sum(m * np.abs(a["dedt"]))
    reach = 2 * 2.0 * 1.3 / 20
    inner = np.all((x > reach) & (x < 1.0 - reach), axis=1)
    assert inner.sum() > 50
    np.testing.assert_allclose(a["dvdt"][inner, 1], 1e6 / RHO0, rtol=1e-9)


def test_correction_order_2_needs_the_kernel_gradient_correction():
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match="physics.correction_order"):
        Scenario.model_validate({
            "dim": 2, "materials": {"m": ELASTIC},
            "bodies": [{"name": "b", "material": "m", "shape": {"kind": "box", "min": [0.0, 0.0], "max": [1.0, 1.0]}}],
            "physics": {"correction_order": 2}, "resolution": {"dx": 0.1}, "time": {"t_end": 1e-3},
            "output": {"snapshot_interval": 1e-3},
        })


def _tension_box(artificial_stress: dict):
    """The plate's scheme (corrected kernel gradients) on a lattice in tension sigma_xx = 1e6 (1 + 10 x) Pa."""
    sc = Scenario.model_validate({
        "dim": 2,
        "materials": {"m": ELASTIC},
        "bodies": [{"name": "b", "material": "m", "shape": {"kind": "box", "min": [0.0, 0.0], "max": [0.1, 0.05]}}],
        "physics": {"artificial_viscosity": {"kind": "none"}, "kernel_gradient_correction": True,
                    "artificial_stress": artificial_stress},
        "resolution": {"dx": 0.0025}, "time": {"t_end": 1e-3}, "output": {"snapshot_interval": 1e-3},
    })
    sim = setup(sc)
    a = sim.arrays
    x = a["x"]
    a["S"][:, 0, 0] = 1e6 * (1.0 + 10.0 * x[:, 0])  # S_yy = 0, so sigma_xx > 0 is the one tensile principal stress
    sim.evaluate()
    reach = 2 * 2.0 * 1.3 * 0.0025
    inner = np.all((x > reach) & (x < np.array([0.1, 0.05]) - reach), axis=1)
    return a["dvdt"][inner, 0]


def test_artificial_stress_on_closer_pairs_only_leaves_smooth_tension_alone():
    """Monaghan's f^n (R_i + R_j) acts on the undeformed lattice too: for a smooth tension field it adds
    -eps phi div(sigma+) with phi the nearest neighbours' share of the kernel moment, i.e. it softens tension
    (here d(sigma_xx)/dx = 1e7 Pa/m must give a_x = 1e4 m/s^2; measured 12.5 % less). pairs = "closer" weights
    the pair by f^n - 1 inside the initial spacing and not at all outside it: zero on the lattice."""
    bare = _tension_box({"kind": "none"})
    np.testing.assert_allclose(bare, 1e4, rtol=1e-9)  # the corrected stress divergence is linear-exact
    closer = _tension_box({"kind": "monaghan_gray", "epsilon": 0.3, "n": 4, "pairs": "closer"})
    np.testing.assert_allclose(closer, bare, rtol=1e-12)
    every = _tension_box({"kind": "monaghan_gray", "epsilon": 0.3, "n": 4})
    softening = 1.0 - np.mean(every) / 1e4
    print(f"literature artificial stress softens the tension force by {softening:.1%}")
    assert 0.05 < softening < 0.2
