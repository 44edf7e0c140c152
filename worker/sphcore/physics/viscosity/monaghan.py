"""Monaghan's (1992) artificial viscosity, with Balsara's (1995) shear switch (docs/physics.md §7).

Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij for approaching pairs, mu_ij = h v_ij . x_ij / (r^2 + eta^2 h^2),
times (f_i + f_j)/2 with the switch f = |div v| / (|div v| + |curl v| + 1e-4 c/h).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..params import Strict

KIND = "monaghan"
FIELDS = ("balsara_factor",)  # with balsara only


class MonaghanAV(Strict):
    """Monaghan (1992): Pi_ij = (-alpha c mu_ij + beta mu_ij^2)/rho_ij for approaching pairs."""

    kind: Literal["monaghan"] = "monaghan"
    alpha: float = Field(1.0, ge=0.0, le=10.0, description="linear coefficient [-]")
    beta: float = Field(2.0, ge=0.0, le=20.0, description="quadratic coefficient [-]")
    eta2: float = Field(0.01, gt=0.0, le=1.0, description="softening eta^2 in units of h^2 [-]")
    balsara: bool = Field(False, description="Balsara (1995) shear switch")


Params = MonaghanAV


def pair_setup(ctx) -> list[str]:
    return ["alpha = prm[P_ALPHA]", "beta = prm[P_BETA]", "eta2 = prm[P_ETA2]"]


def first_pass_particle(ctx) -> list[str]:
    return ["div = 0.0", "cx = 0.0", "cy = 0.0", "cz = 0.0"] if ctx.plan.balsara else []


def first_pass_pair(ctx) -> list[str]:
    """The SPH divergence and curl of v (times rho) for Balsara's switch."""
    if not ctx.plan.balsara:
        return []
    C, D = ctx.C, ctx.D
    body = [f"fac = SIGMA * kernel_dwdq(q) * ih{D + 1} / r if r > 1e-12 * hij else 0.0"]
    body += [f"gw{a} = fac * dx{a}" for a in C]
    body += [f"vij{a} = vi{a} - v[j, {a}]" for a in C]
    body += ["mj = m[j]", "div -= mj * (" + " + ".join(f"vij{a} * gw{a}" for a in C) + ")"]
    if D == 2:
        body += ["cz -= mj * (vij0 * gw1 - vij1 * gw0)"]
    elif D == 3:
        body += ["cx -= mj * (vij1 * gw2 - vij2 * gw1)", "cy -= mj * (vij2 * gw0 - vij0 * gw2)",
                 "cz -= mj * (vij0 * gw1 - vij1 * gw0)"]
    return body


def first_pass_end(ctx) -> list[str]:
    """Balsara (1995): f = |div v| / (|div v| + |curl v| + 1e-4 c/h)."""
    if not ctx.plan.balsara:
        return []
    return ["rr = rho[i]", "adiv = abs(div) / rr", "acurl = math.sqrt(cx * cx + cy * cy + cz * cz) / rr",
            "bal[i] = adiv / (adiv + acurl + 1e-4 * cs[i] / hi + 1e-300)"]


def pair_particle(ctx) -> list[str]:
    return ["bali = bal[i]"] if ctx.plan.balsara else []


def pair(ctx) -> list[str]:
    """Pi_ij (0 for receding pairs) and mu_max for the time step, for the neighbour too when each pair is visited
    once. Branch-free: a receding pair has v_ij . r_ij clipped to 0, so mu_ij = Pi_ij = 0 (approach and recession
    alternate unpredictably from pair to pair; the mispredicted branch cost 30 % of the 2D pair pass)."""
    body = [
        "# artificial viscosity: Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij (Monaghan 1992; docs/physics.md §7)",
        "vr = min(" + " + ".join(f"vij{a} * dx{a}" for a in ctx.C) + ", 0.0)",
        "muij = hij * vr / (r2 + eta2 * hij * hij)",
    ]
    if ctx.plan.balsara:
        body += ["muij *= 0.5 * (bali + bal[j])"]
    rho_bar = "* irhob" if ctx.plan.xsph else "/ (0.5 * (rhoi + rhoj))"
    body += [f"piij = (-alpha * 0.5 * (ci + cs[j]) * muij + beta * muij * muij) {rho_bar}", "mu_max = max(mu_max, -muij)"]
    return body + (["mumax[j] = max(mumax[j], -muij)"] if ctx.symmetric else [])


def signal(ctx) -> list[str]:
    """The Courant condition's signal speed with the viscosity's share, c_L + 1.2 (alpha c_L + beta mu_max)
    (Monaghan 1992; miluphcuda predictor_corrector.cu)."""
    return ["sig = cl + 1.2 * (prm[P_ALPHA] * cl + prm[P_BETA] * mumax[i])"]
