"""Compile a physics module's plain-Python functions for the generated hot loop."""

from __future__ import annotations

import types

import numba


def compiled(module) -> types.SimpleNamespace:
    """The module's own functions as numba dispatchers that call each other compiled.

    The physics modules (sphcore.physics) are plain Python, importable without numba; here every function the
    module defines is rebuilt over one shared namespace in which each of its peers is a dispatcher, so that a
    function calling a helper of its module compiles as one unit; a plain function it imports from another physics
    module (a leaf such as ``strength.radial.radial_return``) is compiled on its own."""
    ns = dict(vars(module))
    own = [k for k, v in ns.items() if isinstance(v, types.FunctionType) and v.__module__ == module.__name__]
    for k, v in ns.items():  # helpers it imports from another physics module (leaf functions, compiled as they are)
        if isinstance(v, types.FunctionType) and v.__module__ != module.__name__ and v.__module__.startswith("sphcore.physics."):
            ns[k] = numba.njit(v)
    for k in own:
        f = ns[k]
        ns[k] = numba.njit(types.FunctionType(f.__code__, ns, f.__name__, f.__defaults__, f.__closure__))
    return types.SimpleNamespace(**{k: ns[k] for k in own})
