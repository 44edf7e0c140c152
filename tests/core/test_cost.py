"""The cost model's step count against runs: every time-step criterion the solver applies (sphcore.cost)."""

from __future__ import annotations

import pytest

from scenarios import example

from sphcore.cost import neighbours, predict_steps, predict_wall


@pytest.mark.parametrize("name", ["sod_shock_tube", "plate_impact_hel", "hard/sedov_blast_2d"])
def test_predicted_steps_within_1_5x_of_the_run(tmp_path, name):
    """Sod (Courant with the AV signal), the plate impact (approach speed), Sedov (the deposit's signal speed:
    a Courant estimate on the cold gas alone says 1 step against 140)."""
    from sphcore.runner import run_scenario

    sc = example(name)
    pred = predict_steps(sc)
    res = run_scenario(sc, tmp_path / "r.h5")
    assert res.status == "succeeded", res.error
    assert 1 / 1.5 <= pred["steps"] / res.steps <= 1.5, (pred, res.steps)
    lo, hi = pred["steps_range"]
    assert lo <= pred["steps"] <= hi


def test_damage_growth_widens_the_step_range():
    """Fracture scenes: the limiter damage_factor (D^(1/d) + 0.1) 2h / (n_act c_g) is below the Courant step, and
    the range spans it (basalt impact: 3,121 steps measured, Courant alone 1,624)."""
    st = predict_steps(example("basalt_impact"))
    lo, hi = st["steps_range"]
    assert hi > 2 * lo and "damage" in st["dt_criterion"]
    assert lo <= 3121 <= hi and 1 / 1.5 <= st["steps"] / 3121 <= 1.5


def test_neighbours_and_threads():
    assert neighbours(example("sod_shock_tube")) == 4  # h = 1.5 dx, |k| < 3
    assert neighbours(example("taylor_bar")) == pytest.approx(4 / 3 * 3.14159 * 2.6**3, rel=0.1)
    sc = example("tensile_rod")  # 5,120 particles: one thread whatever is asked
    assert predict_wall(sc, threads=2)["threads"] == 1
    w = predict_wall(sc, threads=1, cached=False)
    assert w["compile_seconds"] > 0 and w["wall_seconds_range"][0] < w["wall_seconds"] < w["wall_seconds_range"][1]
    assert predict_wall(sc, threads=1, cached=True)["compile_seconds"] == 0.0
