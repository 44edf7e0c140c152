"""Summation density rho_i = sum_j m_j W_ij (fluids), in the first pass (docs/physics.md §3)."""

from __future__ import annotations

from .continuity import ipow


def first_pass_particle(ctx) -> list[str]:
    return [f"rho_sum = m[i] * SIGMA * kernel_w(0.0) * {ipow('ihi', ctx.D)}"] if ctx.plan.density == "summation" else []


def first_pass_pair(ctx) -> list[str]:
    return [f"rho_sum += m[j] * SIGMA * kernel_w(q) * ih{ctx.D}"] if ctx.plan.density == "summation" else []


def first_pass_end(ctx) -> list[str]:
    return ["rho[i] = rho_sum"] if ctx.plan.density == "summation" else []
