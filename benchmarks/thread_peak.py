"""What two threads of this machine give on loops that scale perfectly in principle (issue #21, item 2).

    NUMBA_THREADING_LAYER=omp GOMP_SPINCOUNT=10000 NUMBA_CACHE_DIR=.numba_cache .venv/bin/python \
        benchmarks/thread_peak.py [--rounds 9] [--repeats 3] [--out benchmarks/results/thread_peak.json]

One process; each kernel is a ``prange`` over 2 equal, independent chunks, timed on 1 and on 2 threads
(``numba.set_num_threads``) alternating, round after round, wall clock, minimum over rounds; ``--repeats``
such measurements of each:

* ``fma``: 12 independent multiply-add chains per chunk in registers (``roofline._fma_scalar``; no memory
  traffic);
* ``stream_l2``: each chunk updates dst = 0.5 dst + src over its own 64 KiB row pair (in its core's L2), 2000
  times;
* ``stream_dram``: the same over its own 128 MiB row pair (far beyond the shared L3), twice.

The speed-up 2-thread / 1-thread of each says how much of a second core a thread gets for compute, for
cache-resident and for memory-bound work, the ceiling of any parallel loop here, the pair pass included.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numba
import numpy as np
from numba import njit, prange
from roofline import _fma_scalar as fma_chains

REPO = Path(__file__).resolve().parents[1]


@njit(parallel=True, cache=True)
def fma(n, b, c):
    """roofline's 12 independent multiply-add chains, once per chunk."""
    out = np.zeros(2)
    for k in prange(2):
        out[k] = fma_chains(n, b, c)
    return out


@njit(parallel=True, cache=True)
def stream(dst, src, reps):
    """dst = 0.5 dst + src, reps times over each chunk's rows (a dependent update: not hoisted out of the loop)."""
    for k in prange(2):
        for _ in range(reps):
            for i in range(src.shape[1]):
                dst[k, i] = 0.5 * dst[k, i] + src[k, i]


def speedup(f, rounds, *args):
    """1 and 2 threads alternating, round after round; the minimum wall time of each."""
    times = {1: [], 2: []}
    for threads in (1, 2):
        numba.set_num_threads(threads)
        f(*args)
    for _ in range(rounds):
        for threads in (1, 2):
            numba.set_num_threads(threads)
            t0 = time.perf_counter()
            f(*args)
            times[threads].append(time.perf_counter() - t0)
    return min(times[1]), min(times[2])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--repeats", type=int, default=3, help="independent measurements of each kernel")
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results" / "thread_peak.json"))
    args = ap.parse_args()
    kernels = {
        "fma": (fma, (20_000_000, 0.999999, 1e-7)),
        "stream_l2": (stream, (np.zeros((2, 8192)), np.random.rand(2, 8192), 2000)),
        "stream_dram": (stream, (np.zeros((2, 1 << 24)), np.random.rand(2, 1 << 24), 2)),
    }
    out = {"load_before": os.getloadavg()[0], "threading_layer": None, "kernels": {}}
    for name, (f, a) in kernels.items():
        runs = []
        for _ in range(args.repeats):
            t1, t2 = speedup(f, args.rounds, *a)
            runs.append({"wall_s_1thread": round(t1, 5), "wall_s_2threads": round(t2, 5), "speedup": round(t1 / t2, 3)})
        out["kernels"][name] = runs
        print(name, [r["speedup"] for r in runs], flush=True)
    out["threading_layer"] = numba.threading_layer()
    out["load_after"] = os.getloadavg()[0]
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
