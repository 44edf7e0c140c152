"""Equations of state (sphcore.physics.eos), compiled as the loop compiles them: closed forms, sound speeds, and the Tillotson branches.

Sound speeds are checked against c^2 = dp/drho at constant entropy (de = p/rho^2 drho), taken here by
an independent Richardson-extrapolated central difference of the EOS's own pressure.
"""

import math

import numpy as np
import pytest

from sphcore.jit import compiled
from sphcore.physics.eos import EOS_KIND_ID, EOS_MODELS
from sphcore.physics.eos import parameter_row as eos_row
from sphcore.schema.materials import LIBRARY
from sphcore.schema.scenario import Material

FUNCS = {kind: compiled(m).pressure_sound for kind, m in EOS_MODELS.items()}
PARAMS = {kind: m.PARAMS for kind, m in EOS_MODELS.items()}
ideal_gas, linear, murnaghan = FUNCS["ideal_gas"], FUNCS["linear"], FUNCS["murnaghan"]
stiffened_gas, tillotson = FUNCS["stiffened_gas"], FUNCS["tillotson"]


def row(material: dict) -> np.ndarray:
    return eos_row(Material.model_validate(material).eos)


def isentropic_c2(f, rho, e, par, rel=1e-4):
    """dp/drho along de = (p/rho^2) drho, 4th-order (Richardson) central difference."""

    def along(s):
        # second-order accurate step along the isentrope (midpoint p/rho^2)
        d = s * rho
        p0 = f(rho, e, par)[0]
        e1 = e + p0 / rho**2 * d
        p1 = f(rho + d, e1, par)[0]
        return f(rho + d, e + 0.5 * (p0 / rho**2 + p1 / (rho + d) ** 2) * d, par)[0]

    d1, d2 = rel, 0.5 * rel
    g1 = (along(d1) - along(-d1)) / (2 * d1 * rho)
    g2 = (along(d2) - along(-d2)) / (2 * d2 * rho)
    return (4 * g2 - g1) / 3


# ---------------------------------------------------------------------------------------------
def test_parameter_layout():
    assert set(FUNCS) == set(PARAMS) == set(EOS_KIND_ID)
    par = row({"density": 2000.0, "eos": {"kind": "murnaghan", "bulk_modulus": 3e9, "n": 7.0}})
    assert par[: len(PARAMS["murnaghan"])].tolist() == [2000.0, 3e9, 7.0]  # rho0 defaults to the density


@pytest.mark.parametrize("gamma", [1.4, 5.0 / 3.0, 1.1])
def test_ideal_gas(gamma):
    par = row({"density": 1.0, "eos": {"kind": "ideal_gas", "gamma": gamma}})
    for rho, e in [(1.0, 2.5), (0.125, 2.0), (3.7, 1e5), (1e-3, 1e-2)]:
        p, c = ideal_gas(rho, e, par)
        assert p == pytest.approx((gamma - 1.0) * rho * e, rel=1e-14)
        assert c == pytest.approx(math.sqrt(gamma * p / rho), rel=1e-13)
        assert c * c == pytest.approx(isentropic_c2(ideal_gas, rho, e, par), rel=1e-7)
    # Sod left state: rho = 1, p = 1, gamma = 1.4  ->  e = 2.5, c = sqrt(1.4)
    if gamma == 1.4:
        assert ideal_gas(1.0, 2.5, par) == pytest.approx((1.0, math.sqrt(1.4)), rel=1e-14)
    assert ideal_gas(1.0, 0.0, par) == (0.0, 0.0)


def test_linear():
    par = row({"density": 1000.0, "eos": {"kind": "linear", "bulk_modulus": 2.2e9}})
    for eta in (0.9, 1.0, 1.001, 1.3):
        p, c = linear(1000.0 * eta, 123.0, par)
        assert p == pytest.approx(2.2e9 * (eta - 1.0), rel=1e-12, abs=1e-3)
        assert c == pytest.approx(math.sqrt(2.2e9 / 1000.0), rel=1e-14)
        assert c * c == pytest.approx(isentropic_c2(linear, 1000.0 * eta, 123.0, par), rel=1e-8)
    rho0 = row({"density": 1000.0, "eos": {"kind": "linear", "bulk_modulus": 2.2e9, "rho0": 990.0}})
    assert linear(990.0, 0.0, rho0)[0] == 0.0


