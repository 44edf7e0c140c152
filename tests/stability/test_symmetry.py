"""Scene 8: a head-on impact of two identical discs stays mirror-symmetric."""

from __future__ import annotations

import numpy as np
from stability_helpers import check, hard, run


def mirror_pairs(x):
    """Index of each particle's mirror image about x = 0 (matched on the initial lattice)."""
    key = {(round(a, 9), round(b, 9)): i for i, (a, b) in enumerate(x)}
    return np.array([key[(round(-a, 9), round(b, 9))] for a, b in x])


def test_head_on_impact_stays_mirror_symmetric(tmp_path):
    sc = hard("symmetric_discs_2d")
    result, rd = run(sc, tmp_path)
    # measured 2026-12-16 (632 particles): energy 1.4e-6, momentum 5.3e-17, q_min 0.50, nb 10..23, dt ratio 0.95
    check(result, rd, energy=6e-6, momentum=5e-15, q_floor=0.3, nb=(5, 40), dt_floor=0.3)
    x0 = rd.snapshot(0, ["position"])["position"]
    mir = mirror_pairs(x0)
    dx = sc.resolution.dx
    errs = []
    for k in range(rd.n_snapshots):
        s = rd.snapshot(k, ["position", "velocity", "pressure"])
        x, v = s["position"], s["velocity"]
        ex = np.max(np.abs(x[:, 0] + x[mir, 0])) + np.max(np.abs(x[:, 1] - x[mir, 1]))
        ev = np.max(np.abs(v[:, 0] + v[mir, 0])) + np.max(np.abs(v[:, 1] - v[mir, 1]))
        ep = np.max(np.abs(s["pressure"] - s["pressure"][mir])) / max(np.abs(s["pressure"]).max(), 1.0)
        errs.append((ex / dx, ev / 300.0, ep))
    errs = np.array(errs)
    print("symmetry error per snapshot (position/dx, velocity/v0, pressure/p_max)", errs.tolist())
    # round-off only: measured position 1e-13 dx, velocity 1e-12 v0 after the contact
    assert errs[:, 0].max() < 1e-8
    assert errs[:, 1].max() < 1e-8
    assert errs[:, 2].max() < 1e-8
    # the discs did collide: by t_end the contact has stopped the left disc's centre of mass (300 m/s at the
    # start; measured 2026-12-16: 265 / 190 / 95 / 11 m/s at 5 / 10 / 15 / 20 us), and it has not yet rebounded
    s = rd.snapshot(rd.n_snapshots - 1, ["velocity", "mass"])
    left = x0[:, 0] < 0
    assert abs(np.average(s["velocity"][left, 0], weights=s["mass"][left])) < 0.1 * 300.0


def test_head_on_impact_of_two_spheres_stays_mirror_symmetric_in_3d(tmp_path):
    sc = hard("symmetric_spheres_3d")
    result, rd = run(sc, tmp_path)
    # measured 2026-12-16 (1104 particles): energy 1.3e-6, momentum 9.2e-18, q_min 0.31 (at the contact), nb 31..81,
    # dt ratio 0.92
    check(result, rd, energy=6e-6, momentum=5e-15, q_floor=0.2, nb=(10, 120), dt_floor=0.3)
    x0 = rd.snapshot(0, ["position"])["position"]
    key = {tuple(np.round(p, 9)): i for i, p in enumerate(x0)}
    mir = np.array([key[(round(-a, 9), round(b, 9), round(c, 9))] for a, b, c in x0])
    dx = sc.resolution.dx
    worst = 0.0
    for k in range(rd.n_snapshots):
        s = rd.snapshot(k, ["position", "velocity"])
        x, v = s["position"], s["velocity"]
        ex = np.max(np.abs(x[:, 0] + x[mir, 0])) + np.max(np.abs(x[:, 1:] - x[mir, 1:]))
        ev = np.max(np.abs(v[:, 0] + v[mir, 0])) + np.max(np.abs(v[:, 1:] - v[mir, 1:]))
        worst = max(worst, ex / dx, ev / 300.0)
    print("3D mirror error (max of position/dx, velocity/v0):", worst)
    assert worst < 1e-8
    s = rd.snapshot(rd.n_snapshots - 1, ["velocity", "mass"])
    left = x0[:, 0] < 0
    assert np.average(s["velocity"][left, 0], weights=s["mass"][left]) < 250.0  # the contact decelerated them
