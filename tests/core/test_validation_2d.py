"""2D validation: colliding rubber rings (tensile instability), rigid rotation of a pre-stressed disc,
momentum conservation in an impact."""

from __future__ import annotations

import numpy as np
import pytest
from scenarios import example, run

from sphcore.neighbours import neighbour_lists
from sphcore.schema import Scenario


DX_RINGS = 0.00125  # 8 particles across each ring: affordable in CI, still resolves the instability


def _rings(tmp_path, artificial_stress: bool, t_end: float):
    over = {"resolution": {"dx": DX_RINGS}, "time": {"t_end": t_end}, "output": {"snapshot_interval": 2e-5}}
    if not artificial_stress:
        over["physics"] = {"artificial_stress": {"kind": "none"}}
    sc = example("rubber_rings", **over)
    result, rd = run(sc, tmp_path, f"rings_{artificial_stress}.h5")
    return sc, result, rd


def _ring_of(rd):
    m = rd.snapshot(0, ["mass"])["mass"]
    return np.arange(len(m)) >= len(m) // 2  # bodies are filled in order: left ring first


def _com_vx(rd, k):
    s = rd.snapshot(k, ["velocity", "mass"])
    right = _ring_of(rd)
    return [np.average(s["velocity"][sel, 0], weights=s["mass"][sel]) for sel in (~right, right)]


def _closest_same_ring(rd) -> float:
    """Smallest distance between two particles of the same ring over all snapshots, in units of dx
    (pairs across the contact are not clumping)."""
    right = _ring_of(rd)
    closest = np.inf
    for k in range(rd.n_snapshots):
        x = rd.snapshot(k, ["position"])["position"]
        off, nb = neighbour_lists(np.ascontiguousarray(x), 0.9 * DX_RINGS, np.zeros(3), np.zeros(3))
        i = np.repeat(np.arange(len(x)), np.diff(off))
        same = right[i] == right[nb]
        if same.any():
            d = np.sqrt(np.sum((x[i[same]] - x[nb[same]]) ** 2, axis=1))
            closest = min(closest, d.min() / DX_RINGS)
    return closest


def test_rubber_rings_rebound_with_artificial_stress(tmp_path):
    """Monaghan (2000) / Gray et al. (2001): the rings collide, rebound and separate, energy is kept,
    and no two particles of a ring come closer than half the spacing."""
    sc, result, rd = _rings(tmp_path, artificial_stress=True, t_end=3.4e-4)
    assert result.status == "succeeded", result.error
    v0 = _com_vx(rd, 0)
    v1 = _com_vx(rd, rd.n_snapshots - 1)
    v2 = _com_vx(rd, rd.n_snapshots - 2)
    assert v0[0] > 0 > v0[1]
    # each ring's centre of mass has reversed; regression band: measured 2026-12-16 rebound 176.0 of 237.9 m/s (0.74)
    assert v1[0] < -0.6 * v0[0] and v1[1] > 0.6 * v0[0], v1
    assert abs(v1[0] - v2[0]) < 0.02 * abs(v1[0])  # separated: no more contact force
    assert result.accuracy["energy_error"] < 1e-5  # measured 2.0e-6 (AV heat stays in the total)
    assert result.accuracy["momentum_drift"] < 1e-10
    assert _closest_same_ring(rd) > 0.5


def test_rubber_rings_without_artificial_stress_show_the_tensile_instability(tmp_path):
    """Plain SPH: particles of a ring clump in tension, pairs far closer than the lattice spacing."""
    sc, result, rd = _rings(tmp_path, artificial_stress=False, t_end=1.6e-4)
    assert result.status == "succeeded", (result.error, result.diagnostic)  # the clumping is not a crash
    assert _closest_same_ring(rd) < 0.35


