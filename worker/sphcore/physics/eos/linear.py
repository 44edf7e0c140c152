"""Linear solid or liquid: p = K (rho/rho0 - 1), c^2 = K/rho0 (Murnaghan with n = 1; docs/physics.md §6)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from ..params import Density, Modulus, Strict

KIND = "linear"
PARAMS = ("rho0", "bulk_modulus")


class LinearEOS(Strict):
    """p = K (rho/rho0 - 1): the linear (Murnaghan n = 1) solid/liquid EOS."""

    kind: Literal["linear"] = "linear"
    rho0: Density | None = Field(None, description="reference density [kg/m^3]; default: material density")
    bulk_modulus: Modulus = Field(description="bulk modulus K [Pa]")


Params = LinearEOS


def parameters(p: LinearEOS) -> list[float]:
    return [p.rho0, p.bulk_modulus]


def pressure_sound(rho, e, par):
    """p = K (rho/rho0 - 1), c^2 = K/rho0."""
    rho0 = par[0]
    k = par[1]
    return k * (rho / rho0 - 1.0), math.sqrt(k / rho0)