@pytest.mark.parametrize("n", [1.0, 4.0, 7.15])
def test_murnaghan(n):
    K, rho0 = 140e9, 8930.0
    par = row({"density": rho0, "eos": {"kind": "murnaghan", "bulk_modulus": K, "n": n}})
    assert murnaghan(rho0, 0.0, par)[0] == 0.0
    for eta in (0.8, 0.97, 1.0, 1.05, 1.5):
        p, c = murnaghan(rho0 * eta, 0.0, par)
        assert p == pytest.approx(K / n * (eta**n - 1.0), rel=1e-12, abs=1e-3)
        assert c * c == pytest.approx(K / rho0 * eta ** (n - 1.0), rel=1e-12)
        assert c * c == pytest.approx(isentropic_c2(murnaghan, rho0 * eta, 0.0, par), rel=1e-7)
    # n = 1 is the linear EOS
    if n == 1.0:
        lin = row({"density": rho0, "eos": {"kind": "linear", "bulk_modulus": K}})
        assert murnaghan(1.1 * rho0, 0.0, par)[0] == pytest.approx(linear(1.1 * rho0, 0.0, lin)[0], rel=1e-12)


def test_stiffened_gas_water():
    """Water (gamma = 7.15, p_inf = 3e8 Pa): c = sqrt(gamma p_inf / rho) = 1464.6 m/s at p = 0."""
    par = row({"preset": "water"})
    g, pinf = LIBRARY["water"]["eos"]["gamma"], LIBRARY["water"]["eos"]["p_inf"]
    rho = 1000.0
    e0 = g * pinf / ((g - 1.0) * rho)  # p = 0
    p, c = stiffened_gas(rho, e0, par)
    assert abs(p) < 1e-6 * pinf
    assert c == pytest.approx(1464.0, abs=2.0)
    assert c == pytest.approx(math.sqrt(g * pinf / rho), rel=1e-12)
    for rho_, e_ in [(1000.0, e0), (1050.0, 1.1 * e0), (980.0, 0.99 * e0), (1200.0, 2 * e0)]:
        p, c = stiffened_gas(rho_, e_, par)
        assert p == pytest.approx((g - 1.0) * rho_ * e_ - g * pinf, rel=1e-12)
        assert c * c == pytest.approx(isentropic_c2(stiffened_gas, rho_, e_, par), rel=1e-6)


# ---------------------------------------------------------------------------------------------
# Tillotson, basalt (Benz & Asphaug 1999 via miluphcuda): physics.md 4.1-4.2
BASALT = row({"preset": "basalt"})
BASALT_ZERO_B = row({"preset": "basalt", "eos": {"expanded_cold_B": "zero"}})
RHO0, A, B, E0, EIV, ECV, a_, b_, ALPHA, BETA, KEEP_B, RHO_LIMIT = BASALT
C_FLOOR = 0.01 * math.sqrt(A / RHO0)


def p_of(par, rho, e):
    return tillotson(rho, e, par)[0]


def test_basalt_row_is_the_library_entry():
    lib = LIBRARY["basalt"]["eos"]
    assert (RHO0, A, B, E0, EIV, ECV) == (lib["rho0"], lib["A"], lib["B"], lib["E0"], lib["E_iv"], lib["E_cv"])
    assert (a_, b_, ALPHA, BETA) == (0.5, 1.5, 5.0, 5.0)
    assert A == B == 26.7e9 and RHO0 == 2700.0 and EIV == 4.72e6 and ECV == 18.2e6
    assert KEEP_B == 1.0 and BASALT_ZERO_B[10] == 0.0 and RHO_LIMIT == 0.9


def pc_formula(rho, e, with_b=True):
    eta = rho / RHO0
    mu = eta - 1.0
    om = e / (E0 * eta * eta) + 1.0
    return (a_ + b_ / om) * rho * e + A * mu + (B * mu * mu if with_b else 0.0)


def pe_formula(rho, e):
    eta = rho / RHO0
    mu = eta - 1.0
    om = e / (E0 * eta * eta) + 1.0
    z = 1.0 / eta - 1.0
    return a_ * rho * e + (b_ * rho * e / om + A * mu * math.exp(-BETA * z)) * math.exp(-ALPHA * z * z)


