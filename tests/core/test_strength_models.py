"""The strength slot's yield surfaces against their published formulas, and the radial return in a compiled run.

Formulas: Johnson & Cook (1983) flow stress; Collins, Melosh & Ivanov (2004) intact (Lundborg), damaged
(Drucker-Prager) and blended strength. The hand-written references below are independent of the modules."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphcore.fields import von_mises as sqrt_3j2
from sphcore.jit import compiled
from sphcore.physics.strength import STRENGTH_MODELS, collins, johnson_cook, parameter_row
from sphcore.schema.materials import LIBRARY

from scenarios import example, run

JC = johnson_cook.Params(**LIBRARY["ofhc_copper"]["strength"])
ROCK = collins.Params(kind="collins", shear_modulus=22.7e9, cohesion=90e6, internal_friction=2.0,
                      von_mises_limit=3.5e9, damaged_cohesion=1e6, damaged_friction=0.8)


def jc_reference(eps_p, rate, temperature):
    """Johnson & Cook (1983), OFHC copper: (A + B eps^n)(1 + C ln eps_dot*)(1 - T*^m), eps_dot_0 = 1/s."""
    t_star = (temperature - 298.0) / (1356.0 - 298.0)
    return (90e6 + 292e6 * eps_p**0.31) * (1 + 0.025 * math.log(max(rate, 1.0))) * (1 - max(t_star, 0.0) ** 1.09)


@pytest.mark.parametrize("eps_p, rate, temperature", [(0.0, 1.0, 298.0), (0.5, 1e4, 298.0), (1.0, 1e3, 500.0),
                                                        (2.0, 3e5, 1000.0), (0.1, 0.01, 400.0)])
def test_johnson_cook_flow_stress_is_the_published_formula(eps_p, rate, temperature):
    row = parameter_row(JC)
    e = 383.0 * (temperature - 298.0)  # T = T_room + e / c_v
    got = johnson_cook.flow_stress(row, e, eps_p, rate)
    assert got == pytest.approx(jc_reference(eps_p, rate, temperature), rel=1e-12)
    assert compiled(johnson_cook).flow_stress(np.array(row), e, eps_p, rate) == pytest.approx(got, rel=1e-14)


def test_johnson_cook_has_no_strength_at_the_melt_and_A_at_rest():
    row = parameter_row(JC)
    assert johnson_cook.flow_stress(row, 383.0 * (1356.0 - 298.0) * 1.01, 0.3, 1e3) == 0.0
    assert johnson_cook.flow_stress(row, 0.0, 0.0, 0.5) == 90e6
    # outside the surface the factor returns sqrt(3 J2) to Y exactly; inside it is 1
    y = johnson_cook.flow_stress(row, 1e4, 0.2, 1e3)
    for seq in (0.5 * y, 2.0 * y, 7.3 * y):
        f = johnson_cook.yield_factor(row, seq * seq / 3.0, 0.0, 1e4, 0.2, 1e3, 0.0)
        assert f * seq == pytest.approx(min(seq, y), rel=1e-14)


def collins_reference(p, damage):
    """Collins et al. (2004): Y_i = Y0 + mu_i P / (1 + mu_i P / (Y_M - Y0)), Y_d = min(Y_d0 + mu_d P, Y_i),
    Y = (1 - D) Y_i + D Y_d, P >= 0."""
    p = max(p, 0.0)
    yi = 90e6 + 2.0 * p / (1 + 2.0 * p / (3.5e9 - 90e6))
    yd = min(1e6 + 0.8 * p, yi)
    return (1 - damage) * yi + damage * yd


@pytest.mark.parametrize("p", [-1e9, 0.0, 1e6, 5e7, 3e8, 2e9, 5e10])
@pytest.mark.parametrize("damage", [0.0, 0.3, 1.0])
def test_collins_yield_surface_is_the_published_formula(p, damage):
    row = parameter_row(ROCK)
    assert collins.yield_stress(row, p, damage) == pytest.approx(collins_reference(p, damage), rel=1e-12)


def test_collins_limits():
    """Y(0) = Y0, dY/dP(0) = mu_i, Y -> Y_M at high pressure; fully damaged rock follows the friction line."""
    row = parameter_row(ROCK)
    assert collins.yield_stress(row, 0.0, 0.0) == 90e6
    dp = 1e3
    assert (collins.yield_stress(row, dp, 0.0) - 90e6) / dp == pytest.approx(2.0, rel=1e-5)
    assert collins.yield_stress(row, 1e14, 0.0) == pytest.approx(3.5e9, rel=1e-3)
    assert collins.yield_stress(row, 1e8, 1.0) == pytest.approx(1e6 + 0.8e8, rel=1e-12)


def test_every_registered_model_declares_the_slot_interface():
    from sphcore.physics.strength import YIELD_INPUTS

    for kind, mod in STRENGTH_MODELS.items():
        assert mod.KIND == kind and mod.Params.model_fields["kind"].default == kind
        assert set(mod.NEEDS) <= set(YIELD_INPUTS)
        assert isinstance(mod.HYPOELASTIC, bool) and callable(mod.parameters)
        assert mod.yield_factor is None or callable(mod.yield_factor)


def test_collins_plate_impact_returns_stress_to_the_pressure_dependent_surface(tmp_path):
    """1D plate impact of Collins rock: after every step sqrt(3 J2) = Y(p) on the plastic particles (the return
    reads the pressure array the step ends with), below it elsewhere; Y varies with p across the plastic zone."""
    strength = {"kind": "collins", **ROCK.model_dump(exclude={"kind"})}
    sc = example("plate_impact_hel", materials={"basalt": {"strength": strength}}, resolution={"dx": 0.001},
                 time={"t_end": 1.0e-5}, output={"snapshot_interval": 5e-6})
    res, rd = run(sc, tmp_path)
    assert res.status == "succeeded"
    snap = rd.snapshot(rd.n_snapshots - 1)
    S, p = snap["deviatoric_stress"], snap["pressure"]
    y = np.array([collins.yield_stress(parameter_row(ROCK), pi, 0.0) for pi in p])
    ratio = sqrt_3j2(S) / y  # sqrt(3 J2), J2 = 3/4 S_xx^2 in uniaxial strain
    assert ratio.max() <= 1.0 + 1e-12
    plastic = (ratio > 1.0 - 1e-9) & (snap["plastic_strain"] > 0)
    assert plastic.sum() >= 20
    assert y[plastic].max() > 1.5 * y[plastic].min()  # the surface moves with pressure
    assert y[plastic].max() > 1.0e9 > 90e6  # well above the cohesion: the friction term acts


def test_johnson_cook_bar_stays_on_or_inside_its_hardened_surface(tmp_path):
    """The Taylor bar at coarse resolution: sqrt(3 J2) never exceeds Y_JC of the particle's state; the foot hardens."""
    sc = example("taylor_bar", resolution={"dx": 0.0019}, time={"t_end": 2.0e-5}, output={"snapshot_interval": 1e-5})
    res, rd = run(sc, tmp_path)
    assert res.status == "succeeded"
    snap = rd.snapshot(rd.n_snapshots - 1)
    S = snap["deviatoric_stress"]
    seq = sqrt_3j2(S)
    row = parameter_row(JC)
    eps = snap["plastic_strain"]
    # the largest yield stress the particle's hardening allows: no rate or thermal factor below 1e7/s
    y_max = np.array([johnson_cook.flow_stress(row, 0.0, ep, 1e7) for ep in eps])
    assert (seq <= y_max * (1 + 1e-9)).all()
    assert eps.max() > 0.3 and seq.max() > 1.5 * 90e6


def test_a_plan_compiles_exactly_the_yield_models_its_materials_use():
    """The generated source of a scene holds the yield return of its own strength models and no other; an elastic
    scene has no yield return and no plastic strain, and only Johnson-Cook plans compute the strain rate."""
    from sphcore.codegen import generate
    from sphcore.schema.plan import resolve_plan

    def source(strength: dict) -> str:
        return generate(resolve_plan(example("plate_impact_hel", materials={"basalt": {"strength": strength}})))

    vm = source({"kind": "von_mises", "shear_modulus": 22.7e9, "yield_stress": 3.5e9})
    jc = source({"kind": "johnson_cook", "shear_modulus": 22.7e9})
    co = source({"kind": "collins", **ROCK.model_dump(exclude={"kind"})})
    el = source({"kind": "elastic", "shear_modulus": 22.7e9})
    assert "yield_factor_von_mises" in vm and "johnson_cook" not in vm and "collins" not in vm
    assert "yield_factor_johnson_cook" in jc and "eps_rate" in jc and "von_mises" not in jc
    assert "yield_factor_collins" in co and "eps_rate" not in co and "johnson_cook" not in co
    assert "yield_factor" not in el and "eps_p" not in el and "eps_rate" not in el
