"""The boundaries slot: what holds, drives or wraps particles besides their neighbours (docs/physics.md §8).

``walls`` (rigid frictionless planes), ``kinematic`` (bodies with a prescribed rigid motion) and ``periodic``
(axes that wrap) each declare ``FIELDS`` and the hooks they take part in: ``correct`` (the stage correction),
``hold`` (the pair pass's epilogue), ``guards``. A plan has any combination of them; ``active(plan)`` lists the
plan's in the order their corrections apply.
"""

from __future__ import annotations

from . import kinematic, periodic, walls

BOUNDARIES = (kinematic, walls, periodic)


def active(plan) -> list:
    """The plan's boundary modules, in the order of their corrections."""
    return [b for b in BOUNDARIES if b.present(plan)]
