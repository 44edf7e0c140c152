"""The hooks every hypoelastic strength model shares: the stress the pair force sees, Hooke's law with the
Jaumann rate, the radial return to the material's yield surface, the shear-wave time-step vote and the guards
(docs/physics.md §4, §5). The models themselves (this package's other modules) differ only in ``yield_factor``.
"""

from __future__ import annotations

import math

from . import STRENGTH_KIND_ID, YIELD_INPUTS


def imports(ctx) -> list[str]:
    lines = ["from sphcore.physics import strength", "from sphcore.physics.strength import hooke",
             "deviatoric = compiled(hooke)", "jaumann_rate = deviatoric.jaumann_rate"]
    if "strain_rate" in ctx.plan.yield_inputs:
        lines += ["equivalent_strain_rate = deviatoric.equivalent_strain_rate"]
    return lines + [f"yield_factor_{kind} = compiled(strength.{kind}).yield_factor" for kind in ctx.plan.yield_models]


def particle(ctx, damaged_stress: list[str]) -> list[str]:
    """sigma = -P_hat I + (1 - D) S and tau = V^2 sigma = m^2 sigma / rho^2, the particle's factor of Hu & Adams'
    (2006) pair force; ``damaged_stress`` sets P_hat (ph) and the deviatoric factor (fs) of the fracture model.
    With artificial stress or fracture also the out-of-plane normal stress sgzz (plane strain / uniaxial strain)."""
    plan, C = ctx.plan, ctx.C
    lines = ["# stress sigma = -P_hat I + (1 - D) S, tau = V^2 sigma (Benz & Asphaug 1995; Hu & Adams 2006; docs/physics.md §3, §9)"]
    lines += damaged_stress + ["inv2 = 1.0 / (rhoi * rhoi)", "vol2 = m[i] * m[i] * inv2"]
    for a in C:
        for b in C:
            lines += [f"sg{a}{b} = fs * S[i, {a}, {b}]" + (" - ph" if a == b else ""), f"tau[i, {a}, {b}] = sg{a}{b} * vol2"]
    if plan.artificial_stress or plan.fracture:
        if ctx.D == 2:
            lines += ["sgzz = -fs * (S[i, 0, 0] + S[i, 1, 1]) - ph"]
        elif ctx.D == 1:
            lines += ["sgzz = -0.5 * fs * S[i, 0, 0] - ph"]
    return lines


def pair_particle(ctx, tname: str) -> list[str]:
    """T_i of the pair force: tau (symmetric: the lower triangle names the upper one, one load fewer per
    component pair) or the corrected tau M^-1 (``tc``, not symmetric, read in full)."""
    C = ctx.C
    return [f"ti{a}{b} = ti{b}{a}" if a > b and tname == "tau" else f"ti{a}{b} = {tname}[i, {a}, {b}]" for a in C for b in C]


def stress_rate(ctx) -> list[str]:
    """The per-particle body of the generated ``stress_rate``: Hooke's law with the Jaumann rate, and the
    equivalent strain rate where a yield stress reads it."""
    lines = ["# Hooke's law with the Jaumann rate (Libersky et al. 1993; docs/physics.md §4)",
             "jaumann_rate(gradv[i], S[i], mat_mu[mat[i]], dSdt[i])"]
    if "strain_rate" in ctx.plan.yield_inputs:
        lines += ["eps_rate[i] = equivalent_strain_rate(gradv[i])"]
    return lines


# ---------------------------------------------------------------------------------------------
# per-particle physics, compiled into the loop (sphcore.jit.compiled)
def jaumann_rate(L, S, mu, dSdt):
    """dS/dt = 2 mu (d - tr(d)/3 I) + W S - S W with d = (L + L^T)/2, W = (L - L^T)/2, L = grad v (Libersky et
    al. 1993; docs/physics.md §4), for one particle. (W S - S W)_ab = sum_c W_ac S_cb - S_ac W_cb; W_aa = 0 drops
    the c = a and c = b terms. dS/dt is symmetric: the upper triangle is computed and mirrored."""
    n = L.shape[0]
    tr3 = 0.0
    for a in range(n):
        tr3 += L[a, a]
    tr3 /= 3.0
    mu2 = 2.0 * mu
    for a in range(n):
        for b in range(a, n):
            d = 0.5 * (L[a, b] + L[b, a])
            r = mu2 * (d - tr3) if a == b else mu2 * d
            for c in range(n):
                if c != a:
                    r += 0.5 * (L[a, c] - L[c, a]) * S[c, b]
                if c != b:
                    r -= S[a, c] * (0.5 * (L[c, b] - L[b, c]))
            dSdt[a, b] = r
            dSdt[b, a] = r


