"""Tillotson (1962) with the compressed, expanded and mixed branches (Melosh 1989 form; docs/physics.md §6)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from ..params import Density, Modulus, Strict

KIND = "tillotson"
PARAMS = ("rho0", "A", "B", "E0", "E_iv", "E_cv", "a", "b", "alpha", "beta", "keep_B", "rho_limit")


class TillotsonEOS(Strict):
    """Tillotson (1962) with compressed, expanded and mixed branches (Melosh 1989 form)."""

    kind: Literal["tillotson"] = "tillotson"
    rho0: Density | None = Field(None, description="reference density [kg/m^3]; default: material density")
    A: Modulus = Field(description="Tillotson A (bulk modulus) [Pa]")
    B: Modulus = Field(description="Tillotson B [Pa]")
    E0: float = Field(gt=0.0, le=1e12, description="Tillotson E0 [J/kg]")
    E_iv: float = Field(gt=0.0, le=1e12, description="energy of incipient vaporisation [J/kg]")
    E_cv: float = Field(gt=0.0, le=1e12, description="energy of complete vaporisation [J/kg]")
    a: float = Field(gt=0.0, le=10.0, description="Tillotson a [-]")
    b: float = Field(gt=0.0, le=10.0, description="Tillotson b [-]")
    alpha: float = Field(gt=0.0, le=100.0, description="Tillotson alpha [-]")
    beta: float = Field(gt=0.0, le=100.0, description="Tillotson beta [-]")
    expanded_cold_B: Literal["keep", "zero"] = Field(
        "keep",
        description="cold expanded branch (eta<1, E<E_iv): keep B mu^2 (miluphcuda) or set B = 0 (Saito et al. 2008, Spheral)",
    )
    rho_limit: float = Field(
        0.9, ge=0.0, lt=1.0, description="p = 0 below eta = rho/rho0 < rho_limit when E < E_cv [-]"
    )

    @model_validator(mode="after")
    def _energies_ordered(self) -> "TillotsonEOS":
        if not self.E_iv < self.E_cv:
            raise ValueError("E_iv must be smaller than E_cv")
        return self


Params = TillotsonEOS


def parameters(p: TillotsonEOS) -> list[float]:
    return [p.rho0, p.A, p.B, p.E0, p.E_iv, p.E_cv, p.a, p.b, p.alpha, p.beta,
            1.0 if p.expanded_cold_B == "keep" else 0.0, p.rho_limit]


def pressure(rho, e, par):
    """Tillotson pressure with miluphcuda's guard: p = 0 for eta < rho_limit when E < E_cv."""
    if rho / par[0] < par[11] and e < par[5]:
        return 0.0
    return branches(rho, e, par)


def branches(rho, e, par):
    """Tillotson (1962) pressure with the compressed, expanded and mixed branches (Melosh 1989).

    Cold expanded states (eta < 1, E <= E_iv) keep B mu^2 when ``keep_B`` (miluphcuda) and drop it
    otherwise (Saito et al. 2008).  No guard: see :func:`pressure`.
    """
    rho0 = par[0]
    A = par[1]
    B = par[2]
    E0 = par[3]
    Eiv = par[4]
    Ecv = par[5]
    a = par[6]
    b = par[7]
    alpha = par[8]
    beta = par[9]
    keep_b = par[10]
    eta = rho / rho0
    mu = eta - 1.0
    omega = e / (E0 * eta * eta) + 1.0
    if eta >= 1.0 or e <= Eiv:
        bmu = B * mu * mu if (eta >= 1.0 or keep_b > 0.5) else 0.0
        return (a + b / omega) * rho * e + A * mu + bmu
    # expanded (eta < 1)
    z = 1.0 / eta - 1.0
    pe = a * rho * e + (b * rho * e / omega + A * mu * math.exp(-beta * z)) * math.exp(-alpha * z * z)
    if e >= Ecv:
        return pe
    bmu = B * mu * mu if keep_b > 0.5 else 0.0
    pc = (a + b / omega) * rho * e + A * mu + bmu
    return ((e - Eiv) * pe + (Ecv - e) * pc) / (Ecv - Eiv)


def pressure_sound(rho, e, par):
    """Tillotson p and the isentropic sound speed c^2 = dp/drho|_s, floored at 1 % of sqrt(A/rho0)
    (miluphcuda's cs_limit).

    c^2 is a central difference of the unguarded branches along de = (p/rho^2) drho, so that it never
    straddles the p = 0 guard; a guarded (p = 0) state has the floor speed.
    """
    cmin = 0.01 * math.sqrt(par[1] / par[0])
    p = pressure(rho, e, par)
    if rho / par[0] < par[11] and e < par[5]:
        return p, cmin
    d = 1e-6 * rho
    de = p / (rho * rho) * d
    c2 = (branches(rho + d, e + de, par) - branches(rho - d, e - de, par)) / (2.0 * d)
    return p, math.sqrt(max(c2, cmin * cmin))
