"""Rigid frictionless walls: planes (point p, inward normal n) that particles cannot cross."""

from __future__ import annotations

FIELDS: tuple[str, ...] = ()


def present(plan) -> bool:
    return plan.walls


def hold(ctx) -> list[str]:
    return []


def correct(ctx) -> list[str]:
    """A particle behind a wall goes back onto it, and its velocity into the wall is removed."""
    C = ctx.C
    lines = ["for w in range(wall_p.shape[0]):",
             "    dist = " + " + ".join(f"(x[i, {a}] - wall_p[w, {a}]) * wall_n[w, {a}]" for a in C),
             "    if dist < 0.0:"]
    lines += [f"        x[i, {a}] -= dist * wall_n[w, {a}]" for a in C]
    lines += ["        vn = " + " + ".join(f"v[i, {a}] * wall_n[w, {a}]" for a in C), "        if vn < 0.0:"]
    return lines + [f"            v[i, {a}] -= vn * wall_n[w, {a}]" for a in C]


def guards(ctx) -> list[tuple[str, int]]:
    return []
