"""Scene 6: high material contrast, an iron disc into a foam 156 times lighter."""

from __future__ import annotations

import numpy as np
from stability_helpers import check, hard, run


def test_iron_into_foam_keeps_the_interface(tmp_path):
    sc = hard("iron_into_foam_2d", resolution={"variable_h": True})
    assert sc.materials["iron"].density / sc.materials["foam"].density > 100
    result, rd = run(sc, tmp_path)
    # measured (1,252 particles): energy 9e-7, momentum 1.5e-15, q_min 0.20, nb 5..28, dt ratio 0.56
    check(result, rd, energy=1e-4, momentum=1e-12, q_floor=0.1, nb=(3, 45), dt_floor=0.3)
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
    assert abs((500 - speeds[-1]) / (500 - v_snow) - 1.0) < 0.3  # measured 6.8 vs 7.5 m/s
