"""1D validation against analytic solutions: Sod shock tube, elastic wave, Hugoniot elastic limit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenarios import example, run

from sphcore.analytic import elastic_wave, hugoniot_elastic_limit, measure_front, sod_l1_errors


def _sod(dx: float, tmp_path):
    sc = example(
        "sod_shock_tube",
        bodies=[
            {"name": "left", "material": "gas", "shape": {"kind": "box", "min": [-0.5], "max": [0.5]}, "pressure": 1.0, "dx": dx},
            {"name": "right", "material": "gas_right", "shape": {"kind": "box", "min": [0.5], "max": [1.5]}, "pressure": 0.1, "dx": 8 * dx},
        ],
        output={"snapshot_interval": 0.2},
    )
    result, rd = run(sc, tmp_path, f"sod_{dx}.h5")
    assert result.status == "succeeded"
    s = rd.snapshot(rd.n_snapshots - 1)
    assert rd.times()[-1] == pytest.approx(0.2, rel=1e-12)
    err = sod_l1_errors(s["position"][:, 0], s["density"], s["velocity"][:, 0], s["pressure"], 0.2)
    return err, result


def test_sod_converges_to_exact_riemann_solution(tmp_path):
    """L1 density error vs the exact solution at t = 0.2 decreases with resolution (observed order > 0.5)."""
    dxs = [0.005, 0.0025, 0.00125]
    errs = [_sod(dx, tmp_path)[0] for dx in dxs]
    l1 = [e["density"] for e in errs]
    # the shock and contact are captured over a few h: L1 of a few 1e-3 at 900 particles
    assert l1[-1] < 0.01, l1
    assert l1[0] > l1[1] > l1[2], l1
    print("Sod L1 density", dict(zip(dxs, l1)))
    order = math.log(l1[0] / l1[2]) / math.log(dxs[0] / dxs[2])
    assert 0.5 < order < 2.5, order
    assert errs[0]["pressure"] > errs[2]["pressure"] and errs[0]["velocity"] > errs[2]["velocity"]
    assert errs[-1]["pressure"] < 0.01 and errs[-1]["velocity"] < 0.02, errs[-1]


def test_sod_conserves_energy_and_momentum(tmp_path):
    err, result = _sod(0.0025, tmp_path)
    assert result.accuracy["energy_error"] < 1e-5  # second-order time error of a conservative scheme
    assert result.accuracy["momentum_drift"] < 1e-12


def test_elastic_wave_front_speed_and_stress(tmp_path):
    """Front at c_L t within 2 %, stress behind it rho c_L v0 within 3 % (physics.md 5(d))."""
    sc = example("elastic_wave_bar")
    result, rd = run(sc, tmp_path)
    assert result.status == "succeeded"
    mat = sc.materials["basalt"]
    ref = elastic_wave(mat.bulk_modulus(), mat.shear_modulus(), mat.density, 2.0)
    k = rd.n_snapshots - 1
    t = rd.times()[k]
    s = rd.snapshot(k)
    x = s["position"][:, 0]
    sigma = -s["pressure"] + s["deviatoric_stress"][:, 0, 0]
    front = measure_front(x, s["velocity"][:, 0], ahead=0.0, behind=2.0)
    print("elastic wave: front / c_L t", front["position"] / (ref["c_L"] * t))
    assert front["position"] / (ref["c_L"] * t) == pytest.approx(1.0, abs=0.02)
    behind = (x > 0.01) & (x < front["position"] - 0.02)
    assert behind.sum() > 50
    print("elastic wave: stress / rho c_L v0", -np.mean(sigma[behind]) / ref["stress"])
    assert -np.mean(sigma[behind]) / ref["stress"] == pytest.approx(1.0, abs=0.03)


def test_plate_impact_elastic_precursor_at_hel(tmp_path):
    """The elastic precursor of a 2 km/s basalt plate impact sits at (K + 4 mu/3) Y0/(2 mu) within 3 %."""
    sc = example("plate_impact_hel")
    result, rd = run(sc, tmp_path)
    assert result.status == "succeeded"
    mat = sc.materials["basalt"]
    hel = hugoniot_elastic_limit(mat.bulk_modulus(), mat.shear_modulus(), mat.strength.yield_stress)
    assert hel == pytest.approx(4.39e9, rel=2e-3)
    s = rd.snapshot(rd.n_snapshots - 1)
    x = s["position"][:, 0]
    comp = s["pressure"] - s["deviatoric_stress"][:, 0, 0]  # compressive longitudinal stress
    order = np.argsort(x)
    x, comp = x[order], comp[order]
    # elastic front: leading crossing of HEL/2; plastic front: leading crossing of (HEL + peak)/2
    x_e = measure_front(x, comp, ahead=0.0, behind=hel)["position"]
    peak = np.max(comp)
    assert peak > 2.0 * hel  # the impact is well above the elastic limit
    x_p = measure_front(x, comp, ahead=hel, behind=peak)["position"]
    assert x_e - x_p > 0.01  # the precursor runs ahead (c_L vs the plastic wave)
    window = (x > x_p + 0.3 * (x_e - x_p)) & (x < x_e - 0.3 * (x_e - x_p))
    assert window.sum() >= 10
    print("plate impact: precursor stress / HEL", np.median(comp[window]) / hel)
    assert np.median(comp[window]) / hel == pytest.approx(1.0, abs=0.03)


def test_adiabatic_compression_heats(tmp_path):
    """Uniform compression of an ideal gas: de/dt = -(p/rho) div v > 0 (physics.md finding 5)."""
    from sphcore.runner import setup

    sc = example(
        "sod_shock_tube",
        bodies=[{"name": "gas", "material": "gas", "shape": {"kind": "box", "min": [0.0], "max": [1.0]}, "pressure": 1.0, "dx": 0.01}],
        physics={"artificial_viscosity": {"kind": "none"}},
        boundaries={"periodic_x": [0.0, 1.0]},
    )
    sim = setup(sc)
    a = sim.arrays
    # v = -0.1 x is not periodic; use a periodic compression wave and look at its compressed half
    a["v"][:, 0] = -0.01 * np.sin(2 * np.pi * a["x"][:, 0])
    sim.evaluate()
    div_v = -0.01 * 2 * np.pi * np.cos(2 * np.pi * a["x"][:, 0])
    expected = -a["p"] / a["rho"] * div_v
    mask = np.abs(div_v) > 0.5 * 0.01 * 2 * np.pi
    assert np.all(np.sign(a["dedt"][mask]) == np.sign(expected[mask]))
    np.testing.assert_allclose(a["dedt"][mask], expected[mask], rtol=0.03)
