"""Scene 2: tensile instability of a plate in tension, without and with artificial stress.

The rubber rings (both ways) are covered by tests/core/test_validation_2d.py; this adds a free plate
stretched to ~20 % strain that must spring back elastically.
"""

from __future__ import annotations

import numpy as np
from stability_helpers import check, hard, run

DX = 0.0005


def clumping(rd):
    """Per snapshot: (smallest nearest-neighbour distance / dx, fraction of particles closer than 0.6 dx)."""
    out = []
    for k in range(rd.n_snapshots):
        x = rd.snapshot(k, ["position"])["position"]
        d = np.sqrt(((x[:, None] - x[None]) ** 2).sum(-1))
        np.fill_diagonal(d, np.inf)
        nn = d.min(axis=1)
        out.append((nn.min() / DX, float(np.mean(nn < 0.6 * DX))))
    return np.array(out)


def _plate(tmp_path, with_stress: bool, pairs: str = "all"):
    if with_stress:
        over = {"physics": {"artificial_stress": {"kind": "monaghan_gray", "epsilon": 0.3, "n": 4, "pairs": pairs}}}
    else:
        over = {"physics": {"artificial_stress": {"kind": "none"}}}
    sc = hard("plate_in_tension", **over)
    return run(sc, tmp_path, f"plate_{with_stress}_{pairs}.h5")


def test_plate_in_tension_with_artificial_stress_springs_back_without_clumping(tmp_path):
    result, rd = _plate(tmp_path, True)
    # measured 2026-12-16: energy 1.3e-5, momentum 7.0e-18, q_min 0.20, nb 5..31, dt ratio 0.89
    check(result, rd, energy=5e-5, momentum=5e-15, q_floor=0.1, nb=(3, 40), dt_floor=0.3)
    c = clumping(rd)
    half = [rd.snapshot(k, ["position"])["position"][:, 0].max() for k in (0, rd.n_snapshots - 1)]
    print("nn_min/dx", c[:, 0].min(), "clumped", c[:, 1].max(), "half-length", half)
    assert c[:, 1].max() < 0.12  # measured 0.09 (in the compressive rebound; none in tension)
    assert c[:, 0].min() > 0.25  # measured 0.29
    assert abs(half[1] / half[0] - 1.0) < 0.05  # back to its length after one period (measured +2.7 %)


def test_plate_in_tension_without_artificial_stress_clumps(tmp_path):
    result, rd = _plate(tmp_path, False)
    assert result.status == "succeeded"  # it does not blow up: it clumps and stays stretched
    c = clumping(rd)
    half = [rd.snapshot(k, ["position"])["position"][:, 0].max() for k in (0, rd.n_snapshots - 1)]
    print("nn_min/dx", c[:, 0].min(), "clumped", c[:, 1].max(), "half-length", half)
    assert c[:, 1].max() > 0.2  # measured 0.27: a quarter of the particles pair up
    assert c[:, 0].min() < 0.25  # measured 0.12
    assert half[1] / half[0] - 1.0 > 0.08  # stays stretched (measured +11.6 %): the clumps act as cracks


def test_artificial_stress_on_closer_pairs_only_does_not_stop_clumping_at_large_stretch(tmp_path):
    """The limit of pairs = "closer" (the Gray plate's form, made for small-strain vibration): stretched 20 %,
    the nearest pairs start beyond the initial spacing, where the term is zero, and they pair up before it
    acts. Measured: 23 % of the particles clumped (27 % without artificial stress, 9 % with Monaghan's form)."""
    result, rd = _plate(tmp_path, True, "closer")
    assert result.status == "succeeded"
    c = clumping(rd)
    print("nn_min/dx", c[:, 0].min(), "clumped", c[:, 1].max())
    assert c[:, 1].max() > 0.15
