"""Continuity: rho_i = m_i n_i with the number density's rate dn_i/dt = sum_j v_ij . grad_i W_ij + dW_ij/dh_ij dh_ij/dt
(docs/physics.md §3)."""

from __future__ import annotations


def ipow(name: str, k: int) -> str:
    """name**k as a product (k small)."""
    return " * ".join([name] * k) if k > 0 else "1.0"


def pair(ctx) -> list[str]:
    """``drho`` sums the rate of n_i = sum_j W_ij (particles per volume). With variable h the kernel's own change
    enters through h_ij = (h_i + h_j)/2: half of dW/dh times the neighbour's dh/dt (its last value) goes into the
    sum, the other half of dW/dh into ``omgi``, the coefficient of the particle's own dh/dt, which the epilogue
    solves for (Springel & Hernquist 2002; Price 2012 eq. 39, for the pair-averaged h)."""
    lines = ["# continuity: dn_i/dt = sum_j v_ij . grad_i W_ij + dW_ij/dh_ij dh_ij/dt (docs/physics.md §3)"]
    lines += ["drho += vgw"] + (["drhodt[j] += vgw"] if ctx.symmetric else [])
    if ctx.plan.variable_h:
        D = ctx.D
        lines += [f"dwh = -0.5 * SIGMA * ih{D + 1} * ({D}.0 * wq + q * dwq)", "drho += dwh * dhdt[j]", "omgi += dwh"]
        if ctx.symmetric:
            lines += ["drhodt[j] += dwh * hdi", "omg[j] += dwh"]
    return lines


def density_rate(ctx, dhdt_out: str = "dhdt") -> list[str]:
    """Epilogue: drho_i/dt = m_i dn_i/dt, with ``drho`` the pair sum of dn_i/dt. With variable h,
    dh_i/dt = -(h_i/(D n_i)) dn_i/dt (h ~ n^(-1/D), Benz 1990) and the sum lacks (omgi + dW_ii/dh_i) dh_i/dt, so
    dn_i/dt = drho / (1 + (omgi + dW_ii/dh_i) h_i / (D n_i)), with the self term dW_ii/dh_i = -D W(0, h_i) / h_i."""
    if not ctx.plan.variable_h:
        return ["drhodt[i] = mi * drho"]
    D = ctx.D
    return [
        "ni = rhoi * imi",
        f"dw0 = -{D}.0 * SIGMA * kernel_w(0.0) * {ipow('ihi', D + 1)}",
        f"dni = drho / (1.0 + (omgi + dw0) * hi / ({D}.0 * ni))",
        "drhodt[i] = mi * dni",
        f"{dhdt_out}[i] = -hi * dni / ({D}.0 * ni)",
    ]


def time_step(ctx) -> list[str]:
    """A bounded relative density change per step, dt <= C rho / |drho/dt|."""
    return ["rr = abs(drhodt[i]) / rho[i]", "if rr > 0.0:", "    dti = min(dti, prm[P_COURANT] / rr)"]
