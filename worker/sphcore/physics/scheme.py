"""The scheme of a plan: the implementation of each physics slot that the plan switches on, and what the
generator hands their hooks (docs/physics.md, code map).

The generated loop (sphcore.codegen) is a skeleton of passes: per particle, the pair passes, the stress rate,
the stage correction, the time step, the guards. At fixed points of each pass it splices in the lines of one
hook of each slot, in slot order; a slot that a plan leaves off contributes its ``none`` module's lines, mostly
none at all.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from . import artificial_stress, boundaries, eos, fracture, viscosity, xsph
from .strength import hooke
from .strength import none as no_strength

if TYPE_CHECKING:
    from ..schema.plan import Plan


@dataclass(frozen=True)
class Ctx:
    """The plan a hook writes code for and the pass it writes into.

    ``symmetric``: the pair pass visits each pair once and scatters the pair's share to the neighbour j too
    (sphcore.codegen.symmetric_pairs)."""

    plan: "Plan"
    symmetric: bool = False

    @property
    def D(self) -> int:
        return self.plan.dim

    @property
    def C(self) -> range:
        return range(self.plan.dim)

    # the plan's implementation of each slot
    eos = eos

    @property
    def strength(self):
        return hooke if self.plan.strength else no_strength

    @property
    def fracture(self):
        return fracture.model(self.plan)

    @property
    def viscosity(self):
        return viscosity.model(self.plan)

    @property
    def artificial_stress(self):
        return artificial_stress.model(self.plan)

    @property
    def xsph(self):
        return xsph.model(self.plan)

    @property
    def boundaries(self) -> list:
        return boundaries.active(self.plan)

    def pair_pass(self, symmetric: bool) -> "Ctx":
        return Ctx(self.plan, symmetric)
