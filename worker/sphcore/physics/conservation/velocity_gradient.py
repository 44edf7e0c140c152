"""The velocity gradient the stress rate reads: L_i = -sum_j V_j v_ij (x) grad_i W_ij (docs/physics.md §4),
times M_i^-1 with the corrected gradients (Randles & Libersky 1996; Bonet & Lok 1999)."""

from __future__ import annotations

COMMENT = "# velocity gradient: L_i = -sum_j V_j v_ij (x) grad_i W_ij (docs/physics.md §4)"


def pair(ctx) -> list[str]:
    """The pair's share of L_i, and with each pair visited once L_j's, -V_i v_ij (x) grad_i W_ij. G_ab = v_ij,a
    grad_b W_ij is the energy equation's, where the plan has strength."""
    C, sym = ctx.C, ctx.symmetric
    g = "G{a}{b}" if ctx.plan.strength else "vij{a} * gw{b}"
    body = [COMMENT + ("; L_j gets -V_i v_ij (x) grad_i W_ij" if sym else "")]
    for a in C:
        for b in C:
            body += [f"vg{a}{b} = " + g.format(a=a, b=b), f"l{a}{b} -= vj_ * vg{a}{b}"]
            body += [f"gradv[j, {a}, {b}] -= vi_ * vg{a}{b}"] if sym else []
    return body
