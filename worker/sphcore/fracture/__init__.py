"""Brittle fracture after Benz & Asphaug (1995): Weibull flaws, scalar damage, fragments."""
