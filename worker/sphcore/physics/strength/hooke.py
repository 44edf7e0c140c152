"""The hooks every hypoelastic strength model shares: the stress the pair force sees, Hooke's law with the
Jaumann rate, the radial return to the material's yield surface, the shear-wave time-step vote and the guards
(docs/physics.md §4, §5). The models themselves (this package's other modules) differ only in ``yield_factor``.
"""

from __future__ import annotations

from . import STRENGTH_KIND_ID, YIELD_INPUTS


def imports(ctx) -> list[str]:
    if not ctx.plan.yield_models:
        return []
    return ["from sphcore.physics import strength"] + [
        f"yield_factor_{kind} = compiled(strength.{kind}).yield_factor" for kind in ctx.plan.yield_models]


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
    """dS/dt = 2 mu (d - tr(d)/3 I) + W S - S W with d, W the symmetric and antisymmetric parts of L = grad v
    (Libersky et al. 1993), and the equivalent strain rate where a yield stress reads it."""
    C = ctx.C
    lines = ["# Hooke's law with the Jaumann rate (Libersky et al. 1993; docs/physics.md §4):",
             "#   dS/dt = 2 mu (d - tr(d)/3 I) + W S - S W,  d = (L + L^T)/2,  W = (L - L^T)/2,  L = grad v",
             "mu2 = 2.0 * mat_mu[mat[i]]"]
    for a in C:
        for b in C:
            lines += [f"L{a}{b} = gradv[i, {a}, {b}]", f"S{a}{b} = S[i, {a}, {b}]"]
    lines += ["tr3 = (" + " + ".join(f"L{a}{a}" for a in C) + ") / 3.0"]
    lines += [f"d{a}{b} = 0.5 * (L{a}{b} + L{b}{a})" for a in C for b in C if a <= b]
    lines += [f"w{a}{b} = 0.5 * (L{a}{b} - L{b}{a})" for a in C for b in C if a != b]
    for a in C:
        for b in C:
            if b < a:
                continue
            hooke = f"mu2 * (d{a}{b} - tr3)" if a == b else f"mu2 * d{a}{b}"
            # (W S - S W)_ab = sum_c W_ac S_cb - S_ac W_cb; W_aa = 0 drops the c = a and c = b terms
            rot = "".join((f" + w{a}{c} * S{c}{b}" if c != a else "") + (f" - S{a}{c} * w{c}{b}" if c != b else "") for c in C)
            lines += [f"r{a}{b} = {hooke}{rot}", f"dSdt[i, {a}, {b}] = r{a}{b}"]
            if a != b:
                lines += [f"dSdt[i, {b}, {a}] = r{a}{b}"]
    if "strain_rate" in ctx.plan.yield_inputs:
        # equivalent strain rate sqrt(2/3 dev(eps_dot) : dev(eps_dot)), the out-of-plane diagonal -tr/3 below 3D
        sq = [f"(d{min(a, b)}{max(a, b)}{' - tr3' if a == b else ''}) ** 2" for a in C for b in C]
        sq += ["tr3 * tr3"] * (3 - ctx.D)
        lines += ["eps_rate[i] = math.sqrt(2.0 / 3.0 * (" + " + ".join(sq) + "))"]
    return lines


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
