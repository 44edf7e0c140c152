"""Monaghan's (2000) artificial stress as Gray, Monaghan & Swift (2001) apply it to solids (docs/physics.md §7).

R_i = -eps sigma+_i / rho_i^2 in the principal frame of the particle's stress (the tensile principal stresses
only); the pair adds m_i m_j f_ij^n (R_i + R_j) to X_ij, f_ij = W(r_ij) / W(dp_ij), dp the initial spacing.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..params import Strict

KIND = "monaghan_gray"
FIELDS = ("artificial_stress", "initial_spacing")


class MonaghanGrayStress(Strict):
    """Artificial stress against the tensile instability (Monaghan 2000; Gray et al. 2001)."""

    kind: Literal["monaghan_gray"] = "monaghan_gray"
    epsilon: float = Field(0.3, gt=0.0, le=1.0, description="epsilon [-]")
    n: int = Field(4, ge=1, le=8, description="exponent of f_ij = W(r)/W(dx) [-]")
    pairs: Literal["all", "closer"] = Field(
        "all",
        description="all: the term f^n (R_i + R_j) on every pair (Monaghan 2000). closer: (f^n - 1)(R_i + R_j) on "
        "the pairs closer than the initial spacing only (f > 1), nothing elsewhere (sphlab's variant): it still "
        "pushes clumping pairs apart, but on the undeformed lattice it is zero, so it does not soften smooth "
        "tension. The literature form weakens the Gray plate's tensile side by about 12 % and lengthens its "
        "period by about 3.5 %. closer is for small-strain vibration only: stretched 20 %, the pairs start beyond "
        "the spacing and clump before it acts (docs/physics.md section 7)",
    )


Params = MonaghanGrayStress


def imports(ctx) -> list[str]:
    return {1: [], 2: ["from sphcore.tensors import principal_2"], 3: ["from sphcore.tensors import principal_frame_3"]}[ctx.D]


def pair_setup(ctx) -> list[str]:
    return ["as_n = int(prm[P_AS_N])"]


def particle(ctx) -> list[str]:
    """R = -eps sigma+ / rho^2 in the principal frame (needs sg<ab> and inv2 = 1/rho^2)."""
    C = ctx.C
    lines = ["# artificial stress: R = -eps sigma+ / rho^2 in the principal frame (Monaghan 2000; docs/physics.md §7)",
             "eps_as = prm[P_AS_EPS]"]
    if ctx.D == 1:
        return lines + ["R[i, 0, 0] = -eps_as * sg00 * inv2 if sg00 > 0.0 else 0.0"]
    if ctx.D == 2:  # R = r1 I + (r0 - r1) P, P the projector onto the l0 axis
        return lines + [
            "l0, l1, p00, p01 = principal_2(sg00, sg01, sg11)",
            "r0 = -eps_as * l0 * inv2 if l0 > 0.0 else 0.0", "r1 = -eps_as * l1 * inv2 if l1 > 0.0 else 0.0",
            "R[i, 0, 0] = r1 + (r0 - r1) * p00", "R[i, 1, 1] = r0 - (r0 - r1) * p00",
            "R[i, 0, 1] = (r0 - r1) * p01", "R[i, 1, 0] = R[i, 0, 1]",
        ]
    lines += ["lam, vec = principal_frame_3(sg00, sg01, sg02, sg11, sg12, sg22)"]
    lines += [f"r{c} = -eps_as * lam[{c}] * inv2 if lam[{c}] > 0.0 else 0.0" for c in C]
    return lines + [f"R[i, {a}, {b}] = " + " + ".join(f"r{c} * vec[{a}, {c}] * vec[{b}, {c}]" for c in C)
                    for a in C for b in C]


def pair_particle(ctx) -> list[str]:
    """R_i (symmetric: the lower triangle names the upper one) and 1/W(dp_i/h_i).

    f_ij = W(r)/W(dp_ij): with dp_j == dp_i and h_j == h_i (lattice scenes) W(dp_ij) is the particle's own, bit
    for bit, so its reciprocal is computed once per particle."""
    C = ctx.C
    return [f"ri{a}{b} = ri{b}{a}" if a > b else f"ri{a}{b} = R[i, {a}, {b}]" for a in C for b in C] + \
        ["dpi = dp[i]", "iwdpi = 1.0 / kernel_w(dpi * ihi)"]


def pair(ctx) -> list[str]:
    """f_ij^n = (W(r)/W(dp_ij))^n, n integer: two squarings for n = 4 (every example), else repeated products;
    pairs "closer": f^n - 1 where f > 1 (the pair is inside the initial spacing dp), else 0. With one h (one dx,
    so one initial spacing dp) for all particles W(dp_ij/h_ij) is the particle's own."""
    if ctx.plan.uniform_h:
        fw = ["fw = wq * iwdpi"]
    else:
        fw = ["if dp[j] == dpi and hj == hi:", "    fw = wq * iwdpi", "else:", "    fw = wq / kernel_w(0.5 * (dpi + dp[j]) * ihij)"]
    closer = ["fn = fn - 1.0 if fn > 1.0 else 0.0"] if ctx.plan.artificial_stress_pairs == "closer" else []
    return fw + ["if as_n == 4:", "    fn = fw * fw", "    fn *= fn", "else:", "    fn = fw",
                 "    for _ in range(as_n - 1):", "        fn *= fw"] + closer + ["mfn = mij * fn"]


def pair_stress(ctx, a: int, b: int) -> str | None:
    """The pair's share m_i m_j f^n (R_i + R_j)_ab of X_ij."""
    return f"mfn * (ri{a}{b} + R[j, {a}, {b}])"
