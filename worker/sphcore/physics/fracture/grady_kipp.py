"""Grady & Kipp (1980) scalar damage with Weibull flaws, as in Benz & Asphaug (1995) (docs/physics.md §9).

Per particle: flaws activate where the local tensile strain sigma_max / ((1 - D) E) passes their thresholds;
the damage root d = D^(1/dim) grows at n_act c_g / R_s (or the ``growth_law`` variants, sphcore.physics.fracture
.damage) up to the cap (n_act / n_flaws)^(1/dim); damaged material carries (1 - D) of its tension and shear.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..params import Strict

KIND = "grady_kipp"
#: growth-law ids of ``mat_law`` (sphcore.physics.fracture.damage.damage_rate)
GROWTH_LAW = {"benz_asphaug": 0, "fraction": 1, "cube_root": 2}
FIELDS = ("damage_root", "damage", "damage_root_rate", "damage_root_start", "damage_root_rate_start",
          "active_flaws", "flaw_thresholds", "flaw_count")


class GradyKipp(Strict):
    """Grady & Kipp (1980) scalar damage with Weibull flaws, as in Benz & Asphaug (1995)."""

    kind: Literal["grady_kipp"] = "grady_kipp"
    weibull_k: float = Field(gt=0.0, le=1e80, description="Weibull k [m^-dim] (per volume in 3D, area in 2D, length in 1D)")
    weibull_m: float = Field(gt=0.0, le=100.0, description="Weibull m [-]")
    growth_law: Literal["benz_asphaug", "fraction", "cube_root"] = Field(
        "benz_asphaug",
        description="d(D^(1/dim))/dt = n_act c_g/R_s (benz_asphaug, miluphcuda), (n_act/n_tot) c_g/R_s (fraction, Spheral), n_act^(1/3) c_g/R_s (cube_root, OpenSPH)",
    )
    crack_speed_factor: float = Field(0.4, gt=0.0, le=1.0, description="c_g / c_L [-]")
    damage_acts_on_shear: bool = Field(True, description="sigma_D = -P_hat I + (1-D) S; false keeps S undamaged")


Params = GradyKipp


def parameters(p: GradyKipp) -> dict[str, float]:
    """The material's entries of the fracture columns of the material table (the rest of a row is its EOS's and
    strength model's)."""
    return {"mat_law": GROWTH_LAW[p.growth_law], "mat_cg": p.crack_speed_factor,
            "mat_dmgS": 1 if p.damage_acts_on_shear else 0}


def imports(ctx) -> list[str]:
    """The damage kernels; sigma_max is the strength slot's ``largest_principal_stress`` (strength.hypoelastic)."""
    return ["from sphcore.physics.fracture.damage import flaw_growth, damage_cap, damaged_pressure"]


def damaged_stress(ctx) -> list[str]:
    """D_i = min(d_i^dim, 1); P_hat = (1 - D) p in tension; the deviatoric factor 1 - D where damage acts on shear."""
    return [f"Di = dmg[i] ** {ctx.D}", "if Di > 1.0:", "    Di = 1.0",
            "ph = damaged_pressure(pi, Di)", "fs = 1.0 - Di if mat_dmgS[k] == 1 else 1.0"]


def particle(ctx) -> list[str]:
    """Flaw activation at eps = sigma_max / ((1 - D) E) and the damage-root rate (damage.flaw_growth), from the
    largest principal value of the damaged stress (ph, fs of ``damaged_stress``, the out-of-plane component
    included below 3D) and D_i."""
    return [
        "# flaw activation at eps = sigma_max / ((1 - D) E) and growth dD^(1/d)/dt = n_act c_g / R_s "
        "(Grady & Kipp 1980; Benz & Asphaug 1995; docs/physics.md §9)",
        "law = mat_law[k]", "ddmgdt[i] = 0.0", "if law >= 0 and n_flaws[i] > 0:",
        "    smax = largest_principal_stress(i, ph, fs, S)",
        "    n_act[i], ddmgdt[i] = flaw_growth(smax, Di, mat_K[k], mat_mu[k], rhoi, flaws[i], n_flaws[i], n_act[i], "
        "SUPPORT * h[i], law, mat_cg[k])",
    ]


def correct(ctx) -> list[str]:
    """d <= (n_act / n_flaws)^(1/dim), d >= 0."""
    return ["if n_flaws[i] > 0:", "    cap = damage_cap(n_act[i], n_flaws[i], D)",
            "    if dmg[i] > cap:", "        dmg[i] = cap", "if dmg[i] < 0.0:", "    dmg[i] = 0.0"]


def time_step(ctx) -> list[str]:
    """A bounded change of the damage root per step, dt <= f_D (d + 0.1) / (dd/dt) (docs/physics.md §1.6)."""
    return ["if ddmgdt[i] > 0.0 and dmg[i] < 1.0:", "    dti = min(dti, prm[P_DAMAGE_FACTOR] * (dmg[i] + 0.1) / ddmgdt[i])"]


def guards(ctx) -> list[tuple[str, int]]:
    return [("not math.isfinite(dmg[i])", 6)]


def shear_modulus_factor(ctx) -> list[str]:
    """The damaged shear modulus (1 - D) mu of the time step's wave speed."""
    return [f"ms *= 1.0 - min(dmg[i] ** {ctx.D}, 1.0)"]


def damage(ctx) -> str:
    """D_i from the evolved root."""
    return f"min(dmg[i] ** {ctx.D}, 1.0)"
