"""Sensitivity of the Nakamura & Fujiwara (1991) impact to the fracture and fragment parameters, one run per row.

    NUMBA_NUM_THREADS=1 nice -n 10 .venv/bin/python benchmarks/nakamura_sensitivity.py --dx 0.0025

Runs ``examples/basalt_impact.json`` at one coarse target spacing (``--dx``, default 2.5 mm: 7,368 particles,
about 4 min a run on one thread; the projectile at 0.4 of it, as in ``benchmarks/nakamura_study.py``) to
``--t-end`` (60 us), once per row of the table:

* ``baseline``: the example as shipped (Weibull k = 5e34 m^-3, m = 8.5, damage_factor 0.1, crack speed 0.4 c_L);
* ``weibull_k`` x10 and /10, ``weibull_m`` 8.0 and 9.5: the basalt's flaw parameters;
* ``nakamura2007_m15/16/17``: the flaw parameters Nakamura et al. (2007) measured on basalt, (k, m) = (1e57, 15),
  (1e61, 16), (1e65, 17) m^-3;
* ``av_half``, ``av_double``: the Monaghan artificial viscosity (alpha, beta) = (1, 2) of the example halved and
  doubled;
* ``damage_factor`` x0.5 and x2: the step limit on the change of D^(1/3) per step;
* ``R_s``: the subvolume radius of dD^(1/3)/dt = n_act c_g / R_s is hard-wired to the kernel support radius,
  R_s = 2 h (cubic spline, h the particle's current smoothing length; ``sphcore/codegen.py``, ``damage_rate(...,
  SUPPORT * h[i], ...)``). The rate depends on c_g / R_s only, and c_g appears nowhere else, so the rows
  ``crack_speed_factor`` 0.2 and 0.8 are exactly the runs with R_s = 4 h and R_s = h;
* ``growth_law`` fraction (Spheral, rate (n_act/n_tot) c_g/R_s) and cube_root (OpenSPH, n_act^(1/3) c_g/R_s).

The row ``principal_stresses`` of the JSON was run with ``benchmarks/variants/principal_stress_damage.patch``
applied (its header says how); this script without the patch has no such row.

and then, on the baseline's stored snapshots (no rerun), the post-hoc rows: the friends-of-friends linking
length x0.5 / x1 / x2 (in units of the median h of the snapshot, as the runner does), the damage threshold of an
"intact" particle (D < 1, D < 0.9, D < 0.5) and the evaluation time (40, 50, 60 us). Those refind the fragments
with ``sphcore.physics.fracture.fragments.find_fragments`` on the stored positions, velocities, masses and damage (for a
threshold D* the particles with D >= D* are passed as D = 1).

Every row holds the largest fragment's share of the target mass and its speed (target's initial rest frame), the
fragment count and the slope of N(>m), all from ``nakamura_study.analyse`` (imported), plus wall_s and particles.
Rows are merged into ``benchmarks/results/nakamura_sensitivity.json`` as each one finishes. The result files go to
``--runs-dir`` (default ``results/nakamura_sensitivity``, ignored by git); a row whose file exists and finished is
re-read, not re-run (``--rerun`` forces it). ``--rows`` picks rows by id (``--list`` prints them); ``--table``
prints the JSON's rows at ``--dx`` as the Markdown table of docs/validation.md and runs nothing.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from nakamura_study import analyse, scenario  # noqa: E402  (the study's fit and set-up, reused)

OUT = ROOT / "benchmarks" / "results" / "nakamura_sensitivity.json"
RUNS = ROOT / "results" / "nakamura_sensitivity"


def _fracture(raw: dict) -> dict:
    return raw["materials"]["basalt"].setdefault("fracture", {"kind": "grady_kipp", "weibull_k": 5e34, "weibull_m": 8.5})


def _set_fracture(key, value):
    def edit(raw):
        _fracture(raw)[key] = value
    return edit


def _set_flaws(k, m):
    def edit(raw):
        _fracture(raw).update(weibull_k=k, weibull_m=m)
    return edit


def _set_viscosity(alpha, beta):
    def edit(raw):
        raw["physics"]["artificial_viscosity"].update(alpha=alpha, beta=beta)
    return edit


def _set_integrator(key, value):
    def edit(raw):
        raw["integrator"][key] = value
    return edit


#: Collins et al. (2004) rock strength for the basalt: their granite's cohesion and friction coefficients (90 MPa,
#: mu_i = 2, mu_d = 0.8; no basalt set is in our reference tables) with the basalt's von Mises limit Y_M = 3.5 GPa
COLLINS_BASALT = {"kind": "collins", "shear_modulus": 22.7e9, "cohesion": 90e6, "internal_friction": 2.0,
                  "von_mises_limit": 3.5e9, "damaged_cohesion": 0.0, "damaged_friction": 0.8}


def _set_strength(strength: dict, damage_acts_on_shear: bool):
    def edit(raw):
        raw["materials"]["basalt"]["strength"] = dict(strength)
        _fracture(raw)["damage_acts_on_shear"] = damage_acts_on_shear
    return edit


#: run rows: id -> (parameter, value, what it means, edit of the scenario dict)
RUN_ROWS = {
    "baseline": ("baseline", "k 5e34, m 8.5, damage_factor 0.1, R_s 2h", "examples/basalt_impact.json", None),
    "k_x10": ("weibull_k", 5e35, "flaw number density x10", _set_fracture("weibull_k", 5e35)),
    "k_div10": ("weibull_k", 5e33, "flaw number density /10", _set_fracture("weibull_k", 5e33)),
    "m_8.0": ("weibull_m", 8.0, "Schaefer et al. 2016", _set_fracture("weibull_m", 8.0)),
    "m_9.5": ("weibull_m", 9.5, "", _set_fracture("weibull_m", 9.5)),
    "nakamura2007_m15": ("weibull_k, m", "1e57, 15", "Nakamura et al. 2007, measured (low end)", _set_flaws(1e57, 15.0)),
    "nakamura2007_m16": ("weibull_k, m", "1e61, 16", "Nakamura et al. 2007, measured", _set_flaws(1e61, 16.0)),
    "nakamura2007_m17": ("weibull_k, m", "1e65, 17", "Nakamura et al. 2007, measured (high end)", _set_flaws(1e65, 17.0)),
    "av_half": ("artificial_viscosity", "alpha 0.5, beta 1", "Monaghan AV halved", _set_viscosity(0.5, 1.0)),
    "av_double": ("artificial_viscosity", "alpha 2, beta 4", "Monaghan AV doubled", _set_viscosity(2.0, 4.0)),
    "damage_factor_0.05": ("damage_factor", 0.05, "half", _set_integrator("damage_factor", 0.05)),
    "damage_factor_0.2": ("damage_factor", 0.2, "double", _set_integrator("damage_factor", 0.2)),
    "R_s_4h": ("R_s", "4 h", "crack_speed_factor 0.2 (rate c_g/R_s halved)", _set_fracture("crack_speed_factor", 0.2)),
    "R_s_1h": ("R_s", "1 h", "crack_speed_factor 0.8 (rate c_g/R_s doubled)", _set_fracture("crack_speed_factor", 0.8)),
    "law_fraction": ("growth_law", "fraction", "Spheral: (n_act/n_tot) c_g/R_s", _set_fracture("growth_law", "fraction")),
    "law_cube_root": ("growth_law", "cube_root", "OpenSPH: n_act^(1/3) c_g/R_s", _set_fracture("growth_law", "cube_root")),
    "collins": ("strength", "collins", "Collins et al. 2004; damage blends Y into friction, S not reduced by (1 - D)",
                _set_strength(COLLINS_BASALT, False)),
    "collins_damaged_S": ("strength", "collins, (1 - D) S", "Collins et al. 2004 and the damaged stress (1 - D) S",
                          _set_strength(COLLINS_BASALT, True)),
}

#: post-hoc rows on the baseline: id -> (parameter, value, linking length [h], damage threshold, time [s])
POST_ROWS = {
    "link_0.5": ("linking_length", 0.5, 0.5, 1.0, 6e-5),
    "link_1": ("linking_length", 1.0, 1.0, 1.0, 6e-5),
    "link_2": ("linking_length", 2.0, 2.0, 1.0, 6e-5),
    "intact_D<1": ("intact_threshold", "D < 1", 1.0, 1.0, 6e-5),
    "intact_D<0.9": ("intact_threshold", "D < 0.9", 1.0, 0.9, 6e-5),
    "intact_D<0.5": ("intact_threshold", "D < 0.5", 1.0, 0.5, 6e-5),
    "time_40us": ("evaluation_time", "40 us", 1.0, 1.0, 4e-5),
    "time_50us": ("evaluation_time", "50 us", 1.0, 1.0, 5e-5),
    "time_60us": ("evaluation_time", "60 us", 1.0, 1.0, 6e-5),
}


def run_scenario_of(row: str, dx: float, t_end: float, interval: float, seed: int):
    """The study's scenario at ``dx`` with the row's edit applied (validated again as a Scenario)."""
    from sphcore.schema import Scenario

    raw = scenario(dx, t_end, interval, seed).model_dump(mode="json")
    edit = RUN_ROWS[row][3]
    if edit is not None:
        edit(raw)
    raw["name"] = f"nakamura_{row}_dx{dx * 1e3:g}mm"
    return Scenario.model_validate(raw)


def _finished(path: Path) -> bool:
    from sphcore.io import ResultReader

    if not path.exists():
        return False
    try:
        with ResultReader(path) as rd:
            return rd.attrs.get("status") in ("succeeded", "failed")
    except Exception:  # noqa: BLE001 - unreadable or unfinished: run again
        return False


def target_figures(rd) -> tuple[float, float]:
    """(median particle mass, total mass) of the basalt (material 0: materials are numbered in name order)."""
    s0 = rd.snapshot(0, ["mass", "material_id"])
    basalt = s0["material_id"] == 0
    return float(np.median(s0["mass"][basalt])), float(s0["mass"][basalt].sum())


def snapshot_at(rd, t: float) -> int:
    return int(np.argmin(np.abs(rd.times() - t)))


def measure_run(row: str, dx: float, t_end: float, interval: float, seed: int, runs: Path, rerun: bool) -> dict:
    from sphcore.io import ResultReader
    from sphcore.runner import run_scenario

    sc = run_scenario_of(row, dx, t_end, interval, seed)
    path = runs / f"{row}_dx{dx * 1e3:g}mm.h5"
    if rerun or not _finished(path):
        path.unlink(missing_ok=True)
        path.with_suffix(".xdmf").unlink(missing_ok=True)
        t0 = time.perf_counter()
        run_scenario(sc, path)
        print(f"{row}: ran in {time.perf_counter() - t0:.0f} s", flush=True)
    with ResultReader(path) as rd:
        a = rd.attrs
        cost = a.get("cost") or {}
        m_particle, target_mass = target_figures(rd)
        history = [analyse(rd, k, m_particle, target_mass) for k in range(1, rd.n_snapshots)]
        last = rd.snapshot(rd.n_snapshots - 1, ["damage", "material_id"])
        damaged = float(np.mean(last["damage"][last["material_id"] == 0] >= 1.0))
        final = history[-1] if history else {}
        parameter, value, note, _ = RUN_ROWS[row]
        return {
            "id": row, "kind": "run", "parameter": parameter, "value": value, "note": note,
            "dx": dx, "projectile_dx": 0.4 * dx, "particles": int(rd.n_particles), "time": final.get("time"),
            **{k: final.get(k) for k in ("largest_fraction", "largest_speed", "fragments", "resolved_fragments",
                                         "slope", "speed_mass_exponent")},
            "wall_s": cost.get("wall_seconds"), "steps": cost.get("steps"), "status": a.get("status"),
            "threads": int(os.environ.get("NUMBA_NUM_THREADS", "0")) or None,
            "fully_damaged_fraction": damaged, "result_file": str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path),
            "history": [{k: h[k] for k in ("time", "largest_fraction", "largest_speed", "fragments", "slope")}
                        for h in history],
        }


class Refound:
    """Stands in for a ResultReader in ``analyse``: the fragments of snapshot k found again with other settings."""

    def __init__(self, rd, linking_length: float, threshold: float):
        self.rd, self.linking_length, self.threshold = rd, linking_length, threshold
        self.seconds = 0.0

    def times(self):
        return self.rd.times()

    def fragments(self, k: int) -> dict:
        from sphcore.physics.fracture.fragments import find_fragments

        s = self.rd.snapshot(k, ["position", "velocity", "mass", "damage", "smoothing_length"])
        t0 = time.perf_counter()
        damage = np.where(s["damage"] < self.threshold, s["damage"], 1.0)  # D >= threshold counts as broken
        fr = find_fragments(s["position"], s["mass"], s["velocity"], damage,
                            self.linking_length * float(np.median(s["smoothing_length"])))
        self.seconds += time.perf_counter() - t0
        return {"count": fr.count, "masses": fr.masses, "velocities": fr.com_velocities,
                "largest_fraction": fr.largest_fraction}


def measure_post(row: str, dx: float, runs: Path) -> dict:
    from sphcore.io import ResultReader

    parameter, value, link, threshold, t = POST_ROWS[row]
    path = runs / f"baseline_dx{dx * 1e3:g}mm.h5"
    if not _finished(path):
        raise FileNotFoundError(f"{path}: run the baseline row first")
    with ResultReader(path) as rd:
        m_particle, target_mass = target_figures(rd)
        k = snapshot_at(rd, t)
        ref = Refound(rd, link, threshold)
        res = analyse(ref, k, m_particle, target_mass)
        stored = rd.fragments(k)
        snap = rd.snapshot(k, ["damage", "material_id"])
        damaged = float(np.mean(snap["damage"][snap["material_id"] == 0] >= 1.0))
        return {
            "id": row, "kind": "post hoc", "parameter": parameter, "value": value,
            "note": f"baseline snapshot {k} (t = {res['time'] * 1e6:.0f} us), linking length {link} h, intact D < {threshold}",
            "dx": dx, "particles": int(rd.n_particles), "time": res["time"],
            **{key: res[key] for key in ("largest_fraction", "largest_speed", "fragments", "resolved_fragments",
                                         "slope", "speed_mass_exponent")},
            "wall_s": ref.seconds, "fully_damaged_fraction": damaged,
            "stored_run_largest_fraction": float(stored["masses"][0] / target_mass),
            "stored_run_fragments": int(stored["count"]),
            "result_file": str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path),
        }


def merge(row: dict, meta: dict) -> None:
    """Put the row into the JSON, under a file lock: several processes may run rows side by side."""
    with open(Path(tempfile.gettempdir()) / "sphlab_nakamura_sensitivity.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        data = json.loads(OUT.read_text()) if OUT.exists() else {"rows": []}
        data.update(meta)
        order = list(RUN_ROWS) + list(POST_ROWS)
        rows = [r for r in data["rows"] if not (r["id"] == row["id"] and r["dx"] == row["dx"])] + [row]
        rows.sort(key=lambda r: (-r["dx"], r["kind"] != "run", order.index(r["id"]) if r["id"] in order else len(order)))
        data["rows"] = rows
        OUT.write_text(json.dumps(data, indent=1) + "\n")


def _cell(x, fmt):
    return "—" if x is None else format(x, fmt)


def table(dx: float) -> str:
    """The rows at ``dx`` as a Markdown table (docs/validation.md)."""
    data = json.loads(OUT.read_text())
    base = next(r for r in data["rows"] if r["id"] == "baseline" and r["dx"] == dx)
    lines = ["| row | parameter | value | note | largest fragment (change) | its speed [m/s] | fragments | N(>m) slope "
             "| D = 1 (target) | wall [s] | particles |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in data["rows"]:
        if r["dx"] != dx:
            continue
        d = r["largest_fraction"] - base["largest_fraction"]
        value = f"{r['value']:g}".replace("e+", "e") if isinstance(r["value"], float) else r["value"]
        note = "" if r["kind"] == "post hoc" else r.get("note", "")
        lines.append(
            f"| {r['kind']} | {r['parameter']} | {value} | {note} | {r['largest_fraction']:.3f} ({d:+.3f}) | "
            f"{_cell(r['largest_speed'], '.2f')} | {r['fragments']} | {_cell(r['slope'], '.2f')} | "
            f"{_cell(r.get('fully_damaged_fraction'), '.2f')} | "
            f"{_cell(r['wall_s'], '.0f' if r['kind'] == 'run' else '.2f')} | {r['particles']:,} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", type=float, default=0.0025)
    ap.add_argument("--t-end", type=float, default=6e-5)
    ap.add_argument("--interval", type=float, default=5e-6)
    ap.add_argument("--seed", type=int, default=1991)
    ap.add_argument("--rows", nargs="+", default=None, help="row ids (default: all, runs first)")
    ap.add_argument("--runs-dir", type=Path, default=RUNS)
    ap.add_argument("--rerun", action="store_true", help="run again even when a finished result file exists")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--table", action="store_true", help="print the Markdown table of the rows at --dx and stop")
    args = ap.parse_args()
    if args.table:
        print(table(args.dx))
        return
    if args.list:
        for k, v in {**RUN_ROWS, **POST_ROWS}.items():
            print(k, v[:2])
        return
    args.runs_dir.mkdir(parents=True, exist_ok=True)
    meta = {
        "experiment": {"largest_fraction": 0.31, "largest_speed": 1.35, "speed_mass": "V = 6.4 (m/M)^-0.155 m/s",
                       "small_fragments": "n(m) ~ m^-3/5"},
        "command": "NUMBA_NUM_THREADS=1 nice -n 10 .venv/bin/python benchmarks/nakamura_sensitivity.py --dx 0.0025",
        "machine": "2 cores shared with other work, 1 Numba thread",
        "fit": "benchmarks/nakamura_study.py analyse: slope of log N(>m) vs log m over fragments of >= 5 particles "
               "and < 1 % of the target mass; speeds in the target's initial rest frame",
    }
    for row in args.rows or (list(RUN_ROWS) + list(POST_ROWS)):
        if row in RUN_ROWS:
            r = measure_run(row, args.dx, args.t_end, args.interval, args.seed, args.runs_dir, args.rerun)
        elif row in POST_ROWS:
            r = measure_post(row, args.dx, args.runs_dir)
        else:
            raise SystemExit(f"unknown row {row!r}; --list prints them")
        merge(r, meta)
        slope = "-" if r["slope"] is None else f"{r['slope']:.2f}"
        print(f"{row:20s} {r['parameter']:>16s} = {str(r['value']):<12s} largest {r['largest_fraction']:.3f} "
              f"at {r['largest_speed']:.2f} m/s, {r['fragments']} fragments, slope {slope}, "
              f"{r['particles']} particles, {r['wall_s']:.1f} s", flush=True)


if __name__ == "__main__":
    main()
