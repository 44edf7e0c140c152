"""Resolution study of the Nakamura & Fujiwara (1991) impact against the experiment.

    .venv/bin/python benchmarks/nakamura_study.py --dx 0.004 0.002 0.0014 --t-end 6e-5 --threads 2 [--runs-dir DIR]
    .venv/bin/python benchmarks/nakamura_study.py --analyse RESULT.h5 --threads 2   # a run still going or stopped

Runs ``examples/basalt_impact.json`` (nylon sphere at 3.2 km/s into a 6 cm basalt sphere at 30 degrees) at each
target spacing, with the projectile at 0.4 of it (the shipped 2 mm / 0.8 mm pair), and records, at every snapshot,
the fragments the run found (friends-of-friends over D < 1, linking length ``output.fragment_linking_length`` times
the median h): the largest fragment's share of the target's mass (as the lattice has it) and its speed in the target's initial rest frame, the
fragment count, the slope of the cumulative distribution N(>m) of the small fragments, and the exponent of the fragment
speed against mass. Each run is merged into ``benchmarks/results/nakamura_study.json`` as soon as it ends, so a
session cut short keeps the runs it finished; each run's result file stays in ``--runs-dir`` (default: a new
temporary directory), named ``nakamura_dx<dx>mm.h5``, and its path is in the row (``result_file``). The experiment: largest fragment 31 % of the target at 1.35 m/s,
V(m) = 6.4 (m/M)^-0.155 m/s, small fragments n(m) ~ m^-3/5 (docs/validation.md).

``--analyse`` reads the snapshots a run of this script has written so far (the result file is readable while the
run writes it) and merges them as a row with status ``partial``: ``t_end``, ``steps`` and ``wall_s`` up to the last
snapshot, no energy error (the runner computes it from the whole history when the run ends).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "nakamura_study.json"


def scenario(dx: float, t_end: float, interval: float, seed: int):
    from sphcore.schema import Scenario

    raw = json.loads((ROOT / "examples" / "basalt_impact.json").read_text())
    raw["bodies"][0]["dx"] = dx
    raw["bodies"][1]["dx"] = 0.4 * dx
    raw["resolution"]["dx"] = dx
    raw["time"]["t_end"] = t_end
    raw["output"]["snapshot_interval"] = interval
    raw["seed"] = seed
    raw["name"] = f"nakamura_dx{dx * 1e3:g}mm"
    return Scenario.model_validate(raw)


def power_law(x: np.ndarray, y: np.ndarray) -> tuple[float, float] | None:
    """Least-squares (exponent, prefactor) of y = a x^b in log-log; None with fewer than 4 points."""
    ok = (x > 0) & (y > 0)
    if ok.sum() < 4:
        return None
    b, loga = np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)
    return float(b), float(np.exp(loga))


def analyse(rd, k: int, m_particle: float, target_mass: float) -> dict:
    """Fragment figures of snapshot k (masses relative to the run's target mass)."""
    fr = rd.fragments(k)
    masses, vel = np.asarray(fr["masses"]), np.asarray(fr["velocities"])
    speed = np.linalg.norm(vel, axis=1)
    resolved = masses >= 5 * m_particle  # fragments of at least five particles
    small = resolved & (masses < 0.01 * target_mass)
    n_at_least = np.arange(1, len(masses) + 1)  # masses are sorted descending
    slope = power_law(masses[small], n_at_least[small])
    vm = power_law(masses[resolved][1:] / target_mass, speed[resolved][1:])  # without the largest
    return {
        "time": float(rd.times()[k]),
        "largest_fraction": float(masses[0] / target_mass) if len(masses) else 0.0,
        "largest_speed": float(speed[0]) if len(masses) else None,
        "fragments": int(fr["count"]),
        "resolved_fragments": int(resolved.sum()),
        "slope": None if slope is None else slope[0],
        "speed_mass_exponent": None if vm is None else vm[0],
        "speed_mass_prefactor": None if vm is None else vm[1],
    }


def run_one(dx: float, t_end: float, interval: float, seed: int, runs_dir: Path | None = None) -> dict:
    from sphcore.io import ResultReader
    from sphcore.runner import run_scenario

    sc = scenario(dx, t_end, interval, seed)
    out = (runs_dir or Path(tempfile.mkdtemp())) / f"{sc.name}.h5"
    t0 = time.perf_counter()
    result = run_scenario(sc, out)
    wall = time.perf_counter() - t0
    with ResultReader(out) as rd:
        row = summary(rd, dx, seed)
    row.update(particles=result.n_particles, status=result.status, t_end=t_end, steps=result.steps, wall_s=wall,
               energy_error=result.accuracy.get("energy_error"), result_file=str(out))
    return row


def summary(rd, dx: float, seed: int) -> dict:
    """The row of a run from its snapshots: fragment figures at each, damage at the last."""
    s0 = rd.snapshot(0, ["mass", "material_id"])
    basalt = s0["material_id"] == 0  # materials are numbered in name order: basalt, nylon
    m_particle, target_mass = float(np.median(s0["mass"][basalt])), float(s0["mass"][basalt].sum())
    history = [analyse(rd, k, m_particle, target_mass) for k in range(1, rd.n_snapshots)]
    last = rd.snapshot(rd.n_snapshots - 1, ["damage", "material_id"])
    target = last["material_id"] == 0
    final = history[-1] if history else {}
    return {
        "dx": dx,
        "projectile_dx": 0.4 * dx,
        "particles": int(len(basalt)),
        "seed": seed,
        "threads": int(os.environ.get("NUMBA_NUM_THREADS", "0")) or None,
        "fully_damaged_fraction": float(np.mean(last["damage"][target] >= 1.0)),
        **{k: final.get(k) for k in ("largest_fraction", "largest_speed", "fragments", "slope",
                                     "speed_mass_exponent", "speed_mass_prefactor")},
        "history": history,
    }


def partial_row(path: Path) -> dict:
    """The row of a run still going or stopped: its snapshots so far (status ``partial``)."""
    from sphcore.io import ResultReader

    with ResultReader(path) as rd:
        sc = rd.scenario
        row = summary(rd, float(sc["bodies"][0]["dx"]), int(sc["seed"]))
        k = rd.n_snapshots - 1
        t_last = float(rd.times()[k])
        series = rd.series()
        upto = series["time"] <= t_last * (1 + 1e-12)
        row.update(status="partial", t_end=t_last, steps=int(rd.steps()[k]),
                   wall_s=float(np.sum(series["wall_seconds"][upto])), energy_error=None, result_file=str(path))
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", type=float, nargs="+", default=[0.004, 0.002, 0.0014])
    ap.add_argument("--t-end", type=float, default=6e-5)
    ap.add_argument("--interval", type=float, default=5e-6)
    ap.add_argument("--seed", type=int, default=1991)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs-dir", type=Path, default=None,
                    help="keep each run's result file here (default: a new temporary directory; the path is printed)")
    ap.add_argument("--analyse", type=Path, default=None, help="merge the snapshots so far of this run's result file")
    args = ap.parse_args()
    if args.runs_dir is not None:
        args.runs_dir.mkdir(parents=True, exist_ok=True)
    os.environ["NUMBA_NUM_THREADS"] = str(args.threads)
    data = json.loads(OUT.read_text()) if OUT.exists() else {"experiment": {
        "source": "Nakamura & Fujiwara 1991, as reported by Benz & Asphaug 1994 and later reproductions",
        "largest_fraction": 0.31, "largest_speed": 1.35, "speed_mass": "V = 6.4 (m/M)^-0.155 m/s",
        "small_fragments": "n(m) ~ m^-3/5"}, "runs": []}
    for dx in ([None] if args.analyse else args.dx):
        row = partial_row(args.analyse) if args.analyse else run_one(dx, args.t_end, args.interval, args.seed, args.runs_dir)
        data["runs"] = [r for r in data["runs"] if not (r["dx"] == row["dx"] and r["seed"] == row["seed"])] + [row]
        data["runs"].sort(key=lambda r: (-r["dx"], r["seed"]))
        data["command"] = "benchmarks/nakamura_study.py --dx <m> ... --t-end <s> --threads <n>"
        OUT.write_text(json.dumps(data, indent=1) + "\n")
        print(f"dx {row['dx'] * 1e3:g} mm: {row['particles']} particles, {row['status']}, wall {row['wall_s']:.0f} s; "
              f"largest {row['largest_fraction']:.3f} at {row['largest_speed']:.2f} m/s, {row['fragments']} fragments, "
              f"slope {row['slope']}, V(m) exponent {row['speed_mass_exponent']}; {row['result_file']}", flush=True)
        for h in row["history"]:
            print(f"   t = {h['time'] * 1e6:5.1f} us  largest {h['largest_fraction']:.3f}  speed {h['largest_speed']}  "
                  f"fragments {h['fragments']}", flush=True)


if __name__ == "__main__":
    main()
