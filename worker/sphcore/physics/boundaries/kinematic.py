"""Kinematic bodies: particles whose velocity is a prescribed rigid motion v = v0 + w x (x - c0 - v0 t).

The pair pass still computes the acceleration the other particles would give a held particle (``kacc``): the
boundary accounts take the held set's force, power and torque on the rest from it (sphcore.codegen,
``boundary_rates``)."""

from __future__ import annotations

FIELDS = ("kinematic", "kinematic_velocity", "kinematic_centre", "kinematic_angular_velocity", "kinematic_acceleration")


def present(plan) -> bool:
    return plan.kinematic


def hold(ctx) -> list[str]:
    """A held particle gets no acceleration; the one its neighbours would give it is kept in kacc."""
    lines = ["if kin[i]:"]
    for a in ctx.C:
        lines += [f"    kacc[i, {a}] = dvdt[i, {a}]", f"    dvdt[i, {a}] = 0.0"]
    return lines


def correct(ctx) -> list[str]:
    """v = v0 + w x (x - c(t)), c(t) = c0 + v0 t."""
    rel = [f"(x[i, {a}] - kin_c[i, {a}] - kin_v[i, {a}] * t)" for a in ctx.C]
    if ctx.D == 1:
        body = ["v[i, 0] = kin_v[i, 0]"]
    elif ctx.D == 2:
        body = [f"v[i, 0] = kin_v[i, 0] - kin_w[i, 2] * {rel[1]}", f"v[i, 1] = kin_v[i, 1] + kin_w[i, 2] * {rel[0]}"]
    else:
        body = [
            f"v[i, 0] = kin_v[i, 0] + kin_w[i, 1] * {rel[2]} - kin_w[i, 2] * {rel[1]}",
            f"v[i, 1] = kin_v[i, 1] + kin_w[i, 2] * {rel[0]} - kin_w[i, 0] * {rel[2]}",
            f"v[i, 2] = kin_v[i, 2] + kin_w[i, 0] * {rel[1]} - kin_w[i, 1] * {rel[0]}",
        ]
    return ["if kin[i]:"] + ["    " + line for line in body]


def guards(ctx) -> list[tuple[str, int]]:
    return []
