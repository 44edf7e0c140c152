"""The command line names the offending field the way the user wrote it, and never shows a traceback
for bad input (the same rules as the API: sphcore.schema.errors)."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from sphcore.cli import app


def gas_scene(**over) -> dict:
    box = lambda name, lo, hi: {"name": name, "material": "gas", "pressure": 1.0,  # noqa: E731
                                "shape": {"kind": "box", "min": lo, "max": hi}}
    d = {"dim": 2, "materials": {"gas": {"preset": "ideal_gas"}}, "bodies": [box("a", [0, 0], [1, 1])],
         "resolution": {"dx": 0.1}, "time": {"t_end": 0.01}, "output": {"snapshot_interval": 0.005}}
    d.update(over)
    return d


def invoke(tmp_path, command: str, scenario: dict):
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(scenario))
    args = [command, str(path)] + (["--out", str(tmp_path / "r.h5"), "--quiet"] if command == "run" else [])
    return CliRunner().invoke(app, args)


@pytest.mark.parametrize("command", ["validate", "run"])
def test_overlapping_bodies_named_without_a_traceback(tmp_path, command):
    sc = gas_scene()
    sc["bodies"].append({**sc["bodies"][0], "name": "b", "shape": {"kind": "box", "min": [0.5, 0.5], "max": [1.5, 1.5]}})
    res = invoke(tmp_path, command, sc)
    assert res.exit_code == 2, res.output
    assert "bodies.1.shape: body 'b' overlaps body 'a'" in res.output
    assert "Traceback" not in res.output and not (tmp_path / "r.h5").exists()


def test_union_tag_is_not_part_of_the_path(tmp_path):
    sc = gas_scene(materials={"gas": {"preset": "ideal_gas", "eos": {"kind": "ideal_gas", "gamma": "x"}}})
    res = invoke(tmp_path, "validate", sc)
    assert res.exit_code == 2
    assert "materials.gas.eos.gamma: Input should be a valid number" in res.output
    assert "ideal_gas.gamma" not in res.output


def test_cross_field_rule_names_its_field_once(tmp_path):
    sc = gas_scene()
    del sc["bodies"][0]["pressure"]
    res = invoke(tmp_path, "validate", sc)
    assert res.exit_code == 2
    line = next(ln for ln in res.output.splitlines() if "internal_energy" in ln)
    assert line.startswith("bodies.0.internal_energy: an ideal-gas body needs"), line
    assert "(scenario)" not in res.output and "Value error" not in res.output
