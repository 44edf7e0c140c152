"""Scene 9: degenerate input is rejected at validation with a message naming the field, or handled
(never a crash or a NaN)."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from sphcore.particles import GeometryError
from sphcore.runner import setup
from sphcore.schema import Scenario

GAS = {"preset": "ideal_gas", "density": 1.0, "eos": {"kind": "ideal_gas", "gamma": 1.4}}


def scene(**over) -> dict:
    d = {
        "dim": 2,
        "materials": {"gas": dict(GAS)},
        "bodies": [{"name": "a", "material": "gas", "shape": {"kind": "box", "min": [0.0, 0.0], "max": [0.1, 0.1]}, "pressure": 1.0}],
        "resolution": {"dx": 0.01},
        "time": {"t_end": 0.01},
        "output": {"snapshot_interval": 0.005},
    }
    d.update(over)
    return d


def rejected(d: dict) -> str:
    with pytest.raises(ValidationError) as err:
        Scenario.model_validate(d)
    return str(err.value)


@pytest.mark.parametrize("rho", [0.0, -1.0])
def test_zero_or_negative_density_rejected(rho):
    d = scene()
    d["materials"]["gas"]["density"] = rho
    msg = rejected(d)
    assert "materials.gas" in msg and "density" in msg and "greater than 0" in msg


def test_negative_gas_pressure_rejected():
    d = scene()
    d["bodies"][0]["pressure"] = -1.0
    assert "bodies[0].pressure: an ideal gas cannot hold a negative pressure" in rejected(d)


def test_unstable_fixed_time_step_rejected():
    d = scene(integrator={"fixed_dt": 1.0})  # c = 1.18 m/s, h = 0.013 m: the limit is 0.011 s
    msg = rejected(d)
    assert "integrator.fixed_dt" in msg and "stability limit" in msg and "'a'" in msg
    d = scene(integrator={"fixed_dt": 0.003})  # Courant number 0.27 is accepted
    Scenario.model_validate(d)


def test_zero_volume_body_rejected():
    d = scene()
    d["bodies"][0]["shape"]["max"] = [0.0, 0.1]
    assert "bodies[0].shape: every min must be below its max" in rejected(d)


def test_overlapping_bodies_rejected_naming_both():
    d = scene()
    d["bodies"].append({"name": "b", "material": "gas", "shape": {"kind": "sphere", "center": [0.1, 0.1], "radius": 0.03}, "pressure": 1.0})
    sc = Scenario.model_validate(d)
    with pytest.raises(GeometryError) as err:
        setup(sc)
    assert err.value.loc == ("bodies", 1, "shape") and "'b' overlaps body 'a'" in str(err.value)


def test_empty_deposit_rejected():
    sc = Scenario.model_validate(scene(deposits=[{"center": [5.0, 5.0], "radius": 0.01, "energy": 1.0}]))
    with pytest.raises(GeometryError) as err:
        setup(sc)
    assert err.value.loc == ("deposits", 0, "radius")


def test_initial_damage_needs_a_fracture_model():
    d = scene()
    d["bodies"][0]["initial_damage"] = 1.0
    assert "bodies[0].initial_damage: material 'gas' has no fracture model" in rejected(d)


def test_coincident_particles_are_handled():
    """Two particles at the same point: the pair gradient is zero (r < 1e-12 h), the pair still counts in
    density and viscosity; nothing becomes non-finite and the run goes on."""
    sc = Scenario.model_validate(scene())
    sim = setup(sc)
    a = sim.arrays
    a["x"][1] = a["x"][0]
    a["v"][1] = [0.5, 0.0]  # and approaching-or-not is ill defined at r = 0
    sim.evaluate()
    for k in ("dvdt", "dedt", "drhodt", "p", "cs"):
        assert np.all(np.isfinite(a[k])), k
    steps, code, bad = sim.advance(50, 0.01)
    assert code == 0 and steps > 0
    for k in ("x", "v", "rho", "e"):
        assert np.all(np.isfinite(a[k])), k
    assert np.linalg.norm(a["x"][1] - a["x"][0]) > 0.0  # they separated
