"""Scene 7: 100,000 steps of an oscillating elastic bar; bounded energy drift."""

from __future__ import annotations

import time

import numpy as np
from stability_helpers import hard, run


def test_hundred_thousand_steps_energy_drift_bounded(tmp_path):
    sc = hard("long_run_bar_1d")
    t0 = time.perf_counter()
    result, rd = run(sc, tmp_path)
    wall = time.perf_counter() - t0
    assert result.steps >= 100_000 or result.status == "failed" and result.diagnostic["quantity"] == "max_steps"
    assert result.steps >= 99_990
    print("steps", result.steps, "wall", wall, "stepping", result.cost["stepping_seconds"])
    assert result.cost["stepping_seconds"] < 60.0  # measured ~4 s
    s = rd.series()
    E = s["total_energy"]
    ke = s["kinetic_energy"]
    osc = ke.max()  # the oscillation energy is the scale
    drift = np.abs(E - E[0]).max() / osc
    print("energy drift / oscillation energy", drift, "final", (E[-1] - E[0]) / osc)
    assert drift < 2e-3  # measured 4.5e-4 over 1e5 steps
    assert np.all(np.isfinite(E))
    assert np.abs(s["momentum"][:, 0]).max() < 1e-12 * np.sum(rd.snapshot(0, ["mass"])["mass"]) * 0.02
    q = s["min_pair_distance_over_h"][1:]
    assert q.min() > 0.5  # measured 0.62 (dx/h = 0.77 at rest; 0.16 without AV: pairing)
    # it kept oscillating: the weak AV damps the mode slowly (KE peak in the last tenth: 2.7e-4 of the first)
    late = ke[-len(ke) // 10:]
    assert late.max() > 5e-5 * osc
