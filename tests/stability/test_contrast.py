"""Scene 6: high material contrast, an iron disc into a foam 156 times lighter."""

from __future__ import annotations

import numpy as np
from stability_helpers import check, hard, run


def test_iron_into_foam_keeps_the_interface(tmp_path):
    sc = hard("iron_into_foam_2d", resolution={"variable_h": True})
    assert sc.materials["iron"].density / sc.materials["foam"].density > 100
    result, rd = run(sc, tmp_path)
    # measured 2026-12-16 (1,252 particles): energy 1.8e-6, momentum 2.8e-16, q_min 0.056, nb 7..26, dt ratio 1.00.
    # The closest pair is two foam particles 2.5 h ahead of the disc, in foam shocked to 4.2 rho0, which close to
    # q = 0.057 at 9 us over 3 us at 4-35 m/s while sliding past each other at 40 m/s, and part again (q = 0.22 at
    # 11 us). Between equal masses the pair force is the same in the Hu & Adams and the mass-weighted form; the
    # number-density continuity keeps the shocked foam's density (and so its pressure) at what its particle spacing
    # gives, where the volume-weighted one overestimated it through the shock (issue #15) and held pairs apart
    # (q_min 0.20). A pairing instability would lock such pairs: at the end no pair is closer than 0.15 h.
    m = check(result, rd, energy=8e-6, momentum=5e-15, q_floor=0.03, nb=(3, 45), dt_floor=0.3)
    assert rd.series()["min_pair_distance_over_h"][-1] > 0.15, m  # measured 0.23
    r0 = 0.002
    first = rd.snapshot(0, ["mass", "material_id"])
    iron = first["material_id"] == first["material_id"].max()  # materials are numbered alphabetically
    m_iron = first["mass"][iron].sum()
    gaps, speeds, ys = [], [], []
    for k in range(rd.n_snapshots):
        s = rd.snapshot(k, ["position", "velocity"])
        c = np.average(s["position"][iron], axis=0, weights=first["mass"][iron])
        gaps.append(np.sqrt(((s["position"][~iron] - c) ** 2).sum(1)).min() - np.sqrt(((s["position"][iron] - c) ** 2).sum(1)).max())
        speeds.append(-np.average(s["velocity"][iron, 1], weights=first["mass"][iron]))
        ys.append(c[1])
    print("gap foam-iron [mm]", (np.array(gaps) * 1e3).round(3), "speed", np.round(speeds, 2))
    assert min(gaps) > 0.0  # no foam particle inside the disc (measured gap >= 0.34 mm = 0.7 dx)
    # snowplow: the disc sweeps up a foam column of width 2 r: v = v0 / (1 + rho_f 2 r depth / M)
    depth = r0 - ys[-1]
    v_snow = 500.0 / (1.0 + 50.0 * 2 * r0 * depth / m_iron)
    print("depth", depth, "dv SPH", 500 - speeds[-1], "dv snowplow", 500 - v_snow)
    assert abs((500 - speeds[-1]) / (500 - v_snow) - 1.0) < 0.3  # measured 8.9 vs 7.2 m/s
