"""Von Mises: elastic-perfectly plastic, yield surface sqrt(3 J2) = Y0 (docs/physics.md §5)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from ..params import Modulus, Strict

KIND = "von_mises"
HYPOELASTIC = True
NEEDS: tuple[str, ...] = ()


class VonMises(Strict):
    """Elastic-perfectly plastic with the von Mises yield surface sqrt(3 J2) = Y0."""

    kind: Literal["von_mises"] = "von_mises"
    shear_modulus: Modulus = Field(description="shear modulus mu [Pa]")
    yield_stress: Modulus = Field(description="yield stress Y0 [Pa]")
    yield_form: Literal["radial_return", "ba95_square"] = Field(
        "radial_return",
        description="f = min(Y0/sqrt(3 J2), 1) (radial return, default) or min(Y0^2/(3 J2), 1) as printed in Benz & Asphaug 1995",
    )


Params = VonMises


def parameters(p: VonMises) -> list[float]:
    return [p.yield_stress, 0.0 if p.yield_form == "radial_return" else 1.0]


def yield_factor(row, j2, pressure, internal_energy, plastic_strain, strain_rate, damage):
    """f = Y0 / sqrt(3 J2) (radial return) or Y0^2 / (3 J2) (Benz & Asphaug 1995 as printed) outside the surface."""
    y = row[0]
    if y > 0.0 and 3.0 * j2 > y * y:
        seq = math.sqrt(3.0 * j2)
        return y / seq if row[1] == 0.0 else y * y / (seq * seq)
    return 1.0
