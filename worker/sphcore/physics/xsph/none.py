"""No XSPH: dx/dt = v."""

from __future__ import annotations

from typing import Literal

from ..params import Strict

KIND = "none"
FIELDS: tuple[str, ...] = ()


class NoXSPH(Strict):
    kind: Literal["none"] = "none"


Params = NoXSPH


def pair_setup(ctx) -> list[str]:
    return []


def pair_particle(ctx) -> list[str]:
    return []


def pair(ctx) -> list[str]:
    return []


def position_rate(ctx, velocity: str, a: int) -> str:
    return velocity
