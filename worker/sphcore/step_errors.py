"""Errors raised inside the compiled step, turned into a diagnostic that names the particle, the quantity and the time.

A Numba helper that raises inside a ``prange`` loop (a ZeroDivisionError under Numba's default
``error_model='python'``, a ValueError from a ``raise``) surfaces in Python as
``SystemError: CPUDispatcher(<function advance ...>) returned a result with an exception set``, with the
helper's exception as its ``__cause__`` and no word of where it happened. ``Simulation.advance`` turns it
into a :class:`StepError` (the steps completed before it are kept), and :func:`step_error_diagnostic`
finds the rest by probing the plan's phases at the state the step stopped in:

1. the neighbour grid, then each per-particle phase (``particle_update``, ``stress_rate``, ``time_step``,
   ``correct``) on the whole state; a phase that raises is bisected over contiguous particle ranges (row
   views of the state arrays, so the compiled functions are called as they are, about twice the cost of
   one call) down to the first particle that raises;
2. at that particle, the helpers of ``particle_update`` are called one by one with the particle's inputs
   (equation of state, largest principal stress, active flaws, crack speed, damage rate), which names the
   quantity;
3. the pass over pairs (``first_pass``, ``correction_pass``, ``pair_pass``) is probed as a whole: it sums
   over neighbours, so it names the phase but no particle.

The probes run on one thread: on more, Numba drops an exception raised on a worker thread of a parallel loop
(the call returns normally, that thread's remaining particles unprocessed; measured with Numba 0.68 under the omp
and workqueue layers), so a run on several threads reports only exceptions of the main thread's share, and the
kernels in the step avoid raising (fracture/damage.py). The probes recompute derived arrays (p, cs, tau, rates)
and apply the idempotent stage corrections; the run has stopped, and no snapshot is written after it.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from .codegen import P
from .jit import compiled
from .physics.artificial_stress import tensile
from .physics.eos import EOS_KIND_ID
from .physics.fracture import damage as dm
from .physics.strength import hypoelastic
from .fields import state_arrays
from .kernels import KERNELS

PHASE_WORDS = {
    "neighbour_grid": "the neighbour grid (cell list)",
    "first_pass": "the first pass over pairs (summation density, Balsara switch)",
    "particle_update": "the per-particle update (pressure, damaged stress, flaw activation, damage rate)",
    "correction_pass": "the kernel-gradient correction pass",
    "pair_pass": "the pass over pairs (momentum, energy, density and velocity-gradient sums)",
    "stress_rate": "the stress rate (Hooke and Jaumann terms)",
    "time_step": "the time-step criterion",
    "correct": "the stage corrections (plasticity, damage cap, walls, prescribed motion)",
}

QUANTITY_WORDS = {
    "pressure": "the pressure and sound speed (equation of state)",
    "principal_stress": "the largest principal stress (flaw activation)",
    "active_flaws": "the number of active flaws",
    "crack_speed": "the crack growth speed",
    "damage_rate": "the damage growth rate",
    "artificial_stress": "the artificial stress",
}


class StepError(RuntimeError):
    """An exception raised inside the compiled step; ``steps`` steps of the call completed before it."""

    def __init__(self, exc: BaseException, steps: int):
        self.cause = root_cause(exc)
        self.steps = steps
        super().__init__(describe(self.cause))


def root_cause(exc: BaseException) -> BaseException:
    """The innermost exception of the chain: Numba wraps a helper's exception in SystemError."""
    seen = set()
    while id(exc) not in seen:
        seen.add(id(exc))
        nxt = exc.__cause__ or exc.__context__
        if nxt is None:
            break
        exc = nxt
    return exc


def describe(exc: BaseException) -> str:
    """The exception in words."""
    text = str(exc)
    if isinstance(exc, ZeroDivisionError):
        return "a division by zero"
    if isinstance(exc, MemoryError):
        return "an allocation that ran out of memory"
    if isinstance(exc, OverflowError):
        return f"an overflow ({text})" if text else "an overflow"
    return f"{type(exc).__name__} ({text})" if text else type(exc).__name__


