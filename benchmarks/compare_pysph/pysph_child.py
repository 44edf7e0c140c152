"""Run PySPH's solid_mech/rings.py example once and print one JSON line of timings.

Run with PySPH's own interpreter (benchmarks/compare_pysph/.venv-pysph/bin/python); every
command-line argument is passed to the example (e.g. --openmp --max-steps 200 --disable-output -d DIR).
Environment: RINGS_PERTURB=A adds u += A sin(2 pi y/0.01), v += A sin(2 pi x/0.01) to the initial
particles (0 or unset: the example as shipped).

The solver loop (``Solver.solve``: what PySPH reports as "Run took") is timed in wall-clock and in
process CPU seconds; the CPU time is the robust figure on a loaded machine.
"""

import json
import os
import re
import sys
import time

import numpy as np
from pysph.examples.solid_mech.rings import Rings
from pysph.solver.solver import Solver

AMP = float(os.environ.get("RINGS_PERTURB", "0") or 0)
TIMES = {}

_solve = Solver.solve


def _timed_solve(self, *a, **kw):
    w0, c0 = time.perf_counter(), time.process_time()
    try:
        return _solve(self, *a, **kw)
    finally:
        TIMES["solve_wall_s"] = time.perf_counter() - w0
        TIMES["solve_cpu_s"] = time.process_time() - c0
        TIMES["steps"] = int(self.count)


Solver.solve = _timed_solve


class BenchRings(Rings):
    def create_particles(self):
        pas = super().create_particles()
        if AMP:
            for pa in pas:
                pa.u[:] += AMP * np.sin(2 * np.pi * pa.y / 0.01)
                pa.v[:] += AMP * np.sin(2 * np.pi * pa.x / 0.01)
        TIMES["n"] = int(sum(pa.get_number_of_particles() for pa in pas))
        return pas


if __name__ == "__main__":
    w0 = time.perf_counter()
    app = BenchRings()
    app.run()
    TIMES["process_wall_s"] = time.perf_counter() - w0
    TIMES["perturb"] = AMP
    TIMES["threads"] = int(os.environ.get("OMP_NUM_THREADS", "0"))
    print("PYSPH_BENCH " + json.dumps(TIMES), flush=True)
