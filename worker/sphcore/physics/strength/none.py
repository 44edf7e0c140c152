"""No strength: a fluid. No deviatoric stress is allocated, integrated or written."""

from __future__ import annotations

from typing import Literal

from ..params import Strict

KIND = "none"
HYPOELASTIC = False
NEEDS: tuple[str, ...] = ()
yield_factor = None


class NoStrength(Strict):
    """A fluid: no deviatoric stress is allocated or integrated."""

    kind: Literal["none"] = "none"


Params = NoStrength


def parameters(p: NoStrength) -> list[float]:
    return []


# hooks of the generated loop for a plan without strength (sphcore.physics.strength.hooke: with it)
def imports(ctx) -> list[str]:
    return []


def particle(ctx, damaged_stress: list[str]) -> list[str]:
    return ["tau_i = 0.0"]  # keeps the loop body non-empty for numba; fluids carry -p/rho^2 in the pair loop


def pair_particle(ctx, tname: str) -> list[str]:
    """The fluid's tau_i = -p_i V_i^2 (a scalar: sigma = -p I)."""
    return ["ti = -p[i] * mi * mi / (rhoi * rhoi)"]


def correct(ctx, damage: str) -> list[str]:
    return []


def time_step(ctx, shear_factor: list[str]) -> list[str]:
    return []


def guards(ctx) -> list[tuple[str, int]]:
    return []
