"""Momentum and energy of a pair (docs/physics.md §3): Hu & Adams' (2006) force with the particles' own tau,

    m_i dv_i/dt = sum_j (tau_i + tau_j + X_ij) . grad_i W_ij,   tau = V^2 sigma = m^2 sigma / rho^2,
    m_i de_i/dt = -sum_j (tau_i + X_ij / 2) : (v_ij (x) grad_i W_ij),

X_ij = m_i m_j (f_ij^n (R_i + R_j) - Pi_ij I) the pair's artificial stress and viscosity. The energy form is
conservative, and a particle's work term vanishes with its own stress, so e cannot be driven negative by a
neighbour. With corrected kernel gradients T = tau M^-1 replaces tau (Bonet & Lok 1999). A fluid has
tau = -p V^2 I, a scalar.
"""

from __future__ import annotations

MOMENTUM = "# momentum: m_i dv_i/dt = sum_j (tau_i + tau_j + X_ij) . grad_i W_ij (Hu & Adams 2006; docs/physics.md §3)"
ENERGY = "# energy: m_i de_i/dt = -sum_j (tau_i + X_ij / 2) : (v_ij (x) grad_i W_ij) (docs/physics.md §3)"
FLUID = ("# momentum and energy of a fluid pair, tau = -p V^2 I: m_i dv_i/dt = sum_j (tau_i + tau_j - m_i m_j Pi_ij) grad_i W_ij"
         " (docs/physics.md §3)")


def pair_stress(ctx) -> list[str]:
    """X_ij = m_i m_j (f_ij^n (R_i + R_j) - Pi_ij I): the artificial-stress slot's share and the viscosity's."""
    C = ctx.C
    body = ["# X_ij = m_i m_j (f_ij^n (R_i + R_j) - Pi_ij I): artificial stress (Monaghan 2000) and viscosity (docs/physics.md §3, §7)"]
    body += ctx.artificial_stress.pair(ctx) + ["mpi = mij * piij"]
    for a in C:
        for b in C:
            share = ctx.artificial_stress.pair_stress(ctx, a, b)
            if share is not None:
                body += [f"X{a}{b} = X{b}{a}" if a > b else f"X{a}{b} = {share}" + (" - mpi" if a == b else "")]
            else:
                body += [f"X{a}{b} = " + ("-mpi" if a == b else "0.0")]
    return body


def pair(ctx, tname: str) -> list[str]:
    """The pair's force and work on i; with each pair visited once also on j: -F_ij, and the work with its own
    tau_j. One form for both pair passes: the symmetric pass adds the lines that scatter to j."""
    C, sym = ctx.C, ctx.symmetric
    if not ctx.plan.strength:
        body = [FLUID, "tj = -p[j] * vj_ * vj_", "Tij = ti + tj - mij * piij", "pv = 0.5 * mij * piij * vgw"]
        for a in C:
            body += [f"acc{a} += Tij * gw{a}"] + ([f"dvdt[j, {a}] -= Tij * gw{a}"] if sym else [])
        return body + ["de -= ti * vgw - pv"] + (["dedt[j] -= tj * vgw - pv"] if sym else [])
    body = pair_stress(ctx)
    # tau is symmetric: the lower triangle names the upper one; the corrected tau M^-1 (tc) is read in full
    body += [f"tj{a}{b} = tj{b}{a}" if a > b and tname == "tau" else f"tj{a}{b} = {tname}[j, {a}, {b}]" for a in C for b in C]
    body += [MOMENTUM + ("; -F_ij to j" if sym else "")]
    for a in C:
        body += [f"F{a} = " + " + ".join(f"(ti{a}{b} + tj{a}{b} + X{a}{b}) * gw{b}" for b in C)]
        body += [f"acc{a} += F{a}"] + ([f"dvdt[j, {a}] -= F{a}"] if sym else [])
    body += [f"G{a}{b} = vij{a} * gw{b}" for a in C for b in C]
    body += [ENERGY + (", each side with its own tau" if sym else "")]
    body += ["xg = 0.5 * (" + " + ".join(f"X{a}{b} * G{a}{b}" for a in C for b in C) + ")"]
    body += ["de -= " + " + ".join(f"ti{a}{b} * G{a}{b}" for a in C for b in C) + " + xg"]
    return body + (["dedt[j] -= " + " + ".join(f"tj{a}{b} * G{a}{b}" for a in C for b in C) + " + xg"] if sym else [])


def time_step(ctx) -> list[str]:
    """The force criterion dt <= f_a sqrt(h / |dv/dt|) (Monaghan 1992)."""
    return ["a2 = " + " + ".join(f"dvdt[i, {a}] * dvdt[i, {a}]" for a in ctx.C),
            "if a2 > 0.0:", "    dti = min(dti, prm[P_FORCE_FACTOR] * math.sqrt(hi / math.sqrt(a2)))"]
