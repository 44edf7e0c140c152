"""CPU time per step of a scenario, for A/B comparisons of two checkouts of the core.

    NUMBA_NUM_THREADS=1 PYTHONPATH=worker .venv/bin/python benchmarks/step_ab.py SCENARIO.json [STEPS] [ROUNDS]
        [--set 'path=value' ...] [--resume RESULT.h5:K]

Builds the scene (with ``--resume``, restores the state of snapshot K of a run of it), takes 20 warm-up steps, then ROUNDS (default 5) blocks of STEPS (default 50) steps and prints
one JSON line with the CPU milliseconds per step of each block and their minimum (the least-disturbed block on
a shared machine). Run it once per checkout (PYTHONPATH=/path/to/checkout/worker), alternating, in one window.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from sphcore.runner import setup
from sphcore.schema import Scenario
from sphcore.schema.scenario import merge_overrides


def restore(sim, path: str, k: str) -> None:
    """The full state of snapshot ``k`` of result file ``path`` (a run of the same scenario).

    The field copy of ``sphcore.runner._restore`` (which takes the last snapshot only), written here with the
    names older cores have too, because ``ab_checkouts.py`` runs this file against other checkouts' workers."""
    from sphcore.io import ResultReader
    from sphcore.runner import FIELD_ARRAYS, RESTART_FIELDS

    with ResultReader(path) as rd:
        st = rd.load_state(int(k))
        sim.t = float(rd.times()[int(k)])
    a = sim.arrays
    for f, key in FIELD_ARRAYS.items():
        if f in RESTART_FIELDS and key in a and f in st:
            a[key][:] = np.asarray(st[f])[sim.pid].astype(a[key].dtype)
    sim.lagged_dhdt_ready = "dhdt" in a and "smoothing_length_rate" in st
    sim.rates_current = False


def main(argv: list[str]) -> None:
    flags = ("--set", "--resume")
    sets = [argv[i + 1] for i, a in enumerate(argv) if a == "--set"]
    resume = [argv[i + 1] for i, a in enumerate(argv) if a == "--resume"]
    pos = [a for i, a in enumerate(argv) if a not in flags and (i == 0 or argv[i - 1] not in flags)]
    data = json.loads(Path(pos[0]).read_text())
    for item in sets:
        path, value = item.split("=", 1)
        over: dict = {}
        node = over
        keys = path.split(".")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = json.loads(value)
        data = merge_overrides(data, over)
    steps = int(pos[1]) if len(pos) > 1 else 50
    rounds = int(pos[2]) if len(pos) > 2 else 5
    data["time"]["t_end"] = 1e9
    sim = setup(Scenario.model_validate(data))
    sim.compile()
    if resume:
        restore(sim, *resume[0].rsplit(":", 1))
    sim.advance(20, 1e9)
    ms = []
    for _ in range(rounds):
        c0 = time.process_time()
        done = sim.advance(steps, 1e9)[0]
        ms.append(1e3 * (time.process_time() - c0) / max(done, 1))
    print(json.dumps({"scenario": data["name"], "n": sim.n, "ms_per_step": ms, "min": min(ms)}))


if __name__ == "__main__":
    main(sys.argv[1:])
