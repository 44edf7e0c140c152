"""Compile a physics module's plain-Python functions for the generated hot loop."""

from __future__ import annotations

import functools
import importlib
import types

import numba


def compiled(module, **constants) -> types.SimpleNamespace:
    """The module's own functions as numba dispatchers that call each other compiled.

    The physics modules (sphcore.physics) are plain Python, importable without numba; here every function the
    module defines is rebuilt over one shared namespace in which each of its peers is a dispatcher, so that a
    function calling a helper of its module compiles as one unit. A plain function it imports from another physics
    module is compiled the same way over that module's namespace. ``constants`` replace module globals of the same
    name (``DIM=2``) in the module and in the physics modules it calls: numba freezes globals at compile time, so
    loops over ``range(DIM)`` have a constant trip count and branches on ``DIM`` fold away. A module's
    ``JIT_OPTIONS`` (a dict) are passed to ``numba.njit`` for each of its functions. One namespace per module and
    constants, shared by every plan that asks for it."""
    return _compiled(module.__name__, tuple(sorted(constants.items())))


@functools.lru_cache(maxsize=None)
def _compiled(name: str, constants: tuple) -> types.SimpleNamespace:
    ns = dict(vars(importlib.import_module(name)))
    ns.update((k, v) for k, v in constants if k in ns)
    own = [k for k, v in ns.items() if isinstance(v, types.FunctionType) and v.__module__ == name]
    for k, v in ns.items():  # plain helpers it imports from another physics module
        if isinstance(v, types.FunctionType) and v.__module__ != name and v.__module__.startswith("sphcore.physics."):
            ns[k] = getattr(_compiled(v.__module__, constants), v.__name__)
    for k in own:
        f = ns[k]
        ns[k] = numba.njit(**ns.get("JIT_OPTIONS", {}))(types.FunctionType(f.__code__, ns, f.__name__, f.__defaults__, f.__closure__))
    return types.SimpleNamespace(**{k: ns[k] for k in own})
