"""Write the generated source of many physics plans, to check that a change of the generator keeps the code.

    PYTHONPATH=worker .venv/bin/python benchmarks/plan_sources.py DIR            # one file per plan
    .venv/bin/python benchmarks/plan_sources.py --compare DIR_A DIR_B           # plans whose code differs

The plans are every shipped example's and a seeded sample of valid flag combinations in 1, 2 and 3D. The
comparison starts at the module's constants (``D = ...``): the header and the imports name the core hash and the
modules the code is taken from, so two checkouts compare equal where the emitted functions are the same."""

from __future__ import annotations

import difflib
import json
import random
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def sample_plans(n: int = 600, seed: int = 7):
    from sphcore.schema import Scenario, resolve_plan
    from sphcore.schema.plan import Plan

    plans = {}
    for f in sorted(REPO.glob("examples/**/*.json")):
        try:
            p = resolve_plan(Scenario.model_validate(json.loads(f.read_text())))
        except Exception:
            continue
        plans[p.key] = p
    rng = random.Random(seed)
    eos_kinds = ["ideal_gas", "linear", "murnaghan", "stiffened_gas", "tillotson"]
    yields = ["von_mises", "johnson_cook", "collins"]
    for _ in range(n):
        dim = rng.choice([1, 2, 3])
        strength = rng.random() < 0.7
        kgc = rng.random() < 0.2
        av = rng.random() < 0.8
        ast = strength and rng.random() < 0.4
        vh = rng.random() < 0.3
        p = Plan(
            dim=dim, kernel=rng.choice(["cubic_spline", "wendland_c2"]),
            eos=tuple(sorted(rng.sample(eos_kinds, rng.choice([1, 1, 2])))),
            strength=strength,
            yield_models=tuple(sorted(rng.sample(yields, rng.choice([0, 1, 1, 2])))) if strength else (),
            fracture=strength and rng.random() < 0.4,
            artificial_viscosity=av, balsara=av and rng.random() < 0.3,
            artificial_stress=ast, artificial_stress_pairs=rng.choice(["all", "closer"]) if ast else "",
            xsph=rng.random() < 0.3, gravity=rng.random() < 0.3,
            density=rng.choice(["continuity", "continuity", "summation"]),
            variable_h=vh, uniform_h=(not vh) and rng.random() < 0.5,
            velocity_gradient_correction=kgc or rng.random() < 0.2, kernel_gradient_correction=kgc,
            correction_order=2 if kgc and rng.random() < 0.4 else 1,
            walls=rng.random() < 0.3, kinematic=rng.random() < 0.3,
            periodic=tuple(a for a in range(dim) if rng.random() < 0.2),
            integrator=rng.choice(["predictor_corrector", "rk2_midpoint", "leapfrog"]),
        )
        plans[p.key] = p
    return list(plans.values())


def _body(f: Path) -> list[str]:
    lines = f.read_text().splitlines()
    return lines[next(k for k, line in enumerate(lines) if line.startswith("D = ")):]


def main(argv: list[str]) -> int:
    if argv[0] == "--compare":
        a, b = Path(argv[1]), Path(argv[2])
        names = sorted({f.name for f in a.glob("*.py")} | {f.name for f in b.glob("*.py")})
        bad = 0
        for name in names:
            fa, fb = a / name, b / name
            if not (fa.exists() and fb.exists()):
                print(f"{name}: only in {'A' if fa.exists() else 'B'}")
                bad += 1
                continue
            la, lb = _body(fa), _body(fb)
            if la != lb:
                bad += 1
                if bad <= 3:
                    sys.stdout.writelines(line + "\n" for line in list(difflib.unified_diff(la, lb, name, name, lineterm=""))[:40])
        print(f"{len(names)} plans, {bad} differ")
        return 1 if bad else 0
    from sphcore.codegen import generate

    out = Path(argv[0])
    out.mkdir(parents=True, exist_ok=True)
    for p in sample_plans():
        src = generate(p).split("\n", 1)[1]
        (out / f"{p.key}.py").write_text(src)
    print(f"{len(list(out.glob('*.py')))} plans written to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
