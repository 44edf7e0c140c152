"""An exception raised inside the compiled step reaches the user in words: what, which particle and quantity, when.

The failing case is deliberate: the material's damage growth law is replaced by an id that
``damage_rate`` does not know, so the helper raises ValueError inside the parallel particle loop (as the
3-D principal stress raised ZeroDivisionError in issue #16), once a particle has an active flaw.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from sphcore.cli import app
from sphcore.fracture import damage
from sphcore.io import ResultReader
from sphcore.runner import run_scenario
from sphcore.schema import Scenario

RATE = 20.0  # 1/s: uniform expansion, the weakest flaw (1.6e-4) activates after about 8 us, step ~10


def expanding_block(**over) -> dict:
    d = {
        "name": "expanding_block",
        "dim": 2,
        "materials": {"rock": {"preset": "basalt"}},
        "bodies": [{"name": "block", "material": "rock", "shape": {"kind": "box", "min": [0.0, 0.0], "max": [0.1, 0.1]},
                    "velocity_gradient": [[RATE, 0.0], [0.0, RATE]]}],
        "physics": {"artificial_viscosity": {"kind": "none"}},
        "resolution": {"dx": 0.01},
        "time": {"t_end": 4e-5},
        "output": {"snapshot_interval": 1e-5},
    }
    d.update(over)
    return d


@pytest.fixture
def unknown_growth_law(monkeypatch):
    monkeypatch.setitem(damage.GROWTH_LAW, "benz_asphaug", 7)


def _check(diag: dict, message: str):
    assert diag["quantity"] == "damage_rate" and diag["phase"] == "particle_update", diag
    assert diag["exception"] == "ValueError: unknown damage growth law"
    assert len(diag["particles"]) == 1
    assert diag["values"]["active_flaws"] > 0  # the named particle is one whose damage grows
    assert "CPUDispatcher" not in message and "exception set" not in message
    assert f"the damage growth rate of particle {diag['particles'][0]}" in message
    assert f"in step {diag['step'] + 1} (from t = {diag['time']:.6g} s)" in message


def test_an_exception_in_the_step_names_particle_quantity_and_time(tmp_path, unknown_growth_law):
    out = tmp_path / "r.h5"
    result = run_scenario(Scenario.model_validate(expanding_block()), out)
    assert result.status == "failed"
    diag = result.diagnostic
    _check(diag, result.error)
    assert result.error == diag["message"]
    assert diag["step"] >= 5 and diag["time"] > 0.0  # a later step, not the initial state
    assert result.steps == diag["step"]
    with ResultReader(out) as rd:
        series = rd.series()["time"]
        # the steps completed before the failing one are in the series; the file's diagnostic is the run's
        assert len(series) == diag["step"] + 1 and series[-1] == diag["time"]
        assert rd.attrs["diagnostic"]["message"] == diag["message"]
    # the named particle has the first active flaw in the cell-sorted order: its neighbours are listed
    assert 3 <= len(diag["neighbours"]) <= 30


def test_an_exception_at_the_initial_state(tmp_path, unknown_growth_law):
    sc = expanding_block()
    sc["bodies"][0]["initial_damage"] = 0.5  # every particle has active flaws at t = 0
    result = run_scenario(Scenario.model_validate(sc), tmp_path / "r.h5")
    assert result.status == "failed" and result.steps == 0
    _check(result.diagnostic, result.error)
    assert result.diagnostic["step"] == 0 and result.diagnostic["time"] == 0.0


def test_the_command_line_prints_it_in_words(tmp_path, unknown_growth_law):
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(expanding_block()))
    res = CliRunner().invoke(app, ["run", str(path), "--out", str(tmp_path / "r.h5"), "--quiet"])
    assert res.exit_code == 1
    text = " ".join(res.output.split())  # rich wraps long lines
    assert "ValueError (unknown damage growth law) in the damage growth rate of particle" in text, res.output
    assert "CPUDispatcher" not in text and "Traceback" not in text


def test_without_the_fault_the_block_runs(tmp_path):
    """The same scene with the shipped law succeeds: the failure above is the fault's, not the scene's."""
    result = run_scenario(Scenario.model_validate(expanding_block()), tmp_path / "r.h5")
    assert result.status == "succeeded", result.error
    with ResultReader(tmp_path / "r.h5") as rd:
        assert np.max(rd.snapshot(rd.n_snapshots - 1, ["active_flaws"])["active_flaws"]) > 0
