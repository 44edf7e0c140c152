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
    assert result.status == "succeeded", (result.error, result.diagnostic)
    assert result.steps >= 100_000  # t_end / fixed_dt, plus the steps that land on snapshot times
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
    # The mode decays as the artificial viscosity says. For a smooth 1D flow Monaghan's linear term is a viscosity
    # nu = alpha c h / 2 (expand v_ij about the pair's midpoint; the kernel moment int s W'(s) ds = -1), acting on
    # approaching pairs only, i.e. in the compressing half of each period: nu_eff = alpha c h / 4, with c the bulk
    # sound speed the AV uses (1 here). The first free-free mode, k = pi / L, then loses its energy at
    # nu_eff k^2 = 2.005e-4 per unit time. Measured 2026-12-16 from the kinetic-energy peak of each period after
    # the first five: 2.046e-4 (+2 %; alpha = 0.05 gives 1.116e-4 against 1.003e-4).
    t = s["time"]
    period = 2 * 40.0 / np.sqrt((1.0 + 4.0 / 3.0 * 0.3) / 1.0)  # 2 L / c_L
    window = (t // period).astype(int)
    peaks = [(t[window == w][np.argmax(ke[window == w])], ke[window == w].max()) for w in range(5, window.max())]
    tp, kp = np.array(peaks).T
    rate = -np.polyfit(tp, np.log(kp), 1)[0]
    alpha, h = sc.physics.artificial_viscosity.alpha, sc.resolution.h_over_dx * sc.resolution.dx
    c, k = 1.0, np.pi / 40.0  # sqrt(K / rho); the bar's length 40
    predicted = alpha * c * h * k**2 / 4
    print("mode energy decay rate", rate, "predicted", predicted)
    assert abs(rate / predicted - 1.0) < 0.15
