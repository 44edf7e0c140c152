"""Why a step of the Nakamura impact gets dearer as the run goes on: the cell size follows the largest h.

    NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/impact_step_cost.py RESULT.h5 \
        [--out benchmarks/results/impact_step_cost.json]

RESULT.h5 is a run of ``examples/basalt_impact.json`` (``benchmarks/nakamura_study.py`` writes one per spacing).
For each interval between snapshots: the steps, the wall time per step from the run's own history, and at the
snapshot that opens it the particles' h (largest, 99th percentile, median), the cell side the solver's grid takes
(``sphcore.neighbours.grid_for`` with radius = kernel support x the largest h) and the mean number of candidates a
particle scans: the particles in its 3^3 cells, counted on that grid and on one whose side follows the 99th
percentile of h instead (the particles above it would need a wider stencil: not implemented).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "worker"))

from sphcore.io import ResultReader  # noqa: E402
from sphcore.kernels import KERNELS  # noqa: E402
from sphcore.neighbours import grid_for  # noqa: E402
from sphcore.schema import Scenario  # noqa: E402


def mean_candidates(x: np.ndarray, radius: float) -> tuple[float, list[float]]:
    """Mean over particles of the particle count in the 27 cells around its own, on grid_for's grid."""
    lo, size, ncell = grid_for(x, radius, np.zeros(3), np.zeros(3))
    idx = np.minimum(((x - lo) / size).astype(np.int64), ncell - 1)
    counts = np.zeros(tuple(ncell + 2), dtype=np.int64)
    np.add.at(counts, tuple((idx + 1).T), 1)
    total = np.zeros_like(counts)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                total += np.roll(counts, (dx, dy, dz), axis=(0, 1, 2))
    return float(np.mean(total[tuple((idx + 1).T)])), size.tolist()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("result")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "impact_step_cost.json"))
    ap.add_argument("--label", default=None, help="what the result file is (stored instead of its path)")
    args = ap.parse_args()
    rd = ResultReader(args.result)
    support = KERNELS[Scenario.model_validate(rd.scenario).resolution.kernel].support
    series = rd.series()
    t_hist, wall = series["time"], series["wall_seconds"]
    times = rd.times()
    rows = []
    for k in range(rd.n_snapshots - 1):
        s = rd.snapshot(k, ["position", "smoothing_length"])
        x, h = s["position"], s["smoothing_length"]
        steps = (t_hist > times[k]) & (t_hist <= times[k + 1])
        cand_max, cell_max = mean_candidates(x, support * float(h.max()))
        cand_p99, cell_p99 = mean_candidates(x, support * float(np.percentile(h, 99)))
        rows.append({
            "t_start": float(times[k]), "t_end": float(times[k + 1]), "steps": int(steps.sum()),
            "wall_ms_per_step": round(1e3 * float(np.mean(wall[steps])), 2) if steps.any() else None,
            "h_max": float(h.max()), "h_p99": float(np.percentile(h, 99)), "h_median": float(np.median(h)),
            "cell": cell_max[0], "candidates_per_particle": round(cand_max, 1),
            "cell_from_h_p99": cell_p99[0], "candidates_per_particle_h_p99": round(cand_p99, 1),
            "particles_above_h_p99": int(np.sum(h > np.percentile(h, 99))),
        })
        print(json.dumps(rows[-1]), flush=True)
    Path(args.out).write_text(json.dumps({"result": args.label or str(args.result), "particles": int(len(x)), "rows": rows},
                                         indent=1) + "\n")


if __name__ == "__main__":
    main()
