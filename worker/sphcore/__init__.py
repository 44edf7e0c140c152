"""sphcore: a Numba SPH solver for brittle solids, impacts and fracture.

``sphcore.schema`` is importable without numba (the API uses it); the solver lives in
``sphcore.run`` and friends, which import numba lazily.
"""

__version__ = "0.1.0"
