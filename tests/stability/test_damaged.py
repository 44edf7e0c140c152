"""Scene 3: fully damaged material (initial_damage = 1) slumps like a fluid of the same EOS."""

from __future__ import annotations

import numpy as np
from stability_helpers import all_finite, dt_ratio, hard, raw, run

from sphcore.schema import Scenario, resolve_plan

G, H0 = 9.81, 0.1
#: Martin & Moyce (1952), Phil. Trans. R. Soc. A 244, 312-324, fig. 3: surge front of a collapsing column with
#: n^2 = 2 (height 2a, a = 2.25 in), Z = x/a against T = t sqrt(2 g / a), as digitised in PySPH's db_exp_data.py
MARTIN_MOYCE_N2_2 = np.array([[0.832, 1.217], [1.219, 1.474], [1.997, 2.292], [2.547, 2.995], [3.345, 4.134],
                              [4.034, 4.944], [4.418, 5.881]])


def _fluid() -> Scenario:
    d = raw("damaged_column_2d")
    d["materials"]["rubble"] = {"density": 1000.0, "eos": d["materials"]["rubble"]["eos"]}
    del d["bodies"][0]["initial_damage"]
    return Scenario.model_validate(d)


def _fronts(rd):
    out = []
    for k in range(rd.n_snapshots):
        x = rd.snapshot(k, ["position"])["position"]
        out.append((x[:, 0].max(), x[:, 1].max()))
    return np.array(out)


def test_fully_damaged_column_slumps_like_the_fluid(tmp_path):
    res_d, rd_d = run(hard("damaged_column_2d"), tmp_path, "damaged.h5")
    res_f, rd_f = run(_fluid(), tmp_path, "fluid.h5")
    # q floors: the damaged solid takes no tension (measured 0.22); the fluid's linear EOS does, and its free
    # surface pairs up a little (tensile instability, measured 0.078)
    for res, rd, q_floor in ((res_d, rd_d, 0.15), (res_f, rd_f, 0.05)):
        assert res.status == "succeeded", res.error
        assert all_finite(rd)
        s = rd.series()
        print("q_min", np.min(s["min_pair_distance_over_h"][1:]), "dt ratio", dt_ratio(rd), "energy", res.accuracy["energy_error"])
        assert np.min(s["min_pair_distance_over_h"][1:]) > q_floor
        assert dt_ratio(rd) > 0.5  # measured 0.99
        assert np.min(s["min_neighbours"][1:]) >= 2 and np.max(s["max_neighbours"]) <= 30
        # gravity and a frictionless floor: total energy may only fall (AV, the floor's inelastic clip)
        E = s["total_energy"]
        scale = 1000.0 * H0 * H0 * G * H0 / 2  # potential energy of the column above its centre
        assert np.max(E - E[0]) < 1e-3 * scale, np.max(E - E[0]) / scale
    last = rd_d.snapshot(rd_d.n_snapshots - 1, ["damage", "velocity", "position"])
    assert np.all(last["damage"] == 1.0)  # the preset damage is kept by the flaw cap
    speed = np.sqrt((last["velocity"] ** 2).sum(1)).max()
    assert speed < 2.0 * np.sqrt(2 * G * H0)  # no explosion: measured max speed 1.7 m/s
    fd, ff = _fronts(rd_d), _fronts(rd_f)
    print("damaged fronts", fd.round(4).tolist(), "fluid fronts", ff.round(4).tolist())
    # the same slump, the damaged column a little ahead: the fluid's linear EOS goes to p < 0 at the free
    # surface (cohesion), the damaged material cannot (P_hat = (1 - D) p for p < 0). Measured: fronts
    # +3.4 %, +5.4 %, +7.2 %, +10.7 % at 0.05..0.2 s; highest particle +3 % .. +11.5 %
    assert np.all(fd[1:, 0] >= ff[1:, 0])
    np.testing.assert_allclose(fd[:, 0], ff[:, 0], rtol=0.15)
    np.testing.assert_allclose(fd[:, 1], ff[:, 1], rtol=0.15)
    # a dam break, not a block: the front has run out well past the half-width 0.05 m (Ritter 2 sqrt(gH) = 1.98 m/s)
    assert fd[-1, 0] > 0.05 + 0.5 * 2 * np.sqrt(G * H0) * 0.2 * 0.5
    # against the experiment: by symmetry the free column of width 2a = 0.1 m and height 2a is Martin & Moyce's
    # n^2 = 2 column against a wall. Water takes no tension, nor does the damaged material, so it is the one to
    # compare. Front Z = x/a (the outermost particle plus dx/2) against T = t sqrt(2 g / a); measured 2026-12-16:
    # -2 / -3 / -9 / -8 % at T = 0.99 / 1.98 / 2.97 / 3.96 (the fluid with its surface tension: -5 .. -18 %).
    # The lag is the artificial viscosity at 10 particles across a: nu ~ alpha c h / 8 = 8e-3 m^2/s, Re ~ 10.
    a = 0.05
    T = rd_d.times()[1:] * np.sqrt(2 * G / a)
    Z = (fd[1:, 0] + 0.5 * 0.005) / a
    Z_mm = np.interp(T, MARTIN_MOYCE_N2_2[:, 0], MARTIN_MOYCE_N2_2[:, 1])
    print("Martin & Moyce n^2 = 2: T", T.round(2).tolist(), "Z", Z.round(3).tolist(), "experiment", Z_mm.round(3).tolist())
    assert np.all(np.abs(Z / Z_mm - 1.0) < 0.12), Z / Z_mm - 1.0
    # the intact solid (same material, undamaged) stands: elastic, mu = 3e5 Pa >> rho g H = 981 Pa. The body
    # gets no flaws (bodies[].flaws = false), so its damage stays 0 and it runs the damaged column's plan: the
    # same compiled code with D = 0 (sigma = -p I + S) instead of a plan without fracture
    d = raw("damaged_column_2d")
    del d["bodies"][0]["initial_damage"]
    d["bodies"][0]["flaws"] = False
    d["time"]["t_end"] = 0.05
    sc_s = Scenario.model_validate(d)
    assert resolve_plan(sc_s) == resolve_plan(hard("damaged_column_2d"))
    res_s, rd_s = run(sc_s, tmp_path, "solid.h5")
    assert res_s.status == "succeeded", res_s.error
    last_s = rd_s.snapshot(rd_s.n_snapshots - 1, ["position", "damage"])
    assert np.all(last_s["damage"] == 0.0)
    xs = last_s["position"]
    print("intact solid front at 0.05 s", xs[:, 0].max(), "damaged", fd[1, 0])
    assert xs[:, 0].max() < 0.0475 + 0.002 < fd[1, 0]
