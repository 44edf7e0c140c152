"""The radial return shared by the yield surfaces of the form sqrt(3 J2) = Y (docs/physics.md §5)."""

from __future__ import annotations

import math


def radial_return(y, j2):
    """f = min(Y / sqrt(3 J2), 1): S <- f S puts a stress outside the surface sqrt(3 J2) = Y back onto it."""
    if 3.0 * j2 > y * y:
        return y / math.sqrt(3.0 * j2)
    return 1.0
