"""An exception raised inside the compiled step reaches the user in words: what, which particle and quantity, when.

The failures are deliberate: the material's reference density in the equation-of-state table is set to 0, so the
Tillotson EOS (``error_model='python'``) raises ZeroDivisionError inside the parallel particle loop, as the 3-D
principal stress did in issue #16. The runs have fewer than 4,000 particles, so they run on one thread: on a Numba
worker thread the exception would be dropped (see ``sphcore.step_errors``).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import sphcore.runner as runner
from sphcore.cli import app
from sphcore.physics.fracture.grady_kipp import GROWTH_LAW
from sphcore.io import ResultReader
from sphcore.runner import RunControl, run_scenario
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
def zero_reference_density(monkeypatch):
    """Every run's EOS table gets rho0 = 0 (Tillotson's par[0]): the first EOS call divides by zero."""
    materials = runner._materials

    def faulty(sc, names):
        out = materials(sc, names)
        out["mat_eos"][:, 0] = 0.0
        return out

    monkeypatch.setattr(runner, "_materials", faulty)


def _check(diag: dict, message: str):
    assert diag["quantity"] == "pressure" and diag["phase"] == "particle_update", diag
    assert diag["exception"] == "ZeroDivisionError: division by zero"
    assert len(diag["particles"]) == 1 and 3 <= len(diag["neighbours"]) <= 30
    assert diag["values"]["density"] > 2000.0
    assert "CPUDispatcher" not in message and "exception set" not in message
    assert message.startswith(f"A division by zero (ZeroDivisionError) in the pressure and sound speed (equation of "
                              f"state) of particle {diag['particles'][0]}, in the per-particle update"), message
    assert diag["step"] == diag["steps_completed"] + 1  # the step that raised
    assert message.endswith(f"in step {diag['step']} (from t = {diag['time']:.6g} s)"), message


def test_an_exception_in_a_later_step_names_particle_quantity_and_time(tmp_path, monkeypatch):
    setup, sims = runner.setup, []
    monkeypatch.setattr(runner, "setup", lambda sc, plan=None: sims.append(setup(sc, plan)) or sims[-1])

    def fault(info):  # between chunks, once 8 steps are done: the next step's EOS divides by zero
        if info["step"] >= 8:
            sims[0].arrays["mat_eos"][:, 0] = 0.0

    out = tmp_path / "r.h5"
    result = run_scenario(Scenario.model_validate(expanding_block()), out, control=RunControl(on_progress=fault))
    assert result.status == "failed"
    diag = result.diagnostic
    _check(diag, result.error)
    assert result.error == diag["message"]
    assert diag["steps_completed"] >= 8 and diag["time"] > 0.0 and result.steps == diag["steps_completed"]
    with ResultReader(out) as rd:
        assert len(rd.series()["time"]) == diag["step"] and rd.series()["time"][-1] == diag["time"]
        assert rd.attrs["diagnostic"]["message"] == diag["message"]


def test_steps_completed_in_the_chunk_before_the_exception_are_kept(tmp_path, monkeypatch):
    """A chunk that raises after 3 of its steps: the run's steps, time and series include those 3."""
    setup = runner.setup

    class RaisesAfterThreeSteps:
        def __init__(self, mod):
            self._mod = mod

        def __getattr__(self, name):
            return getattr(self._mod, name)

        def advance(self, max_steps, t, t_stop, *args):
            if max_steps == 0:  # Simulation.compile
                return self._mod.advance(max_steps, t, t_stop, *args)
            self._mod.advance(min(max_steps, 3), t, t_stop, *args)
            raise ZeroDivisionError("division by zero")

    def faulty_setup(sc, plan=None):
        sim = setup(sc, plan)
        sim.mod = RaisesAfterThreeSteps(sim.mod)
        return sim

    monkeypatch.setattr(runner, "setup", faulty_setup)
    out = tmp_path / "r.h5"
    result = run_scenario(Scenario.model_validate(expanding_block()), out)
    diag = result.diagnostic
    assert result.status == "failed" and result.steps == 3 and diag["steps_completed"] == 3 and diag["step"] == 4
    assert diag["phase"] is None and diag["particles"] == []  # the probes do not raise: nothing to name
    assert result.error.startswith("A division by zero (ZeroDivisionError) in the compiled step"), result.error
    with ResultReader(out) as rd:
        series = rd.series()
        times = series["time"]
        assert len(times) == 4 and times[-1] == diag["time"] == result.time > 0.0
        # and the accounts: the energy error is the largest drift of those steps' rows, not 0
        e = series["total_energy"] - series["boundary_work"] if "boundary_work" in series else series["total_energy"]
        scale = max(abs(series["kinetic_energy"][0]) + abs(series["internal_energy"][0]) + abs(series["potential_energy"][0]),
                    float(np.abs(series["kinetic_energy"]).max()))
        drift = float(np.abs(e[1:] - e[0]).max()) / scale
        assert drift > 0.0 and result.accuracy["energy_error"] == pytest.approx(drift, rel=1e-9)


