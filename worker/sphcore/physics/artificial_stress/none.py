"""No artificial stress."""

from __future__ import annotations

from typing import Literal

from ..params import Strict

KIND = "none"
FIELDS: tuple[str, ...] = ()


class NoArtificialStress(Strict):
    kind: Literal["none"] = "none"


Params = NoArtificialStress


def imports(ctx) -> list[str]:
    return []


def pair_setup(ctx) -> list[str]:
    return []


def particle(ctx) -> list[str]:
    return []


def pair_particle(ctx) -> list[str]:
    return []


def pair(ctx) -> list[str]:
    return []


def pair_stress(ctx, a: int, b: int) -> str | None:
    return None
