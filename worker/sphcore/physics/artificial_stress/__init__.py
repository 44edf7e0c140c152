"""The artificial-stress slot: a repulsive pair term against the tensile instability (docs/physics.md §7).

Implementations (``none``, ``monaghan_gray``) declare ``KIND``, ``Params`` (the scenario's
``physics.artificial_stress``), ``FIELDS`` and the hooks ``imports``, ``pair_setup``, ``particle`` (R_i from the
particle's stress), ``pair_particle``, ``pair`` (the pair factor f_ij^n) and ``pair_stress`` (its share of X_ij in
the momentum equation).
"""

from __future__ import annotations

from . import monaghan_gray, none

ARTIFICIAL_STRESS_MODELS = {m.KIND: m for m in (none, monaghan_gray)}


def model(plan):
    return monaghan_gray if plan.artificial_stress else none
