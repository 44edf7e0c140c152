"""The hooks every hypoelastic strength model shares: the stress the pair force sees, Hooke's law with the
Jaumann rate, the radial return to the material's yield surface, the shear-wave time-step vote and the guards
(docs/physics.md §4, §5). The per-particle arithmetic is the plain functions of ``hypoelastic``, compiled for the
plan's dimension; the models themselves (this package's other modules) differ only in ``yield_factor``.
"""

from __future__ import annotations

from . import STRENGTH_KIND_ID, YIELD_INPUTS


def imports(ctx) -> list[str]:
    """The shared per-particle functions of ``hypoelastic`` for the plan's dimension, and each yield model's
    ``yield_factor``."""
    names = ["pair_force_stress", "largest_principal_stress", "deviatoric_stress_rate",
             "equivalent_strain_rate", "second_invariant", "scale_deviatoric_stress"]
    lines = ["from sphcore.physics.strength import hypoelastic", f"hypoelastic_{ctx.D}d = compiled(hypoelastic, DIM={ctx.D})"]
    lines += [f"{name} = hypoelastic_{ctx.D}d.{name}" for name in names]
    if not ctx.plan.yield_models:
        return lines
    return lines + ["from sphcore.physics import strength"] + [
        f"yield_factor_{kind} = compiled(strength.{kind}).yield_factor" for kind in ctx.plan.yield_models]


def particle(ctx, damaged_stress: list[str]) -> list[str]:
    """tau = V^2 sigma = m^2 sigma / rho^2 with sigma = -P_hat I + (1 - D) S, the particle's factor of Hu & Adams'
    (2006) pair force; ``damaged_stress`` sets P_hat (ph) and the deviatoric factor (fs) of the fracture model,
    which the artificial stress and the flaw activation read too."""
    return ["# stress sigma = -P_hat I + (1 - D) S, tau = V^2 sigma (Benz & Asphaug 1995; Hu & Adams 2006; docs/physics.md §3, §9)",
            *damaged_stress, "inv2 = 1.0 / (rhoi * rhoi)", "pair_force_stress(i, ph, fs, m[i] * m[i] * inv2, S, tau)"]


def pair_particle(ctx, tname: str) -> list[str]:
    """T_i of the pair force: tau (symmetric: the lower triangle names the upper one, one load fewer per
    component pair) or the corrected tau M^-1 (``tc``, not symmetric, read in full)."""
    C = ctx.C
    return [f"ti{a}{b} = ti{b}{a}" if a > b and tname == "tau" else f"ti{a}{b} = {tname}[i, {a}, {b}]" for a in C for b in C]


def stress_rate(ctx) -> list[str]:
    """dS/dt = 2 mu (d - tr(d)/3 I) + W S - S W with d, W the symmetric and antisymmetric parts of L = grad v
    (Libersky et al. 1993), and the equivalent strain rate where a yield stress reads it."""
    lines = ["# Hooke's law with the Jaumann rate (Libersky et al. 1993; docs/physics.md §4):",
             "#   dS/dt = 2 mu (d - tr(d)/3 I) + W S - S W,  d = (L + L^T)/2,  W = (L - L^T)/2,  L = grad v",
             "deviatoric_stress_rate(i, mat_mu[mat[i]], gradv, S, dSdt)"]
    if "strain_rate" in ctx.plan.yield_inputs:
        lines += ["# equivalent strain rate sqrt(2/3 dev(eps_dot) : dev(eps_dot)) (docs/physics.md §5)",
                  "eps_rate[i] = equivalent_strain_rate(i, gradv)"]
    return lines


def correct(ctx, damage: str) -> list[str]:
    """Return S radially to the yield surface of the particle's strength model (physics.md §5): S <- f S with
    f = min(Y / sqrt(3 J2), 1) from the model's ``yield_factor``, and on the step's last stage the plastic strain
    grows by (1 - f) sqrt(3 J2) / (3 mu). ``damage``: the expression of D_i."""
    plan = ctx.plan
    if not plan.plasticity:
        return []
    lines = ["# yield: S <- f S, f = min(Y / sqrt(3 J2), 1) for the material's strength model (docs/physics.md §5)",
             "j2 = second_invariant(i, S)"]
    source = {"pressure": "p[i]", "internal_energy": "e[i]", "plastic_strain": "eps_p[i]", "strain_rate": "eps_rate[i]",
              "damage": damage}
    args = ", ".join(source[name] if name in plan.yield_inputs else "0.0" for name in YIELD_INPUTS)
    lines += ["f = 1.0", "sk = mat_strength_kind[k]"]
    for n, kind in enumerate(plan.yield_models):
        lines += [f"{'if' if n == 0 else 'elif'} sk == {STRENGTH_KIND_ID[kind]}:  # {kind}",
                  f"    f = yield_factor_{kind}(mat_strength[k], j2, {args})"]
    return lines + ["if f < 1.0:", "    seq = math.sqrt(3.0 * j2)", "    scale_deviatoric_stress(i, f, S)",
                    "    if final:", "        eps_p[i] += (1.0 - f) * seq / (3.0 * mat_mu[k])"]


def time_step(ctx, shear_factor: list[str]) -> list[str]:
    """The longitudinal speed c_L^2 = c^2 + 4 mu / (3 rho), mu reduced by the fracture model's ``shear_factor``."""
    return ["ms = mat_mu[mat[i]]"] + shear_factor + ["c2 += 4.0 * ms / (3.0 * rho[i])"]


def guards(ctx) -> list[tuple[str, int]]:
    return [(f"not math.isfinite(S[i, {a}, {b}])", 5) for a in ctx.C for b in ctx.C]
