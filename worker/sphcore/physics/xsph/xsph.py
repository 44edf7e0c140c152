"""XSPH (Monaghan 1989): dx_i/dt = v_i + eps sum_j (m_j / rho_ij) (v_j - v_i) W_ij (docs/physics.md §7)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..params import Strict

KIND = "xsph"
FIELDS: tuple[str, ...] = ()


class XSPH(Strict):
    """dx/dt = v + eps sum_j m_j/rho_ij (v_j - v_i) W_ij (Monaghan 1989)."""

    kind: Literal["xsph"] = "xsph"
    epsilon: float = Field(0.5, gt=0.0, le=1.0, description="epsilon [-]")


Params = XSPH

COMMENT = "# XSPH: dx_i/dt = v_i + eps sum_j (m_j / rho_ij) (v_j - v_i) W_ij (Monaghan 1989; docs/physics.md §7)"


def pair_setup(ctx) -> list[str]:
    return ["xsph_eps = prm[P_XSPH_EPS]"]


def pair_particle(ctx) -> list[str]:
    return [f"xs{a} = 0.0" for a in ctx.C]


def pair(ctx) -> list[str]:
    """The pair's sum; with each pair visited once, the neighbour's share goes to dxdt[j] (the epilogue adds v)."""
    C, D = ctx.C, ctx.D
    if not ctx.symmetric:
        return [COMMENT, f"wx = SIGMA * wq * ih{D} * mj * irhob"] + [f"xs{a} -= wx * vij{a}" for a in C]
    body = [COMMENT, f"wx = SIGMA * wq * ih{D} * irhob"]
    for a in C:
        body += [f"xs{a} -= wx * mj * vij{a}", f"dxdt[j, {a}] += wx * mi * vij{a}"]
    return body


def position_rate(ctx, velocity: str, a: int) -> str:
    """dx_a/dt from the particle's velocity component and the XSPH sum (xs<a>, or dxdt[i, a] when scattered)."""
    return f"{velocity} + xsph_eps * " + (f"dxdt[i, {a}]" if ctx.symmetric else f"xs{a}")
