"""The velocity gradient the stress rate reads: L_i = -sum_j V_j v_ij (x) grad_i W_ij (docs/physics.md §4),
times M_i^-1 with the corrected gradients (Randles & Libersky 1996; Bonet & Lok 1999)."""

from __future__ import annotations

COMMENT = "# velocity gradient: L_i = -sum_j V_j v_ij (x) grad_i W_ij (docs/physics.md §4)"


def pair(ctx) -> list[str]:
    """The pair's share of L_i, and with each pair visited once L_j's, -V_i v_ij (x) grad_i W_ij."""
    C = ctx.C
    if not ctx.symmetric:
        return [COMMENT] + [f"l{a}{b} -= vj_ * vij{a} * gw{b}" for a in C for b in C]
    body = [COMMENT + "; L_j gets -V_i v_ij (x) grad_i W_ij"]
    for a in C:
        for b in C:
            body += [f"vg{a}{b} = G{a}{b}", f"l{a}{b} -= vj_ * vg{a}{b}", f"gradv[j, {a}, {b}] -= vi_ * vg{a}{b}"]
    return body
