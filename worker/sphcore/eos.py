"""Equations of state: p(rho, e) and the sound speed c(rho, e).

Each EOS is a module-level jitted function ``<kind>(rho, e, par) -> (p, c)`` where ``par`` is the
material's row of the parameter table (layout in :data:`PARAMS`).  The generated loop calls only
the kinds present in the scene.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: parameter layout per EOS kind: index -> name (row of the material parameter table)
PARAMS = {
    "ideal_gas": ("gamma",),
    "linear": ("rho0", "bulk_modulus"),
    "murnaghan": ("rho0", "bulk_modulus", "n"),
    "stiffened_gas": ("gamma", "p_inf"),
    "tillotson": ("rho0", "A", "B", "E0", "E_iv", "E_cv", "a", "b", "alpha", "beta", "keep_B", "rho_limit"),
}
EOS_KIND_ID = {name: i for i, name in enumerate(PARAMS)}
N_EOS_PARAMS = max(len(v) for v in PARAMS.values())


def eos_row(eos) -> np.ndarray:
    """The parameter row of a validated EOS model (see :data:`PARAMS`)."""
    row = np.zeros(N_EOS_PARAMS)
    for k, name in enumerate(PARAMS[eos.kind]):
        if name == "keep_B":
            row[k] = 1.0 if eos.expanded_cold_B == "keep" else 0.0
        else:
            row[k] = float(getattr(eos, name))
    return row


@njit(cache=True)
def ideal_gas(rho, e, par):
    """p = (gamma - 1) rho e, c^2 = gamma (gamma - 1) e."""
    g = par[0]
    p = (g - 1.0) * rho * e
    c = math.sqrt(g * (g - 1.0) * max(e, 0.0))
    return p, c


@njit(cache=True)
def linear(rho, e, par):
    """p = K (rho/rho0 - 1), c^2 = K/rho0."""
    rho0 = par[0]
    k = par[1]
    return k * (rho / rho0 - 1.0), math.sqrt(k / rho0)


@njit(cache=True)
def murnaghan(rho, e, par):
    """p = (K/n)((rho/rho0)^n - 1), c^2 = (K/rho0)(rho/rho0)^(n-1)."""
    rho0 = par[0]
    k = par[1]
    n = par[2]
    eta = rho / rho0
    return k / n * (eta**n - 1.0), math.sqrt(k / rho0 * eta ** (n - 1.0))


@njit(cache=True)
def stiffened_gas(rho, e, par):
    """p = (gamma - 1) rho e - gamma p_inf, c^2 = gamma (p + p_inf)/rho (Harlow & Amsden 1971)."""
    g = par[0]
    pinf = par[1]
    p = (g - 1.0) * rho * e - g * pinf
    return p, math.sqrt(max(g * (p + pinf) / rho, 0.0))


@njit(cache=True)
def tillotson_pressure(rho, e, par):
    """Tillotson pressure with miluphcuda's guard: p = 0 for eta < rho_limit when E < E_cv."""
    if rho / par[0] < par[11] and e < par[5]:
        return 0.0
    return tillotson_branches(rho, e, par)


@njit(cache=True)
def tillotson_branches(rho, e, par):
    """Tillotson (1962) pressure with the compressed, expanded and mixed branches (Melosh 1989).

    Cold expanded states (eta < 1, E <= E_iv) keep B mu^2 when ``keep_B`` (miluphcuda) and drop it
    otherwise (Saito et al. 2008).  No guard: see :func:`tillotson_pressure`.
    """
    rho0 = par[0]
    A = par[1]
    B = par[2]
    E0 = par[3]
    Eiv = par[4]
    Ecv = par[5]
    a = par[6]
    b = par[7]
    alpha = par[8]
    beta = par[9]
    keep_b = par[10]
    eta = rho / rho0
    mu = eta - 1.0
    omega = e / (E0 * eta * eta) + 1.0
    if eta >= 1.0 or e <= Eiv:
        bmu = B * mu * mu if (eta >= 1.0 or keep_b > 0.5) else 0.0
        return (a + b / omega) * rho * e + A * mu + bmu
    # expanded (eta < 1)
    z = 1.0 / eta - 1.0
    pe = a * rho * e + (b * rho * e / omega + A * mu * math.exp(-beta * z)) * math.exp(-alpha * z * z)
    if e >= Ecv:
        return pe
    bmu = B * mu * mu if keep_b > 0.5 else 0.0
    pc = (a + b / omega) * rho * e + A * mu + bmu
    return ((e - Eiv) * pe + (Ecv - e) * pc) / (Ecv - Eiv)


@njit(cache=True)
def tillotson(rho, e, par):
    """Tillotson p and the isentropic sound speed c^2 = dp/drho|_s, floored at 1 % of sqrt(A/rho0)
    (miluphcuda's cs_limit).

    c^2 is a central difference of the unguarded branches along de = (p/rho^2) drho, so that it never
    straddles the p = 0 guard; a guarded (p = 0) state has the floor speed.
    """
    cmin = 0.01 * math.sqrt(par[1] / par[0])
    p = tillotson_pressure(rho, e, par)
    if rho / par[0] < par[11] and e < par[5]:
        return p, cmin
    d = 1e-6 * rho
    de = p / (rho * rho) * d
    c2 = (tillotson_branches(rho + d, e + de, par) - tillotson_branches(rho - d, e - de, par)) / (2.0 * d)
    return p, math.sqrt(max(c2, cmin * cmin))