def _raises(call) -> BaseException | None:
    try:
        call()
    except Exception as exc:  # noqa: BLE001 - the probe's whole point
        return root_cause(exc)
    return None


def _first_raising_particle(sim, call) -> int:
    """Bisect ``call(lo, hi)`` (a per-particle phase on rows lo..hi) down to the first particle that raises; -1 if none."""
    lo, hi = 0, sim.n
    if _raises(lambda: call(lo, hi)) is None:
        return -1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _raises(lambda: call(lo, mid)) is not None:
            hi = mid
        else:
            lo = mid
    return lo


def _probe_phases(sim) -> tuple[str | None, int]:
    """(phase, particle) of the first phase that raises at the current state; particle -1 for passes over pairs."""
    mod, plan, a = sim.mod, sim.plan, sim.arrays
    state = state_arrays(plan)
    grid: dict = {}

    def build_grid():
        grid.update(sim.cell_grid())

    def whole(name):
        return lambda: sim.call(name, t=sim.t, final=False, **grid)

    def rows(name):  # the phase on particles lo..hi: every state array's rows
        return lambda lo, hi: sim.call(name, t=sim.t, final=False, **{k: a[k][lo:hi] for k in state})

    if _raises(build_grid) is not None:
        return "neighbour_grid", -1
    # in the order of the step: (phase, call, whether it runs per particle rows or over the whole state)
    phases = []
    if hasattr(mod, "first_pass"):
        phases.append(("first_pass", whole("first_pass"), False))
    phases.append(("particle_update", rows("particle_update"), True))
    if hasattr(mod, "correction_pass"):
        phases.append(("correction_pass", whole("correction_pass"), False))
    phases.append(("pair_pass", whole("pair_pass"), False))
    if hasattr(mod, "stress_rate"):
        phases.append(("stress_rate", rows("stress_rate"), True))
    phases.append(("time_step", rows("time_step"), True))
    phases.append(("correct", rows("correct"), True))
    for name, call, per_particle in phases:
        if per_particle:
            i = _first_raising_particle(sim, call)
            if i >= 0:
                return name, i
        elif _raises(call) is not None:
            return name, -1
    return None, -1


def _probe_particle_update(sim, i: int) -> str | None:
    """The helper of the generated ``particle_update`` that raises at particle i, called with its inputs
    (codegen.generate, "per-particle" section: EOS, the artificial stress R and sigma_max of sigma = -P_hat I + (1 - D) S,
    n_active, c_g, rate)."""
    mod, plan, a = sim.mod, sim.plan, sim.arrays
    D = plan.dim
    k = int(a["mat"][i])
    kind = {v: n for n, v in EOS_KIND_ID.items()}[int(a["mat_eos_kind"][k])]
    if _raises(lambda: getattr(mod, f"eos_{kind}")(a["rho"][i], a["e"][i], a["mat_eos"][k])) is not None:
        return "pressure"
    if not plan.strength:
        return None
    pi, _ = getattr(mod, f"eos_{kind}")(a["rho"][i], a["e"][i], a["mat_eos"][k])
    if plan.fracture:
        Di = min(float(a["dmg"][i]) ** D, 1.0)
        ph = dm.damaged_pressure(pi, Di)
        fs = 1.0 - Di if a["mat_dmgS"][k] == 1 else 1.0
    else:
        Di, ph, fs = 0.0, pi, 1.0
    S = a["S"][i:i + 1]  # the particle's row: the per-particle functions index it as particle 0
    if plan.artificial_stress:
        tensile_correction = compiled(tensile, DIM=D).tensile_correction
        R = np.empty_like(S)
        if _raises(lambda: tensile_correction(0, a["prm"][P["as_eps"]], 1.0 / (a["rho"][i] * a["rho"][i]), ph, fs, S, R)) is not None:
            return "artificial_stress"
    if not plan.fracture or a["mat_law"][k] < 0 or a["n_flaws"][i] <= 0:
        return None
    largest_principal_stress = compiled(hypoelastic, DIM=D).largest_principal_stress
    if _raises(lambda: largest_principal_stress(0, ph, fs, S)) is not None:
        return "principal_stress"
    smax = largest_principal_stress(0, ph, fs, S)
    K, mu = float(a["mat_K"][k]), float(a["mat_mu"][k])
    if smax > 0.0 and Di < 1.0:
        strain = dm.local_strain(smax, Di, dm.youngs_modulus(K, mu))
        if _raises(lambda: dm.count_active(a["flaws"][i], a["n_flaws"][i], strain)) is not None:
            return "active_flaws"
    if a["n_act"][i] > 0:
        if _raises(lambda: dm.crack_speed(K, mu, Di, a["rho"][i], a["mat_cg"][k])) is not None:
            return "crack_speed"
        cg = dm.crack_speed(K, mu, Di, a["rho"][i], a["mat_cg"][k])
        if _raises(lambda: dm.damage_rate(a["n_act"][i], a["n_flaws"][i], cg, mod.SUPPORT * a["h"][i], int(a["mat_law"][k]))) is not None:
            return "damage_rate"
    return None


