"""Shared helpers for the core's physics tests: shipped examples with small overrides."""

from __future__ import annotations

import json
from pathlib import Path

from sphcore.io import ResultReader
from sphcore.runner import run_scenario
from sphcore.schema import Scenario
from sphcore.schema.scenario import merge_overrides

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


merge = merge_overrides  # one definition: the schema's preset/override rule


def example(name: str, **over) -> Scenario:
    """An example scenario with nested overrides, e.g. ``example("sod_shock_tube", time={"t_end": 0.1})``."""
    data = json.loads((EXAMPLES / f"{name}.json").read_text())
    return Scenario.model_validate(merge(data, over))


def run(sc: Scenario, tmp_path: Path, name: str = "result.h5"):
    """Run a scenario; returns (RunResult, open ResultReader)."""
    out = tmp_path / name
    result = run_scenario(sc, out)
    return result, ResultReader(out)
