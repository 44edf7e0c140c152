"""The XSPH slot: particles moved with a kernel-smoothed velocity (docs/physics.md §7).

Implementations (``none``, ``xsph``) declare ``KIND``, ``Params`` (the scenario's ``physics.xsph``), ``FIELDS``
and the hooks ``pair_setup``, ``pair_particle``, ``pair`` and ``position_rate`` (dx/dt of the particle).
"""

from __future__ import annotations

from . import none, xsph

XSPH_MODELS = {m.KIND: m for m in (none, xsph)}


def model(plan):
    return xsph if plan.xsph else none