def equivalent_strain_rate(L):
    """sqrt(2/3 dev(d) : dev(d)), d = (L + L^T)/2; below 3D the out-of-plane diagonal of dev(d) is -tr(d)/3."""
    n = L.shape[0]
    tr3 = 0.0
    for a in range(n):
        tr3 += L[a, a]
    tr3 /= 3.0
    s = 0.0
    for a in range(n):
        for b in range(n):
            d = 0.5 * (L[min(a, b), max(a, b)] + L[max(a, b), min(a, b)])
            if a == b:
                d -= tr3
            s += d * d
    for _ in range(3 - n):
        s += tr3 * tr3
    return math.sqrt(2.0 / 3.0 * s)


def correct(ctx, damage: str) -> list[str]:
    """Return S radially to the yield surface of the particle's strength model (physics.md §5): S <- f S with
    f = min(Y / sqrt(3 J2), 1) from the model's ``yield_factor``, and on the step's last stage the plastic strain
    grows by (1 - f) sqrt(3 J2) / (3 mu). J2 = S:S / 2 includes the out-of-plane S_zz = -(S_xx + S_yy) in 2D
    (plane strain) and S_yy = S_zz = -S_xx / 2 in 1D (uniaxial strain). ``damage``: the expression of D_i."""
    plan, C, D = ctx.plan, ctx.C, ctx.D
    if not plan.plasticity:
        return []
    lines = ["# yield: S <- f S, f = min(Y / sqrt(3 J2), 1) for the material's strength model (docs/physics.md §5)"]
    if D == 1:
        lines += ["j2 = 0.75 * S[i, 0, 0] * S[i, 0, 0]"]
    elif D == 2:
        lines += ["szz = -(S[i, 0, 0] + S[i, 1, 1])", "j2 = 0.5 * (S[i, 0, 0] ** 2 + S[i, 1, 1] ** 2 + szz * szz + 2.0 * S[i, 0, 1] ** 2)"]
    else:
        lines += ["j2 = 0.5 * (" + " + ".join(f"S[i, {a}, {b}] ** 2" for a in C for b in C) + ")"]
    source = {"pressure": "p[i]", "internal_energy": "e[i]", "plastic_strain": "eps_p[i]", "strain_rate": "eps_rate[i]",
              "damage": damage}
    args = ", ".join(source[name] if name in plan.yield_inputs else "0.0" for name in YIELD_INPUTS)
    lines += ["f = 1.0", "sk = mat_strength_kind[k]"]
    for n, kind in enumerate(plan.yield_models):
        lines += [f"{'if' if n == 0 else 'elif'} sk == {STRENGTH_KIND_ID[kind]}:  # {kind}",
                  f"    f = yield_factor_{kind}(mat_strength[k], j2, {args})"]
    lines += ["if f < 1.0:", "    seq = math.sqrt(3.0 * j2)"]
    lines += [f"    S[i, {a}, {b}] *= f" for a in C for b in C]
    return lines + ["    if final:", "        eps_p[i] += (1.0 - f) * seq / (3.0 * mat_mu[k])"]


def time_step(ctx, shear_factor: list[str]) -> list[str]:
    """The longitudinal speed c_L^2 = c^2 + 4 mu / (3 rho), mu reduced by the fracture model's ``shear_factor``."""
    return ["ms = mat_mu[mat[i]]"] + shear_factor + ["c2 += 4.0 * ms / (3.0 * rho[i])"]


def guards(ctx) -> list[tuple[str, int]]:
    return [(f"not math.isfinite(S[i, {a}, {b}])", 5) for a in ctx.C for b in ctx.C]
