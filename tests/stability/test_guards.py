"""Every run-time guard, triggered on purpose: the diagnostic names the quantity and the particle, the run
ends as failed (or warns), and the snapshots written before the trip stay readable."""

from __future__ import annotations

import numpy as np
import pytest
from stability_helpers import hard

import sphcore.runner as runner
from sphcore.codegen import P, TRIPS
from sphcore.io import ResultReader
from sphcore.runner import RunControl, run_scenario, setup
from sphcore.schema import Scenario

GAS = {"preset": "ideal_gas", "density": 1.0, "eos": {"kind": "ideal_gas", "gamma": 1.4}}


def gas_scene(bodies, **over) -> Scenario:
    d = {
        "dim": 2,
        "materials": {"gas": GAS},
        "bodies": bodies,
        "resolution": {"dx": 0.01, "h_over_dx": 1.3},
        "time": {"t_end": 0.05},
        "output": {"snapshot_interval": 0.01},
    }
    d.update(over)
    return Scenario.model_validate(d)


def block(name="block", lo=(-0.1, -0.1), hi=(0.1, 0.1), **kw):
    return {"name": name, "material": "gas", "shape": {"kind": "box", "min": list(lo), "max": list(hi)}, "pressure": 1.0, **kw}


CLUSTER = {"name": "cluster", "material": "gas", "shape": {"kind": "sphere", "center": [0.5, 0.0], "radius": 0.01}, "pressure": 1.0}


def cluster_pids(sc):
    """pids (input order) of the 4-particle cluster (the second body)."""
    from sphcore.particles import build_particles

    ps = build_particles(sc)
    return set(np.nonzero(ps.body == 1)[0].tolist())


def assert_readable_before(rd: ResultReader, t_trip: float):
    assert rd.n_snapshots >= 1
    for k in range(rd.n_snapshots):
        assert rd.times()[k] <= t_trip + 1e-15
        snap = rd.snapshot(k)
        for arr in snap.values():
            if np.issubdtype(np.asarray(arr).dtype, np.floating):
                assert np.all(np.isfinite(arr))


def _run(sc, tmp_path, control=None):
    out = tmp_path / "trip.h5"
    result = run_scenario(sc, out, control=control)
    rd = ResultReader(out)
    assert rd.attrs["status"] == result.status
    return result, rd


# ---------------------------------------------------------------------------------------------
# the generated guard() names the code and the particle for every per-particle check
@pytest.mark.parametrize(
    "code,array,value",
    [(1, "x", np.nan), (2, "v", np.inf), (3, "rho", np.nan), (4, "e", np.nan), (5, "S", np.nan), (6, "dmg", np.nan),
     (7, "rho", -1.0), (12, "h", 0.0), (9, "nnb", -1), (10, "nnb", 10**9), (11, "x", 1e6)],
)
def test_generated_guard_names_quantity_and_particle(code, array, value):
    sim = setup(hard("damaged_column_2d"))  # a plan with strength and fracture: every check is compiled in
    sim.evaluate()
    a = sim.arrays
    a["prm"][P["min_nb"]], a["prm"][P["max_nb"]] = 0, 1000
    k = sim.n // 2
    target = a[array]
    if target.ndim == 1:
        target[k] = value
    elif target.ndim == 2:
        target[k, 0] = value
    else:
        target[k, 0, 1] = value
    got, bad = sim.call("guard")
    assert (got, bad) == (code, k), (TRIPS.get(got), bad, k)
    assert runner._diagnostic(sim, got, bad)["particles"] == [int(sim.pid[k])]


# ---------------------------------------------------------------------------------------------
# each guard tripped by a running scene
def test_nonfinite_velocity_injected_mid_run(tmp_path, monkeypatch):
    sc = gas_scene([block()])
    held = {}
    real_setup = runner.setup
    monkeypatch.setattr(runner, "setup", lambda s, plan=None: held.setdefault("sim", real_setup(s, plan)))
    victim = 0

    def poison(index, t):
        if index == 1:
            sim = held["sim"]
            victim_at = int(np.nonzero(sim.pid == victim)[0][0])
            sim.arrays["v"][victim_at, 0] = np.nan

    result, rd = _run(sc, tmp_path, RunControl(on_snapshot=poison))
    d = result.diagnostic
    assert result.status == "failed" and d["quantity"] in ("position", "velocity"), d
    # one step spreads the NaN to the victim's neighbours; the guard reports the first of them it scans
    assert d["particles"][0] == victim or victim in d["neighbours"], d
    assert d["time"] >= 0.01 and "tripped at particle" in d["message"]
    assert_readable_before(rd, d["time"])
    assert rd.n_snapshots == 2  # t = 0 and t = 0.01: the last good snapshots


