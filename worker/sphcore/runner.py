"""Run a scenario: set up particles, advance the generated loop in chunks, write HDF5.

The core advances in chunks of steps (about half a second of wall time each) and returns to Python
between them for progress, cancellation, snapshots and guards: signals do not reach a running Numba
loop.  A guard trip, a non-finite value or an exception raised inside the compiled step (step_errors.py)
ends the run with a diagnostic naming the particle, the quantity and the time; every snapshot written so far
stays readable.
"""

from __future__ import annotations

import json
import math
import resource
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable

import numba
import numpy as np

from . import __version__
from . import fields as registry
from .codegen import (H, HISTORY, PRM, TRIPS, P, periodic_bounds, GRID_ARRAYS, has_boundaries, history_columns,
                      load_plan_module, plan_lock, wide_ratio as wide_ratio_of)
from .physics.eos import EOS_KIND_ID, N_PARAMS as N_EOS_PARAMS, parameter_row as eos_row
from .physics.fracture import FRACTURE_MODELS
from .kernels import KERNELS
from .particles import build_particles
from .physics.strength import N_PARAMS as N_STRENGTH_PARAMS, STRENGTH_KIND_ID, parameter_row
from .schema.plan import Plan, resolve_plan
from .schema.scenario import Scenario
from .step_errors import StepError, step_error_diagnostic

SERIES = {
    "time": (),
    "dt": (),
    "kinetic_energy": (),
    "internal_energy": (),
    "potential_energy": (),
    "total_energy": (),
    "momentum": (3,),
    "angular_momentum": (3,),
    "max_density_change": (),
    "min_pair_distance_over_h": (),
    "min_neighbours": (),
    "max_neighbours": (),
    "damaged_fraction": (),
    "wall_seconds": (),
}
#: series of plans with boundaries (walls, kinematic sets): their work and impulses since t = 0
BOUNDARY_SERIES = {"boundary_work": (), "boundary_impulse": (3,), "boundary_angular_impulse": (3,)}


def series_fields(plan: Plan) -> dict:
    return dict(SERIES, **BOUNDARY_SERIES) if has_boundaries(plan) else SERIES


#: particles per thread below which another thread costs more in synchronisation than it saves
PARTICLES_PER_THREAD = 4000