def _particle_values(sim, i: int) -> dict[str, Any]:
    a = sim.arrays
    keys = [("position", "x"), ("velocity", "v"), ("density", "rho"), ("internal_energy", "e"),
            ("smoothing_length", "h"), ("pressure", "p"), ("deviatoric_stress", "S"), ("plastic_strain", "eps_p")]
    vals = {f: np.asarray(a[k][i]).tolist() for f, k in keys if k in a}
    if "dmg" in a:
        vals["damage"] = min(float(a["dmg"][i]), 1.0) ** sim.sc.dim
        vals["active_flaws"] = int(a["n_act"][i])
        vals["flaws"] = int(a["n_flaws"][i])

    def finite(v):
        if isinstance(v, list):
            return [finite(u) for u in v]
        return v if not isinstance(v, float) or math.isfinite(v) else None

    return {k: finite(v) for k, v in vals.items()}


def step_error_diagnostic(sim, err: StepError) -> dict:
    """The run's diagnostic for ``err``: what (the exception in words), where (phase, quantity, particle in the
    input numbering, its neighbours and state) and when (the step that raised and the time it started from)."""
    cause = err.cause
    threads = numba.get_num_threads()
    numba.set_num_threads(1)  # on more threads an exception raised on a worker thread is dropped: probe on one
    try:
        phase, bad = _probe_phases(sim)
        quantity = _probe_particle_update(sim, bad) if phase == "particle_update" and bad >= 0 else None
    finally:
        numba.set_num_threads(threads)
    step = sim.step + 1
    info: dict[str, Any] = {
        "quantity": quantity or phase or "compiled_step",
        "phase": phase,
        "exception": f"{type(cause).__name__}: {cause}",
        "time": sim.t,  # the start of the step that raised
        "step": step,  # the step that raised, counted from 1 (a guard names the step after which it tripped)
        "steps_completed": sim.step,
        "particles": [],
    }
    what = describe(cause)
    if type(cause).__name__ not in what:
        what += f" ({type(cause).__name__})"
    what = what[0].upper() + what[1:]
    in_phase = PHASE_WORDS.get(phase, "the compiled step")
    if bad >= 0:
        a = sim.arrays
        pid = int(sim.pid[bad])
        r = np.sqrt(np.sum((a["x"] - a["x"][bad]) ** 2, axis=1))
        nb = np.nonzero((r < KERNELS[sim.plan.kernel].support * a["h"][bad]) & (np.arange(sim.n) != bad))[0]
        info["particles"] = [pid]
        info["neighbours"] = sorted(int(sim.pid[j]) for j in nb[:64])
        info["values"] = _particle_values(sim, bad)
        where = f"{QUANTITY_WORDS[quantity]} of particle {pid}" if quantity in QUANTITY_WORDS else f"particle {pid}"
        message = f"{what} in {where}, in {in_phase}"
    elif phase:
        message = f"{what} in {in_phase} (a sum over neighbours: no single particle)"
    else:
        message = f"{what} in the compiled step (no phase raised it again at the stopped state)"
    info["message"] = f"{message}, in step {step} (from t = {sim.t:.6g} s)"
    return info
