"""Johnson-Cook: yield with strain hardening, strain-rate hardening and thermal softening (Johnson & Cook 1983).

Y = (A + B eps_p^n) (1 + C ln(eps_dot / eps_dot_0)) (1 - T*^m), T* = (T - T_room) / (T_melt - T_room),
with eps_p the equivalent plastic strain, eps_dot the equivalent strain rate sqrt(2/3 dev(eps_dot) : dev(eps_dot))
(no rate term below eps_dot_0) and T = T_room + e / c_v: the specific internal energy e counts from the
room-temperature state, so e = 0 at T_room and T* = e / (c_v (T_melt - T_room)), clipped to [0, 1].
The defaults are OFHC copper as fitted by Johnson & Cook (1983).
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from .radial import radial_return
from ..params import Modulus, Strict

KIND = "johnson_cook"
HYPOELASTIC = True
NEEDS = ("internal_energy", "plastic_strain", "strain_rate")


class JohnsonCook(Strict):
    """Johnson-Cook (1983) flow stress; defaults: OFHC copper."""

    kind: Literal["johnson_cook"] = "johnson_cook"
    shear_modulus: Modulus = Field(description="shear modulus mu [Pa]")
    A: Modulus = Field(90.0e6, description="yield stress at zero plastic strain, reference rate and room temperature [Pa]")
    B: float = Field(292.0e6, ge=0.0, le=1e13, description="strain-hardening modulus [Pa]")
    n: float = Field(0.31, gt=0.0, le=5.0, description="strain-hardening exponent [-]")
    C: float = Field(0.025, ge=0.0, le=10.0, description="strain-rate coefficient [-]")
    m: float = Field(1.09, gt=0.0, le=10.0, description="thermal-softening exponent [-]")
    reference_strain_rate: float = Field(1.0, gt=0.0, le=1e9, description="eps_dot_0 [1/s]")
    room_temperature: float = Field(298.0, gt=0.0, le=1e5, description="T_room, the temperature at e = 0 [K]")
    melt_temperature: float = Field(1356.0, gt=0.0, le=1e5, description="T_melt [K]")
    specific_heat: float = Field(383.0, gt=0.0, le=1e6, description="c_v [J/(kg K)]")

    @model_validator(mode="after")
    def _melt_above_room(self) -> "JohnsonCook":
        if self.melt_temperature <= self.room_temperature:
            raise ValueError("melt_temperature must be above room_temperature")
        return self


Params = JohnsonCook


def parameters(p: JohnsonCook) -> list[float]:
    heat_to_melt = p.specific_heat * (p.melt_temperature - p.room_temperature)
    return [p.A, p.B, p.n, p.C, p.m, p.reference_strain_rate, heat_to_melt]


def flow_stress(row, internal_energy, plastic_strain, strain_rate):
    """Y(eps_p, eps_dot, T) of Johnson & Cook (1983); 0 at and above the melt."""
    a, b, n, c, m, rate0, heat_to_melt = row[0], row[1], row[2], row[3], row[4], row[5], row[6]
    hardening = a + b * plastic_strain ** n if plastic_strain > 0.0 else a
    rate = 1.0 + c * math.log(strain_rate / rate0) if strain_rate > rate0 else 1.0
    t_star = internal_energy / heat_to_melt
    if t_star <= 0.0:
        softening = 1.0
    elif t_star >= 1.0:
        softening = 0.0
    else:
        softening = 1.0 - t_star ** m
    return hardening * rate * softening


def yield_factor(row, j2, pressure, internal_energy, plastic_strain, strain_rate, damage):
    """Radial return onto sqrt(3 J2) = Y_JC."""
    return radial_return(flow_stress(row, internal_energy, plastic_strain, strain_rate), j2)
