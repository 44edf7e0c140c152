"""Periodic axes: positions wrap into [lo, hi), pairs take the minimum image (sphcore.codegen's neighbour loop)."""

from __future__ import annotations

FIELDS: tuple[str, ...] = ()


def present(plan) -> bool:
    return bool(plan.periodic)


def hold(ctx) -> list[str]:
    return []


def correct(ctx) -> list[str]:
    """Back into [lo, hi) along each periodic axis."""
    lines = []
    for a in ctx.plan.periodic:
        lines += [f"plo = prm[P_PERIODIC_LO{a}]", f"plen = prm[P_PERIODIC_HI{a}] - plo",
                  f"if x[i, {a}] < plo:", f"    x[i, {a}] += plen", f"elif x[i, {a}] >= plo + plen:", f"    x[i, {a}] -= plen"]
    return lines


def guards(ctx) -> list[tuple[str, int]]:
    """Minimum-image pairs are the right ones only while the kernel support is below half the periodic length."""
    return [(f"SUPPORT * h[i] > 0.5 * (prm[P_PERIODIC_HI{a}] - prm[P_PERIODIC_LO{a}])", 13) for a in ctx.plan.periodic]
