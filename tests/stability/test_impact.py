"""Scene 1: hypervelocity impact, basalt on basalt at 5 km/s (3D, Tillotson, strength, fracture)."""

from __future__ import annotations

import numpy as np
from stability_helpers import check, hard, run

from sphcore.analytic import hugoniot_pressure
from sphcore.eos import eos_row, tillotson


def basalt_hugoniot_pressure(material, up: float) -> float:
    """Planar Hugoniot pressure of the Tillotson material at particle velocity up."""
    par = eos_row(material.eos)
    return hugoniot_pressure(lambda rho, e: tillotson(rho, e, par)[0], material.density, up)[0]


def test_hypervelocity_basalt_impact_stays_stable(tmp_path):
    sc = hard("hypervelocity_basalt")
    result, rd = run(sc, tmp_path)
    # measured (dx = 1 mm, 2,104 particles): energy 3.0e-5, momentum 1.2e-15, q_min 0.27, nb 18..84, dt ratio 0.038
    check(result, rd, energy=1e-3, momentum=1e-12, q_floor=0.15, nb=(8, 120), dt_floor=0.01)
    # symmetric impact at 5 km/s: u_p = 2.5 km/s, planar Tillotson Hugoniot 48.1 GPa
    p_h = basalt_hugoniot_pressure(sc.materials["basalt"], 2500.0)
    assert 47e9 < p_h < 49.5e9
    p_max = max(float(rd.snapshot(k, ["pressure"])["pressure"].max()) for k in range(rd.n_snapshots))
    print("p_max / P_H", p_max / p_h)
    # measured 1.72: the contact ring of a sphere on a plane overshoots the planar value (and SPH smears it)
    assert 0.7 * p_h < p_max < 2.0 * p_h
    last = rd.snapshot(rd.n_snapshots - 1, ["damage", "velocity"])
    frac = float(np.mean(last["damage"] > 0.99))
    print("fully damaged fraction", frac)
    assert 0.1 < frac < 1.0  # the block is shattering (measured 0.44 at 2 us), but not everywhere at once
    assert np.max(np.abs(last["velocity"])) < 5000.0  # nothing is faster than the impact