@pytest.mark.parametrize(
    "eta, e, branch",
    [
        (1.0, 0.0, "c"),
        (1.3, 0.0, "c"),
        (1.3, 5e7, "c"),  # compressed and hot: still the condensed form
        (0.95, 1e6, "c"),
        (0.95, 3e7, "e"),
        (0.5, 3e7, "e"),
        (0.95, 1e7, "m"),
    ],
)
def test_tillotson_branches_match_the_formula(eta, e, branch):
    rho = RHO0 * eta
    if branch == "c":
        want = pc_formula(rho, e)
    elif branch == "e":
        want = pe_formula(rho, e)
    else:
        want = ((e - EIV) * pe_formula(rho, e) + (ECV - e) * pc_formula(rho, e)) / (ECV - EIV)
    assert p_of(BASALT, rho, e) == pytest.approx(want, rel=1e-12, abs=1e-3)


@pytest.mark.parametrize("e", [0.0, 1e5, 2e6, EIV, 1e7, ECV, 2e7, 1e8])
def test_tillotson_continuous_at_eta_one(e):
    """Compressed (eta >= 1) and expanded (eta < 1) branches meet at eta = 1 for every energy."""
    for par in (BASALT, BASALT_ZERO_B):
        for eps in (1e-10, 1e-13):
            pp = p_of(par, RHO0 * (1.0 + eps), e)
            pm = p_of(par, RHO0 * (1.0 - eps), e)
            p1 = p_of(par, RHO0, e)
            slope = 4.0 * eps * (A + RHO0 * e)  # the smooth change of p over [1 - eps, 1 + eps]
            assert abs(pp - pm) <= 1e-6 * abs(p1) + slope, (e, eps, pp, pm)
            assert abs(pp - p1) <= 1e-6 * abs(p1) + slope


@pytest.mark.parametrize("eta", [RHO_LIMIT + 1e-9, 0.92, 0.95, 0.99, 1.0 - 1e-9])
def test_tillotson_continuous_across_eiv_and_ecv(eta):
    """In the expanded regime where the mixed branch interpolates (rho_limit <= eta < 1)."""
    rho = RHO0 * eta
    for par in (BASALT, BASALT_ZERO_B):
        for E in (EIV, ECV):
            for eps in (1e-9, 1e-12):
                lo = p_of(par, rho, E * (1.0 - eps))
                hi = p_of(par, rho, E * (1.0 + eps))
                assert abs(hi - lo) <= 1e-6 * max(abs(hi), abs(lo)), (eta, E, lo, hi)
        # the mixed branch reduces to the cold value at E_iv and the hot value at E_cv
        pc_end = pc_formula(rho, EIV, with_b=par[10] > 0.5)
        assert p_of(par, rho, EIV * (1 + 1e-12)) == pytest.approx(pc_end, rel=1e-9)
        assert p_of(par, rho, ECV * (1 - 1e-12)) == pytest.approx(pe_formula(rho, ECV), rel=1e-9)


def test_tillotson_pressure_monotone_in_energy():
    for eta in (0.92, 1.0, 1.2):
        es = np.linspace(0.0, 5.0 * ECV, 401)
        ps = np.array([p_of(BASALT, RHO0 * eta, e) for e in es])
        assert np.all(np.diff(ps) > 0.0)


RHOS = RHO0 * np.array([0.3, 0.6, 0.85, 0.9, 0.95, 0.999, 1.0, 1.001, 1.1, 1.5, 2.5])
ES = np.array([0.0, 1e3, 1e5, 1e6, EIV, 1e7, ECV, 5e7, 1e8, 1e9])


@pytest.mark.parametrize("par", [BASALT, BASALT_ZERO_B], ids=["keep_B", "zero_B"])
def test_tillotson_sound_speed_real_positive_everywhere(par):
    for rho in RHOS:
        for e in ES:
            p, c = tillotson(rho, e, par)
            assert math.isfinite(p) and math.isfinite(c), (rho, e)
            assert c >= C_FLOOR * (1 - 1e-12), (rho, e, c)
    # compressed or hot states are far above the floor
    for rho, e in [(RHO0, 0.0), (1.5 * RHO0, 0.0), (1.1 * RHO0, 1e8), (0.6 * RHO0, 1e8), (0.3 * RHO0, 1e9)]:
        assert tillotson(rho, e, par)[1] > 10.0 * C_FLOOR


