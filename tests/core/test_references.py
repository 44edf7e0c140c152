"""references.reference_error: the error against the analytic reference, on real tiny runs and a synthetic signal."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenarios import example, run

from sphcore.analytic import cantilever_period, sod_l1_errors
from sphcore.references import observables, reference_error

def test_sod_reference_error_is_recorded_by_the_runner_and_matches_a_fresh_measurement(tmp_path):
    sc = example("sod_shock_tube", bodies=[
        {"name": "left", "material": "gas", "shape": {"kind": "box", "min": [-0.5], "max": [0.5]}, "pressure": 1.0, "dx": 0.01},
        {"name": "right", "material": "gas_right", "shape": {"kind": "box", "min": [0.5], "max": [1.5]}, "pressure": 0.1, "dx": 0.08},
    ], output={"snapshot_interval": 0.1})
    result, rd = run(sc, tmp_path)
    assert result.status == "succeeded"
    ref = result.accuracy["reference_error"]
    assert ref["kind"] == "sod_shock_tube" and ref["metric"] == "l1_density"
    # the same numbers in the file's attributes (the runner wrote them while still holding the file)
    assert rd.attrs["accuracy"]["reference_error"] == ref
    s = rd.snapshot(-1)
    want = sod_l1_errors(s["position"][:, 0], s["density"], s["velocity"][:, 0], s["pressure"], 0.2)
    assert ref["value"] == ref["l1_density"] == pytest.approx(want["density"], rel=1e-12)
    assert ref["l1_velocity"] == pytest.approx(want["velocity"], rel=1e-12)
    assert ref["l1_pressure"] == pytest.approx(want["pressure"], rel=1e-12)
    assert 0.005 < ref["value"] < 0.05  # 100 particles on the left: a coarse but converging tube
    obs = observables(sc, rd)
    assert obs["primary"] == "kinetic_energy_final" and obs["kinetic_energy_final"] > 0


def test_no_reference_gives_none(tmp_path):
    sc = example("sod_shock_tube", reference="none", time={"t_end": 0.01}, output={"snapshot_interval": 0.01},
                 resolution={"dx": 0.02}, bodies=[
                     {"name": "left", "material": "gas", "shape": {"kind": "box", "min": [-0.5], "max": [0.5]}, "pressure": 1.0, "dx": 0.02},
                     {"name": "right", "material": "gas_right", "shape": {"kind": "box", "min": [0.5], "max": [1.5]}, "pressure": 0.1, "dx": 0.16}])
    result, rd = run(sc, tmp_path)
    assert result.accuracy["reference_error"] is None
    assert reference_error(sc, rd) is None


def test_elastic_wave_front_and_amplitude_errors(tmp_path):
    sc = example("elastic_wave_bar", resolution={"dx": 0.002})
    result, rd = run(sc, tmp_path)
    ref = result.accuracy["reference_error"]
    assert ref["metric"] == "front_position_error"
    mat = sc.materials["basalt"]
    c_l = mat.longitudinal_wave_speed()
    assert ref["front_position_reference"] == pytest.approx(c_l * 4e-5, rel=1e-12)
    assert ref["amplitude_reference"] == pytest.approx(mat.density * c_l * 2.0, rel=1e-12)  # v0 of the piston
    # 150 particles: the front lags (measured -7.8 %; within 2 % at the example's dx = 0.0005)
    assert ref["value"] == abs(ref["front_position_error_signed"]) < 0.15
    assert ref["front_position_error_signed"] < 0
    assert ref["amplitude_error"] < 0.1


def test_hel_precursor_error(tmp_path):
    sc = example("plate_impact_hel", resolution={"dx": 0.001})
    result, rd = run(sc, tmp_path)
    ref = result.accuracy["reference_error"]
    assert ref["metric"] == "precursor_error", ref
    assert ref["precursor_reference"] == pytest.approx(4.39e9, rel=2e-3)
    assert ref["value"] is not None and ref["value"] < 0.1, ref
    assert ref["elastic_front"] > ref["plastic_front"]


def test_cantilever_period_on_a_coarse_plate(tmp_path):
    """Five particles through the thickness, the first quarter period: one zero crossing of the tip velocity.

    The example's own physics (corrected gradients): the plan test_validation_2d's cantilever and test_threads
    compile anyway, so this file adds no compile of its own."""
    sc = example("oscillating_plate", resolution={"dx": 0.004}, time={"t_end": 0.1}, output={"snapshot_interval": 0.004})
    result, rd = run(sc, tmp_path)
    ref = result.accuracy["reference_error"]
    assert ref["metric"] == "period_error"
    assert ref["period_reference"] == pytest.approx(0.2541, rel=2e-3)  # the example's documented period
    assert ref["crossings"] >= 1 and ref["tip_particles"] == 5
    # coarse SPH plates are too soft: the period comes out long (measured +18.1 % at dx = 0.004 with the example's
    # corrections, as test_validation_2d's cantilever finds from its own snapshots; +38 % without them)
    assert 0.0 < ref["period_error_signed"] < 0.3, ref
    assert ref["period"] == pytest.approx(4 * ref["first_crossing"], rel=1e-12)


def test_cantilever_no_crossing_is_reported_not_raised(tmp_path):
    sc = example("oscillating_plate", resolution={"dx": 0.005}, time={"t_end": 0.004}, output={"snapshot_interval": 0.002})
    result, rd = run(sc, tmp_path)
    ref = result.accuracy["reference_error"]
    assert ref["value"] is None and "does not cross zero" in ref["note"]


class _FakeReader:
    """Snapshots of a plate whose tip moves with v_y = cos(2 pi t / T) (the rest at rest)."""

    def __init__(self, x0, T, times):
        self.x0, self.T, self.t = x0, T, np.asarray(times)
        self.n_snapshots = len(times)

    def refresh(self):
        return self.n_snapshots

    def times(self):
        return self.t

    def snapshot(self, k, fields):
        v = np.zeros_like(self.x0)
        v[self.x0[:, 0] > 0.198, 1] = math.cos(2 * math.pi * self.t[k] / self.T)
        return {"position": self.x0, "velocity": v}


def test_cantilever_period_from_several_crossings_is_exact_on_a_cosine():
    sc = example("oscillating_plate")
    mat = sc.materials["plate"]
    K, mu = mat.bulk_modulus(), mat.shear_modulus()
    E, nu = 9 * K * mu / (3 * K + mu), (3 * K - 2 * mu) / (2 * (3 * K + mu))
    T_ref = cantilever_period(E, nu, 1000.0, 0.02, 0.2)
    xs = np.array([[x, y] for x in np.arange(-0.049, 0.2, 0.002) for y in np.arange(-0.009, 0.01, 0.002)])
    T = 1.1 * T_ref
    ref = reference_error(sc, _FakeReader(xs, T, np.linspace(0, 0.7, 701)))
    assert ref["crossings"] == 5 and ref["tip_particles"] == 10
    assert ref["period"] == pytest.approx(T, rel=1e-4)
    assert ref["period_error_signed"] == pytest.approx(0.1, abs=1e-3)
