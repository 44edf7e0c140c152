"""Shared helpers for the core's physics tests: shipped examples with small overrides."""

from __future__ import annotations

import json
from pathlib import Path

from sphcore.io import ResultReader
from sphcore.runner import run_scenario
from sphcore.schema import Scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def merge(base: dict, over: dict) -> dict:
    """Nested override; a physics slot whose ``kind`` changes is replaced whole."""
    out = dict(base)
    for k, v in over.items():
        old = out.get(k)
        same_kind = isinstance(old, dict) and isinstance(v, dict) and v.get("kind", old.get("kind")) == old.get("kind")
        out[k] = merge(old, v) if same_kind else v
    return out


def example(name: str, **over) -> Scenario:
    """An example scenario with nested overrides, e.g. ``example("sod_shock_tube", time={"t_end": 0.1})``."""
    data = json.loads((EXAMPLES / f"{name}.json").read_text())
    return Scenario.model_validate(merge(data, over))


def run(sc: Scenario, tmp_path: Path, name: str = "result.h5"):
    """Run a scenario; returns (RunResult, open ResultReader)."""
    out = tmp_path / name
    result = run_scenario(sc, out)
    return result, ResultReader(out)