def test_an_exception_at_the_initial_state(tmp_path, zero_reference_density):
    result = run_scenario(Scenario.model_validate(expanding_block()), tmp_path / "r.h5")
    assert result.status == "failed" and result.steps == 0
    _check(result.diagnostic, result.error)
    assert result.diagnostic["step"] == 1 and result.diagnostic["time"] == 0.0


def test_the_command_line_prints_it_in_words(tmp_path, zero_reference_density):
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(expanding_block()))
    res = CliRunner().invoke(app, ["run", str(path), "--out", str(tmp_path / "r.h5"), "--quiet"])
    assert res.exit_code == 1
    text = " ".join(res.output.split())  # rich wraps long lines
    assert "A division by zero (ZeroDivisionError) in the pressure and sound speed (equation of state) of particle" in text, res.output
    assert "CPUDispatcher" not in text and "Traceback" not in text


def test_an_unknown_growth_law_is_a_damage_trip_not_an_exception(tmp_path, monkeypatch):
    """damage_rate returns NaN rather than raising (a worker thread would drop the exception): the guard names it."""
    monkeypatch.setitem(GROWTH_LAW, "benz_asphaug", 7)
    result = run_scenario(Scenario.model_validate(expanding_block()), tmp_path / "r.h5")
    diag = result.diagnostic
    assert result.status == "failed" and diag["quantity"] == "damage" and len(diag["particles"]) == 1, diag
    assert diag["step"] >= 5 and "damage tripped at particle" in result.error


def test_without_the_fault_the_block_runs(tmp_path):
    """The same scene unchanged succeeds, with active flaws: the failures above are the faults'."""
    result = run_scenario(Scenario.model_validate(expanding_block()), tmp_path / "r.h5")
    assert result.status == "succeeded", result.error
    with ResultReader(tmp_path / "r.h5") as rd:
        assert np.max(rd.snapshot(rd.n_snapshots - 1, ["active_flaws"])["active_flaws"]) > 0


def test_the_particle_probe_names_nothing_at_a_healthy_cracking_particle():
    """At a particle with active flaws under tension every helper of the fracture path is called (sigma_max, the
    flaw count, the crack speed, the damage rate) and none raises, so the probe names no quantity: a helper it
    could not call would be reported as the quantity that failed."""
    from sphcore.runner import setup
    from sphcore.step_errors import _probe_particle_update

    sim = setup(Scenario.model_validate(expanding_block()))
    sim.advance(40, 1e9)
    a = sim.arrays
    cracking = np.flatnonzero((a["n_act"] > 0) & (a["n_flaws"] > 0) & (a["p"] < 0.0))
    assert cracking.size > 0
    assert [_probe_particle_update(sim, int(i)) for i in cracking[:5]] == [None] * min(5, cracking.size)