def test_density_nonpositive(tmp_path):
    # a cold gas squeezed in x and torn apart in y faster than the fixed dt can follow. The continuity equation
    # sums v_ij . grad W at the half step, where a uniform expansion has thinned the particles as much as it
    # would thin the density, so an isotropic expansion never drives rho <= 0 in one predictor-corrector step
    # (rho1/rho0 = 1 - D G dt / (1 + G dt / 2)^D > 0). Here the half step squeezes x to 1 - 900 dt/2 = 0.1 and
    # stretches y by 2.2, so n at the half step is 4.5 n0 and rho1/rho0 = 1 - 4.5 (300 dt) = -1.7 (continuum)
    sc = gas_scene([block(velocity_gradient=[[-900.0, 0.0], [0.0, 1200.0]], pressure=1e-6)],
                   integrator={"fixed_dt": 0.002}, time={"t_end": 0.05}, output={"snapshot_interval": 0.01})
    result, rd = _run(sc, tmp_path)
    d = result.diagnostic
    assert result.status == "failed" and d["quantity"] == "density_nonpositive", d
    assert d["values"]["density"] <= 0.0 and len(d["particles"]) >= 1
    assert d["time"] == pytest.approx(0.002)  # the first step
    assert_readable_before(rd, d["time"])


def test_time_step_collapse_names_the_limiting_particle(tmp_path):
    # two gas blocks 0.04 m apart close at 200 m/s (Mach 170): dt = dt_max = 3e-5 s until they touch, then the
    # AV signal speed cuts it below half its start
    left = block("left", (-0.22, -0.05), (-0.02, 0.05), velocity=[100.0, 0.0])
    right = block("right", (0.02, -0.05), (0.22, 0.05), velocity=[-100.0, 0.0])
    sc = gas_scene([left, right], guards={"dt_min_fraction": 0.5}, integrator={"dt_max": 3e-5},
                   time={"t_end": 0.002}, output={"snapshot_interval": 1e-4})
    result, rd = _run(sc, tmp_path)
    d = result.diagnostic
    assert result.status == "failed" and d["quantity"] == "time_step_collapse", d
    assert d["dt_min"] > 0.0
    assert abs(d["values"]["position"][0]) < 0.05, d  # the limiting particle sits in the collision zone
    assert_readable_before(rd, d["time"])


def test_neighbour_count_low_names_the_isolated_cluster(tmp_path):
    sc = gas_scene([block(), CLUSTER], guards={"min_neighbours": 4})
    result, rd = _run(sc, tmp_path)
    d = result.diagnostic
    assert d["quantity"] == "neighbour_count_low" and d["particles"][0] in cluster_pids(sc), d
    assert len(d["neighbours"]) == 3
    assert_readable_before(rd, d["time"])


def test_neighbour_count_high_in_a_fixed_h_implosion(tmp_path):
    disc = {"name": "disc", "material": "gas", "shape": {"kind": "sphere", "center": [0.0, 0.0], "radius": 0.2},
            "pressure": 1e-4, "velocity_field": {"kind": "radial", "speed": -1.0}}
    sc = gas_scene([disc], guards={"max_neighbours": 40}, time={"t_end": 0.2}, output={"snapshot_interval": 0.02})
    result, rd = _run(sc, tmp_path)
    d = result.diagnostic
    assert result.status == "failed" and d["quantity"] == "neighbour_count_high", d
    assert len(d["neighbours"]) > 40 and np.hypot(*d["values"]["position"]) < 0.1, d
    assert_readable_before(rd, d["time"])


def test_left_domain_names_the_escaping_cluster(tmp_path):
    cluster = {**CLUSTER, "velocity": [200.0, 0.0]}
    sc = gas_scene([block(), cluster], guards={"domain_scale": 1.5})
    result, rd = _run(sc, tmp_path)
    d = result.diagnostic
    assert result.status == "failed" and d["quantity"] == "left_domain" and d["particles"][0] in cluster_pids(sc), d
    assert_readable_before(rd, d["time"])


def test_left_domain_with_on_trip_warn_keeps_running(tmp_path):
    cluster = {**CLUSTER, "velocity": [200.0, 0.0]}
    sc = gas_scene([block(), cluster], guards={"domain_scale": 1.5, "on_trip": "warn"}, time={"t_end": 0.01},
                   output={"snapshot_interval": 0.005})
    result, rd = _run(sc, tmp_path)
    assert result.status == "succeeded" and result.diagnostic["quantity"] == "left_domain"
    assert rd.n_snapshots == 3


def test_energy_error_guard(tmp_path):
    sc = gas_scene([block(velocity=[1.0, 0.0])], guards={"max_energy_error": 1e-15})
    result, rd = _run(sc, tmp_path)
    d = result.diagnostic
    assert result.status == "failed" and d["quantity"] == "energy_error" and d["particles"] == [], d
    assert "exceeds" in d["message"]
    assert_readable_before(rd, d["time"])


def test_limiting_particle_mirrors_the_generated_time_step_with_damage_growth():
    """The diagnostic's time-step criteria (runner.time_step_criteria) are the compiled time_step's, damage growth
    included: 80 steps into the 5 km/s basalt impact (t = 1.18 us) the damage criterion sets dt."""
    from sphcore.runner import time_step_criteria

    sim = setup(hard("hypervelocity_basalt"))
    sim.compile()
    sim.advance(80, 2e-6)
    dt = sim.evaluate()
    crit = time_step_criteria(sim)
    assert crit.min() == pytest.approx(dt, rel=1e-12)
    a = sim.arrays
    k = runner._limiting_particle(sim)
    assert a["ddmgdt"][k] > 0.0 and a["dmg"][k] < 1.0  # a growing-damage particle limits the step
    courant = a["prm"][P["courant"]] * a["h"][k] / a["cs"][k]
    assert dt < 0.5 * courant  # and well below its Courant step (measured 3.3e-9 s against 1.5e-8 s)
