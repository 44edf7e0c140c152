"""Collins, Melosh & Ivanov (2004): pressure-dependent rock strength, intact and damaged.

Intact (Lundborg 1968):  Y_i = Y_0 + mu_i P / (1 + mu_i P / (Y_M - Y_0)),
damaged (Drucker-Prager friction):  Y_d = min(Y_d0 + mu_d P, Y_i),
blended by the scalar damage D:  Y = (1 - D) Y_i + D Y_d,
with P = max(p, 0): in tension the yield stress is the zero-pressure one, and tensile failure is the fracture
model's. Y_0 is the cohesion (the intact strength at zero pressure), Y_M the von Mises limit at high pressure,
mu_i and mu_d the coefficients of internal friction of the intact and the damaged rock. Without a fracture model
D = 0 and the rock stays intact.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from .radial import radial_return
from ..params import Modulus, Strict

KIND = "collins"
HYPOELASTIC = True
NEEDS = ("pressure", "damage")


class Collins(Strict):
    """Collins et al. (2004): Lundborg intact strength blended by damage into a Drucker-Prager friction law."""

    kind: Literal["collins"] = "collins"
    shear_modulus: Modulus = Field(description="shear modulus mu [Pa]")
    cohesion: Modulus = Field(description="Y_0, intact yield stress at zero pressure [Pa]")
    internal_friction: float = Field(gt=0.0, le=10.0, description="mu_i, intact coefficient of internal friction [-]")
    von_mises_limit: Modulus = Field(description="Y_M, the yield stress at high pressure [Pa]")
    damaged_cohesion: float = Field(0.0, ge=0.0, le=1e13, description="Y_d0, damaged yield stress at zero pressure [Pa]")
    damaged_friction: float = Field(gt=0.0, le=10.0, description="mu_d, damaged coefficient of friction [-]")

    @model_validator(mode="after")
    def _limits_ordered(self) -> "Collins":
        if self.von_mises_limit <= self.cohesion:
            raise ValueError("von_mises_limit must be above cohesion")
        return self


Params = Collins


def parameters(p: Collins) -> list[float]:
    return [p.cohesion, p.internal_friction, p.von_mises_limit, p.damaged_cohesion, p.damaged_friction]


def yield_stress(row, pressure, damage):
    """Y(P, D) of Collins et al. (2004), eqs. for the intact, damaged and blended strength."""
    y0, mu_i, y_m, yd0, mu_d = row[0], row[1], row[2], row[3], row[4]
    pp = pressure if pressure > 0.0 else 0.0
    y_intact = y0 + mu_i * pp / (1.0 + mu_i * pp / (y_m - y0))
    y_damaged = min(yd0 + mu_d * pp, y_intact)
    return (1.0 - damage) * y_intact + damage * y_damaged


def yield_factor(row, j2, pressure, internal_energy, plastic_strain, strain_rate, damage):
    """Radial return onto sqrt(3 J2) = Y(P, D)."""
    return radial_return(yield_stress(row, pressure, damage), j2)
