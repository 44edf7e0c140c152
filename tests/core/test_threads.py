"""Parallel runs are deterministic: the same state and diagnostics on 1 and 2 threads, and on every repeat.

The symmetric pair pass writes each particle's sums in an order fixed by the cell-slab colouring, the
gather pass (corrected gradients) writes each particle once, and the per-step reductions (time step,
guards, diagnostics row) use fixed chunks. Any race or thread-dependent summation order shows up as a
difference in the last bits after a few steps of a perturbed start: the rubber rings (2D slabs), the
oscillating plate (gather pass) and the basalt impact (3D slabs, fracture, two smoothing lengths), there with
every 20th particle's h widened 2.5 times, so that the wide particles' serial pass (sphcore.neighbours) runs.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

CHILD = """
import hashlib, json, sys
import numpy as np
import sphcore.runner as runner
sys.path.insert(0, "tests/core")
from scenarios import example

def digest(sim):
    h = hashlib.sha256()
    for k in ("x", "v", "rho", "e", "S", "dmg"):
        if k in sim.arrays:
            h.update(np.ascontiguousarray(sim.arrays[k]).tobytes())
    h.update(sim.hist[:sim.step].tobytes())
    return h.hexdigest()

def run(name, threads, steps, widen):
    runner.threads_for = lambda n: threads
    sim = runner.setup(example(name))
    if widen:
        sim.arrays["h"][::20] *= 2.5
    sim.evaluate()
    x = sim.arrays["x"]
    span = float(x.max() - x.min())
    # a smooth perturbation of a few per cent of the bodies' speeds: every branch of the pair loop runs
    speed = max(float(np.abs(sim.arrays["v"]).max()), 1e-3)
    sim.arrays["v"][:, 0] += 0.05 * speed * np.sin(2 * np.pi * x[:, 1] / (0.1 * span))
    sim.arrays["v"][:, 1] += 0.05 * speed * np.sin(2 * np.pi * x[:, 0] / (0.1 * span))
    done, code, _ = sim.advance(steps, 1e9)
    assert done == steps and code == 0, (name, done, code)
    g = sim.cell_grid()
    cells = int(np.prod(g["ncell"]))
    return digest(sim), int(g["start"][cells + 1] - g["start"][cells])

out = {}
for name, steps, widen in (("rubber_rings", 12, False), ("oscillating_plate", 12, False), ("basalt_impact", 8, True)):
    out[name] = [run(name, t, steps, widen) for t in (1, 2, 2)]
print(json.dumps(out))
"""


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores for a two-thread run")
def test_one_and_two_threads_give_identical_states_and_diagnostics():
    env = dict(os.environ, NUMBA_NUM_THREADS="2")
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(CHILD)], capture_output=True, text=True, env=env,
                          cwd=ROOT, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    runs = json.loads(proc.stdout.strip().splitlines()[-1])
    for name, ((one, _), (two, _), (two_again, wide)) in runs.items():
        assert two == two_again, f"{name}: two runs on 2 threads differ"
        assert one == two, f"{name}: 1 and 2 threads differ"
        assert (wide > 0) == (name == "basalt_impact"), (name, wide)
