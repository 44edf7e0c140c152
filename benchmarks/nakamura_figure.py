"""Damage pattern and fragments of the Nakamura & Fujiwara impact from a stored run (docs/img/nakamura_damage.png).

    .venv/bin/python benchmarks/nakamura_figure.py --run results/nakamura_sensitivity/baseline_dx2.5mm.h5

Reads one result file written by ``benchmarks/nakamura_sensitivity.py`` (the baseline row) and draws, at the
snapshot nearest ``--time`` (60 us), the particles of the slice |y| < dx (y = 0 is the plane that holds the
target's centre, the impact point and the impact velocity; the lattice's two middle layers sit at
y = +-dx/2): left, the damage D of the basalt; right, the
fragments (friends-of-friends over D < 1 with the run's linking length, ``sphcore.physics.fracture.fragments``), the ten
largest in their own colours and the rest grey; fully damaged particles (D = 1) as small dots. Positions are at
that time, in mm; the projectile's particles (nylon) are left out. Matplotlib comes with the venv
(requirements-dev.lock).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "img" / "nakamura_damage.png"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, default=ROOT / "results" / "nakamura_sensitivity" / "baseline_dx2.5mm.h5")
    ap.add_argument("--time", type=float, default=6e-5)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    from sphcore.physics.fracture.fragments import find_fragments
    from sphcore.io import ResultReader

    with ResultReader(args.run) as rd:
        sc = rd.scenario
        k = int(np.argmin(np.abs(rd.times() - args.time)))
        t = float(rd.times()[k])
        s = rd.snapshot(k, ["position", "velocity", "mass", "damage", "smoothing_length", "material_id"])
        s0 = rd.snapshot(0, ["mass", "material_id"])
    dx = float(sc["bodies"][0]["dx"])
    link = float(sc["output"].get("fragment_linking_length", 1.0)) * float(np.median(s["smoothing_length"]))
    fr = find_fragments(s["position"], s["mass"], s["velocity"], s["damage"], link)
    target_mass = float(s0["mass"][s0["material_id"] == 0].sum())

    x, y, z = (s["position"][:, d] * 1e3 for d in range(3))
    basalt = s["material_id"] == 0
    cut = basalt & (np.abs(y) < dx * 1e3)
    dmg = s["damage"]
    intact = cut & (dmg < 1.0)
    broken = cut & (dmg >= 1.0)

    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.6), constrained_layout=True)
    ax = axes[0]
    order = np.flatnonzero(cut)[np.argsort(dmg[cut])]
    sc0 = ax.scatter(x[order], z[order], c=dmg[order], s=9, cmap="inferno", vmin=0.0, vmax=1.0, linewidths=0)
    fig.colorbar(sc0, ax=ax, shrink=0.85, label="damage D")
    ax.set_title(f"damage, slice |y| < {dx * 1e3:g} mm, t = {t * 1e6:.0f} µs")

    ax = axes[1]
    labels = fr.labels
    n_col = 10
    palette = plt.get_cmap("tab10")(np.arange(n_col))
    ax.scatter(x[broken], z[broken], s=2, c="0.75", linewidths=0, label="D = 1")
    rest = intact & (labels >= n_col)
    ax.scatter(x[rest], z[rest], s=9, c="0.45", linewidths=0, label=f"fragments {n_col + 1}+")
    top = intact & (labels < n_col)
    ax.scatter(x[top], z[top], s=9, c=labels[top], cmap=ListedColormap(palette), vmin=-0.5, vmax=n_col - 0.5,
               linewidths=0)
    for i in range(min(3, fr.count)):
        ax.scatter([], [], s=20, color=palette[i], label=f"#{i + 1}: {fr.masses[i] / target_mass:.3f} M")
    ax.legend(loc="lower left", fontsize=7, frameon=False, markerscale=1.5)
    ax.set_title(f"fragments (D < 1, link {link * 1e3:.2f} mm), {fr.count} in all")

    for ax in axes:
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("z [mm]")
        ax.set_xlim(-25, 55)
        ax.set_ylim(-40, 40)
        ax.annotate("impact", xy=(0.0, 26.0), xytext=(-22, 34), fontsize=8, arrowprops={"arrowstyle": "->", "lw": 0.8})
    fig.suptitle(f"Nakamura & Fujiwara impact, target dx = {dx * 1e3:g} mm ({args.run.name})", fontsize=10)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=90)
    print(f"{args.out}: {args.out.stat().st_size / 1e3:.0f} kB, snapshot {k} (t = {t * 1e6:.1f} us), "
          f"{fr.count} fragments, largest {fr.masses[0] / target_mass:.3f} of the target")


if __name__ == "__main__":
    main()
