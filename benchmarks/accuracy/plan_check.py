"""`sphlab plan` against runs at the proposed resolution: the achieved error within 1.5x of the target.

    NUMBA_NUM_THREADS=1 python benchmarks/accuracy/plan_check.py [--only cantilever] [--out FILE]

Sod and the elastic wave are also tests (tests/core/test_study.py); the cantilever (a 1,250-particle plate over
a quarter period, minutes) is checked here. Writes benchmarks/results/plan_check.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "worker"))

CHECKS = {"sod": ("sod_shock_tube", 0.008), "elastic_wave": ("elastic_wave_bar", 0.025),
          "cantilever": ("oscillating_plate", 0.05)}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--out", default=str(ROOT / "benchmarks/results/plan_check.json"))
    args = ap.parse_args(argv)
    from sphcore.runner import run_scenario
    from sphcore.schema import Scenario
    from sphcore.study import plan_resolution

    rows = []
    for name, (example, target) in CHECKS.items():
        if args.only and name not in args.only:
            continue
        sc = Scenario.model_validate_json((ROOT / "examples" / f"{example}.json").read_text())
        p = plan_resolution(sc, error=target)
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory() as d:
            res = run_scenario(Scenario.model_validate(p["scenario"]), Path(d) / "r.h5")
        got = (res.accuracy.get("reference_error") or {}).get("value")
        ok = got is not None and target / 1.5 <= got <= target * 1.5
        row = {"check": name, "target": target, "dx": p["dx"], "predicted_error": p["predicted_error"],
               "achieved_error": got, "within_1_5x": ok, "confidence": p["confidence"], "status": res.status,
               "predicted_wall": p["wall_seconds"], "wall": time.perf_counter() - t0, "steps": res.steps,
               "predicted_steps": p["steps"], "particles": res.n_particles}
        rows.append(row)
        print(json.dumps(row), flush=True)
        Path(args.out).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
