"""No artificial viscosity: Pi_ij = 0 (smooth flows, elastic vibration)."""

from __future__ import annotations

from typing import Literal

from ..params import Strict

KIND = "none"
FIELDS: tuple[str, ...] = ()


class NoAV(Strict):
    kind: Literal["none"] = "none"


Params = NoAV


def pair_setup(ctx) -> list[str]:
    return []


def pair_particle(ctx) -> list[str]:
    return []


def pair(ctx) -> list[str]:
    return ["piij = 0.0"]


def first_pass_particle(ctx) -> list[str]:
    return []


def first_pass_pair(ctx) -> list[str]:
    return []


def first_pass_end(ctx) -> list[str]:
    return []


def signal(ctx) -> list[str]:
    """The Courant condition's signal speed: the wave speed alone."""
    return ["sig = cl"]
