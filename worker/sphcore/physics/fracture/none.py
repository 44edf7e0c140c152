"""No fracture: the stress is undamaged; no damage, flaws or fragments are allocated, integrated or written."""

from __future__ import annotations

from typing import Literal

from ..params import Strict

KIND = "none"
FIELDS: tuple[str, ...] = ()


class NoFracture(Strict):
    kind: Literal["none"] = "none"


Params = NoFracture


def parameters(p: NoFracture) -> dict[str, float]:
    """No fracture columns: the table's defaults (growth law -1: no flaws grow)."""
    return {}


def imports(ctx) -> list[str]:
    return []


def damaged_stress(ctx) -> list[str]:
    return ["ph = pi", "fs = 1.0"]


def particle(ctx) -> list[str]:
    return []


def correct(ctx) -> list[str]:
    return []


def time_step(ctx) -> list[str]:
    return []


def guards(ctx) -> list[tuple[str, int]]:
    return []


def shear_modulus_factor(ctx) -> list[str]:
    return []


def damage(ctx) -> str:
    return "0.0"
