"""The wide particles' pass finds the same pairs as a grid sized by the largest h (sphcore.neighbours).

The basalt impact's plan on a random cloud of its particles with log-normal h (sigma 0.35: about a third above
WIDE_H = 1.1 times the mean h, hence wide) and a clump of ten adjacent particles at 3 times the median h (pairs
between wide particles): the symmetric pair pass on the plan's grid (narrow particles in cells of side WIDE_H x
mean h x support, wide ones in their own pass) gives the rates of the pass on a grid that bins every particle in cells sized by the
largest h, to round-off (the sums are taken in another order), and the same neighbour counts exactly."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios import example
from sphcore import codegen
from sphcore.neighbours import WIDE_H, grid_h
from sphcore.runner import setup

RATES = ("dvdt", "drhodt", "dedt", "dhdt", "omg", "gradv", "mumax")


@pytest.fixture(scope="module")
def widened():
    sim = setup(example("basalt_impact"))  # plan of the example; state replaced below
    assert codegen.wide_split(sim.plan)
    rng = np.random.default_rng(11)
    x, h = sim.arrays["x"], sim.arrays["h"]
    # a random cloud (no lattice: pairs at every distance up to the cutoff) with a long tail of h
    x[:] = rng.uniform(-0.03, 0.03, size=x.shape)
    h[:] = 2.6e-3 * rng.lognormal(0.0, 0.35, size=h.shape)
    clump = np.argsort(np.linalg.norm(x - x[7], axis=1))[:10]
    h[clump] = 3.0 * np.median(h)  # pairs between wide particles
    sim.evaluate()  # stresses, sound speeds, lagged dh/dt on this state
    return sim, {k: v.copy() for k, v in sim.arrays.items()}


def rates_on(sim, saved, wide_ratio):
    for k, v in saved.items():
        sim.arrays[k][...] = v
    g = sim.cell_grid(wide_ratio=wide_ratio)
    sim.call("pair_pass", t=sim.t, **g)
    cells = int(np.prod(g["ncell"]))
    out = {k: sim.arrays[k].copy() for k in RATES + ("nnb", "rmin")}
    return out, int(g["start"][cells + 1] - g["start"][cells]), float(g["size"][0])


def test_wide_pass_gives_the_rates_of_the_full_grid(widened):
    sim, saved = widened
    full, nwide_full, side_full = rates_on(sim, saved, np.inf)
    split, nwide, side = rates_on(sim, saved, None)
    h = saved["h"]
    assert nwide_full == 0 and nwide == np.count_nonzero(h > grid_h(h, WIDE_H)) > 50 and side < 0.7 * side_full
    assert np.array_equal(split["nnb"], full["nnb"])
    assert split["rmin"].min() == full["rmin"].min()
    for k in RATES:
        scale = np.abs(full[k]).max()
        assert scale > 0.0, k
        # every rate is a sum of O(100) terms, none larger than the largest rate times the neighbour count
        assert np.abs(split[k] - full[k]).max() <= 1e-12 * scale * full["nnb"].max(), k
