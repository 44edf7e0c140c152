"""Stiffened gas: p = (gamma - 1) rho e - gamma p_inf, c^2 = gamma (p + p_inf)/rho (Harlow & Amsden 1971;
docs/physics.md §6)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from ..params import Strict

KIND = "stiffened_gas"
PARAMS = ("gamma", "p_inf")


class StiffenedGasEOS(Strict):
    """p = (gamma - 1) rho e - gamma p_inf (Harlow & Amsden 1971)."""

    kind: Literal["stiffened_gas"] = "stiffened_gas"
    gamma: float = Field(gt=1.0, le=20.0, description="adiabatic index [-]")
    p_inf: float = Field(ge=0.0, le=1e12, description="stiffening pressure [Pa]")


Params = StiffenedGasEOS


def parameters(p: StiffenedGasEOS) -> list[float]:
    return [p.gamma, p.p_inf]


def pressure_sound(rho, e, par):
    """p = (gamma - 1) rho e - gamma p_inf, c^2 = gamma (p + p_inf)/rho."""
    g = par[0]
    pinf = par[1]
    p = (g - 1.0) * rho * e - g * pinf
    return p, math.sqrt(max(g * (p + pinf) / rho, 0.0))
