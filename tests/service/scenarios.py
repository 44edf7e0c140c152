"""Tiny scenarios for service tests (1D Sod tube, ~100-250 particles, well under 2 s per job)."""

from __future__ import annotations

import copy


def sod(dx: float = 0.01, t_end: float = 0.05, interval: float = 0.01, **extra) -> dict:
    sc = {
        "name": "tiny_sod", "dim": 1,
        "materials": {"gas": {"preset": "ideal_gas", "density": 1.0, "eos": {"kind": "ideal_gas", "gamma": 1.4}},
                      "gas_right": {"preset": "ideal_gas", "density": 0.125, "eos": {"kind": "ideal_gas", "gamma": 1.4}}},
        "bodies": [
            {"name": "left", "material": "gas", "shape": {"kind": "box", "min": [-0.5], "max": [0.5]},
             "pressure": 1.0, "dx": dx},
            {"name": "right", "material": "gas_right", "shape": {"kind": "box", "min": [0.5], "max": [1.5]},
             "pressure": 0.1, "dx": 8 * dx},
        ],
        # variable h, as examples/sod_shock_tube.json: with fixed h each body keeps h = 1.5 of its own spacing, the
        # first right particle sees the 8x denser left gas through the pair-averaged h, and the number-density
        # continuity drives its density to zero as the left gas expands (docs/physics.md section 3)
        "resolution": {"dx": dx, "h_over_dx": 1.5, "variable_h": True},
        "time": {"t_end": t_end},
        "output": {"snapshot_interval": interval},
    }
    for k, v in extra.items():
        sc[k] = v
    return copy.deepcopy(sc)


def failing() -> dict:
    """Trips the energy guard within a few steps: the run ends failed with a diagnostic."""
    return sod(t_end=0.05, guards={"max_energy_error": 1e-12})
