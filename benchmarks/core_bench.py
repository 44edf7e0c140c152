"""Core throughput benchmark (issue #8): scaling, threads, per-phase cost, memory, compile time, output.

    NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/core_bench.py            # everything below
    ... core_bench.py scaling --cases elastic:2 elastic:3 fracture:3 --sizes 1e4 3e4 1e5 3e5 1e6 --threads 1 2
    ... core_bench.py compile --cases elastic:2 fracture:3 rings
    ... core_bench.py memory  --cases fracture:3 --sizes 1e6 --steps 2    # state B/particle and peak RSS only
    ... core_bench.py plot    --json benchmarks/results/core.json --png docs/img/performance_scaling.png

Every (scene, dim, size, threads) measurement runs in its own process (NUMBA_NUM_THREADS and the
threading layer are fixed per process).  In the child:

* **setup** (``sphcore.runner.setup``) is timed, and inside it the particle generation, the Weibull flaw
  table (fracture scenes) and the cell sort;
* the plan is compiled or loaded from the cache (``evaluate`` + ``advance(0)``) and timed separately;
* the lattice gets random velocities of 1 % of the sound speed (every branch of the loop runs), then
  ``--steps`` steps are timed in wall-clock and process CPU seconds (1e6 particles: 1-3 steps);
* **phases**: the generated module's functions are called directly on the Simulation and timed
  (median of a few calls): neighbour search (``grid_for`` + ``build_cells``), ``particle_update``,
  ``pair_pass``, ``stress_rate``, the whole ``rhs``, ``time_step``, the integrator stages
  (``save_start``, ``stage``, ``correct``), the per-step diagnostics (``record``, ``guard``) and one
  snapshot through ``sphcore.io.ResultWriter`` (fields gathered back to input order, as ``run_scenario``
  does) plus, for fracture scenes, the fragment search (``find_fragments``);
* **memory**: the bytes of every per-particle array divided by N, and the peak RSS of the process.

A "pair interaction" is one directed neighbour pair (i gathers j, self excluded) in one right-hand side;
a step has two (Heun predictor-corrector).  ``compile`` measures the first-run compile time of a plan in
a fresh, empty NUMBA_CACHE_DIR (cold) and then in a second process on the same directory (warm).
Times are from a shared machine: the JSON records the load average before and after every child.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

SCENES = {
    "hydro": {"materials": {"m": {"preset": "ideal_gas"}}, "energy": 2.5, "strength": False},
    "elastic": {"materials": {"m": {"density": 1000.0, "eos": {"kind": "linear", "bulk_modulus": 1e9},
                                    "strength": {"kind": "elastic", "shear_modulus": 5e8}}}},
    "elastic_plastic": {"materials": {"m": {"preset": "aluminium"}}},
    "fracture": {"materials": {"m": {"preset": "basalt"}}},
}

#: rough wall seconds per particle-step on 1 thread, to size the step count
EST = {2: 1.2e-6, 3: 4e-6}


def load() -> list[float]:
    return [round(v, 2) for v in os.getloadavg()]


def scenario(scene: str, dim: int, n: float) -> dict:
    if scene == "rings":
        d = json.loads((REPO / "examples" / "rubber_rings.json").read_text())
        for b in d["bodies"]:
            b["lattice"] = "nodes"
        d["integrator"]["fixed_dt"] = 1e-8
        return d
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


def _median_time(f, reps: int) -> float:
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


CPU_PHASES: dict[str, float] = {}


def _phase_time(name: str, f, reps: int) -> float:
    """Min over ``reps`` calls of the wall time (the least-disturbed call on a shared machine); the min
    of the process CPU time goes to CPU_PHASES."""
    ws, cs = [], []
    for _ in range(reps):
        w0, c0 = time.perf_counter(), time.process_time()
        f()
        ws.append(time.perf_counter() - w0)
        cs.append(time.process_time() - c0)
    CPU_PHASES[name] = min(cs)
    return min(ws)


# ---------------------------------------------------------------------------------------------
def measure(scene: str, dim: int, n: float, steps: int, phases: bool = True) -> dict:
    """Runs inside the child process."""
    import resource

    import numpy as np

    import sphcore.physics.fracture.flaws as flaws_mod
    import sphcore.runner as runner
    from sphcore.schema import Scenario

    parts: dict[str, float] = {}

    def timed(name, f):
        def g(*a, **kw):
            t0 = time.perf_counter()
            try:
                return f(*a, **kw)
            finally:
                parts[name] = parts.get(name, 0.0) + time.perf_counter() - t0
        return g

    runner.build_particles = timed("particles", runner.build_particles)
    runner.load_plan_module = timed("plan_module", runner.load_plan_module)
    flaws_mod.make_flaw_table = timed("flaws", flaws_mod.make_flaw_table)
    runner.Simulation.reorder = timed("cell_sort", runner.Simulation.reorder)

    sc = Scenario.model_validate(scenario(scene, dim, n))
    t0 = time.perf_counter()
    sim = runner.setup(sc)
    t_setup = time.perf_counter() - t0
    rss_setup = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    a = sim.arrays
    t0 = time.perf_counter()
    sim.evaluate()
    sim.advance(0, 1e9)
    t_compile = time.perf_counter() - t0
    rng = np.random.default_rng(1)
    c = float(np.median(a["cs"])) + (float(np.median(np.sqrt(a["mat_mu"][a["mat"]] / a["rho"]))) if "S" in a else 0.0)
    if scene != "rings":
        a["v"][:] += 0.01 * c * rng.standard_normal(a["v"].shape)
    if sim.n < 500_000:
        sim.advance(1, 1e9)  # warm caches
    w0, c0 = time.perf_counter(), time.process_time()
    done, code, _ = sim.advance(steps, 1e9)
    t_step = (time.perf_counter() - w0) / max(done, 1)
    cpu_step = (time.process_time() - c0) / max(done, 1)
    pairs = int(a["nnb"].sum())
    state_bytes = sum(v.nbytes for k, v in a.items() if isinstance(v, np.ndarray) and v.ndim >= 1 and v.shape[0] == sim.n)
    array_bytes = {k: v.nbytes for k, v in a.items() if isinstance(v, np.ndarray) and v.ndim >= 1 and v.shape[0] == sim.n}
    row = {
        "scene": scene,
        "dim": sc.dim,
        "n": sim.n,
        "threads": int(os.environ.get("NUMBA_NUM_THREADS", "0")),
        "threading_layer": os.environ.get("NUMBA_THREADING_LAYER", ""),
        "steps": done,
        "trip": code,
        "seconds_per_step": t_step,
        "cpu_seconds_per_step": cpu_step,
        "us_per_particle_step": t_step / sim.n * 1e6,
        "cpu_us_per_particle_step": cpu_step / sim.n * 1e6,
        "particle_steps_per_second": sim.n / t_step,
        "pairs_per_rhs": pairs,
        "pair_interactions_per_second": 2 * pairs / t_step,
        "pair_interactions_per_cpu_second": 2 * pairs / cpu_step,
        "neighbours_mean": pairs / sim.n,
        "compile_or_load_seconds": t_compile,
        "setup_seconds": t_setup,
        "setup_parts_seconds": parts,
        "state_bytes_per_particle": state_bytes / sim.n,
        "state_bytes_total": state_bytes,
        "array_bytes_per_particle": {k: v / sim.n for k, v in sorted(array_bytes.items(), key=lambda kv: -kv[1])},
    }
    if phases:
        row["phases_seconds"] = _phases(sim, sc, reps=1 if sim.n >= 500_000 else 3)
        row["phases_cpu_seconds"] = dict(CPU_PHASES)
        ph = row["phases_seconds"]
        row["pair_pass_interactions_per_second"] = pairs / ph["pair_pass"]
    row["peak_rss_after_setup_bytes"] = rss_setup
    row["peak_rss_bytes"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    row["peak_rss_bytes_per_particle"] = row["peak_rss_bytes"] / sim.n
    return row


def _phases(sim, sc, reps: int) -> dict:
    import numpy as np

    from sphcore.io import ResultWriter
    from sphcore.runner import SERIES, _snapshot_fields

    m, a = sim.mod, sim.arrays
    out: dict[str, float] = {}
    g = sim.cell_grid()
    row = np.zeros(a["hist"].shape[1])

    def phase(name, **given):
        return sim.bind(name, t=sim.t, **g, **given)

    out["neighbour_search"] = _phase_time("neighbour_search", sim.cell_grid, reps)
    out["particle_update"] = _phase_time("particle_update", phase("particle_update"), reps)
    for name in ("first_pass", "correction_pass"):
        if hasattr(m, name):
            out[name] = _phase_time(name, phase(name), reps)
    out["pair_pass"] = _phase_time("pair_pass", phase("pair_pass"), reps)
    if hasattr(m, "stress_rate"):
        out["stress_rate"] = _phase_time("stress_rate", phase("stress_rate"), reps)
    out["rhs"] = _phase_time("rhs", phase("rhs"), reps)
    out["time_step"] = _phase_time("time_step", phase("time_step"), reps)
    phase("save_start", c_start=0.0)()
    out["save_start"] = _phase_time("save_start", phase("save_start", c_start=0.0), reps)  # c = 0: y stays
    out["stage"] = _phase_time("stage", phase("stage", c_start=0.0, c_new=0.0), reps)  # y = y0: restores the saved state
    out["correct"] = _phase_time("correct", phase("correct", final=False), reps)
    out["record"] = _phase_time("record", phase("record", row=row, dt=1e-9), reps)
    out["guard"] = _phase_time("guard", phase("guard"), reps)
    for d in (out, CPU_PHASES):
        d["step_sum"] = (2 * d["rhs"] + d["time_step"] + d["save_start"] + d["stage"] + 2 * d["correct"]
                         + d["record"] + d["guard"])
    # one snapshot as run_scenario writes it
    fields = _snapshot_fields(sim)
    tmp = Path(tempfile.mkdtemp(prefix="sphlab-bench-"))
    try:
        plan_d = sim.plan.model_dump()
        w = ResultWriter(tmp / "bench.h5", scenario_json=sc.model_dump_json(), plan=plan_d, n_particles=sim.n, dim=sc.dim,
                         fields=fields, precision=sc.output.precision, series_fields=SERIES,
                         fragments=sim.plan.fracture and sc.output.fragments)

        def snap():
            arrays = {f: sim.field(f) for f in fields}
            w.write_snapshot(sim.step, sim.t, arrays)

        out["snapshot_first"] = _phase_time("snapshot_first", snap, 1)
        out["snapshot"] = _phase_time("snapshot", snap, 2)
        out["snapshot_bytes"] = (tmp / "bench.h5").stat().st_size / 3  # three snapshots written
        if sim.plan.fracture:
            from sphcore.physics.fracture.fragments import find_fragments

            def frag():
                find_fragments(sim.field("position"), sim.field("mass"), sim.field("velocity"), sim.field("damage"),
                               sc.output.fragment_linking_length * float(np.median(a["h"])))

            out["fragments_first"] = _phase_time("fragments_first", frag, 1)
            out["fragments"] = _phase_time("fragments", frag, 1)
        w.close()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def compile_child(case: str) -> dict:
    """Time imports, setup and the first evaluate/advance (= compile or cache load) of one plan."""
    t0 = time.perf_counter()
    from sphcore.runner import setup
    from sphcore.schema import Scenario

    t_import = time.perf_counter() - t0
    scene, dim = (case.split(":") + ["2"])[:2] if case != "rings" else ("rings", "2")
    sc = Scenario.model_validate(scenario(scene, int(dim), 4000 if int(dim) == 2 else 8000))
    t0 = time.perf_counter()
    sim = setup(sc)
    t_setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    sim.evaluate()
    sim.advance(0, 1e9)
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    sim.advance(1, 1e9)
    t_one = time.perf_counter() - t0
    return {"case": case, "plan": sim.plan.key, "n": sim.n, "import_s": t_import, "setup_s": t_setup,
            "compile_or_load_s": t_first, "first_step_s": t_one}


# ---------------------------------------------------------------------------------------------
def _child(args: list[str], env: dict) -> dict | None:
    la = load()
    out = subprocess.run([sys.executable, __file__, *args], capture_output=True, text=True, env=env)
    if out.returncode != 0:
        print(out.stderr[-3000:], file=sys.stderr)
        return None
    row = json.loads(out.stdout.strip().splitlines()[-1])
    row["load_before"], row["load_after"] = la, load()
    return row


def _env(threads: int, layer: str, cache: str | None = None) -> dict:
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads), NUMBA_THREADING_LAYER=layer)
    env.setdefault("NUMBA_CACHE_DIR", str(REPO / ".numba_cache"))
    if cache:
        env["NUMBA_CACHE_DIR"] = cache
    env["PYTHONPATH"] = str(REPO / "worker") + os.pathsep + env.get("PYTHONPATH", "")
    return env


def run_scaling(args) -> list[dict]:
    rows = []
    for case in args.cases:
        scene, dim = case.split(":")
        dim = int(dim)
        for n in args.sizes:
            for th in args.threads:
                steps = args.steps or (min(3, max(1, int(20.0 / (n * EST[dim] / th)))) if n >= 5e5 else
                                       min(40, max(2, int(4.0 / (n * EST[dim] / th)))))
                for layer in args.layers:
                    row = _child(["--child", scene, str(dim), str(n), str(steps)], _env(th, layer))
                    if row is None:
                        continue
                    rows.append(row)
                    ph = row.get("phases_seconds", {})
                    print(f"{scene:9s} {dim}D n={row['n']:>8d} thr={th} {layer:9s} {row['seconds_per_step'] * 1e3:9.2f} ms/step "
                          f"(cpu {row['cpu_seconds_per_step'] * 1e3:8.2f}) {row['us_per_particle_step']:6.3f} us/p-step "
                          f"{row['pair_interactions_per_second'] / 1e6:6.1f} Mpairs/s (cpu {row['pair_interactions_per_cpu_second'] / 1e6:5.1f}) "
                          f"pair_pass {ph.get('pair_pass', 0) * 1e3:8.2f} ms nb={row['neighbours_mean']:.1f} "
                          f"setup={row['setup_seconds']:.2f}s state={row['state_bytes_per_particle']:.0f} B/p "
                          f"rss={row['peak_rss_bytes'] / 2**20:.0f} MiB load={row['load_before'][0]}", flush=True)
    return rows


def run_compile(args) -> list[dict]:
    rows = []
    for case in args.cases:
        cache = tempfile.mkdtemp(prefix="sphlab-cold-cache-")
        try:
            for label in ("cold", "warm"):
                row = _child(["--compile-child", case], _env(1, args.layers[0], cache))
                if row:
                    row["cache"] = label
                    rows.append(row)
                    print(f"compile {case:12s} {label}: import {row['import_s']:.2f}s setup {row['setup_s']:.2f}s "
                          f"compile/load {row['compile_or_load_s']:.2f}s first step {row['first_step_s']:.3f}s "
                          f"load={row['load_before'][0]}", flush=True)
        finally:
            shutil.rmtree(cache, ignore_errors=True)
    return rows


def plot(rows: list[dict], png: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    groups = sorted({(r["scene"], r["dim"], r["threads"]) for r in rows})
    for scene, dim, th in groups:
        sel = sorted((r for r in rows if (r["scene"], r["dim"], r["threads"]) == (scene, dim, th)), key=lambda r: r["n"])
        if not sel:
            continue
        ns = [r["n"] for r in sel]
        style = "-o" if th == 1 else "--s"
        axes[0].loglog(ns, [r["us_per_particle_step"] for r in sel], style, label=f"{scene} {dim}D, {th} thr (wall)")
        if th == 1:
            axes[1].semilogx(ns, [r["pair_interactions_per_cpu_second"] / 1e6 for r in sel], style, label=f"{scene} {dim}D step")
            axes[1].semilogx(ns, [r["pair_pass_interactions_per_second"] / 1e6 for r in sel if "pair_pass_interactions_per_second" in r],
                             ":^", label=f"{scene} {dim}D pair pass (wall)")
    axes[0].set_xlabel("particles N")
    axes[0].set_ylabel("µs per particle-step (wall)")
    axes[0].set_title("cost per particle-step")
    axes[0].grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[1].set_xlabel("particles N")
    axes[1].set_ylabel("M pair interactions / s, 1 thread")
    axes[1].set_title("pair rate per core (step: per CPU-second)")
    axes[1].grid(True, which="both", alpha=0.3)
    axes[1].legend(fontsize=7)
    la = sorted({tuple(r.get("load_before", [])) for r in rows})
    fig.suptitle(f"sphlab core, 2-vCPU shared VM (load average during runs {min(x[0] for x in la if x):.1f}-{max(x[0] for x in la if x):.1f})",
                 fontsize=9)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)


DEFAULT_SIZES = [1e4, 3e4, 1e5, 3e5, 1e6]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mode", nargs="?", default="all", choices=["all", "scaling", "compile", "plot", "memory"])
    ap.add_argument("--cases", nargs="+", default=None, help="scene:dim (scaling) or plan cases (compile); rings = PySPH's rings")
    ap.add_argument("--sizes", nargs="+", type=float, default=DEFAULT_SIZES)
    ap.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    ap.add_argument("--layers", nargs="+", default=["workqueue"], help="NUMBA_THREADING_LAYER values to compare")
    ap.add_argument("--steps", type=int, default=0, help="steps to time (default: ~4 s of work, 1-3 steps at >= 5e5)")
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results" / "core.json")
    ap.add_argument("--json", type=Path, default=None, help="plot: read this results file")
    ap.add_argument("--png", type=Path, default=REPO / "docs" / "img" / "performance_scaling.png")
    ap.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    ap.add_argument("--no-phases", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--compile-child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        scene, dim, n, steps = args.child
        print(json.dumps(measure(scene, int(dim), float(n), int(steps), phases=not args.no_phases)))
        return
    if args.mode == "memory":
        # setup + compile/load + --steps steps (default 2), no phase timings: state bytes and peak RSS
        for case in args.cases or ["fracture:3"]:
            scene, dim = case.split(":")
            for n in args.sizes if args.sizes != DEFAULT_SIZES else [1e6]:
                row = _child(["--child", scene, dim, str(n), str(args.steps or 2), "--no-phases"], _env(1, args.layers[0]))
                if row is None:
                    continue
                big = ", ".join(f"{k} {v:.0f}" for k, v in list(row["array_bytes_per_particle"].items())[:4])
                print(f"memory {scene} {dim}D n={row['n']}: state {row['state_bytes_per_particle']:.0f} B/particle "
                      f"({row['state_bytes_total'] / 1e9:.3f} GB; {big}), peak RSS after setup "
                      f"{row['peak_rss_after_setup_bytes'] / 1e9:.3f} GB, peak RSS {row['peak_rss_bytes'] / 1e9:.3f} GB "
                      f"({row['peak_rss_bytes'] / 2**20:.0f} MiB) after {row['steps']} steps", flush=True)
                print(json.dumps(row))
        return
    if args.compile_child:
        print(json.dumps(compile_child(args.compile_child)))
        return
    if args.mode == "plot":
        data = json.loads((args.json or args.out).read_text())
        plot(data["scaling"] if isinstance(data, dict) else data, args.png)
        return
    prev = json.loads(args.out.read_text()) if args.out.exists() else {}
    if not isinstance(prev, dict):
        prev = {}
    result = dict(prev)
    result["load_start"] = load()
    if args.mode in ("all", "scaling"):
        a = argparse.Namespace(**vars(args))
        a.cases = args.cases or ["elastic:2", "elastic:3", "fracture:3"]
        result["scaling"] = run_scaling(a)
    if args.mode in ("all", "compile"):
        a = argparse.Namespace(**vars(args))
        a.cases = args.cases if args.mode == "compile" and args.cases else ["elastic:2", "fracture:3", "rings"]
        result["compile"] = run_compile(a)
    result["load_end"] = load()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1))
    if result.get("scaling"):
        plot(result["scaling"], args.png)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
