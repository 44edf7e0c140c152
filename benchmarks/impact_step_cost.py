"""What a step of the Nakamura impact costs as the run goes on, and the pairs its cell grid makes it scan.

    NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/impact_step_cost.py LABEL=RESULT.h5 [LABEL=RESULT.h5 ...] \
        [--out benchmarks/results/impact_step_cost.json]

Each RESULT.h5 is a run of ``examples/basalt_impact.json`` (``benchmarks/nakamura_study.py --runs-dir DIR`` keeps
one per spacing); LABEL says what it is (the core and the command that made it).  For each interval between
snapshots: the steps and the wall time per step from the run's own history, and at the snapshot that opens it the
particles' h (largest, median, mean) and, on two grids (``sphcore.neighbours.cell_grid``), the cell side, the wide
particles and the mean number of candidates a particle scans:

* ``largest_h``: every particle binned, cells sized by the largest h (``wide_ratio = inf``); a particle scans the
  particles of its 3^D cells;
* ``wide_split``: cells sized by ``WIDE_H`` times the mean h where the largest h is above that; a narrow particle
  scans its 3^D cells, a wide one the cells its support reaches plus the other wide particles.

The symmetric pair pass visits each pair once, so it scans about half of these candidates.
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
from sphcore.neighbours import WIDE_H, cell_grid  # noqa: E402
from sphcore.schema import Scenario  # noqa: E402


def box_sums(table: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sums of ``table`` over the inclusive index boxes a[k] .. b[k] (3 axes), from its summed-area table."""
    sat = np.zeros(tuple(s + 1 for s in table.shape), dtype=np.int64)
    sat[1:, 1:, 1:] = table.cumsum(0).cumsum(1).cumsum(2)
    out = np.zeros(len(a), dtype=np.int64)
    b1 = b + 1
    for corner in range(8):
        idx = [np.where((corner >> d) & 1, b1[:, d], a[:, d]) for d in range(3)]
        sign = (-1) ** (3 - sum((corner >> d) & 1 for d in range(3)))
        out += sign * sat[idx[0], idx[1], idx[2]]
    return out


def grid_candidates(x: np.ndarray, h: np.ndarray, support: float, ratio: float) -> dict:
    """Cell side, wide particles and mean candidates per particle on ``cell_grid(x, h, ratio, ...)``."""
    dim = x.shape[1]
    xx = np.zeros((len(x), 3))
    xx[:, :dim] = x
    start, order, cell_of, ncell, lo, size = cell_grid(xx, h, ratio, support, np.zeros(3), np.zeros(3))
    total = int(np.prod(ncell))
    counts = np.diff(start[:total + 1]).reshape(tuple(ncell[::-1])).transpose(2, 1, 0)  # [c0, c1, c2]
    wide = cell_of == total
    narrow = ~wide
    k = np.minimum(((xx[narrow] - lo) / size).astype(np.int64), ncell - 1)
    cand = box_sums(counts, np.maximum(k - 1, 0), np.minimum(k + 1, ncell - 1)).astype(float)
    nwide = int(wide.sum())
    if nwide:
        reach = 0.5 * (support * h[wide][:, None] + size[None, :])
        a = np.floor((xx[wide] - reach - lo) / size).astype(np.int64)
        b = np.floor((xx[wide] + reach - lo) / size).astype(np.int64)
        empty = np.any((b < 0) | (a >= ncell), axis=1)
        a, b = np.clip(a, 0, ncell - 1), np.clip(b, 0, ncell - 1)
        wide_cand = np.where(empty, 0, box_sums(counts, a, b)) + (nwide - 1)
        cand = np.concatenate([cand, wide_cand])
    return {"cell": float(size[0]), "wide": nwide, "candidates_per_particle": round(float(cand.mean()), 1)}


def rows_of(path: str) -> tuple[int, list[dict]]:
    rd = ResultReader(path)
    support = KERNELS[Scenario.model_validate(rd.scenario).resolution.kernel].support
    series = rd.series()
    t_hist, wall = series["time"], series["wall_seconds"]
    times = rd.times()
    rows = []
    for k in range(rd.n_snapshots - 1):
        s = rd.snapshot(k, ["position", "smoothing_length"])
        x, h = s["position"], s["smoothing_length"]
        steps = (t_hist > times[k]) & (t_hist <= times[k + 1])
        rows.append({
            "t_start": float(times[k]), "t_end": float(times[k + 1]), "steps": int(steps.sum()),
            "wall_ms_per_step": round(1e3 * float(np.mean(wall[steps])), 2) if steps.any() else None,
            "h_max": float(h.max()), "h_median": float(np.median(h)), "h_mean": float(h.mean()),
            "largest_h": grid_candidates(x, h, support, np.inf),
            "wide_split": grid_candidates(x, h, support, WIDE_H),
        })
        print(json.dumps(rows[-1]), flush=True)
    return len(x), rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", metavar="LABEL=RESULT.h5")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "impact_step_cost.json"))
    args = ap.parse_args()
    runs = []
    for item in args.results:
        label, _, path = item.rpartition("=")
        n, rows = rows_of(path)
        runs.append({"label": label or path, "particles": n, "rows": rows})
    Path(args.out).write_text(json.dumps({"wide_h": WIDE_H, "runs": runs}, indent=1) + "\n")


if __name__ == "__main__":
    main()
