"""Time integrators on undamped elastic waves: stability on the oscillatory axis and order of accuracy.

A periodic 1D elastic bar on a uniform lattice has its Fourier modes as exact eigenmodes of the linearised
SPH operator, so a standing wave stays a single mode and its energy (kinetic + internal) is a constant of
the semi-discrete system. What an integrator does to that energy is its own amplification factor.
"""

import math

import numpy as np
import pytest

from sphcore.runner import setup
from sphcore.schema import Scenario

N, DX, RHO, K, MU = 64, 1e-3, 1000.0, 3.0e6, 1.0e6
C_L = math.sqrt((K + 4.0 * MU / 3.0) / RHO)


def _bar(scheme: str, fixed_dt: float | None = None) -> Scenario:
    return Scenario.model_validate(
        {
            "dim": 1,
            "materials": {
                "bar": {"density": RHO, "eos": {"kind": "linear", "bulk_modulus": K}, "strength": {"kind": "elastic", "shear_modulus": MU}}
            },
            "bodies": [{"name": "bar", "material": "bar", "shape": {"kind": "box", "min": [0.0], "max": [N * DX]}}],
            "physics": {"artificial_viscosity": {"kind": "none"}},
            "resolution": {"dx": DX, "h_over_dx": 1.3},
            "integrator": {"scheme": scheme, "courant": 0.3, "fixed_dt": fixed_dt},
            "boundaries": {"periodic_x": [0.0, N * DX]},
            "time": {"t_end": 1.0},
            "output": {"snapshot_interval": 1.0},
        }
    )


def _standing_wave(scheme: str, wavelength_cells: int, steps: int, fixed_dt: float | None = None, chunk: int | None = None):
    """Start v = v0 sin(k x) (v0 = 1e-4 c_L: linear), advance (in calls of ``chunk`` steps if given); returns
    (sim, history rows of the last call, initial energy)."""
    sim = setup(_bar(scheme, fixed_dt))
    x = sim.arrays["x"][:, 0]
    sim.arrays["v"][:, 0] = 1e-4 * C_L * np.sin(2.0 * math.pi * x / (wavelength_cells * DX))
    m = sim.arrays["m"]
    e0 = 0.5 * np.sum(m * sim.arrays["v"][:, 0] ** 2) + np.sum(m * sim.arrays["e"])
    done = 0
    while done < steps:
        n, code, _ = sim.advance(min(chunk or steps, steps - done), 1e9)
        assert code == 0
        done += n
    return sim, sim.hist[:n].copy(), e0


def test_leapfrog_keeps_the_shortest_wave_bounded_heun_amplifies_it():
    """lambda = 4 dx, the top of the lattice's spectrum (omega dt = 0.3 at Courant 0.3), no viscosity.

    Heun multiplies the amplitude by (1 + (omega dt)^4 / 4)^(1/2) per step: over 3000 steps the kinetic
    energy of the wave grows exp(3000 * 0.3^4 / 4) ~ 400-fold. Leapfrog (Stoermer-Verlet in S and v) keeps
    the amplitude: its kinetic-energy maxima stay at the initial energy. What it does not keep exactly is the
    internal-energy account (the heating pairs S predicted to the half step with v there): an additive drift,
    third order in dt per unit time, so halving dt cuts it about 8-fold (first order would be 2-fold)."""
    steps = 3000
    _, h_lf, e0 = _standing_wave("leapfrog", 4, steps)
    _, h_heun, _ = _standing_wave("predictor_corrector", 4, steps)
    ke_lf, ke_heun = h_lf[:, 2], h_heun[:, 2]
    late = slice(steps - 200, steps)  # the last ~10 periods
    print(f"kinetic-energy maxima / initial energy, last 200 of {steps} steps: leapfrog {ke_lf[late].max() / e0:.4f}, "
          f"Heun {ke_heun[late].max() / e0:.1f}")
    assert ke_lf[late].max() == pytest.approx(e0, rel=0.02)
    assert ke_heun[late].max() > 50.0 * e0
    # the energy account: drift over the same simulated time at dt and dt/2
    dt = h_lf[0, 1]
    _, h_half, _ = _standing_wave("leapfrog", 4, 2 * steps, fixed_dt=dt / 2)
    drift, drift_half = h_lf[-1, 5] - e0, h_half[-1, 5] - e0
    print(f"total-energy drift over {steps * dt:.4g} s / initial: dt {drift / e0:.3g}, dt/2 {drift_half / e0:.3g}")
    assert abs(drift_half) > 0  # there is a drift to measure
    assert abs(drift / drift_half) > 6.0


def test_leapfrog_is_second_order_in_the_time_step():
    """One wavelength over the bar (lambda = 64 dx) for a fixed time at dt, dt/2 and dt/4, against dt/16:
    the velocity error falls by 4 per halving (ratio 3.5-4.5)."""
    t_end = 9e-4  # about 0.9 of the period lambda / c_L
    dt = 1.5e-5  # c_L dt / h = 0.76: coarse, so the time error dominates the comparison
    fields = {}
    for k in (1, 2, 4, 16):
        steps = round(t_end / (dt / k))
        sim, _, _ = _standing_wave("leapfrog", N, steps, fixed_dt=dt / k)
        assert sim.t == pytest.approx(t_end, rel=1e-9)
        fields[k] = sim.field("velocity")[:, 0].copy()
    err = {k: np.max(np.abs(fields[k] - fields[16])) for k in (1, 2, 4)}
    print(f"velocity error ratios dt/(dt/2) {err[1] / err[2]:.2f}, (dt/2)/(dt/4) {err[2] / err[4]:.2f}")
    assert err[1] > 0  # the coarse run does differ
    assert 3.5 < err[1] / err[2] < 4.5
    assert 3.5 < err[2] / err[4] < 4.5


def test_leapfrog_in_chunks_is_the_same_run():
    """The last rates of a leapfrog step are the first of the next; Simulation.advance evaluates them only on a
    fresh state, so 300 steps in chunks of 7 reproduce 300 steps in one call bit for bit."""
    one, _, _ = _standing_wave("leapfrog", 8, 300)
    sim, _, _ = _standing_wave("leapfrog", 8, 300, chunk=7)
    assert sim.t == one.t
    for name in ("x", "v", "rho", "e", "S"):
        np.testing.assert_array_equal(sim.arrays[name], one.arrays[name])
