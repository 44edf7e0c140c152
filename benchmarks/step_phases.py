"""One step and each of its phases, timed round after round in one process: robust on a shared machine.

    NUMBA_NUM_THREADS=1 NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/step_phases.py elastic:2:1e5 \
        [--rounds 9] [--stat min|median] [--clock cpu|wall]
    ... benchmarks/step_phases.py SCENARIO.json --resume RESULT.h5:K     # snapshot K of a run of a scenario file

The case is ``scene:dim:N`` of ``core_bench.py`` (``rings:2:0`` for the PySPH rings, perturbed by 20 m/s
as in ``compare_pysph``). Each round calls every phase of the generated module once on the same state
(``grid`` = ``grid_for`` + ``build_cells``), then one whole step (``Simulation.advance(1)``). With other
jobs on the machine the minimum over rounds is the figure closest to the code's own cost; ``core_bench.py
scaling`` averages over consecutive steps instead. Use ``--clock wall`` with 2 threads (process CPU time
counts both threads). Prints one line per phase and the step-level rate in directed pairs per second
(pairs per right-hand side x 2 right-hand sides / step time).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from core_bench import scenario


def prepare(case: str, resume: str | None = None):
    """The ``scene:dim:N`` case of core_bench.py, set up and perturbed (the rings by 20 m/s as in compare_pysph,
    the others by 1 % of the wave speed), three steps in: the state every phase is timed on.  A scenario file
    instead, with ``resume`` = ``RESULT.h5:K``: snapshot K of a run of it, three steps in."""
    from sphcore.runner import setup
    from sphcore.schema import Scenario

    if case.endswith(".json"):
        import json
        from pathlib import Path

        from step_ab import restore

        sim = setup(Scenario.model_validate(json.loads(Path(case).read_text())))
        sim.compile()
        if resume:
            restore(sim, *resume.rsplit(":", 1))
        sim.advance(3, 1e9)
        return sim
    scene, dim, n = case.split(":")
    sim = setup(Scenario.model_validate(scenario(scene, int(dim), float(n))))
    sim.evaluate()
    a = sim.arrays
    if scene == "rings":
        x = a["x"]
        a["v"][:, 0] += 20 * np.sin(2 * np.pi * x[:, 1] / 0.01)
        a["v"][:, 1] += 20 * np.sin(2 * np.pi * x[:, 0] / 0.01)
    else:
        c = float(np.median(a["cs"])) + (float(np.median(np.sqrt(a["mat_mu"][a["mat"]] / a["rho"]))) if "S" in a else 0.0)
        a["v"][:] += 0.01 * c * np.random.default_rng(1).standard_normal(a["v"].shape)
    sim.advance(3, 1e9)
    return sim


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("case")
    ap.add_argument("--resume", default=None, help="RESULT.h5:K, with a scenario file as the case")
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--stat", choices=("min", "median"), default="min")
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu")
    args = ap.parse_args()


    sim = prepare(args.case, args.resume)
    a, m = sim.arrays, sim.mod
    g = sim.cell_grid()
    row = np.zeros(a["hist"].shape[1])

    def phase(name, **given):
        return sim.bind(name, t=sim.t, **g, **given)

    phases = {
        "grid": sim.cell_grid,
        "particle_update": phase("particle_update"),
        "pair_pass": phase("pair_pass"),
        "rhs": phase("rhs"),
        **({"stress_rate": phase("stress_rate")} if hasattr(m, "stress_rate") else {}),
        "time_step": phase("time_step"),
        "save_start": phase("save_start", c_start=0.0),  # c = 0: the state stays
        "stage": phase("stage", c_start=0.0, c_new=0.0),  # y = y0: restores the saved state
        "record": phase("record", row=row, dt=1e-9),
        "guard": phase("guard"),
        "step": lambda: sim.advance(1, 1e9),
    }
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    times: dict[str, list[float]] = {k: [] for k in phases}
    phases["save_start"]()
    for _ in range(args.rounds):
        for k, f in phases.items():
            t0 = clock()
            f()
            times[k].append(clock() - t0)
            if k == "step":
                phases["save_start"]()
    pick = min if args.stat == "min" else statistics.median
    ms = {k: pick(v) * 1e3 for k, v in times.items()}
    pairs = int(a["nnb"].sum())
    print(f"{args.case}: {sim.n} particles, {pairs} directed pairs per right-hand side, {args.stat} of {args.rounds} "
          f"rounds, {args.clock} ms")
    for k, v in ms.items():
        print(f"  {k:16s} {v:9.3f}")
    print(f"  step level {2 * pairs / ms['step'] / 1e3:.1f} M pairs/s, pair pass {pairs / ms['pair_pass'] / 1e3:.1f} M pairs/s")


if __name__ == "__main__":
    main()
