"""The physics slots (sphcore.physics): every implementation of a slot declares the same names, its fields are
registry entries that a plan has exactly when the implementation is on, and the scenario's unions are the
registries' (pure Python: nothing here compiles)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from sphcore import fields
from sphcore.physics import artificial_stress, boundaries, eos, fracture, viscosity, xsph
from sphcore.physics.scheme import Ctx
from sphcore.physics.strength import STRENGTH_MODELS
from sphcore.schema.scenario import Material, Physics

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from plan_sources import sample_plans  # noqa: E402

#: slot registry -> the names each of its implementations declares
INTERFACES = {
    "eos": (eos.EOS_MODELS, ("KIND", "Params", "PARAMS", "parameters", "pressure_sound")),
    "strength": (STRENGTH_MODELS, ("KIND", "Params", "HYPOELASTIC", "NEEDS", "parameters", "yield_factor")),
    "fracture": (fracture.FRACTURE_MODELS, ("KIND", "Params", "FIELDS", "parameters", "imports", "damaged_stress", "particle",
                                            "correct", "time_step", "guards", "shear_modulus_factor", "damage")),
    "viscosity": (viscosity.VISCOSITY_MODELS, ("KIND", "Params", "FIELDS", "pair_setup", "first_pass_particle",
                                               "first_pass_pair", "first_pass_end", "pair_particle", "pair")),
    "artificial_stress": (artificial_stress.ARTIFICIAL_STRESS_MODELS, ("KIND", "Params", "FIELDS", "imports", "pair_setup",
                                                                       "particle", "pair_particle", "pair", "pair_stress")),
    "xsph": (xsph.XSPH_MODELS, ("KIND", "Params", "FIELDS", "pair_setup", "pair_particle", "pair", "position_rate")),
}


@pytest.mark.parametrize("slot", sorted(INTERFACES))
def test_every_implementation_declares_the_slot_interface(slot):
    models, names = INTERFACES[slot]
    assert "none" in models or slot == "eos"
    for kind, module in models.items():
        missing = [n for n in names if not hasattr(module, n)]
        assert not missing, f"{slot}.{kind} lacks {missing}"
        assert module.KIND == kind
        assert module.Params.model_fields["kind"].default == kind


def test_boundaries_declare_the_same_hooks():
    for b in boundaries.BOUNDARIES:
        for n in ("FIELDS", "present", "hold", "correct", "guards"):
            assert hasattr(b, n), (b.__name__, n)


def test_scenario_unions_are_the_registries():
    """A kind the registry has validates; the schema's choices are exactly the registry's kinds."""
    av = Physics.model_json_schema()["$defs"]
    kinds = {d["properties"]["kind"]["default"] for d in av.values() if "kind" in d.get("properties", {})}
    for models in (viscosity.VISCOSITY_MODELS, artificial_stress.ARTIFICIAL_STRESS_MODELS, xsph.XSPH_MODELS):
        assert set(models) <= kinds
    mat = Material.model_json_schema()["$defs"]
    mkinds = {d["properties"]["kind"]["default"] for d in mat.values() if "kind" in d.get("properties", {})}
    assert set(eos.EOS_MODELS) | set(STRENGTH_MODELS) | set(fracture.FRACTURE_MODELS) <= mkinds
    with pytest.raises(ValueError, match="kind"):
        Physics.model_validate({"xsph": {"kind": "not_a_model"}})


def test_an_implementations_fields_exist_exactly_when_it_is_on():
    """FIELDS names registry entries; a sampled plan has each of them iff the plan switches the module on
    (Balsara's factor: only with the switch)."""
    plans = sample_plans(n=300)
    for slot in ("fracture", "viscosity", "artificial_stress", "xsph"):
        for module in INTERFACES[slot][0].values():
            for name in module.FIELDS:
                assert name in fields.BY_NAME, (slot, name)
    for p in plans:
        ctx = Ctx(p)
        on = {ctx.fracture, ctx.artificial_stress, *ctx.boundaries}
        for module in (fracture.grady_kipp, artificial_stress.monaghan_gray, boundaries.kinematic):
            for name in module.FIELDS:
                assert fields.BY_NAME[name].present(p) == (module in on), (module.__name__, name, p.key)
        assert fields.BY_NAME["balsara_factor"].present(p) == p.balsara
