"""Planar shocks in solids: 1D plate impacts with the Tillotson EOS against Hugoniots computed from the EOS itself
(sphcore.analytic.hugoniot_pressure), the shock that starts the basalt impact. No strength, so the comparison is
with the EOS's own Rankine-Hugoniot states."""

from __future__ import annotations

import numpy as np
import pytest

from sphcore.analytic import hugoniot_pressure, impedance_match
from sphcore.physics.eos import parameter_row as eos_row
from sphcore.physics.eos import tillotson
from sphcore.io import ResultReader
from sphcore.runner import run_scenario
from sphcore.schema import Scenario

DX = 2e-4


def eos_of(sc: Scenario, name: str):
    mat = sc.materials[name]
    par = eos_row(mat.eos)
    return (lambda rho, e: tillotson.pressure_sound(rho, e, par)[0]), mat.density


def plate_impact(flyer: str, target: str, v: float, t_end: float) -> Scenario:
    fluid = {"strength": {"kind": "none"}, "fracture": {"kind": "none"}}
    mats = {"flyer": dict(preset=flyer, **fluid), "target": dict(preset=target, **fluid)}
    return Scenario.model_validate({
        "name": f"{flyer}_on_{target}_{v:g}", "dim": 1, "materials": mats,
        "bodies": [
            {"name": "flyer", "material": "flyer", "shape": {"kind": "box", "min": [-0.04], "max": [0.0]},
             "velocity": [v], "dx": DX},
            {"name": "target", "material": "target", "shape": {"kind": "box", "min": [0.0], "max": [0.04]}, "dx": DX},
        ],
        "physics": {"artificial_viscosity": {"kind": "monaghan", "alpha": 1.0, "beta": 2.0}},
        "resolution": {"dx": DX, "h_over_dx": 1.3, "kernel": "cubic_spline"},
        "integrator": {"scheme": "predictor_corrector", "courant": 0.3},
        "time": {"t_end": t_end}, "output": {"snapshot_interval": t_end}, "seed": 1,
    })


def shocked_states(sc: Scenario, tmp_path, ref: dict):
    """Mean velocity and pressure of the middle half of each shocked region (contact to shock front)."""
    out = tmp_path / f"{sc.name}.h5"
    result = run_scenario(sc, out)
    assert result.status == "succeeded", result.diagnostic
    with ResultReader(out) as rd:
        s = rd.snapshot(rd.n_snapshots - 1)
        t = float(rd.times()[-1])
    x, u, p = s["position"][:, 0], s["velocity"][:, 0], s["pressure"]
    xc = ref["u"] * t
    regions = {"target": (xc, ref["shock_speed_target"] * t), "flyer": ((sc.bodies[0].velocity[0] - ref["shock_speed_flyer"]) * t, xc)}
    states = {}
    for name, (a, b) in regions.items():
        sel = (x > a + 0.25 * (b - a)) & (x < b - 0.25 * (b - a))
        assert sel.sum() >= 10, (name, int(sel.sum()))
        states[name] = (float(np.mean(u[sel])), float(np.mean(p[sel])))
    return states, result


@pytest.mark.parametrize("v", [1000.0, 3000.0, 5000.0])
def test_symmetric_basalt_impact_on_the_tillotson_hugoniot(v, tmp_path):
    """Basalt on basalt: both plates at u = v/2, at the Hugoniot pressure of the basalt Tillotson EOS, within 3 %."""
    sc = plate_impact("basalt", "basalt", v, 2.5e-6)
    basalt = eos_of(sc, "target")
    p_h, us = hugoniot_pressure(*basalt, 0.5 * v)
    ref = {"u": 0.5 * v, "p": p_h, "shock_speed_target": us, "shock_speed_flyer": us}
    states, _ = shocked_states(sc, tmp_path, ref)
    print(f"v = {v:g}: P_H {p_h / 1e9:.3f} GPa, U_s {us:.0f} m/s; measured", {k: (u, p / 1e9) for k, (u, p) in states.items()})
    for name, (u, p) in states.items():
        assert u == pytest.approx(0.5 * v, rel=0.03), name
        assert p == pytest.approx(p_h, rel=0.03), name


def test_nylon_on_basalt_at_3_2_km_s_matches_the_impedance_match(tmp_path):
    """The projectile shock of Nakamura & Fujiwara: nylon on basalt at 3.2 km/s, contact velocity and pressure of the
    two Hugoniots' intersection, within 3 % in both plates."""
    sc = plate_impact("nylon", "basalt", 3200.0, 2.5e-6)
    ref = impedance_match(eos_of(sc, "flyer"), eos_of(sc, "target"), 3200.0)
    states, _ = shocked_states(sc, tmp_path, ref)
    print(f"impedance match u {ref['u']:.1f} m/s, p {ref['p'] / 1e9:.3f} GPa; measured", states)
    for name, (u, p) in states.items():
        assert u == pytest.approx(ref["u"], rel=0.03), name
        assert p == pytest.approx(ref["p"], rel=0.03), name
