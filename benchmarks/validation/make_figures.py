"""Figures for docs/validation.md from result files of the shipped examples.

    NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/validation/make_figures.py --runs var/validation

Runs each example that has no result file yet (``sphlab run`` semantics), then draws:
the Sod profiles against the exact solution, the tensile-rod damage field, and the basalt-impact damage
in a slice through the impact axis together with the fragment mass distribution N(>m).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sphcore.analytic import sod_exact  # noqa: E402
from sphcore.io import ResultReader  # noqa: E402
from sphcore.runner import run_scenario  # noqa: E402
from sphcore.schema import Scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
IMG = ROOT / "docs" / "img"


def result(name: str, runs: Path) -> Path:
    out = runs / f"{name}.h5"
    if not out.exists():
        sc = Scenario.model_validate(json.loads((ROOT / "examples" / f"{name}.json").read_text()))
        r = run_scenario(sc, out)
        print(name, r.status, json.dumps(r.cost), json.dumps(r.accuracy))
    return out


def sod(runs: Path):
    with ResultReader(result("sod_shock_tube", runs)) as r:
        s = r.snapshot(r.n_snapshots - 1)
        t = float(r.times()[-1])
    x = s["position"][:, 0]
    keep = (x > 0.0) & (x < 1.0)
    xs = np.linspace(0, 1, 1000)
    ex = sod_exact(xs, t)
    fig, axs = plt.subplots(1, 3, figsize=(12, 3.2))
    for ax, (name, q) in zip(axs, (("density", s["density"]), ("velocity", s["velocity"][:, 0]), ("pressure", s["pressure"]))):
        ax.plot(xs, ex[name], "k-", lw=1, label="exact")
        ax.plot(x[keep], q[keep], ".", ms=3, label="sphcore")
        ax.set_title(f"{name}, t = {t:.2f}")
        ax.set_xlabel("x")
    axs[0].legend()
    fig.tight_layout()
    fig.savefig(IMG / "validation_sod.png", dpi=90)


def rod(runs: Path):
    with ResultReader(result("tensile_rod", runs)) as r:
        ks = [r.n_snapshots // 2, 3 * r.n_snapshots // 4, r.n_snapshots - 1]
        fig, axs = plt.subplots(len(ks), 1, figsize=(9, 2.3 * len(ks)))
        for ax, k in zip(axs, ks):
            s = r.snapshot(k, ["position", "damage"])
            x = s["position"]
            sc = ax.scatter(x[:, 0], x[:, 1], c=s["damage"], s=2, cmap="inferno", vmin=0, vmax=1)
            fr = r.fragments(k)
            ax.set_title(f"t = {r.times()[k]:.3g}: {fr['count']} fragments, largest {fr['largest_fraction']:.2f}")
            ax.set_aspect("equal")
        fig.colorbar(sc, ax=axs, label="damage D")
        fig.savefig(IMG / "validation_tensile_rod.png", dpi=90)


def impact(runs: Path, name: str = "basalt_impact"):
    with ResultReader(result(name, runs)) as r:
        k = r.n_snapshots - 1
        s = r.snapshot(k, ["position", "damage", "material_id"])
        fr = r.fragments(k)
        t = float(r.times()[k])
        dx = r.scenario["bodies"][0]["dx"] or r.scenario["resolution"]["dx"]
        y0 = r.snapshot(0, ["position"])["position"][:, 1]
    x = s["position"]
    sl = (np.abs(y0) < 0.75 * dx) & (s["material_id"] == 0)  # target layers at y = +-dx/2, followed from t = 0
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
    sc = axs[0].scatter(x[sl, 0], x[sl, 2], c=s["damage"][sl], s=6, cmap="inferno", vmin=0, vmax=1)
    axs[0].set_aspect("equal")
    axs[0].set_title(f"target damage in the y = 0 slice, t = {t * 1e6:.0f} us")
    c = np.median(x[sl], axis=0)
    axs[0].set_xlim(c[0] - 0.045, c[0] + 0.045)
    axs[0].set_ylim(c[2] - 0.045, c[2] + 0.045)
    fig.colorbar(sc, ax=axs[0])
    m = np.sort(np.asarray(fr["masses"]))[::-1]
    total = m[0] / fr["largest_fraction"]
    axs[1].loglog(m / total, np.arange(1, len(m) + 1), "o-", ms=3)
    axs[1].set_xlabel("fragment mass / total mass")
    axs[1].set_ylabel("N(> m)")
    axs[1].set_title(f"{fr['count']} fragments, largest fraction {fr['largest_fraction']:.3f}")
    fig.tight_layout()
    fig.savefig(IMG / f"validation_{name}.png", dpi=90)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=Path, default=ROOT / "var" / "validation")
    ap.add_argument("--only", nargs="*", default=["sod", "rod", "impact"])
    args = ap.parse_args()
    args.runs.mkdir(parents=True, exist_ok=True)
    IMG.mkdir(parents=True, exist_ok=True)
    for name in args.only:
        globals()[name](args.runs)


if __name__ == "__main__":
    main()
