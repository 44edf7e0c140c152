"""Core throughput benchmark: particle-steps/s and pair interactions/s per scene, size and thread count.

    NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/core_bench.py --sizes 1e4 1e5 1e6 --threads 1 2 \
        --out benchmarks/results/core.json --markdown docs/performance_table.md

Each (scene, size, threads) runs in its own process (NUMBA_NUM_THREADS is fixed per process): the plan
is compiled (or loaded from the cache) first and timed separately, then ``--steps`` steps are timed.
A "pair interaction" is one directed neighbour pair (i gathers j) in one right-hand side; a step has two.
Scenes start from a perturbed lattice (random velocities of 1 % of the sound speed) so that every branch
of the loop (artificial viscosity, plasticity) runs.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

SCENES = {
    "hydro": {"materials": {"m": {"preset": "ideal_gas"}}, "energy": 2.5, "strength": False},
    "elastic": {"materials": {"m": {"density": 1000.0, "eos": {"kind": "linear", "bulk_modulus": 1e9},
                                    "strength": {"kind": "elastic", "shear_modulus": 5e8}}}},
    "elastic_plastic": {"materials": {"m": {"preset": "aluminium"}}},
    "fracture": {"materials": {"m": {"preset": "basalt"}}},
}


def scenario(scene: str, dim: int, n: float) -> dict:
    side = 1.0
    dx = side / round(n ** (1.0 / dim))
    spec = SCENES[scene]
    body = {"name": "block", "material": "m", "shape": {"kind": "box", "min": [0.0] * dim, "max": [side] * dim}}
    if "energy" in spec:
        body["internal_energy"] = spec["energy"]
    return {
        "name": f"bench_{scene}_{dim}d",
        "dim": dim,
        "materials": spec["materials"],
        "bodies": [body],
        "resolution": {"dx": dx, "h_over_dx": 1.3},
        "time": {"t_end": 1e9},
        "output": {"snapshot_interval": 1e9},
        "guards": {"max_neighbours": 100000},
    }


def measure(scene: str, dim: int, n: float, steps: int) -> dict:
    """Runs inside the child process."""
    import numpy as np

    from sphcore.runner import setup
    from sphcore.schema import Scenario

    sc = Scenario.model_validate(scenario(scene, dim, n))
    t0 = time.perf_counter()
    sim = setup(sc)
    t_setup = time.perf_counter() - t0
    rng = np.random.default_rng(1)
    a = sim.arrays
    t0 = time.perf_counter()
    sim.evaluate()
    sim.advance(0, 1e9)
    t_compile = time.perf_counter() - t0
    c = float(np.median(a["cs"])) + (float(np.median(np.sqrt(a["mat_mu"][a["mat"]] / a["rho"]))) if "S" in a else 0.0)
    a["v"][:] += 0.01 * c * rng.standard_normal(a["v"].shape)
    sim.advance(1, 1e9)  # warm caches
    t0 = time.perf_counter()
    done, code, _ = sim.advance(steps, 1e9)
    t_step = (time.perf_counter() - t0) / max(done, 1)
    pairs = int(a["nnb"].sum())
    state_bytes = sum(v.nbytes for k, v in a.items() if hasattr(v, "nbytes") and v.ndim >= 1 and v.shape[0] == sim.n)
    import resource

    return {
        "scene": scene,
        "dim": dim,
        "n": sim.n,
        "threads": int(os.environ.get("NUMBA_NUM_THREADS", "0")),
        "steps": done,
        "trip": code,
        "seconds_per_step": t_step,
        "particle_steps_per_second": sim.n / t_step,
        "pairs_per_rhs": pairs,
        "pair_interactions_per_second": 2 * pairs / t_step,
        "neighbours_mean": pairs / sim.n,
        "compile_or_load_seconds": t_compile,
        "setup_seconds": t_setup,
        "state_bytes_per_particle": state_bytes / sim.n,
        "peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", nargs="+", default=["hydro", "elastic", "elastic_plastic", "fracture"])
    ap.add_argument("--dims", nargs="+", type=int, default=[2, 3])
    ap.add_argument("--sizes", nargs="+", type=float, default=[1e4, 1e5])
    ap.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    ap.add_argument("--steps", type=int, default=0, help="steps to time (default: about 3 s of work)")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/core.json"))
    ap.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        scene, dim, n, steps = args.child
        print(json.dumps(measure(scene, int(dim), float(n), int(steps))))
        return
    rows = []
    for dim in args.dims:
        for scene in args.scenes:
            if scene == "fracture" and dim != 3:
                continue
            for n in args.sizes:
                for th in args.threads:
                    # about 3 s of work, at most 40 steps (the perturbed lattice barely moves in that time)
                    steps = args.steps or min(40, max(2, int(3.0 / (n * {2: 4e-7, 3: 1.2e-6}[dim] / th))))
                    env = dict(os.environ, NUMBA_NUM_THREADS=str(th))
                    out = subprocess.run([sys.executable, __file__, "--child", scene, str(dim), str(n), str(steps)],
                                         capture_output=True, text=True, env=env)
                    if out.returncode != 0:
                        print(out.stderr[-2000:], file=sys.stderr)
                        continue
                    row = json.loads(out.stdout.strip().splitlines()[-1])
                    rows.append(row)
                    print(f"{scene:16s} {dim}D n={row['n']:>8d} threads={th} {row['seconds_per_step'] * 1e3:9.2f} ms/step "
                          f"{row['particle_steps_per_second']:10.3g} p-steps/s {row['pair_interactions_per_second']:10.3g} pairs/s "
                          f"nb={row['neighbours_mean']:.1f} compile={row['compile_or_load_seconds']:.1f}s "
                          f"state={row['state_bytes_per_particle']:.0f} B/particle", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
