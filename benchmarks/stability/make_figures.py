"""Run the hard scenes (examples/hard/*.json, CI sizes) and write docs/img/stability_*.png.

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/stability/make_figures.py [scene ...]

Each figure shows the case-specific check of tests/stability/ (see docs/stability.md). About 2 minutes
warm on one core; prints the figures' numbers.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "stability"))
from stability_helpers import hard, measure, raw  # noqa: E402

from sphcore.analytic import sedov_radius  # noqa: E402
from sphcore.io import ResultReader  # noqa: E402
from sphcore.runner import run_scenario, setup  # noqa: E402
from sphcore.schema import Scenario  # noqa: E402

IMG = ROOT / "docs" / "img"
TMP = Path(tempfile.mkdtemp(prefix="sphlab-stability-"))


def go(sc, tag):
    out = TMP / f"{tag}.h5"
    res = run_scenario(sc, out)
    rd = ResultReader(out)
    print(tag, res.status, res.n_particles, "particles", {k: (round(v, 6) if isinstance(v, float) else v) for k, v in measure(res, rd).items()},
          f"stepping {res.cost['stepping_seconds']:.1f} s")
    return res, rd


def save(fig, name):
    fig.tight_layout()
    fig.savefig(IMG / f"stability_{name}.png", dpi=110)
    plt.close(fig)


def scatter(ax, snap, c, cmap="viridis", s=4, **kw):
    x = snap["position"]
    im = ax.scatter(x[:, 0], x[:, 1], c=c, s=s, cmap=cmap, **kw)
    ax.set_aspect("equal")
    return im


def impact():
    res, rd = go(hard("hypervelocity_basalt"), "impact")
    k = rd.n_snapshots - 1
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    for ax, kk in zip(axs, (2, k)):
        s = rd.snapshot(kk)
        sl = np.abs(s["position"][:, 1]) < 0.0006
        im = ax.scatter(s["position"][sl, 0] * 1e3, s["position"][sl, 2] * 1e3, c=s["pressure"][sl] / 1e9 if kk == 2 else s["damage"][sl],
                        s=12, cmap="inferno" if kk == 2 else "viridis")
        ax.set_aspect("equal")
        ax.set_title(f"t = {rd.times()[kk]*1e6:.2f} us: " + ("pressure [GPa]" if kk == 2 else "damage D"))
        ax.set_xlabel("x [mm]"), ax.set_ylabel("z [mm]")
        fig.colorbar(im, ax=ax)
    save(fig, "impact")


def tension():
    fig, axs = plt.subplots(2, 1, figsize=(9, 5))
    for ax, (tag, over) in zip(axs, (("with artificial stress", {}), ("without", {"physics": {"artificial_stress": {"kind": "none"}}}))):
        res, rd = go(hard("plate_in_tension", **over), "plate_" + tag.split()[0])
        k = 4  # t = 12 us, just after the largest stretch
        s = rd.snapshot(k, ["position"])
        x = s["position"]
        d = np.sqrt(((x[:, None] - x[None]) ** 2).sum(-1))
        np.fill_diagonal(d, np.inf)
        im = scatter(ax, s, d.min(1) / 0.0005, cmap="coolwarm_r", vmin=0, vmax=1.2, s=3)
        ax.set_title(f"plate in tension {tag}, t = {rd.times()[k]*1e6:.0f} us: nearest-neighbour distance / dx")
        fig.colorbar(im, ax=ax)
    save(fig, "tension")


def damaged():
    d = raw("damaged_column_2d")
    fl = raw("damaged_column_2d")
    fl["materials"]["rubble"] = {"density": 1000.0, "eos": fl["materials"]["rubble"]["eos"]}
    del fl["bodies"][0]["initial_damage"]
    _, rd_d = go(Scenario.model_validate(d), "damaged")
    _, rd_f = go(Scenario.model_validate(fl), "fluid")
    fig, ax = plt.subplots(figsize=(9, 3.5))
    for rd, col, lab in ((rd_f, "tab:blue", "fluid, same EOS"), (rd_d, "tab:red", "solid with D = 1")):
        for k in (0, 2, 4):
            x = rd.snapshot(k, ["position"])["position"]
            ax.scatter(x[:, 0], x[:, 1], s=3, c=col, alpha=0.35 + 0.15 * k, label=f"{lab}, t = {rd.times()[k]:.2f} s" if k == 4 else None)
    ax.set_aspect("equal"), ax.legend(loc="upper right", fontsize=8), ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]")
    ax.set_title("fully damaged column slumps like the fluid (t = 0, 0.1, 0.2 s)")
    save(fig, "damaged")


def shocks():
    _, rd = go(hard("sedov_blast_2d"), "sedov")
    _, rn = go(hard("noh_implosion_2d"), "noh")
    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    for k in range(1, rd.n_snapshots):
        s = rd.snapshot(k, ["position", "density"])
        r = np.sqrt((s["position"] ** 2).sum(1))
        axs[0].plot(r, s["density"], ".", ms=2, label=f"t = {rd.times()[k]:.3f}")
        axs[0].axvline(sedov_radius(1.0, 1.0, rd.times()[k], dim=2), color="k", lw=0.7, ls="--")
    axs[0].set_xlabel("r [m]"), axs[0].set_ylabel("density"), axs[0].set_xlim(0, 0.5)
    axs[0].set_title("Sedov 2D: density; dashed: R = 1.004 (E t^2/rho)^(1/4)"), axs[0].legend(fontsize=8)
    s = rn.snapshot(rn.n_snapshots - 1, ["position", "density"])
    r = np.sqrt((s["position"] ** 2).sum(1))
    t = rn.times()[-1]
    axs[1].plot(r, s["density"], ".", ms=2, label="SPH")
    rr = np.linspace(0.001, 0.6, 300)
    axs[1].plot(rr, np.where(rr < t / 3, 16.0, 1.0 + t / rr), "k-", lw=1, label="exact")
    axs[1].set_xlim(0, 0.6), axs[1].set_ylim(0, 20), axs[1].set_xlabel("r [m]"), axs[1].set_ylabel("density")
    axs[1].set_title(f"Noh 2D, gamma = 5/3, t = {t:.2f} s"), axs[1].legend()
    save(fig, "shocks")


def expansion():
    _, rv = go(hard("gas_expansion_2d", guards={"min_neighbours": 0}), "expansion_variable")
    _, rf = go(hard("gas_expansion_2d", resolution={"variable_h": False}, guards={"min_neighbours": 0}), "expansion_fixed")
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.8))
    for rd, lab in ((rv, "variable h"), (rf, "fixed h")):
        med, p5, t = [], [], []
        for k in range(rd.n_snapshots):
            s = rd.snapshot(k, ["position", "smoothing_length"])
            x, h = s["position"], s["smoothing_length"]
            d = np.sqrt(((x[:, None] - x[None]) ** 2).sum(-1))
            nb = (d < (h[:, None] + h[None])).sum(1) - 1
            med.append(np.median(nb)), p5.append(np.percentile(nb, 5)), t.append(rd.times()[k])
        axs[0].plot(t, med, "o-", label=f"{lab}: median")
        axs[0].plot(t, p5, "s--", label=f"{lab}: 5th percentile")
    axs[0].set_xlabel("t [s]"), axs[0].set_ylabel("neighbours"), axs[0].legend(fontsize=8)
    s = rv.snapshot(rv.n_snapshots - 1, ["position", "pressure"])
    im = scatter(axs[1], s, s["pressure"], s=3)
    fig.colorbar(im, ax=axs[1], label="pressure [Pa]")
    axs[1].set_title(f"variable h, t = {rv.times()[-1]:.2f} s (p >= 0)")
    save(fig, "expansion")


def contrast():
    _, rd = go(hard("iron_into_foam_2d", resolution={"variable_h": True}), "contrast")
    fig, axs = plt.subplots(1, 2, figsize=(9, 4))
    for ax, k in zip(axs, (0, rd.n_snapshots - 1)):
        s = rd.snapshot(k, ["position", "density"])
        im = scatter(ax, s, np.log10(s["density"]), cmap="magma", s=5)
        ax.set_title(f"t = {rd.times()[k]*1e6:.0f} us: log10 density")
        fig.colorbar(im, ax=ax)
    save(fig, "contrast")


def long_run():
    _, rd = go(hard("long_run_bar_1d"), "long_run")
    s = rd.series()
    osc = s["kinetic_energy"].max()
    fig, axs = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    axs[0].semilogy(s["time"], s["kinetic_energy"] / osc + 1e-12, lw=0.4)
    axs[0].set_ylabel("KE / KE_max")
    axs[1].plot(s["time"], (s["total_energy"] - s["total_energy"][0]) / osc)
    axs[1].set_ylabel("(E - E0) / KE_max"), axs[1].set_xlabel("t [s] (100,000 steps)")
    axs[0].set_title("1D elastic bar, 100,000 steps at Courant 0.27")
    save(fig, "long_run")


def symmetry():
    _, rd = go(hard("symmetric_discs_2d"), "symmetry")
    x0 = rd.snapshot(0, ["position"])["position"]
    key = {(round(a, 9), round(b, 9)): i for i, (a, b) in enumerate(x0)}
    mir = np.array([key[(round(-a, 9), round(b, 9))] for a, b in x0])
    errs = []
    for k in range(rd.n_snapshots):
        x = rd.snapshot(k, ["position"])["position"]
        errs.append(np.max(np.abs(x[:, 0] + x[mir, 0])) / 0.002 + 1e-17)
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.8))
    s = rd.snapshot(rd.n_snapshots - 1, ["position", "pressure"])
    im = scatter(axs[0], s, s["pressure"] / 1e6, cmap="coolwarm", s=6)
    fig.colorbar(im, ax=axs[0], label="pressure [MPa]")
    axs[0].set_title(f"t = {rd.times()[-1]*1e6:.0f} us")
    axs[1].semilogy(rd.times() * 1e6, errs, "o-")
    axs[1].set_xlabel("t [us]"), axs[1].set_ylabel("max |x_i + x_mirror(i)| / dx"), axs[1].set_title("mirror-symmetry error")
    save(fig, "symmetry")


def degenerate():
    """Scene 9: two particles put on the same point separate with finite fields; an unstable step trips a guard
    whose diagnostic names the particle (the scenes of tests/stability/test_degenerate.py and test_guards.py)."""
    gas = {"preset": "ideal_gas", "density": 1.0, "eos": {"kind": "ideal_gas", "gamma": 1.4}}

    def box(name, lo, hi, **kw):
        return {"name": name, "material": "gas", "shape": {"kind": "box", "min": list(lo), "max": list(hi)}, "pressure": 1.0, **kw}

    sim = setup(Scenario.model_validate({"dim": 2, "materials": {"gas": gas}, "bodies": [box("a", (0.0, 0.0), (0.1, 0.1))],
                                         "resolution": {"dx": 0.01}, "time": {"t_end": 0.01}, "output": {"snapshot_interval": 0.005}}))
    a = sim.arrays
    a["x"][1] = a["x"][0]
    a["v"][1] = [0.5, 0.0]
    sep, finite = [0.0], [True]
    for _ in range(60):
        sim.advance(1, 1.0)
        sep.append(float(np.linalg.norm(a["x"][1] - a["x"][0])) / 0.01)
        finite.append(all(np.all(np.isfinite(a[k])) for k in ("x", "v", "rho", "e", "p")))
    print("degenerate: coincident pair separation after 60 steps", round(sep[-1], 4), "dx; all finite", all(finite))

    sc = Scenario.model_validate({"dim": 2, "materials": {"gas": gas},
                                  "bodies": [box("left", (-0.22, -0.05), (-0.02, 0.05), velocity=[100.0, 0.0]),
                                             box("right", (0.02, -0.05), (0.22, 0.05), velocity=[-100.0, 0.0])],
                                  "resolution": {"dx": 0.01, "h_over_dx": 1.3}, "guards": {"dt_min_fraction": 0.5},
                                  "integrator": {"dt_max": 3e-5}, "time": {"t_end": 0.002}, "output": {"snapshot_interval": 2e-5}})
    out = TMP / "collapse.h5"
    res = run_scenario(sc, out)
    rd = ResultReader(out)
    d = res.diagnostic
    print("degenerate: unstable step ->", res.status, d["quantity"], "particle", d["particles"], "t", d["time"], "dt_min", d["dt_min"])
    ser = rd.series()
    fig, axs = plt.subplots(1, 3, figsize=(15, 4), gridspec_kw={"width_ratios": [1, 1, 1.6]})
    axs[0].plot(sep, "o-", ms=3)
    axs[0].set_xlabel("step"), axs[0].set_ylabel("|x_1 - x_0| / dx")
    axs[0].set_title("two particles on one point: they separate, all finite" if all(finite) else "NON-FINITE")
    ok = ser["dt"] > 0
    axs[1].semilogy(ser["time"][ok] * 1e3, ser["dt"][ok], ".-", ms=3, label="dt")
    axs[1].axhline(d["dt_min"], color="r", ls="--", label="trip: dt_min_fraction x dt0")
    axs[1].set_xlabel("t [ms]"), axs[1].set_ylabel("dt [s]"), axs[1].legend(fontsize=8)
    axs[1].set_title("blocks meeting at Mach 170: time_step_collapse")
    snap = rd.snapshot(rd.n_snapshots - 1, ["position", "pressure"])
    im = scatter(axs[2], snap, snap["pressure"] - 1.0, cmap="magma", s=10)
    xb = np.asarray(d["values"]["position"])
    axs[2].scatter([xb[0]], [xb[1]], s=160, facecolors="none", edgecolors="cyan", linewidths=2)
    fig.colorbar(im, ax=axs[2], label="pressure - 1 Pa")
    axs[2].set_title(f"t = {rd.times()[-1]*1e3:.2f} ms; trip at {d['time']*1e3:.2f} ms names particle {d['particles'][0]} (circled)")
    save(fig, "degenerate")


SCENES = {"impact": impact, "tension": tension, "damaged": damaged, "shocks": shocks, "expansion": expansion,
          "contrast": contrast, "long_run": long_run, "symmetry": symmetry,
          "degenerate": degenerate}

if __name__ == "__main__":
    for name in sys.argv[1:] or SCENES:
        SCENES[name]()
