"""Murnaghan: p = (K/n) ((rho/rho0)^n - 1), c^2 = (K/rho0) (rho/rho0)^(n-1) (docs/physics.md §6)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from ..params import Density, Modulus, Strict

KIND = "murnaghan"
PARAMS = ("rho0", "bulk_modulus", "n")


class MurnaghanEOS(Strict):
    """p = (K/n) ((rho/rho0)^n - 1)."""

    kind: Literal["murnaghan"] = "murnaghan"
    rho0: Density | None = Field(None, description="reference density [kg/m^3]; default: material density")
    bulk_modulus: Modulus = Field(description="bulk modulus K [Pa]")
    n: float = Field(4.0, gt=0.0, le=20.0, description="pressure derivative of K [-]")


Params = MurnaghanEOS


def parameters(p: MurnaghanEOS) -> list[float]:
    return [p.rho0, p.bulk_modulus, p.n]


def pressure_sound(rho, e, par):
    """p = (K/n)((rho/rho0)^n - 1), c^2 = (K/rho0)(rho/rho0)^(n-1)."""
    rho0 = par[0]
    k = par[1]
    n = par[2]
    eta = rho / rho0
    return k / n * (eta**n - 1.0), math.sqrt(k / rho0 * eta ** (n - 1.0))