def test_prestressed_disc_rigid_rotation_keeps_invariants_and_turns_the_stress(tmp_path):
    """Jaumann objectivity (catches Spheral's pre-PR-507 bug): a quarter turn swaps S_xx and S_yy."""
    sc = example("spinning_prestressed_disc")
    result, rd = run(sc, tmp_path)
    assert result.status == "succeeded"
    s0 = rd.snapshot(0, ["deviatoric_stress"])["deviatoric_stress"]
    s1 = rd.snapshot(rd.n_snapshots - 1, ["deviatoric_stress"])["deviatoric_stress"]

    def j2(s):
        szz = -(s[:, 0, 0] + s[:, 1, 1])
        return 0.5 * (s[:, 0, 0] ** 2 + s[:, 1, 1] ** 2 + szz**2 + 2 * s[:, 0, 1] ** 2)

    # measured 2026-12-16 (the time integration's error of the rotation): J2 4.4e-8, diagonal 2.2e-8,
    # off-diagonal 7.7e-6 of S, pure shear at the eighth turn 1.1e-8; a lost Jaumann term is O(1)
    np.testing.assert_allclose(j2(s1), j2(s0), rtol=2e-7)
    s_ref = 1e7
    # a quarter turn: S' = R S R^T with R a 90 degree rotation swaps the diagonal
    np.testing.assert_allclose(s1[:, 0, 0], -s_ref, rtol=1e-7)
    np.testing.assert_allclose(s1[:, 1, 1], s_ref, rtol=1e-7)
    assert np.max(np.abs(s1[:, 0, 1])) < 4e-5 * s_ref
    # halfway (an eighth of a turn) the stress is pure shear of the same magnitude
    mid = rd.snapshot(rd.n_snapshots // 2, ["deviatoric_stress"])["deviatoric_stress"]
    np.testing.assert_allclose(np.abs(mid[:, 0, 1]), s_ref, rtol=5e-8)


@pytest.mark.parametrize("scheme", ["predictor_corrector", "leapfrog"])
def test_impact_conserves_linear_momentum_to_round_off(tmp_path, scheme):
    """Two elastic discs collide off-centre: linear momentum to round-off; angular momentum within 1 %
    (the tensor-stress SPH form is not exactly torque-free; measured 0.46 % over the contact), with either
    integrator (both kick every particle by sums of antisymmetric pair forces)."""
    sc = Scenario.model_validate(
        {
            "dim": 2,
            "materials": {"rock": {"preset": "granite", "fracture": {"kind": "none"}}},
            "bodies": [
                {"name": "a", "material": "rock", "shape": {"kind": "sphere", "center": [-0.021, 0.005], "radius": 0.02}, "velocity": [300.0, 0.0]},
                {"name": "b", "material": "rock", "shape": {"kind": "sphere", "center": [0.021, -0.005], "radius": 0.02}, "velocity": [-300.0, 0.0]},
            ],
            "resolution": {"dx": 0.002},
            "integrator": {"scheme": scheme},
            "time": {"t_end": 2e-5},
            "output": {"snapshot_interval": 1e-5},
        }
    )
    result, rd = run(sc, tmp_path)
    assert result.status == "succeeded"
    series = rd.series()
    p = series["momentum"]
    scale = np.sum(rd.snapshot(0, ["mass"])["mass"]) * 300.0
    assert np.max(np.abs(p - p[0])) < 1e-12 * scale
    L = series["angular_momentum"][:, 2]
    assert abs(L[0]) > 0  # off-centre: there is angular momentum to keep
    assert np.max(np.abs(L - L[0])) < 1e-2 * abs(L[0])
    assert result.accuracy["energy_error"] < 0.01


def _plate_period(tmp_path, dx: float, t_end: float) -> float:
    """First-mode period from the first zero crossing of the tip velocity (T/4 for a pure mode start), found by
    ``t_end``: a period longer than 4 t_end fails with "no zero crossing"."""
    sc = example("oscillating_plate", resolution={"dx": dx}, time={"t_end": t_end}, output={"snapshot_interval": 0.0025})
    result, rd = run(sc, tmp_path, f"plate_{dx}.h5")
    assert result.status == "succeeded", result.error
    assert result.accuracy["energy_error"] < 1e-4  # elastic, clamped (no work done): energy is kept
    x0 = rd.snapshot(0, ["position"])["position"]
    tip = x0[:, 0] > 0.2 - dx
    vy = np.array([rd.snapshot(k, ["velocity"])["velocity"][tip, 1].mean() for k in range(rd.n_snapshots)])
    t = rd.times()
    crossings = np.flatnonzero((vy[:-1] > 0) & (vy[1:] <= 0))
    assert crossings.size, f"no zero crossing of the tip velocity by t = {t[-1]} s (period > {4 * t[-1]:.3f} s)"
    k = int(crossings[0])
    t0 = t[k] + (t[k + 1] - t[k]) * vy[k] / (vy[k] - vy[k + 1])
    return 4.0 * t0


def test_cantilever_plate_period(tmp_path):
    """Gray et al. (2001) plate, V_f = 0.01: thin-plate theory T = 0.2540 s (Euler-Bernoulli, plane strain).

    Measured with corrected kernel gradients and the artificial stress on closer-than-spacing pairs only:
    +4.1 % at dx = 0.002 (10 particles through the thickness; the linearised operator alone gives +4.4 %
    for this start and measurement), +18.1 % at dx = 0.004. With Monaghan's artificial stress on every pair
    it is +7.2 %: that form softens the tensile side by 12.5 % (docs/validation.md, cantilever)."""
    from sphcore.analytic import cantilever_period

    theory = cantilever_period(2.0e6, 0.3975, 1000.0, 0.02, 0.2)
    # the fine run stops at 0.07 s = 0.276 theory / 4: it sees the crossing of any period up to +10 % (the bound
    # is +5 %; measured +4.1 %, crossing at 0.0661 s); the coarse one (+18.1 %, crossing at 0.075 s) runs to 0.09 s
    fine = _plate_period(tmp_path, 0.002, 0.07)
    coarse = _plate_period(tmp_path, 0.004, 0.09)
    err_fine, err_coarse = fine / theory - 1.0, coarse / theory - 1.0
    print(f"cantilever period: dx=0.004 {coarse:.4f} s ({err_coarse:+.1%}), dx=0.002 {fine:.4f} s ({err_fine:+.1%}), theory {theory:.4f} s")
    assert 0.0 < err_fine < 0.05
    assert err_coarse > err_fine  # converging from above
