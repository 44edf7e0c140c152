"""Predicted against measured wall time for every shipped example (sphcore.cost.predict_wall).

    python benchmarks/cost_model.py [--threads 1,2] [--budget 20] [--only NAME ...] [--out FILE] [--fit]
    python benchmarks/cost_model.py --rescore [--fit]     # today's model against the recorded runs

Each example runs in a fresh process (imports, plan load or compile, setup, steps, snapshots: what a user
waits for), at a reduced t_end where its predicted stepping exceeds --budget seconds (t_end and the snapshot
interval scaled together, so the snapshot count is the shipped one). The prediction is made for the scenario
as run, with the plan's cache state checked just before. The number compared with the prediction is the
child's CPU time per thread it used, the wall time it would take on free cores (the wall time and the load
average before each run are recorded too: on a shared machine they explain outliers). ``--fit`` prints the
per-pair, per-particle and per-step costs that fit the measured stepping seconds per step (least squares per
dimension): the calibration the model's constants come from.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "worker"))

CHILD = r"""
import json, sys, time, tempfile, os
t0 = time.perf_counter()
from sphcore.schema import Scenario
from sphcore.runner import run_scenario
sc = Scenario.model_validate_json(sys.stdin.read())
with tempfile.TemporaryDirectory() as d:
    r = run_scenario(sc, os.path.join(d, "r.h5"))
import resource
ru = resource.getrusage(resource.RUSAGE_SELF)
print("RESULT " + json.dumps({"status": r.status, "steps": r.steps, "n": r.n_particles, "cost": r.cost,
                              "process_seconds": time.perf_counter() - t0, "cpu_seconds": ru.ru_utime + ru.ru_stime,
                              "error": r.error}))
