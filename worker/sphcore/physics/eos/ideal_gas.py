"""Ideal gas: p = (gamma - 1) rho e, c^2 = gamma (gamma - 1) e (docs/physics.md §6)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from ..params import Strict

KIND = "ideal_gas"
PARAMS = ("gamma",)


class IdealGas(Strict):
    """p = (gamma - 1) rho e."""

    kind: Literal["ideal_gas"] = "ideal_gas"
    gamma: float = Field(1.4, gt=1.0, le=5.0, description="adiabatic index [-]")


Params = IdealGas


def parameters(p: IdealGas) -> list[float]:
    return [p.gamma]


def pressure_sound(rho, e, par):
    """p = (gamma - 1) rho e, c^2 = gamma (gamma - 1) e."""
    g = par[0]
    p = (g - 1.0) * rho * e
    c = math.sqrt(g * (g - 1.0) * max(e, 0.0))
    return p, c