def test_tillotson_sound_speed_is_isentropic_derivative():
    """Where no floor or guard interferes, c^2 is dp/drho|_s: in the condensed branch the closed form
    c^2 = aE + bE(3 omega - 2)/omega^2 + (A + 2 B mu)/rho0 + (p/rho)(a + b/omega^2)."""
    for eta, e in [(1.0, 0.0), (1.2, 0.0), (1.2, 3e6), (2.0, 1e8), (0.95, 1e6)]:
        rho = RHO0 * eta
        mu, om = eta - 1.0, e / (E0 * eta * eta) + 1.0
        p, c = tillotson(rho, e, BASALT)
        c2 = a_ * e + b_ * e * (3 * om - 2) / om**2 + (A + 2 * B * mu) / RHO0 + p / rho * (a_ + b_ / om**2)
        assert c * c == pytest.approx(c2, rel=1e-6), (eta, e)
    for eta, e in [(0.6, 5e7), (0.95, 3e7), (0.95, 1e7), (1.1, 5e7)]:
        rho = RHO0 * eta
        c = tillotson(rho, e, BASALT)[1]
        assert c * c == pytest.approx(isentropic_c2(tillotson, rho, e, BASALT), rel=1e-5), (eta, e)


def test_keep_b_and_zero_b_differ_only_in_the_cold_expanded_branch():
    """Identical for eta >= 1 and for E >= E_cv; for rho_limit <= eta < 1 the zero variant drops B mu^2
    (E <= E_iv) and its share (E_cv - E)/(E_cv - E_iv) in the mixed branch."""
    for rho in RHOS:
        eta = rho / RHO0
        mu = eta - 1.0
        for e in np.concatenate([ES, [EIV * 0.5, 0.5 * (EIV + ECV)]]):
            keep, zero = p_of(BASALT, rho, e), p_of(BASALT_ZERO_B, rho, e)
            if eta >= 1.0 or e >= ECV or eta < RHO_LIMIT:
                assert keep == zero, (eta, e)
            elif e <= EIV:
                assert keep - zero == pytest.approx(B * mu * mu, rel=1e-6), (eta, e)
            else:
                share = (ECV - e) / (ECV - EIV)
                assert keep - zero == pytest.approx(share * B * mu * mu, rel=1e-6), (eta, e)
    # the difference is positive where it exists (B mu^2 > 0)
    assert p_of(BASALT, 0.95 * RHO0, 0.0) > p_of(BASALT_ZERO_B, 0.95 * RHO0, 0.0)


@pytest.mark.parametrize("eta", [0.1, 0.5, 0.8, RHO_LIMIT * (1 - 1e-9)])
def test_rho_limit_guard(eta):
    """p = 0 for eta < rho_limit when E < E_cv (miluphcuda); the hot expanded branch is untouched."""
    rho = RHO0 * eta
    for par in (BASALT, BASALT_ZERO_B):
        for e in (0.0, 1e5, EIV, 0.5 * (EIV + ECV), ECV * (1 - 1e-9)):
            p, c = tillotson(rho, e, par)
            assert p == 0.0, (eta, e, p)
            if eta < 0.85:  # near rho_limit see test_tillotson_sound_speed_bounded_at_the_guard_edges
                assert c == pytest.approx(C_FLOOR, rel=1e-12)
        assert p_of(par, rho, ECV) == pytest.approx(pe_formula(rho, ECV), rel=1e-12)
        assert p_of(par, rho, ECV) > 0.0
    # a custom rho_limit moves the guard
    par = row({"preset": "basalt", "eos": {"rho_limit": 0.5}})
    if eta > 0.5:
        assert p_of(par, rho, 0.0) == pytest.approx(pc_formula(rho, 0.0), rel=1e-12)
        assert p_of(par, rho, 0.0) < 0.0  # tension in the cold expanded state


def test_tillotson_sound_speed_bounded_at_the_guard_edges():
    """c must stay of the order of the neighbouring states' sound speed (basalt: < 12 km/s for E < 1.1 E_cv
    at eta <= 1), not blow up as sqrt(jump / (2 drho)) next to the guard."""
    c_max = 20e3
    cases = [(RHO_LIMIT * (1 - 1e-9), EIV), (RHO_LIMIT * (1 + 1e-9), EIV), (RHO_LIMIT * (1 - 1e-9), 1e7), (0.5, ECV + 1.0), (0.8, ECV + 1.0)]
    got = {(eta, e): tillotson(RHO0 * eta, e, BASALT)[1] for eta, e in cases}
    assert all(c < c_max for c in got.values()), got
