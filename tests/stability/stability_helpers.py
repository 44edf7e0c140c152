"""Helpers for the hard-case stability tests (issue #6): load examples/hard/*.json, run, measure.

Every test reports numbers, not "it ran": ``measure`` returns the figures docs/stability.md quotes
(energy error, momentum drift, minimum pair distance over h, neighbour range, smallest time step over
the first one) and ``check`` asserts them against the stated bounds.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from sphcore.io import ResultReader
from sphcore.runner import run_scenario
from sphcore.schema import Scenario
from sphcore.schema.scenario import merge_overrides

HARD = Path(__file__).resolve().parents[2] / "examples" / "hard"


merge = merge_overrides  # one definition: the schema's preset/override rule


def raw(name: str) -> dict:
    return json.loads((HARD / f"{name}.json").read_text())


def hard(name: str, **over) -> Scenario:
    """A hard example with nested overrides."""
    return Scenario.model_validate(merge(raw(name), over))


def run(sc: Scenario, tmp_path: Path, name: str = "result.h5"):
    out = tmp_path / name
    return run_scenario(sc, out), ResultReader(out)


def dt_ratio(rd: ResultReader) -> float:
    """Smallest dt over the first step's dt, ignoring the steps shortened to land on a snapshot time."""
    s = rd.series()
    t, dt = s["time"][1:], s["dt"][1:]
    snap = rd.times()
    landing = np.isclose(t[:, None], snap[None, :], rtol=1e-12, atol=0.0).any(axis=1)
    keep = ~(landing | np.roll(landing, -1))
    keep[-1] = False
    return float(dt[keep].min() / dt[0]) if keep.any() else 1.0


def all_finite(rd: ResultReader) -> bool:
    """Every snapshot field and every per-step series entry is finite."""
    for k in range(rd.n_snapshots):
        for name, arr in rd.snapshot(k).items():
            if np.issubdtype(np.asarray(arr).dtype, np.floating) and not np.all(np.isfinite(arr)):
                return False
    return all(np.all(np.isfinite(v)) for v in rd.series().values())


def measure(result, rd: ResultReader) -> dict:
    s = rd.series()
    return {
        "energy_error": result.accuracy["energy_error"],
        "momentum_drift": result.accuracy["momentum_drift"],
        "q_min": float(np.min(s["min_pair_distance_over_h"][1:])),
        "nb_min": int(np.min(s["min_neighbours"][1:])),
        "nb_max": int(np.max(s["max_neighbours"][1:])),
        "dt_ratio": dt_ratio(rd),
        "steps": result.steps,
    }


def check(result, rd: ResultReader, *, energy: float, momentum: float, q_floor: float,
          nb: tuple[int, int], dt_floor: float) -> dict:
    """Assert the common stability figures; returns them (printed with -s for docs/stability.md).

    Each test's energy ceiling is 3-5 times the error it measured, noted beside it with the date; momentum is
    conserved to round-off by the antisymmetric pair terms (measured 5e-18 .. 7e-16 of sum m|v|), bounded at 5e-15."""
    assert result.status == "succeeded", (result.error, result.diagnostic)
    assert all_finite(rd)
    m = measure(result, rd)
    print(result.n_particles, "particles", m)
    assert m["energy_error"] < energy, m
    assert m["momentum_drift"] < momentum, m
    assert m["q_min"] > q_floor, m
    assert nb[0] <= m["nb_min"] and m["nb_max"] <= nb[1], m
    assert m["dt_ratio"] > dt_floor, m
    return m
