"""Scenario schema, material library and physics plan. Imports pydantic only (never numba)."""

from .materials import LIBRARY
from .plan import Plan, estimate_cost, estimate_particles, resolve_plan
from .scenario import Scenario

__all__ = ["LIBRARY", "Plan", "Scenario", "estimate_cost", "estimate_particles", "resolve_plan"]