def threads_for(n_particles: int) -> int:
    """Threads for a run: NUMBA_NUM_THREADS at most, one per PARTICLES_PER_THREAD particles at least.

    Each step launches about ten parallel regions; for a 40-particle bar 100,000 steps on two
    threads took 335 s against 4 s on one (tests/stability/test_long_run.py, loaded machine)."""
    return max(1, min(numba.config.NUMBA_NUM_THREADS, n_particles // PARTICLES_PER_THREAD))


class RunControl:
    """Hooks between chunks; subclass or pass callables."""

    def __init__(
        self,
        on_progress: Callable[[dict], None] | None = None,
        on_snapshot: Callable[[int, float], None] | None = None,
        should_stop: Callable[[], bool] | None = None,
    ):
        self._p, self._s, self._x = on_progress, on_snapshot, should_stop

    def on_progress(self, info: dict) -> None:
        if self._p:
            self._p(info)

    def on_snapshot(self, index: int, time: float) -> None:
        if self._s:
            self._s(index, time)

    def should_stop(self) -> bool:
        return bool(self._x and self._x())


@dataclass
class RunResult:
    status: str
    n_particles: int
    steps: int
    time: float
    snapshots: int
    cost: dict
    accuracy: dict
    plan: dict
    diagnostic: dict | None = None
    error: str | None = None
    resumed_from: str | None = None
    out_path: str = ""

    def to_dict(self) -> dict:
        return asdict(self)


# ---------------------------------------------------------------------------------------------
#: snapshot field -> core array, for the written fields that are core arrays (sphcore.fields; ``damage`` is
#: derived from ``damage_root`` when written)
FIELD_ARRAYS = {f.name: f.array for f in registry.FIELDS if f.written and f.array is not None}
#: the fields a restart reads back (the rest follow from them or are constant); each is written when the plan
#: has it, whatever output.fields selects
RESTART_FIELDS = registry.RESTART


@dataclass
class Simulation:
    """Particle state for one plan, in cell-sorted order (``pid`` maps back to the input order)."""

    sc: Scenario
    plan: Plan
    mod: Any
    arrays: dict[str, np.ndarray]
    pid: np.ndarray
    t: float = 0.0
    step: int = 0
    hist: np.ndarray = field(default_factory=lambda: np.zeros((0, len(HISTORY))))
    rates_current: bool = False
    # the neighbours' dh/dt that the continuity's grad-h term reads (sphcore.physics.conservation.continuity) hold the last
    # right-hand side's values: after setup they do not yet, after a restore from a file that stores them they do
    lagged_dhdt_ready: bool = False

    @property
    def n(self) -> int:
        return len(self.pid)

    def arguments(self, name: str, **given) -> list:
        """The arguments of the plan's generated function ``name``: the arrays it takes (the module's PARAMETERS, each
        kernel only what it reads or writes), by name, with ``given`` for its scalars, grid arrays or replacements."""
        return [given[k] if k in given else self.arrays[k] for k in self.mod.PARAMETERS[name]]

    def bind(self, name: str, **given) -> Callable[[], Any]:
        """``name`` with its arguments resolved now, to call repeatedly (timing loops, probes)."""
        f, args = getattr(self.mod, name), self.arguments(name, **given)
        return lambda: f(*args)

    def call(self, name: str, **given):
        return self.bind(name, **given)()

    def cell_grid(self, x: np.ndarray | None = None, h: np.ndarray | None = None,
                  wide_ratio: float | None = None) -> dict[str, Any]:
        """The cell grid of positions ``x`` and smoothing lengths ``h`` (the state's by default) as the generated
        ``rhs`` builds it for the pair passes, by GRID_ARRAYS name; ``wide_ratio`` replaces the plan's
        (sphcore.neighbours.grid_h)."""
        from .neighbours import cell_grid

        x = self.arrays["x"] if x is None else x
        h = self.arrays["h"] if h is None else h
        ratio = wide_ratio_of(self.plan) if wide_ratio is None else wide_ratio
        grid = cell_grid(x, h, ratio, KERNELS[self.plan.kernel].support, *periodic_bounds(self.arrays["prm"]))
        return dict(zip(GRID_ARRAYS, grid))

    def evaluate(self) -> float:
        """The right-hand side at the current state (fills p, cs, derivatives); returns dt.

        With variable h the continuity's grad-h term reads the neighbours' dh/dt of the previous evaluation
        (sphcore.physics.conservation.continuity); on a fresh state a first evaluation provides them."""
        self.rates_current = True
        args = self.arguments("evaluate", t=self.t)
        try:
            if self.plan.variable_h and not self.lagged_dhdt_ready:
                self.mod.evaluate(*args)
                self.lagged_dhdt_ready = True
            return self.mod.evaluate(*args)
        except Exception as exc:  # raised inside the compiled right-hand side
            raise StepError(exc, 0) from exc

    def compile(self) -> float:
        """Compile (or load from the Numba cache) every function of the plan under the plan's inter-process
        lock (codegen.plan_lock); evaluates the current state's rates on the way and returns its dt."""
        with plan_lock(self.plan):
            dt = self.evaluate()
            self.advance(0, self.t)
        return dt

    def advance(self, max_steps: int, t_stop: float) -> tuple[int, int, int]:
        """Up to ``max_steps`` steps towards ``t_stop``. The leapfrog loop starts from the rates of the current
        state and ends every step with them; they are evaluated here first after setup or a restore (code that
        writes into ``arrays`` by hand sets ``rates_current = False``). An exception raised inside the compiled
        step becomes a ``StepError``; ``t`` and ``step`` then include the steps completed before it."""
        if self.plan.integrator == "leapfrog" and not self.rates_current:
            self.evaluate()
        numba.set_num_threads(threads_for(self.n))
        if len(self.hist) < max_steps:
            self.hist = np.zeros((max_steps, len(history_columns(self.plan))))
            self.arrays["hist"] = self.hist
        self.hist[:, H["time"]] = np.nan  # rows of completed steps get their time: counted if the step raises
        try:
            steps, t, code, bad = self.call("advance", max_steps=max_steps, t=self.t, t_stop=t_stop)
        except Exception as exc:  # raised inside the compiled step: keep the steps completed before it
            finite = np.isfinite(self.hist[:max_steps, H["time"]])
            done = len(finite) if finite.all() else int(finite.argmin())
            if done:
                self.t = float(self.hist[done - 1, H["time"]])
                self.step += done
            raise StepError(exc, done) from exc
        self.t = t
        self.step += steps
        return steps, code, bad

    def reorder(self):
        """Sort particles by cell (cache locality): permutes every per-particle array of the plan in place.

        In place (cycle by cycle, one row of scratch) rather than ``arr[order]``: a copy would hold the
        largest array twice (the 1e6-particle flaw table: +280 MB of peak).
        """
        from .neighbours import build_cells

        a = self.arrays
        # the pair passes' cells with every particle in one (the wide ones too, in the cell of their position): the
        # order depends on the positions and the order before only, not on which particles are wide at this moment,
        # so a resumed run takes the same order
        g = self.cell_grid()
        order = build_cells(a["x"], a["h"], math.inf, g["lo"], g["size"], g["ncell"])[1]
        n = self.n
        seq, first = _cycles(order)
        permuted = set()
        for k in registry.state_arrays(self.plan):
            arr = a[k]
            if arr.shape[0] != n:
                raise ValueError(f"per-particle array {k!r} has {arr.shape[0]} rows, not {n}")
            addr = arr.__array_interface__["data"][0]
            if addr in permuted:  # the same buffer under two names: permute it once
                continue
            if arr.size == 0:
                continue
            if arr.flags.c_contiguous:
                _permute_rows(arr.reshape(n, arr.size // n), seq, first)
                permuted.add(addr)
            else:
                a[k] = np.ascontiguousarray(arr[order])
        self.pid = self.pid[order]

    def field(self, name: str) -> np.ndarray:
        """A snapshot field in the original particle order."""
        a = self.arrays
        inv = np.empty_like(self.pid)
        inv[self.pid] = np.arange(self.n)
        f = registry.BY_NAME[name]
        if f.array is None:  # derived when written (damage from damage_root)
            return f.derive({k: self.field(k) for k in f.derived_from}, self.sc.dim)
        return a[f.array][inv]


@numba.njit(cache=True)
def _cycles(order):
    """The permutation k <- order[k] as its cycles: positions in cycle order (``seq``), ``first`` marking
    each cycle's start.  The pointer chase is paid once; applying it to an array is then a stream of
    independent loads and stores."""
    n = order.size
    seq = np.empty(n, dtype=np.int64)
    first = np.zeros(n, dtype=np.bool_)
    done = np.zeros(n, dtype=np.bool_)
    p = 0
    for s in range(n):
        if done[s]:
            continue
        first[p] = True
        k = s
        while not done[k]:
            done[k] = True
            seq[p] = k
            p += 1
            k = order[k]
    return seq, first


@numba.njit(cache=True)
def _permute_rows(a, seq, first):
    """a[k] <- a[order[k]] for every row k, in place, along the cycles from ``_cycles(order)``."""
    n, w = a.shape
    tmp = np.empty(w, dtype=a.dtype)
    p = 0
    while p < n:
        q = p + 1
        while q < n and not first[q]:
            q += 1
        if q - p > 1:
            k0 = seq[p]
            for c in range(w):
                tmp[c] = a[k0, c]
            for r in range(p, q - 1):
                dst = seq[r]
                src = seq[r + 1]
                for c in range(w):
                    a[dst, c] = a[src, c]
            k1 = seq[q - 1]
            for c in range(w):
                a[k1, c] = tmp[c]
        p = q


def _materials(sc: Scenario, names: list[str]) -> dict[str, np.ndarray]:
    """The material table: one row per material of each array (codegen.MATERIAL_ARRAYS), from the parameters
    of its EOS, strength and fracture models."""
    k = len(names)
    out = {
        "mat_eos_kind": np.zeros(k, dtype=np.int64),
        "mat_eos": np.zeros((k, N_EOS_PARAMS)),
        "mat_mu": np.zeros(k),
        "mat_strength_kind": np.zeros(k, dtype=np.int64),
        "mat_strength": np.zeros((k, N_STRENGTH_PARAMS)),
        "mat_K": np.zeros(k),
        "mat_law": np.full(k, -1, dtype=np.int64),
        "mat_cg": np.zeros(k),
        "mat_dmgS": np.ones(k, dtype=np.int64),
    }
    for i, name in enumerate(names):
        m = sc.materials[name]
        out["mat_eos_kind"][i] = EOS_KIND_ID[m.eos.kind]
        out["mat_eos"][i] = eos_row(m.eos)
        out["mat_mu"][i] = m.shear_modulus()
        out["mat_K"][i] = m.bulk_modulus()
        out["mat_strength_kind"][i] = STRENGTH_KIND_ID[m.strength.kind]
        out["mat_strength"][i] = parameter_row(m.strength)
        for column, value in FRACTURE_MODELS[m.fracture.kind].parameters(m.fracture).items():
            out[column][i] = value
    return out


def _parameters(sc: Scenario, x: np.ndarray, h: np.ndarray) -> np.ndarray:
    prm = np.zeros(len(PRM))
    ph = sc.physics
    av = ph.artificial_viscosity
    if av.kind == "monaghan":
        prm[P["alpha"]], prm[P["beta"]], prm[P["eta2"]] = av.alpha, av.beta, av.eta2
    if ph.artificial_stress.kind != "none":
        prm[P["as_eps"]], prm[P["as_n"]] = ph.artificial_stress.epsilon, ph.artificial_stress.n
    if ph.xsph.kind != "none":
        prm[P["xsph_eps"]] = ph.xsph.epsilon
    if ph.gravity.kind != "none":
        for a, g in enumerate(ph.gravity.g):
            prm[P[f"g{a}"]] = g
    it = sc.integrator
    prm[P["courant"]], prm[P["force_factor"]], prm[P["damage_factor"]] = it.courant, it.force_factor, it.damage_factor
    prm[P["dt_max"]] = it.dt_max or 0.0
    prm[P["fixed_dt"]] = it.fixed_dt or 0.0
    for a, (lo_a, hi_a) in sc.boundaries.periodic_domain().items():
        prm[P[f"periodic_lo{a}"]], prm[P[f"periodic_hi{a}"]] = lo_a, hi_a
    g = sc.guards
    prm[P["min_nb"]], prm[P["max_nb"]] = g.min_neighbours, g.max_neighbours
    lo = x.min(axis=0)
    hi = x.max(axis=0)
    mid = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo) + 2.0 * h.max()
    for a in range(3):
        if a < sc.dim:
            prm[P[f"box_lo{a}"]] = mid[a] - g.domain_scale * half[a]
            prm[P[f"box_hi{a}"]] = mid[a] + g.domain_scale * half[a]
        else:
            prm[P[f"box_lo{a}"]], prm[P[f"box_hi{a}"]] = -np.inf, np.inf
    return prm


def setup(sc: Scenario, plan: Plan | None = None) -> Simulation:
    """Particles, material tables, flaws and work arrays for the scenario's plan (``plan``: the scenario's plan,
    resolved by the caller)."""
    plan = plan or resolve_plan(sc)
    mod = load_plan_module(plan)
    ps = build_particles(sc)
    n, D = ps.n, sc.dim
    a: dict[str, np.ndarray] = {}
    # the plan's core arrays (sphcore.fields): zeros, ones or the particle set's array; the flaw table below
    for f in registry.core_fields(plan):
        if f.init == "particles":
            a[f.array] = np.ascontiguousarray(getattr(ps, f.array))
        elif f.init in ("zeros", "ones"):
            a[f.array] = (np.zeros if f.init == "zeros" else np.ones)((n, *f.dims(D)), dtype=f.dtype)
    if plan.fracture:
        from .physics.fracture.flaws import make_flaw_table

        bodies = []
        for bi, b in enumerate(sc.bodies):
            mat = sc.materials[b.material]
            if mat.fracture.kind == "grady_kipp" and b.flaws:
                idx = np.nonzero(ps.body == bi)[0]
                bodies.append((idx, ps.body_measure[bi], mat.fracture.weibull_k, mat.fracture.weibull_m))
        table = make_flaw_table(bodies, n, D, sc.seed)
        a["flaws"] = np.ascontiguousarray(table.thresholds)
        a["n_flaws"] = table.n_flaws.astype(np.int64)
        del table, bodies
        if ps.damage is not None and ps.damage.any():
            # preset damage (bodies[i].initial_damage): store D^(1/dim) and mark ceil(D n_flaws) flaws active
            # so that the cap (n_act/n_flaws)^(1/dim) keeps it
            a["dmg"][:] = ps.damage ** (1.0 / D)
            a["n_act"][:] = np.minimum(np.ceil(ps.damage * a["n_flaws"] - 1e-9), a["n_flaws"]).astype(np.int64)
    if has_boundaries(plan):
        a["bacc"] = np.zeros(7)  # boundary work, impulse, angular impulse since t = 0 (codegen.BOUNDARY_HISTORY)
    a.update(_materials(sc, ps.material_names))
    a["prm"] = _parameters(sc, ps.x, ps.h)
    del ps  # the particle set's own arrays (body ids, unused kinematic/damage columns) go before the sort
    if plan.walls:
        a["wall_p"] = np.array([w.point for w in sc.boundaries.walls], float)
        nrm = np.array([w.normal for w in sc.boundaries.walls], float)
        a["wall_n"] = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    a["hist"] = np.zeros((1, len(history_columns(plan))))
    sim = Simulation(sc=sc, plan=plan, mod=mod, arrays=a, pid=np.arange(n))
    sim.hist = a["hist"]
    sim.reorder()
    return sim


# ---------------------------------------------------------------------------------------------
def _snapshot_fields(sim: Simulation) -> dict[str, tuple]:
    """The run's snapshot fields and their trailing shapes: those output.fields selects and the restart state
    (sphcore.fields.snapshot_fields)."""
    return registry.snapshot_fields(sim.plan, sim.sc.output.fields)


def _diagnostic(sim: Simulation, code: int, bad: int) -> dict:
    quantity = TRIPS.get(code, f"code {code}")
    a = sim.arrays
    info: dict[str, Any] = {"quantity": quantity, "time": sim.t, "step": sim.step}
    if code == 8 and bad < 0:
        bad = _limiting_particle(sim)
        info["dt_min"] = float(a["prm"][P["dt_min"]])
    if bad >= 0:
        pid = int(sim.pid[bad])
        xb = a["x"][bad]
        r = np.sqrt(np.sum((a["x"] - xb) ** 2, axis=1))
        supp = KERNELS[sim.plan.kernel].support * a["h"][bad]
        nb = np.nonzero((r < supp) & (np.arange(sim.n) != bad))[0]
        info["particles"] = [pid]
        info["neighbours"] = sorted(int(sim.pid[j]) for j in nb[:64])
        vals = {}
        for f, key in (("position", "x"), ("velocity", "v"), ("density", "rho"), ("internal_energy", "e"), ("smoothing_length", "h"), ("pressure", "p")):
            vals[f] = np.asarray(a[key][bad]).tolist()
        info["values"] = json.loads(json.dumps(vals, default=float).replace("NaN", "null").replace("Infinity", "null"))
        info["message"] = f"{quantity} tripped at particle {pid} at t = {sim.t:.6g} s (step {sim.step})"
    else:
        info["particles"] = []
        info["message"] = f"{quantity} at t = {sim.t:.6g} s (step {sim.step})"
    return info


def _limiting_particle(sim: Simulation) -> int:
    """Index of the particle with the smallest time-step criterion."""
    return int(np.argmin(time_step_criteria(sim)))


def time_step_criteria(sim: Simulation) -> np.ndarray:
    """Each particle's time step from the current rates, the generated ``particle_time_step`` (every slot's
    vote: Courant with the AV signal, force, density change, damage growth; physics.md §8), without dt_max.
    A NaN criterion (a non-finite state) is -inf, so that it is the smallest."""
    out = np.empty(sim.n)
    sim.call("time_step_votes", out=out)
    return np.where(np.isnan(out), -np.inf, out)


def _series_rows(hist: np.ndarray, wall_per_step: float) -> dict[str, np.ndarray]:
    rows = {}
    names = list(SERIES) + (list(BOUNDARY_SERIES) if hist.shape[1] > len(HISTORY) else [])
    for name in names:
        if name in ("boundary_impulse", "boundary_angular_impulse"):
            rows[name] = hist[:, [H[f"{name}_{k}"] for k in range(3)]]
        elif name == "momentum":
            rows[name] = hist[:, [H["momentum_0"], H["momentum_1"], H["momentum_2"]]]
        elif name == "angular_momentum":
            rows[name] = hist[:, [H["angular_momentum_0"], H["angular_momentum_1"], H["angular_momentum_2"]]]
        elif name == "wall_seconds":
            rows[name] = np.full(len(hist), wall_per_step)
        else:
            rows[name] = hist[:, H[name]]
    return rows


def _initial_row(sim: Simulation) -> np.ndarray:
    row = np.zeros(len(history_columns(sim.plan)))
    sim.call("record", row=row, t=sim.t, dt=0.0)
    if "bacc" in sim.arrays:
        row[len(HISTORY):] = sim.arrays["bacc"]
    return row


def _balance(rows: np.ndarray, name: str) -> np.ndarray:
    """A conserved quantity of history rows less what the boundaries gave the particles: total energy minus
    the boundaries' work, momentum (angular momentum) minus their impulse (angular impulse)."""
    if name == "total_energy":
        out = rows[..., H["total_energy"]]
        return out - rows[..., H["boundary_work"]] if rows.shape[-1] > len(HISTORY) else out
    cols = [H[f"{name}_{k}"] for k in range(3)]
    out = rows[..., cols]
    if rows.shape[-1] > len(HISTORY):
        account = {"momentum": "boundary_impulse", "angular_momentum": "boundary_angular_impulse"}[name]
        out = out - rows[..., [H[f"{account}_{k}"] for k in range(3)]]
    return out


def _threading_layer() -> str | None:
    """Numba's threading layer of this process (omp, tbb or workqueue), once a parallel region has run."""
    try:
        return numba.threading_layer()
    except ValueError:
        return None


def _conservation_reference(sim: Simulation) -> tuple[np.ndarray, float, float]:
    """The history row of the current state, and the scales of linear and angular momentum
    (sum m|v| and sum m|r - r_com||v|) that momentum drifts are measured against."""
    a = sim.arrays
    speed = np.sqrt(np.sum(a["v"] ** 2, axis=1))
    com = np.sum(a["m"][:, None] * a["x"], axis=0) / np.sum(a["m"])
    arm = np.sqrt(np.sum((a["x"] - com) ** 2, axis=1))
    return _initial_row(sim), float(np.sum(a["m"] * speed)), float(np.sum(a["m"] * arm * speed))


def _restore(sim: Simulation, path: Path) -> tuple[float, int, int]:
    """Load the last complete snapshot of an earlier attempt (full float64 state)."""
    from .io import ResultReader

    with ResultReader(path) as rd:
        k = rd.n_snapshots - 1
        if k < 0:
            raise ValueError(f"{path}: no complete snapshot to resume from")
        st = rd.load_state(k)
        t = float(rd.times()[k])
        step = int(rd.steps()[k])
        rd_series = rd.series()
    a = sim.arrays
    order = sim.pid
    for f, key in FIELD_ARRAYS.items():
        if f in RESTART_FIELDS and key in a and f in st:
            a[key][:] = np.asarray(st[f])[order].astype(a[key].dtype)
    sim.lagged_dhdt_ready = "dhdt" in a and "smoothing_length_rate" in st
    if "bacc" in a:  # the boundary accounts carry on from the resumed snapshot's series row
        series = rd_series
        if "boundary_work" in series and len(series["time"]):
            r = int(np.searchsorted(series["time"], t * (1 + 1e-12), side="right")) - 1
            if r >= 0:
                a["bacc"][0] = series["boundary_work"][r]
                a["bacc"][1:4] = series["boundary_impulse"][r]
                a["bacc"][4:7] = series["boundary_angular_impulse"][r]
    sim.t, sim.step, sim.rates_current = t, step, False
    return t, step, k


def _carry_over(writer, source: Path, t_resume: float) -> int:
    """Copy an earlier attempt's snapshots before ``t_resume`` (with their fragments) and its series rows up
    to there into the new result, so that a resumed run's file holds the whole run. Returns the count copied."""
    from .io import ResultReader

    before = t_resume * (1 - 1e-12)  # the resume snapshot itself is written again from the restored state
    with ResultReader(source) as rd:
        times = rd.times()
        steps = rd.steps()
        keep = [k for k in range(rd.n_snapshots) if times[k] < before]
        for k in keep:
            writer.write_snapshot(int(steps[k]), float(times[k]), rd.snapshot(k, list(writer.fields)))
            if writer.has_fragments and rd.has_fragments:
                try:
                    fr = rd.fragments(k)
                except KeyError:
                    continue
                writer.write_fragments(k, count=fr["count"], masses=fr["masses"], com_velocities=fr["velocities"],
                                       largest_fraction=fr["largest_fraction"])
        series = rd.series()
        rows = series["time"] < before
        if rows.any():
            writer.append_series({key: v[rows] for key, v in series.items()})
    return len(keep)


# ---------------------------------------------------------------------------------------------
#: steps of the first chunk; later chunks take about CHUNK_SECONDS of wall time, MAX_CHUNK steps at most
FIRST_CHUNK = 8
CHUNK_SECONDS = 0.5
MAX_CHUNK = 100_000
#: steps since the last cell sort after which the next snapshot time sorts the particles again
REORDER_STEPS = 200
#: the trip code of an energy error above guards.max_energy_error (the compiled guards' codes are codegen.TRIPS)
ENERGY_TRIP = -1
#: trips that end the run also when guards.on_trip is "warn": position, velocity, density, internal energy,
#: deviatoric stress, damage, time-step collapse, smoothing length, kernel wider than the periodic domain
FATAL_TRIPS = (1, 2, 3, 4, 5, 6, 8, 12, 13)


def run_scenario(
    scenario: Scenario,
    out_path: Path | str,
    *,
    plan: Plan | None = None,
    control: RunControl | None = None,
    resume_from: Path | str | None = None,
    attrs: dict | None = None,
) -> RunResult:
    """Run ``scenario`` and write its HDF5 result to ``out_path`` (``plan``: the scenario's plan when the caller
    has resolved it, as the worker does to compare it with the job's stored plan).

    Prepare the simulation (setup, compile, the t = 0 references, the resumed state), open the result file, write
    the starting series row and snapshot, step to the end, then record cost and accuracy in the file."""
    control = control or RunControl()
    out_path = Path(out_path)
    resumed = str(resume_from) if resume_from is not None else None
    wall0 = time.perf_counter()
    start = _prepare(scenario, plan, resume_from)
    sim = start.sim
    plan_record = _plan_record(sim.plan)
    root_attrs = _root_attrs(sim, resumed, attrs)
    output = _Output(_open_writer(out_path, sim, plan_record, root_attrs), sim, control)
    accounts = _Accounts(start.reference, start.p_scale, start.l_scale, start.first_row)
    if resumed:
        output.count = _carry_over(output.writer, Path(resumed), sim.t)
    output.append_rows(start.first_row[None, :], 0.0)
    output.snapshot()

    outcome = _run_steps(sim, output, accounts, control, start.initial_error, wall0)

    cost = _cost(
        sim,
        steps=sim.step - (root_attrs["start_step"] or 0),
        wall_s=time.perf_counter() - wall0,
        compile_s=start.compile_s,
        setup_s=start.setup_s,
        step_s=outcome.step_s,
        out_s=output.seconds,
    )
    accuracy = accounts.accuracy(sim.plan)
    _close(output.writer, scenario, out_path, outcome, cost, accuracy)
    return RunResult(
        status=outcome.status,
        n_particles=sim.n,
        steps=sim.step,
        time=sim.t,
        snapshots=output.count,
        cost=cost,
        accuracy=accuracy,
        plan=plan_record,
        diagnostic=outcome.diagnostic,
        error=outcome.error,
        resumed_from=resumed,
        out_path=str(out_path),
    )


@dataclass
class _Start:
    """A simulation ready to step, and what its run is measured against."""

    sim: Simulation
    reference: np.ndarray  # history row of the scenario's t = 0 state (energy and momenta are measured against it)
    p_scale: float  # sum m|v| at t = 0: the scale of momentum drift
    l_scale: float  # sum m|r - r_com||v| at t = 0: the scale of angular momentum drift
    first_row: np.ndarray  # history row of the state the run starts from: t = 0 or the resumed snapshot
    initial_error: StepError | None  # the starting state's right-hand side raised: the run fails with it
    setup_s: float
    compile_s: float


def _prepare(sc: Scenario, plan: Plan | None, resume_from: Path | str | None) -> _Start:
    """Set up and compile the simulation, arm the time-step-collapse guard, take the t = 0 references and, with
    ``resume_from``, restore that file's last snapshot."""
    t0 = time.perf_counter()
    sim = setup(sc, plan)
    setup_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    initial_error = None
    try:
        dt0 = sim.compile()
    except StepError as err:
        initial_error, dt0 = err, math.inf
    compile_s = time.perf_counter() - t0
    _arm_time_step_guard(sim, dt0)
    if initial_error is None:
        sim.evaluate()
    reference, p_scale, l_scale = _conservation_reference(sim)
    first_row = reference
    if resume_from is not None:
        first_row, resume_error = _resume(sim, Path(resume_from))
        initial_error = initial_error or resume_error
    return _Start(sim, reference, p_scale, l_scale, first_row, initial_error, setup_s, compile_s)


def _arm_time_step_guard(sim: Simulation, dt0: float) -> None:
    """Trip time_step_collapse when dt < guards.dt_min_fraction * dt0, the t = 0 state's dt (capped at dt_max;
    also on resume)."""
    dt_ref = min(dt0, sim.sc.integrator.dt_max or math.inf)
    if math.isfinite(dt_ref) and dt_ref < 1e299:
        sim.arrays["prm"][P["dt_min"]] = sim.sc.guards.dt_min_fraction * dt_ref


def _resume(sim: Simulation, path: Path) -> tuple[np.ndarray, StepError | None]:
    """Restore the last complete snapshot of ``path`` and evaluate its rates; the next step then reads the dh/dt
    that the interrupted run's last step left, where the file holds them. Returns the restored state's history row
    and the StepError its right-hand side raised, if any."""
    _restore(sim, path)
    lagged = sim.arrays["dhdt"].copy() if sim.lagged_dhdt_ready else None
    error = None
    try:
        sim.evaluate()
    except StepError as err:
        error = err
    if lagged is not None:
        sim.arrays["dhdt"][:] = lagged
    return _initial_row(sim), error


def _plan_record(plan: Plan) -> dict:
    """The plan as the result file and the RunResult record it: its settings, key and effects."""
    record = plan.model_dump()
    record["key"] = plan.key
    record["effects"] = plan.effects()
    return record


def _root_attrs(sim: Simulation, resumed: str | None, attrs: dict | None) -> dict:
    """The result file's root attributes: code version, the file resumed from, the start's time and step, and the
    caller's ``attrs``."""
    root = {"code_version": __version__, "resumed_from": resumed or "", "start_time": sim.t, "start_step": sim.step}
    root.update(attrs or {})
    return root


def _open_writer(out_path: Path, sim: Simulation, plan_record: dict, root_attrs: dict):
    """Create the result file: scenario, plan, snapshot fields, series and (fracture plans with output.fragments)
    fragments."""
    from .io import ResultWriter

    sc = sim.sc
    return ResultWriter(
        out_path,
        scenario_json=sc.model_dump_json(),
        plan=plan_record,
        n_particles=sim.n,
        dim=sc.dim,
        fields=_snapshot_fields(sim),
        precision=sc.output.precision,
        series_fields=series_fields(sim.plan),
        fragments=sim.plan.fracture and sc.output.fragments,
        attrs=root_attrs,
    )


class _Output:
    """What a run writes as it goes: series rows, and snapshots with (fracture plans with output.fragments) their
    fragments. Counts the snapshots (``count``, the next snapshot's index) and the wall time they take."""

    def __init__(self, writer, sim: Simulation, control: RunControl):
        self.writer, self.sim, self.control = writer, sim, control
        self.count = 0
        self.seconds = 0.0

    def append_rows(self, rows: np.ndarray, wall_per_step: float) -> None:
        self.writer.append_series(_series_rows(rows, wall_per_step))

    def snapshot(self) -> None:
        """Write the current state's snapshot fields (input particle order), then call control.on_snapshot."""
        sim = self.sim
        t0 = time.perf_counter()
        arrays = {f: sim.field(f) for f in self.writer.fields}
        self.writer.write_snapshot(sim.step, sim.t, arrays)
        if sim.plan.fracture and sim.sc.output.fragments:
            self._fragments(arrays)
        self.seconds += time.perf_counter() - t0
        self.control.on_snapshot(self.count, sim.t)
        self.count += 1

    def _fragments(self, arrays: dict[str, np.ndarray]) -> None:
        """Friends-of-friends fragments of the snapshot just written (linking length in units of the median h)."""
        from .physics.fracture.fragments import find_fragments

        sim = self.sim
        fr = find_fragments(
            arrays["position"], arrays["mass"] if "mass" in arrays else sim.field("mass"),
            arrays["velocity"], sim.field("damage"),
            sim.sc.output.fragment_linking_length * float(np.median(sim.arrays["h"])),
        )
        self.writer.write_fragments(
            self.count, count=fr.count, masses=fr.masses, com_velocities=fr.com_velocities,
            largest_fraction=fr.largest_fraction,
        )


class _Accounts:
    """Energy and momentum accounts against the scenario's t = 0 state, net of what the boundaries gave the
    particles (_balance), taken in once per chunk of steps: the relative energy error (against the larger of
    |KE| + |IE| + |PE| at t = 0 and the largest kinetic energy so far), the largest density change and the last
    history row."""

    def __init__(self, reference: np.ndarray, p_scale: float, l_scale: float, first_row: np.ndarray):
        ke = H["kinetic_energy"]
        self.E0 = float(_balance(reference, "total_energy"))
        self.e_scale = abs(reference[ke]) + abs(reference[H["internal_energy"]]) + abs(reference[H["potential_energy"]])
        self.P0 = _balance(reference, "momentum")
        self.L0 = _balance(reference, "angular_momentum")
        self.p_scale, self.l_scale = p_scale, l_scale
        self.ke_max = max(abs(reference[ke]), abs(first_row[ke]))
        self.energy_error = 0.0
        self.max_density_change = 0.0
        self.last = first_row

    def add(self, rows: np.ndarray) -> None:
        """Take in a chunk's history rows (the last one is copied: the next chunk reuses the history buffer)."""
        self.last = rows[-1].copy()
        self.ke_max = max(self.ke_max, float(rows[:, H["kinetic_energy"]].max()))
        self.max_density_change = max(self.max_density_change, float(rows[:, H["max_density_change"]].max()))
        scale = max(self.e_scale, self.ke_max, 1e-300)
        drift = float(np.max(np.abs(_balance(rows, "total_energy") - self.E0)) / scale)
        self.energy_error = max(self.energy_error, drift)

    def accuracy(self, plan: Plan) -> dict:
        """The run's accuracy record (``reference_error`` is filled in once the file is written)."""
        dp = np.linalg.norm(_balance(self.last, "momentum") - self.P0)
        dl = np.linalg.norm(_balance(self.last, "angular_momentum") - self.L0)
        accuracy = {
            "energy_error": self.energy_error,
            "momentum_drift": float(dp / self.p_scale) if self.p_scale > 0 else float(dp),
            "angular_momentum_drift": float(dl / self.l_scale) if self.l_scale > 0 else float(dl),
            "max_density_change": self.max_density_change,
            "reference_error": None,
        }
        if has_boundaries(plan):  # the accounts above are net of these (docs/accuracy.md, energy and momentum accounts)
            last = self.last
            accuracy["boundary_work"] = float(last[H["boundary_work"]])
            accuracy["boundary_impulse"] = [float(last[H[f"boundary_impulse_{k}"]]) for k in range(3)]
            accuracy["boundary_angular_impulse"] = [float(last[H[f"boundary_angular_impulse_{k}"]]) for k in range(3)]
        return accuracy


@dataclass
class _Outcome:
    """How the step loop ended, and the wall time spent in the compiled steps."""

    status: str = "succeeded"
    diagnostic: dict | None = None
    error: str | None = None
    step_s: float = 0.0

    def fail(self, diagnostic: dict) -> None:
        self.status, self.diagnostic, self.error = "failed", diagnostic, diagnostic["message"]


def _run_steps(sim: Simulation, output: _Output, accounts: _Accounts, control: RunControl,
               initial_error: StepError | None, wall0: float) -> _Outcome:
    """The step loop and its failures: a StepError (of the starting state or raised inside the compiled step) is
    diagnosed like a guard trip (step_errors.py); any other exception ends the run, keeping what was written."""
    outcome = _Outcome()
    if initial_error is not None:
        outcome.fail(step_error_diagnostic(sim, initial_error))
        return outcome
    try:
        _step_to_end(sim, output, accounts, control, outcome, wall0)
    except StepError as err:
        outcome.fail(step_error_diagnostic(sim, err))
    except Exception as exc:  # a bug or a resource error: keep what was written
        message = f"{type(exc).__name__}: {exc}"
        outcome.fail({"quantity": "exception", "time": sim.t, "step": sim.step, "particles": [], "message": message})
    return outcome


def _step_to_end(sim: Simulation, output: _Output, accounts: _Accounts, control: RunControl, outcome: _Outcome,
                 wall0: float) -> None:
    """Advance to time.t_end in chunks, with a snapshot at every output.snapshot_interval (and a cell sort there
    every REORDER_STEPS steps or more) and progress after each chunk. Stops at control.should_stop, at a trip that
    ends the run (guards.on_trip "stop", or FATAL_TRIPS) or at time.max_steps."""
    sc = sim.sc
    t_end, interval, max_steps = sc.time.t_end, sc.output.snapshot_interval, sc.time.max_steps
    next_snap = min(t_end, (math.floor(sim.t / interval + 1e-9) + 1) * interval)
    chunk, t_begin, steps_since_sort = FIRST_CHUNK, sim.t, 0
    while sim.t < t_end * (1 - 1e-12) and sim.step < max_steps:
        if control.should_stop():
            outcome.status = "cancelled"
            return
        steps, code, bad, elapsed = _advance_chunk(sim, output, accounts, outcome, min(chunk, max_steps - sim.step),
                                                   next_snap)
        if steps and elapsed > 0:
            chunk = int(min(max(steps * CHUNK_SECONDS / elapsed, 1), MAX_CHUNK))
        steps_since_sort += steps
        if code == 0 and accounts.energy_error > sc.guards.max_energy_error:
            code, bad = ENERGY_TRIP, -1
        if code != 0:
            outcome.diagnostic = _trip_diagnostic(sim, code, bad, accounts.energy_error)
            if sc.guards.on_trip == "stop" or code in FATAL_TRIPS:
                outcome.fail(outcome.diagnostic)
                return
        if sim.t >= next_snap * (1 - 1e-12):
            output.snapshot()
            next_snap = min(t_end, next_snap + interval)
            if steps_since_sort >= REORDER_STEPS:
                sim.reorder()
                steps_since_sort = 0
        control.on_progress(_progress(sim, accounts, t_begin, outcome.step_s, wall0))
    if sim.t < t_end * (1 - 1e-12) and sim.step >= max_steps:
        message = f"time.max_steps = {max_steps} reached at t = {sim.t:.6g} s before t_end"
        outcome.fail({"quantity": "max_steps", "time": sim.t, "step": sim.step, "particles": [], "message": message})


def _advance_chunk(sim: Simulation, output: _Output, accounts: _Accounts, outcome: _Outcome, n_max: int,
                   t_stop: float) -> tuple[int, int, int, float]:
    """Up to ``n_max`` compiled steps towards ``t_stop``; their history rows go into the series and the accounts.
    Returns (steps, trip code, tripping particle, wall seconds). On a StepError the rows of the steps completed
    before it are written and taken into the accounts, and the error propagates."""
    t0 = time.perf_counter()
    try:
        steps, code, bad = sim.advance(n_max, t_stop)
    except StepError as err:
        elapsed = time.perf_counter() - t0
        outcome.step_s += elapsed
        if err.steps:
            output.append_rows(sim.hist[:err.steps], elapsed / err.steps)
            accounts.add(sim.hist[:err.steps])
        raise
    elapsed = time.perf_counter() - t0
    outcome.step_s += elapsed
    if steps:
        rows = sim.hist[:steps]
        output.append_rows(rows, elapsed / steps)
        accounts.add(rows)
    return steps, code, bad, elapsed


def _trip_diagnostic(sim: Simulation, code: int, bad: int, energy_error: float) -> dict:
    """The diagnostic of a trip: a compiled guard's (_diagnostic) or the energy account's (ENERGY_TRIP)."""
    if code != ENERGY_TRIP:
        return _diagnostic(sim, code, bad)
    limit = sim.sc.guards.max_energy_error
    return {
        "quantity": "energy_error",
        "time": sim.t,
        "step": sim.step,
        "particles": [],
        "message": f"relative energy error {energy_error:.3g} exceeds {limit:g} at t = {sim.t:.6g} s",
    }


def _progress(sim: Simulation, accounts: _Accounts, t_begin: float, step_s: float, wall0: float) -> dict:
    """What control.on_progress gets after each chunk (eta: the remaining time at this attempt's stepping rate)."""
    t_end = sim.sc.time.t_end
    eta = (t_end - sim.t) / max(sim.t - t_begin, 1e-300) * step_s if sim.t > t_begin else None
    return {
        "step": sim.step,
        "time": sim.t,
        "t_end": t_end,
        "fraction": min(sim.t / t_end, 1.0),
        "dt": float(accounts.last[H["dt"]]),
        "wall_seconds": time.perf_counter() - wall0,
        "eta_seconds": eta,
        "energy_error": accounts.energy_error,
        "n_particles": sim.n,
    }


def _cost(sim: Simulation, *, steps: int, wall_s: float, compile_s: float, setup_s: float, step_s: float,
          out_s: float) -> dict:
    """The run's cost record: wall time and its parts, throughput, peak memory, threads."""
    return {
        "wall_seconds": wall_s,
        "compile_seconds": compile_s,
        "setup_seconds": setup_s,
        "stepping_seconds": step_s,
        "output_seconds": out_s,
        "particle_steps_per_second": sim.n * steps / step_s if step_s > 0 else 0.0,
        "peak_memory_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
        "steps": steps,
        "threads": threads_for(sim.n),
        "threading_layer": _threading_layer(),
    }


def _close(writer, sc: Scenario, out_path: Path, outcome: _Outcome, cost: dict, accuracy: dict) -> None:
    """Measure the analytic reference error on the file written so far (issue #7: an SWMR read of our own file),
    record status, cost, accuracy and diagnostic in its attributes, close it and write the XDMF sidecar."""
    from .io import write_xdmf
    from .references import reference_error_of_file

    accuracy["reference_error"] = reference_error_of_file(sc, out_path)
    writer.set_attrs({"status": outcome.status, "cost": cost, "accuracy": accuracy,
                      "diagnostic": outcome.diagnostic or {}, "error": outcome.error or ""})
    writer.close()
    try:
        write_xdmf(out_path)
    except Exception:  # the sidecar is a convenience; the HDF5 file is the result
        pass
