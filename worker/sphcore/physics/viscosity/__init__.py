"""The artificial-viscosity slot: the pair pressure Pi_ij that spreads shocks over a few h (docs/physics.md §7).

Implementations (``none``, ``monaghan``) declare ``KIND``, ``Params`` (the scenario's
``physics.artificial_viscosity``), ``FIELDS`` and the hooks ``pair_setup`` (run-time parameters), ``first_pass``
(the Balsara switch's sums), ``pair_particle`` and ``pair`` (``piij`` for the pair, ``mu_max`` for the time step).
"""

from __future__ import annotations

from . import monaghan, none

VISCOSITY_MODELS = {m.KIND: m for m in (none, monaghan)}


def model(plan):
    return monaghan if plan.artificial_viscosity else none
