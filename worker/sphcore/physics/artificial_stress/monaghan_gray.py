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


# ---------------------------------------------------------------------------------------------
# hooks of the generated loop (sphcore.codegen)
def imports(ctx) -> list[str]:
    return ["from sphcore.physics.artificial_stress import tensile",
            f"tensile_correction = compiled(tensile, DIM={ctx.D}).tensile_correction"]


def pair_setup(ctx) -> list[str]:
    return ["as_n = int(prm[P_AS_N])"]


def particle(ctx) -> list[str]:
    """R_i from the damaged stress (ph, fs) and inv2 = 1/rho^2 of the strength slot's ``particle``."""
    return ["# artificial stress: R = -eps sigma+ / rho^2 in the principal frame (Monaghan 2000; docs/physics.md §7)",
            "tensile_correction(i, prm[P_AS_EPS], inv2, ph, fs, S, R)"]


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
