"""Elastic: Hooke's law with the Jaumann rate and no yield surface (Libersky et al. 1993)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..params import Modulus, Strict

KIND = "elastic"
HYPOELASTIC = True
NEEDS: tuple[str, ...] = ()
yield_factor = None


class Elastic(Strict):
    """Hooke's law with the Jaumann rate: dS/dt = 2 mu dev(eps_dot) + W S - S W (Libersky et al. 1993)."""

    kind: Literal["elastic"] = "elastic"
    shear_modulus: Modulus = Field(description="shear modulus mu [Pa]")


Params = Elastic


def parameters(p: Elastic) -> list[float]:
    return []
