"""Scene 1: hypervelocity impact, basalt on basalt at 5 km/s (3D, Tillotson, strength, fracture)."""

from __future__ import annotations

import numpy as np
from stability_helpers import check, hard, run

from sphcore.analytic import hugoniot_pressure
from sphcore.physics.eos import parameter_row as eos_row
from sphcore.physics.eos import tillotson


def basalt_hugoniot_pressure(material, up: float) -> float:
    """Planar Hugoniot pressure of the Tillotson material at particle velocity up."""
    par = eos_row(material.eos)
    return hugoniot_pressure(lambda rho, e: tillotson.pressure_sound(rho, e, par)[0], material.density, up)[0]


def test_hypervelocity_basalt_impact_stays_stable(tmp_path):
    sc = hard("hypervelocity_basalt", output={"snapshot_interval": 5e-8})  # the contact's peak is ~0.1 us wide
    result, rd = run(sc, tmp_path)
    # measured 2026-12-16 (dx = 1 mm, 2,104 particles): energy 2.4e-5, momentum 7.4e-16, q_min 0.24, nb 18..84,
    # dt ratio 0.042
    check(result, rd, energy=1e-4, momentum=5e-15, q_floor=0.15, nb=(8, 120), dt_floor=0.01)
    # symmetric impact at 5 km/s: u_p = 2.5 km/s, planar Tillotson Hugoniot 48.1 GPa
    p_h = basalt_hugoniot_pressure(sc.materials["basalt"], 2500.0)
    assert 47e9 < p_h < 49.5e9
    # On the axis the first contact is planar: the contact circle a = (2 R v t)^(1/2) grows faster than the
    # shock (da/dt = R v / a > U_s for the first ~0.3 us), so the block's top on-axis particles see the planar
    # Hugoniot state before any release reaches them. Measured 2026-12-16: peak 1.107 P_H at 0.45 us with
    # u_z = 2368 m/s (dx = 1 mm); at dx = 0.8 mm 1.162 P_H and 2533 m/s (snapshots every 25 ns; this test samples every 50 ns). The excess is
    # the start-up spike of two colliding free surfaces under artificial viscosity, which finer spacing resolves
    # rather than removes; 15 % bounds it at this resolution.
    x0 = rd.snapshot(0, ["position"])["position"]
    contact = (np.hypot(x0[:, 0], x0[:, 1]) < 0.75 * sc.resolution.dx) & (x0[:, 2] < 0) & (x0[:, 2] > -sc.resolution.dx)
    assert contact.sum() == 4  # the block's top layer on the axis: the lattice's four central columns
    early = [k for k in range(rd.n_snapshots) if rd.times()[k] <= 0.6e-6]
    p_contact = max(float(rd.snapshot(k, ["pressure"])["pressure"][contact].mean()) for k in early)
    u_contact = max(float(-rd.snapshot(k, ["velocity"])["velocity"][contact, 2].mean()) for k in early)
    print("contact p / P_H", p_contact / p_h, "u / u_p", u_contact / 2500.0)
    assert abs(p_contact / p_h - 1.0) < 0.15
    assert abs(u_contact / 2500.0 - 1.0) < 0.10
    last = rd.snapshot(rd.n_snapshots - 1, ["damage", "velocity"])
    frac = float(np.mean(last["damage"] > 0.99))
    print("fully damaged fraction", frac)
    assert 0.1 < frac < 1.0  # the block is shattering (measured 0.44 at 2 us), but not everywhere at once
    assert np.max(np.abs(last["velocity"])) < 5000.0  # nothing is faster than the impact
