"""The equation-of-state slot: pressure p(rho, e) and sound speed c(rho, e) per material (docs/physics.md §6).

Each implementation module declares, under the same names:

``KIND``
    the scenario's ``materials.<name>.eos.kind``.
``Params``
    the pydantic model of that scenario entry.
``PARAMS``
    the names of its row of the material table ``mat_eos``, in order.
``parameters(params)``
    that row (floats, at most ``N_PARAMS``).
``pressure_sound(rho, e, row)``
    ``(p, c)``, plain Python that the generated ``particle_update`` compiles (sphcore.jit.compiled).

The generated loop calls only the kinds of the scene's materials, by ``mat_eos_kind`` where there are several.
Adding an EOS is one module here and one entry in ``EOS_MODELS``.
"""

from __future__ import annotations

import numpy as np

from . import ideal_gas, linear, murnaghan, stiffened_gas, tillotson

#: kind -> implementation module; the position is the kind's id in ``mat_eos_kind``
EOS_MODELS = {m.KIND: m for m in (ideal_gas, linear, murnaghan, stiffened_gas, tillotson)}
EOS_KIND_ID = {kind: k for k, kind in enumerate(EOS_MODELS)}
#: width of a material's row in ``mat_eos``
N_PARAMS = max(len(m.PARAMS) for m in EOS_MODELS.values())


def parameter_row(params) -> np.ndarray:
    """The material's ``mat_eos`` row, zero-padded to N_PARAMS."""
    row = np.zeros(N_PARAMS)
    values = EOS_MODELS[params.kind].parameters(params)
    row[: len(values)] = values
    return row


# ---------------------------------------------------------------------------------------------
# hooks of the generated loop (sphcore.codegen)
def imports(ctx) -> list[str]:
    lines = ["from sphcore.physics import eos"]
    return lines + [f"eos_{kind} = compiled(eos.{kind}).pressure_sound" for kind in ctx.plan.eos]


def particle(ctx) -> list[str]:
    """p_i, c_i of the particle's material."""
    lines = ["# equation of state p(rho, e), c(rho, e) of the particle's material (docs/physics.md §6)"]
    kinds = list(ctx.plan.eos)
    if len(kinds) == 1:
        lines += [f"pi, ci = eos_{kinds[0]}(rhoi, ei, mat_eos[k])"]
    else:
        lines += ["ek = mat_eos_kind[k]"]
        for n, kind in enumerate(kinds):
            lines += ["else:" if n == len(kinds) - 1 else f"{'if' if n == 0 else 'elif'} ek == {EOS_KIND_ID[kind]}:"]
            lines += [f"    pi, ci = eos_{kind}(rhoi, ei, mat_eos[k])"]
    return lines + ["p[i] = pi", "cs[i] = ci"]
