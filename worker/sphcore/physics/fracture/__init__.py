"""The fracture slot: brittle damage after Benz & Asphaug (1995), and its absence (docs/physics.md §9).

Implementations (``none``, ``grady_kipp``) declare, under the same names: ``KIND``, ``Params`` (the scenario's
``materials.<name>.fracture`` entry), ``FIELDS`` (the field-registry entries a plan with it has) and the hooks
of the generated loop: ``imports``, ``damaged_stress`` (the pressure and deviatoric factors of the stress the
pair force sees), ``particle`` (flaw activation and damage rate), ``correct`` (the damage cap), ``time_step``
(its vote) and ``guards``. Besides them: ``flaws.py`` deals the Weibull flaws at set-up, ``damage.py`` holds the
per-particle kernels the hooks call, ``fragments.py`` finds the fragments of a result.
"""

from __future__ import annotations

from . import grady_kipp, none

#: kind -> implementation module
FRACTURE_MODELS = {m.KIND: m for m in (none, grady_kipp)}


def model(plan):
    """The plan's fracture implementation."""
    return grady_kipp if plan.fracture else none