"""


def examples(only):
    paths = sorted(ROOT.glob("examples/*.json")) + sorted(ROOT.glob("examples/hard/*.json"))
    return [p for p in paths if not only or p.stem in only]


def reduced(sc, threads, budget):
    from sphcore.cost import predict_wall

    w = predict_wall(sc, threads=threads, cached=True)
    if w["stepping_seconds"] <= budget:
        return sc, 1.0
    f = budget / w["stepping_seconds"]
    return scaled(sc, f), f


def scaled(sc, f):
    if f == 1.0:
        return sc
    d = json.loads(sc.model_dump_json())
    d["time"]["t_end"] = sc.time.t_end * f
    d["output"]["snapshot_interval"] = sc.output.snapshot_interval * f
    from sphcore.schema import Scenario

    return Scenario.model_validate(d)


def rescore(path):
    """Predictions of today's model for the runs recorded in ``path`` (the same reduced scenarios)."""
    from sphcore.cost import predict_wall
    from sphcore.schema import Scenario

    rows = json.loads(Path(path).read_text())["rows"]
    print("| example | threads | t_end x | particles | cached | steps predicted (range) | steps measured | "
          "wall predicted [range] s | measured s (CPU per thread) | ratio | wall s (load) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    n_ok = 0
    for r in rows:
        p = next(p for p in examples(None) if p.stem == r["example"])
        sc = scaled(Scenario.model_validate_json(p.read_text()), r["t_end_fraction"])
        w = predict_wall(sc, threads=r["threads"], cached=bool(r["plan_cached"]))
        lo, hi = w["wall_seconds_range"]
        m = r["measured"]
        ratio = m["free_core_wall"] / w["wall_seconds"]
        n_ok += 1 / 1.5 <= ratio <= 1.5
        print(f"| {r['example']} | {r['threads']} | {r['t_end_fraction']:.3g} | {r['particles']} | {r['plan_cached']} | "
              f"{w['steps']} ({w['steps_range'][0]}-{w['steps_range'][1]}) | {m['steps']} | {w['wall_seconds']:.3g} "
              f"[{lo:.3g}, {hi:.3g}] | {m['free_core_wall']:.3g} | {ratio:.2f} | {m['wall']:.3g} ({r['load_before']:.1f}) |")
    print(f"\nwithin 1.5x: {n_ok} of {len(rows)}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--budget", type=float, default=20.0, help="predicted stepping seconds per run at most")
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--out", default=str(ROOT / "benchmarks/results/cost_model.json"))
    ap.add_argument("--fit", action="store_true")
    ap.add_argument("--rescore", action="store_true", help="only re-predict the runs recorded in --out (no runs)")
    args = ap.parse_args(argv)
    if args.rescore:
        rescore(args.out)
        if args.fit:
            fit(json.loads(Path(args.out).read_text())["rows"])
        return
    from sphcore.cost import plan_cached, predict_wall
    from sphcore.schema import Scenario

    rows = []
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "worker"), os.environ.get("PYTHONPATH", "")]))
    for T in [int(t) for t in args.threads.split(",")]:
        for path in examples(args.only):
            sc0 = Scenario.model_validate_json(path.read_text())
            sc, f = reduced(sc0, T, args.budget)
            cached = plan_cached(sc)
            pred = predict_wall(sc, threads=T, cached=bool(cached))
            load = os.getloadavg()[0]
            t0 = time.perf_counter()
            p = subprocess.run([sys.executable, "-c", CHILD], input=sc.model_dump_json(), capture_output=True,
                               text=True, env=dict(env, NUMBA_NUM_THREADS=str(T)))
            wall = time.perf_counter() - t0
            line = next((ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")), None)
            if line is None:
                print(f"{path.stem}: child failed: {p.stderr[-500:]}", file=sys.stderr)
                continue
            res = json.loads(line[7:])
            lo, hi = pred["wall_seconds_range"]
            row = {
                "example": path.stem, "threads": T, "t_end_fraction": f, "particles": res["n"], "plan_cached": cached,
                "load_before": load, "status": res["status"],
                "predicted": {"wall": pred["wall_seconds"], "range": [lo, hi], "steps": pred["steps"],
                              "steps_range": list(pred["steps_range"]), "dt_criterion": pred["dt_criterion"],
                              "step_seconds": pred["step_seconds"], "compile": pred["compile_seconds"]},
                "measured": {"wall": wall, "steps": res["steps"], "compile": res["cost"]["compile_seconds"],
                             "setup": res["cost"]["setup_seconds"], "stepping": res["cost"]["stepping_seconds"],
                             "output": res["cost"]["output_seconds"],
                             "step_seconds": res["cost"]["stepping_seconds"] / max(res["steps"], 1)},
            }
            # on a shared machine the process's CPU time per thread used is the wall time it would take on free
            # cores: the number compared (wall is recorded too)
            used = res["cost"].get("threads") or 1
            free = res["cpu_seconds"] / used
            row["measured"]["cpu"] = res["cpu_seconds"]
            row["measured"]["free_core_wall"] = free
            row["ratio"] = free / pred["wall_seconds"]
            row["wall_ratio"] = wall / pred["wall_seconds"]
            row["in_range"] = lo <= free <= hi
            rows.append(row)
            print(f"{path.stem:28s} T={T} f={f:6.3g} N={res['n']:6d} cached={str(cached):5s} load={load:4.1f} "
                  f"steps {pred['steps']:7d} vs {res['steps']:7d}  wall {pred['wall_seconds']:8.2f} "
                  f"[{lo:7.2f},{hi:8.2f}] vs cpu/thread {free:8.2f} (wall {wall:7.2f})  ratio {row['ratio']:.2f}", flush=True)
            Path(args.out).parent.mkdir(parents=True, exist_ok=True)
            Path(args.out).write_text(json.dumps({"rows": rows, "budget": args.budget}, indent=1))
    ok = [r for r in rows if 1 / 1.5 <= r["ratio"] <= 1.5]
    print(f"within 1.5x: {len(ok)} of {len(rows)}; in the predicted range: {sum(r['in_range'] for r in rows)}")
    if args.fit:
        fit(rows)


def fit(rows):
    """Least squares per dimension of measured seconds per step against 2 N n_nb, N and 1 (1-thread rows)."""
    import numpy as np

    from sphcore.cost import neighbours
    from sphcore.schema import Scenario

    by_dim = {}
    for r in rows:
        if r["threads"] != 1:
            continue
        p = next(p for p in examples(None) if p.stem == r["example"])
        sc = Scenario.model_validate_json(p.read_text())
        # stepping share of the CPU time (the process's CPU less the parts outside the step loop)
        m = r["measured"]
        share = m["stepping"] / max(m["wall"], 1e-9)
        by_dim.setdefault(sc.dim, []).append((2.0 * r["particles"] * neighbours(sc), r["particles"], 1.0,
                                              m["cpu"] * share / max(m["steps"], 1)))
    for d, pts in sorted(by_dim.items()):
        a = np.array(pts)
        coef, *_ = np.linalg.lstsq(a[:, :3] / a[:, 3:4], np.ones(len(a)), rcond=None)  # relative residuals
        print(f"dim {d}: pair {coef[0]:.3g} s, particle {coef[1]:.3g} s, step {coef[2]:.3g} s ({len(a)} examples)")


if __name__ == "__main__":
    main()
