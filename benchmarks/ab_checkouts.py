"""Two checkouts of the core, step for step: ``step_ab.py`` run alternately under each, in pairs of processes.

    .venv/bin/python benchmarks/ab_checkouts.py SCENARIO /path/to/A /path/to/B [--steps 30] [--rounds 3]
        [--pairs 32] [--resume RESULT.h5:K] [--out results.jsonl]   # --summary results.jsonl: print a file's summary

SCENARIO is a scenario file or a ``scene:dim:N`` case of ``core_bench.py`` (``rings:2:0``, ``fracture:3:64000``).
Each pair runs A then B (B then A in every other pair), each process with its checkout's ``worker`` on
PYTHONPATH, its own NUMBA_CACHE_DIR (``/tmp/ab_cache_<name of the checkout's folder>``; warm it with one run
first) and one Numba thread. On this machine one process's step time differs from the next one's by up to
1.7x, so one pair says little; the summary gives, over all pairs, the median and the minimum of B's and A's
blocks and the quartiles of the per-pair ratio B / A (median of B's blocks over median of A's).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def rev(checkout: str) -> str:
    """The checkout's commit (``-dirty`` with uncommitted changes) and its folder's name."""
    described = subprocess.run(["git", "-C", checkout, "describe", "--always", "--dirty"], capture_output=True, text=True)
    return f"{described.stdout.strip()}:{Path(checkout).resolve().name}"


def one_run(checkout: str, scenario: str, steps: int, rounds: int, extra: list[str]) -> dict:
    env = dict(os.environ, NUMBA_NUM_THREADS="1", PYTHONPATH=str(Path(checkout) / "worker"),
               NUMBA_CACHE_DIR=f"/tmp/ab_cache_{Path(checkout).resolve().name}")
    out = subprocess.run([sys.executable, str(HERE / "step_ab.py"), scenario, str(steps), str(rounds), *extra], cwd=checkout,
                         env=env, capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def summary(path: str) -> str:
    rows = [json.loads(line) for line in open(path)]
    a, b = rows[0]["core"], next(r["core"] for r in rows if r["core"] != rows[0]["core"])
    by: dict[int, dict] = {}
    for r in rows:
        by.setdefault(r["pair"], {})[r["core"]] = r["run"]["ms_per_step"]
    pairs = [v for v in by.values() if a in v and b in v]
    blocks = {c: [x for v in pairs for x in v[c]] for c in (a, b)}
    ratio = sorted(statistics.median(v[b]) / statistics.median(v[a]) for v in pairs)
    q = lambda f: ratio[int(f * (len(ratio) - 1))]  # noqa: E731
    return (f"{len(pairs)} pairs; ms per step: {a} median {statistics.median(blocks[a]):.2f} min {min(blocks[a]):.2f}, "
            f"{b} median {statistics.median(blocks[b]):.2f} min {min(blocks[b]):.2f}; "
            f"{b} / {a} per pair: median {statistics.median(ratio):.3f}, quartiles {q(0.25):.3f} {q(0.75):.3f}")


def main() -> None:
    if sys.argv[1] == "--summary":
        print(summary(sys.argv[2]))
        return
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario")
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--pairs", type=int, default=32)
    ap.add_argument("--resume", default=None, help="start from snapshot K of a run of SCENARIO (step_ab.py --resume)")
    ap.add_argument("--out", default="/tmp/ab_checkouts.jsonl")
    args = ap.parse_args()
    if Path(args.scenario).is_file():
        scenario = str(Path(args.scenario).resolve())
    else:  # a core_bench case, written out (the same file for both checkouts)
        sys.path.insert(0, str(HERE))
        import core_bench

        scene, dim, n = args.scenario.split(":")
        scenario = f"/tmp/ab_checkouts_{scene}_{dim}_{n}.json"
        Path(scenario).write_text(json.dumps(core_bench.scenario(scene, int(dim), float(n))))
    with open(args.out, "a") as out:
        for p in range(1, args.pairs + 1):
            for checkout in ((args.a, args.b) if p % 2 else (args.b, args.a)):
                run = one_run(checkout, scenario, args.steps, args.rounds, ["--resume", args.resume] if args.resume else [])
                out.write(json.dumps({"pair": p, "core": rev(checkout), "run": run}) + "\n")
                out.flush()
    print(summary(args.out))


if __name__ == "__main__":
    main()
