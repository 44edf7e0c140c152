"""Simulate only what a scene calls for: generated code per plan, no unused physics, cached compilation."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from scenarios import EXAMPLES, example

from sphcore.codegen import generate
from sphcore.runner import setup
from sphcore.schema import resolve_plan

ROOT = Path(__file__).resolve().parents[2]


def _python(code: str, cache_dir: Path | None = None) -> dict:
    """Run ``code`` in a fresh process (with ``cache_dir`` as its Numba cache, else the tests' own) and read the JSON
    line it prints last."""
    env = dict(os.environ, NUMBA_NUM_THREADS="1", **({"NUMBA_CACHE_DIR": str(cache_dir)} if cache_dir else {}))
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, env=env, cwd=ROOT, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_fluid_plan_has_no_strength_or_fracture_code():
    src = generate(resolve_plan(example("sod_shock_tube")))
    for absent in ("stress_rate", "dSdt", "tau[", "damage", "eps_p", "principal_frame", "kin_v", "wall_n"):
        assert absent not in src, absent
    elastic = generate(resolve_plan(example("elastic_wave_bar")))
    assert "stress_rate" in elastic and "damage" not in elastic and "eps_p" not in elastic


def test_fluid_scene_allocates_no_strength_arrays():
    sim = setup(example("sod_shock_tube"))
    for absent in ("S", "dSdt", "tau", "gradv", "eps_p", "dmg", "flaws", "n_act"):
        assert absent not in sim.arrays
    sim = setup(example("elastic_wave_bar"))
    assert "S" in sim.arrays and "dmg" not in sim.arrays and "eps_p" not in sim.arrays


def test_fluid_run_never_compiles_strength_or_fracture(tmp_path):
    """In a fresh process a fluid run leaves the strength/fracture helpers uncompiled (compiling its plan or loading
    it from the cache)."""
    res = _python(
        f"""
        import json
        from pathlib import Path
        from sphcore.runner import run_scenario
        from sphcore.schema import Scenario
        from sphcore import tensors
        from sphcore.physics.fracture import damage
        sc = Scenario.model_validate(json.loads(Path({str(EXAMPLES / 'sod_shock_tube.json')!r}).read_text()))
        r = run_scenario(sc, {str(tmp_path / 'sod.h5')!r})
        print(json.dumps({{"status": r.status,
            "damage": sum(len(getattr(damage, n).signatures) for n in ("count_active", "damage_rate", "damage_cap", "crack_speed", "damaged_pressure", "max_principal_stress_1d", "max_principal_stress_2d", "max_principal_stress_3d")),
            "tensors": sum(len(getattr(tensors, n).signatures) for n in ("principal_2", "principal_frame_3"))}}))
        """
    )
    assert res == {"status": "succeeded", "damage": 0, "tensors": 0}


def test_strength_path_with_negligible_shear_matches_fluid_path():
    """No hidden coupling: an elastic plan with mu -> 0 reproduces the fluid plan's right-hand side."""
    base = {
        "dim": 2,
        "resolution": {"dx": 0.01, "h_over_dx": 1.3},
        "time": {"t_end": 1e-3},
        "output": {"snapshot_interval": 1e-3},
        "bodies": [{"name": "b", "material": "m", "shape": {"kind": "sphere", "center": [0.0, 0.0], "radius": 0.1},
                    "velocity": [3.0, 1.0], "angular_velocity": [40.0]}],
    }
    from sphcore.schema import Scenario

    fluid_m = {"density": 1000.0, "eos": {"kind": "linear", "bulk_modulus": 2e7}}
    solid_m = dict(fluid_m, strength={"kind": "elastic", "shear_modulus": 1e-30})
    sims = []
    for m in (fluid_m, solid_m):
        sim = setup(Scenario.model_validate(dict(base, materials={"m": m})))
        a = sim.arrays
        a["rho"][:] *= 1.0 + 0.01 * np.sin(37.0 * a["x"][:, 0])  # a non-trivial pressure field
        a["v"][:, 0] += 0.5 * np.sin(29.0 * a["x"][:, 1])  # and a shearing, compressing flow
        sim.evaluate()
        sims.append(sim)
    f, s = sims
    assert np.array_equal(f.pid, s.pid)
    for key in ("dvdt", "drhodt", "dedt"):
        ref = f.arrays[key]
        assert np.abs(ref).max() > 0
        np.testing.assert_allclose(s.arrays[key], ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())


@pytest.mark.parametrize("name", ["sod_shock_tube", "plate_impact_hel"])
def test_step_estimate_close_to_the_run(tmp_path, name):
    """The estimate that the API checks its step and wall limits against is not optimistic: its Courant
    criterion includes the artificial viscosity's signal speed (the solver's own), so the step count of a
    shipped example is at most 20 % low and 60 % high (Sod: 463 against 490; it was 211 without it;
    the plate impact 2,894 against 2,082, its impact speed counted twice)."""
    from sphcore.runner import run_scenario
    from sphcore.schema import estimate_cost

    sc = example(name)
    est = estimate_cost(sc)["steps"]
    res = run_scenario(sc, tmp_path / "r.h5")
    assert res.status == "succeeded"
    assert 0.8 < est / res.steps < 1.6, (est, res.steps)


def test_a_process_waits_for_the_plan_lock_compiles_and_the_next_loads_from_the_cache(tmp_path):
    """Compiling a plan holds its inter-process lock (codegen.plan_lock): two workers starting one new plan
    together must not both write Numba's cache (a torn cache entry segfaults later loads; numba#4807).
    While this process holds the lock a child's run does not even write the plan's module (which takes
    milliseconds after its imports); released, it compiles the plan, and a second process gets every function
    from Numba's cache."""
    import time

    from filelock import FileLock

    from sphcore.codegen import module_name

    cache = tmp_path / "cache"
    sc = example("sod_shock_tube")
    lock_path = cache / "sphlab_plans" / f"{module_name(resolve_plan(sc))}.lock"
    lock_path.parent.mkdir(parents=True)
    code = f"""
        import json, time
        from pathlib import Path
        from sphcore.runner import run_scenario
        from sphcore.schema import Scenario
        sc = Scenario.model_validate(json.loads(Path({str(EXAMPLES / 'sod_shock_tube.json')!r}).read_text()))
        print("started", flush=True)
        r = run_scenario(sc, {str(tmp_path)!r} + '/' + str(time.time_ns()) + '.h5')
        from sphcore.codegen import load_plan_module
        from sphcore.schema import resolve_plan
        mod = load_plan_module(resolve_plan(sc))
        print(json.dumps({{"status": r.status, "compile": r.cost["compile_seconds"],
            "misses": sum(sum(f.stats.cache_misses.values()) for f in (mod.advance, mod.evaluate, mod.record)),
            "hits": sum(sum(f.stats.cache_hits.values()) for f in (mod.advance, mod.evaluate, mod.record))}}))
        """
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), NUMBA_NUM_THREADS="1")
    with FileLock(lock_path):
        child = subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT)
        assert child.stdout.readline().strip() == "started"
        time.sleep(3.0)
        assert child.poll() is None
        assert not lock_path.with_suffix(".py").exists()  # blocked on the lock before writing the module
    out, _ = child.communicate(timeout=600)
    assert child.returncode == 0, out
    first = json.loads(out.strip().splitlines()[-1])
    assert first["status"] == "succeeded" and first["misses"] > 0 and first["hits"] == 0
    second = _python(code, cache)
    assert second["misses"] == 0 and second["hits"] >= 3
    assert second["compile"] < 0.25 * first["compile"]


def test_setup_runs_the_plan_it_is_given_without_resolving_again(monkeypatch):
    """The worker resolves a job's plan once, compares it with the stored one and hands it to run_scenario."""
    import sphcore.runner
    from sphcore.schema.plan import resolve_plan

    sc = example("sod_shock_tube")
    plan = resolve_plan(sc)

    def refuse(_):
        raise AssertionError("resolved again")

    monkeypatch.setattr(sphcore.runner, "resolve_plan", refuse)
    sim = sphcore.runner.setup(sc, plan)
    assert sim.plan is plan
