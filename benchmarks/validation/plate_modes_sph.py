"""First bending mode of the Gray et al. (2001) plate with sphlab, clamped or free-free: T from the tip velocity.

The tip's transverse velocity (mean over the last lattice column) starts at its maximum in the thin-plate mode
shape and first crosses zero at T/4. Free-free (beta L = 4.73004, no clamp particles) runs in ~1 minute, so the
sensitivity to resolution and to each option is cheap to map; compare with plate_modes_fem.py.

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/validation/plate_modes_sph.py free|clamped 0.002 [key=value ...]

keys: h_over_dx, kernel, kgc (0/1), vgc (0/1), order (1/2: physics.correction_order), sections (1: start with
v_x = -y dv_y/dx too), alpha, beta, balsara (0/1), scheme, courant, xsph (epsilon),
artificial_stress (epsilon, 0: off), as_pairs (all/closer), tip (clamped only: first-mode tip speed, m/s),
full (1: run to the 3T/4 crossing too). A clamped run takes a few minutes (full: about eight at 2 mm).

Printed: T and error from the tip velocity's first crossing (the test's measure); modal_error from the
first-mode coordinate q(t) = sum m v_y phi / sum m phi^2 (phi the start's mode shape), which filters out the
higher modes the start excites; with full=1 also the half-period errors 2 (t_3T/4 - t_T/4) / T_thin - 1.
"""

import json
import math
import sys
from pathlib import Path

import numpy as np

from sphcore.particles import cantilever_mode
from sphcore.runner import setup
from sphcore.schema import Scenario

K, MU, RHO, L, H = 3.252e6, 7.1582e5, 1000.0, 0.2, 0.02
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "oscillating_plate.json"


def scene(dx: float, free: bool, opts: dict) -> Scenario:
    d = json.loads(EXAMPLE.read_text())
    d["resolution"]["dx"] = dx
    d["time"]["t_end"] = 1.0
    phys, av = d["physics"], d["physics"]["artificial_viscosity"]
    for k, v in opts.items():
        if k == "h_over_dx":
            d["resolution"]["h_over_dx"] = float(v)
        elif k == "kernel":
            d["resolution"]["kernel"] = v
        elif k in ("kgc", "vgc"):
            phys[{"kgc": "kernel_gradient_correction", "vgc": "velocity_gradient_correction"}[k]] = v == "1"
        elif k in ("sections", "full"):  # read by first_mode_period
            pass
        elif k == "order":
            phys["correction_order"] = int(v)
        elif k in ("alpha", "beta"):
            av[k] = float(v)
        elif k in ("scheme", "courant"):
            d["integrator"][k] = v if k == "scheme" else float(v)
        elif k == "balsara":
            av["balsara"] = v == "1"
        elif k == "xsph":
            phys["xsph"] = {"kind": "none"} if float(v) == 0.0 else {"kind": "xsph", "epsilon": float(v)}
        elif k == "artificial_stress":  # 0: off, else its epsilon
            if float(v) == 0.0:
                phys["artificial_stress"] = {"kind": "none"}
            else:
                phys["artificial_stress"]["epsilon"] = float(v)
        elif k == "as_pairs":  # artificial_stress.pairs: all | closer
            phys["artificial_stress"]["pairs"] = v
        elif k == "tip":  # clamped plate: tip speed of the first-mode start [m/s] (shipped 0.5703, V_f = 0.01)
            next(b for b in d["bodies"] if b["name"] == "plate")["velocity_mode"]["tip_velocity"] = float(v)
        else:
            raise SystemExit(f"unknown option {k}")
    if free:
        plate = next(b for b in d["bodies"] if b["name"] == "plate")
        plate.pop("velocity_mode")
        plate["shape"] = {"kind": "box", "min": [-L / 2, -H / 2], "max": [L / 2, H / 2]}
        d["bodies"] = [plate]
    return Scenario.model_validate(d)


def first_mode_period(dx: float, free: bool, opts: dict) -> dict:
    sc = scene(dx, free, opts)
    sim = setup(sc)
    a = sim.arrays
    s = a["x"][:, 0] + (L / 2 if free else 0.0)  # distance from the left end / the root
    beta = 4.73004074 if free else 1.87510407
    k = beta / L
    if free:
        sg = (math.cosh(beta) - math.cos(beta)) / (math.sinh(beta) - math.sin(beta))

        def mode(z):  # v_y of the free-free start
            return 0.025 * (np.cosh(k * z) + np.cos(k * z) - sg * (np.sinh(k * z) + np.sin(k * z)))

        a["v"][:, 1] = mode(s)
        a["v"][:, 0] = 0.0
        moving = np.ones(len(s), bool)
    else:
        tipv = next(b for b in sc.bodies if b.name == "plate").velocity_mode.tip_velocity

        def mode(z):  # v_y of the clamped start, as the scenario's velocity_mode sets it
            return cantilever_mode(z, L) * tipv

        moving = a["x"][:, 0] > 0.0
    if opts.get("sections") == "1":  # Euler-Bernoulli kinematics: v_x = -y d(v_y)/dx, no shear in the start
        e = 1e-7
        a["v"][moving, 0] = -a["x"][moving, 1] * (mode(s[moving] + e) - mode(s[moving] - e)) / (2 * e)
    lam = K - 2 * MU / 3
    Ep = 4 * MU * (lam + MU) / (lam + 2 * MU)  # plane-strain plate modulus E / (1 - nu^2)
    thin = 2 * math.pi / math.sqrt(Ep * H * H * k**4 / (12 * RHO))
    tip = s > L - dx
    phi = np.where(moving, mode(s), 0.0)  # modal coordinate q(t) = sum m v_y phi / sum m phi^2 (first mode only)
    m = a["m"]

    def probes():
        return np.array([a["v"][tip, 1].mean(), np.sum(m * a["v"][:, 1] * phi) / np.sum(m * phi * phi)])

    sign = np.sign(probes())
    full = opts.get("full") == "1"  # also the 3T/4 crossing: T = 2 (t_3/4 - t_1/4), free of the start's phase
    t0, v0 = 0.0, sign * probes()
    cross = [[], []]
    while sim.t < (0.9 if full else 0.6) * thin:
        sim.advance(2, 1.0)
        v1 = sign * probes()
        for k in range(2):
            if np.sign(v0[k]) != np.sign(v1[k]) and v0[k] != 0.0:
                cross[k].append(t0 + (sim.t - t0) * v0[k] / (v0[k] - v1[k]))
        if all(len(c) >= (2 if full else 1) for c in cross):
            out = {"case": "free-free" if free else "cantilever", "dx": dx, "options": opts, "thin_plate": thin}
            out["T"] = 4.0 * cross[0][0]
            out["error"] = out["T"] / thin - 1
            out["modal_error"] = 4.0 * cross[1][0] / thin - 1
            if full:
                out["half_period_error"] = 2.0 * (cross[0][1] - cross[0][0]) / thin - 1
                out["modal_half_period_error"] = 2.0 * (cross[1][1] - cross[1][0]) / thin - 1
            return out
        t0, v0 = sim.t, v1
    raise SystemExit("no zero crossing of the tip velocity")


if __name__ == "__main__":
    case, dx = sys.argv[1], float(sys.argv[2])
    opts = dict(kv.split("=", 1) for kv in sys.argv[3:])
    print(json.dumps(first_mode_period(dx, case == "free", opts)))
