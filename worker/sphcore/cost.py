"""Particle counts, memory and limits of a scene from its geometry, without building a particle.

``count_particles`` reproduces ``particles.body_points`` (the same lattice axes and the same inside tests,
evaluated in the same floating-point order) one lattice row at a time: a box is a product of axis counts,
a disc, sphere, cylinder or ring a count per row of sorted squared distances.  Memory is O(rows), never
O(particles); a scene whose rough count (shape measure / dx^dim) exceeds ``EXACT_COUNT_CAP`` is not
counted exactly (its count is the measure estimate, flagged ``exact=False``): such a scene is refused by
any limit long before the rounding matters.

The API calls ``scene_estimate(sc)`` (particles, memory, steps, wall time) and ``limit_violations``;
neither allocates per-particle arrays, so a request path can check a 1e9-particle scene in microseconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .schema.scenario import Scenario

#: a rough count above this is not counted exactly (rows would cost more than a second)
EXACT_COUNT_CAP = 50_000_000


@dataclass(frozen=True)
class ParticleCount:
    total: int
    per_body: tuple[int, ...]
    exact: bool  # False: measure estimate (shape measure / dx^dim) for at least one body
    lattice_points: int  # points of the bounding lattices build_particles would generate (memory peak)


# ------------------------------------------------------------------------------------------------
def _axis(lo: float, hi: float, dx: float, anchor: float | None, offset: float) -> np.ndarray:
    """One axis of particles._lattice (the same expression, so the same floats)."""
    if anchor is None:
        n = max(int(round((hi - lo) / dx)), 1)
        return lo + (np.arange(n) + 0.5) * dx
    k0 = int(math.floor((lo - anchor) / dx)) - 1
    k1 = int(math.ceil((hi - anchor) / dx)) + 1
    return anchor + (np.arange(k0, k1) + offset) * dx


def _axes(body, dx: float, dim: int) -> list[np.ndarray]:
    from .particles import _bounds, shape_centre

    lo, hi, anchor = _bounds(body.shape, dim)
    if body.lattice == "nodes":
        anchor = 0.5 * (lo + hi) if anchor is None else shape_centre(body.shape, dim)
        offset = 0.0
    else:
        offset = 0.5
    return [_axis(lo[d], hi[d], dx, None if anchor is None else anchor[d], offset) for d in range(dim)]


def _count_below(a: np.ndarray, b_sorted: np.ndarray, r2: float) -> np.ndarray:
    """Per entry of ``a``: how many b in ``b_sorted`` give fl(a + b) < r2 (fl(a + b) is monotone in b)."""
    if b_sorted.size == 0:
        return np.zeros(a.shape, dtype=np.int64)
    idx = np.searchsorted(b_sorted, r2 - a, side="left").astype(np.int64)
    nb = b_sorted.size
    for _ in range(4):  # rounding of r2 - a moves the threshold by at most an element or two
        up = (idx < nb) & (a + b_sorted[np.minimum(idx, nb - 1)] < r2)
        down = (idx > 0) & (a + b_sorted[np.maximum(idx - 1, 0)] >= r2)
        if not (up.any() or down.any()):
            break
        idx = idx + up - down
    return idx


def _round_count(a_rows: np.ndarray, b: np.ndarray, r2: float) -> int:
    """Points (row, b) with fl(a_row + b) < r2."""
    return int(_count_below(a_rows, np.sort(b), r2).sum())


def _body_count(body, dx: float, dim: int) -> tuple[int, int]:
    """(particles, bounding-lattice points) of one body, as particles.body_points gives them."""
    sh = body.shape
    ax = _axes(body, dx, dim)
    lattice = math.prod(len(a) for a in ax)
    if sh.kind == "box":
        lo, hi = sh.min, sh.max
        return math.prod(int(np.count_nonzero((a >= lo[d]) & (a <= hi[d]))) for d, a in enumerate(ax)), lattice
    c = sh.center
    sq = [(a - c[d]) ** 2 for d, a in enumerate(ax)]
    if sh.kind == "sphere":
        r2 = sh.radius**2
        if dim == 1:
            return int(np.count_nonzero(sq[0] < r2)), lattice
        if dim == 2:
            return _round_count(sq[0], sq[1], r2), lattice
        rows = (sq[0][:, None] + sq[1][None, :]).ravel()  # numpy sums axis=1 left to right: (t0 + t1) + t2
        return _round_count(rows, sq[2], r2), lattice
    if sh.kind == "cylinder":
        a = "xyz".index(sh.axis)
        other = [d for d in range(3) if d != a]
        axial = int(np.count_nonzero(np.abs(ax[a] - c[a]) < 0.5 * sh.length))
        return axial * _round_count(sq[other[0]], sq[other[1]], sh.radius**2), lattice
    # ring: r2 < ro^2 and r2 >= ri^2 in the xy plane, |z - cz| < length / 2 in 3D
    disc = _round_count(sq[0], sq[1], sh.outer_radius**2) - _round_count(sq[0], sq[1], sh.inner_radius**2)
    if dim == 3:
        disc *= int(np.count_nonzero(np.abs(ax[2] - c[2]) < 0.5 * sh.length))
    return disc, lattice


def _measure(shape, dim: int) -> float:
    from .schema.plan import _shape_measure

    return _shape_measure(shape, dim)


def count_particles(sc: Scenario, exact_cap: int = EXACT_COUNT_CAP) -> ParticleCount:
    """Particles each body gets on its lattice, without building them (see the module docstring)."""
    per, exact, lattice = [], True, 0
    for b in sc.bodies:
        dx = b.dx or sc.resolution.dx
        rough = _measure(b.shape, sc.dim) / dx**sc.dim
        if rough > exact_cap:
            per.append(int(round(rough)))
            lattice += int(round(rough * (2.0 ** sc.dim / max(_fill(b.shape, sc.dim), 1e-12))))
            exact = False
            continue
        n, pts = _body_count(b, dx, sc.dim)
        per.append(n)
        lattice += pts
    return ParticleCount(total=int(sum(per)), per_body=tuple(per), exact=exact, lattice_points=int(lattice))


def _fill(shape, dim: int) -> float:
    """Fraction of the bounding box a shape fills, times 2^dim (the box of side 2 per unit radius)."""
    return {"box": 2.0**dim, "sphere": {1: 2.0, 2: math.pi, 3: 4.0 / 3.0 * math.pi}[dim],
            "cylinder": 2.0 * math.pi, "ring": math.pi * (2.0 if dim == 3 else 1.0)}[shape.kind]


# ------------------------------------------------------------------------------------------------
def memory_bytes(sc: Scenario, count: ParticleCount | None = None) -> dict:
    """Peak memory of a run [bytes]: the solver state of the plan plus the particle build (setup), each from
    the array list of runner.setup and particles.build_particles; ``base`` is the interpreter with numpy,
    numba, h5py and a loaded plan module."""
    from .schema.plan import resolve_plan

    count = count or count_particles(sc)
    plan = resolve_plan(sc)
    n, D = count.total, sc.dim
    vec, ten = D, D * D
    # runner.setup: x v rho e h m mat p cs nnb rmin mumax, rates, start values and saved rates
    w = 2 * vec + 10 + 6 * vec + 6  # x v + 10 scalars; dxdt dvdt x0 v0 f_dxdt f_dvdt; 6 scalar rates/starts
    if plan.variable_h:
        w += 3
    if plan.strength:
        w += 6 * ten
    if plan.kernel_gradient_correction:
        w += 2 * ten
    if plan.quadratic_correction:
        w += 2 * D * D * (D + 1) // 2
    if plan.plasticity:
        w += 1
    if plan.artificial_stress:
        w += ten + 1
    if plan.balsara:
        w += 1
    if plan.fracture:
        w += 6 + 2.5 * math.log(max(n, 2)) + 5  # damage state + the padded flaw table (~ N ln N flaws)
    if plan.kinematic:
        w += 1 + 3 * 3 + D
    w += 3  # cell lists (start, order, cell_of)
    state = 8.0 * w * n
    # build_particles: the bounding lattice (D floats + mask), then ~20 columns per particle, 3-wide for kin
    build = count.lattice_points * (8.0 * D + 1.0) + n * 8.0 * (10 + 5 * 3 + D * D + 2 * D)
    base = 180 * 2**20
    return {"state_bytes": int(state), "setup_bytes": int(build), "base_bytes": base,
            "peak_bytes": int(base + state + build)}


def available_memory_bytes() -> int | None:
    """Physical memory available now (Linux /proc/meminfo MemAvailable), or None where unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


# ------------------------------------------------------------------------------------------------
#: the service's default submission limits (backend/sphapi/config.py Limits); used where sphapi is absent
DEFAULT_LIMITS = {
    "max_particles": 200_000,
    "max_steps": 2_000_000,
    "max_sim_time": 100.0,
    "max_output_bytes": 20 * 2**30,
    "max_wall_seconds": 24 * 3600.0,
}


def service_limits() -> dict:
    """The service's limits as configured here (``SPHLAB_LIMITS__*``), or DEFAULT_LIMITS without sphapi."""
    try:
        from sphapi.config import Settings
    except Exception:
        return dict(DEFAULT_LIMITS)
    try:
        lim = Settings().limits
    except Exception:
        return dict(DEFAULT_LIMITS)
    return {k: getattr(lim, k) for k in DEFAULT_LIMITS}


def scene_estimate(sc: Scenario, threads: int | None = None) -> dict:
    """Particles (lattice count), memory, steps, wall time and output size of a scene; builds no particle."""
    from .schema.plan import estimate_cost

    count = count_particles(sc)
    est = estimate_cost(sc, particles=count.total, threads=threads)
    est["particles_exact"] = count.exact
    est["particles_per_body"] = list(count.per_body)
    est["memory"] = memory_bytes(sc, count)
    return est


def limit_violations(sc: Scenario, est: dict, limits: dict | None = None, memory_available: int | None = None) -> list[tuple[str, str]]:
    """(field path, message) per limit the estimate exceeds: the service's rules, plus physical memory."""
    lim = limits if limits is not None else service_limits()
    out = []
    n = est["particles"]
    how = "" if est.get("particles_exact", True) else " (from the shape measures)"
    if n > lim["max_particles"]:
        out.append(("resolution.dx", f"{n:,} particles{how} exceed the limit max_particles = {lim['max_particles']:,}; "
                    "use a coarser resolution.dx (or bodies[i].dx) or smaller bodies"))
    if sc.time.t_end > lim["max_sim_time"]:
        out.append(("time.t_end", f"t_end = {sc.time.t_end:g} s exceeds the limit max_sim_time = {lim['max_sim_time']:g} s"))
    if est["steps"] > lim["max_steps"]:
        out.append(("time.t_end", f"about {est['steps']:,} steps exceed the limit max_steps = {lim['max_steps']:,}; "
                    "shorten time.t_end or lower time.max_steps"))
    if est["output_bytes"] > lim["max_output_bytes"]:
        out.append(("output.snapshot_interval", f"about {est['output_bytes'] / 2**30:.3g} GiB of output exceed the limit "
                    f"max_output_bytes = {lim['max_output_bytes'] / 2**30:.3g} GiB; raise output.snapshot_interval or "
                    "write fewer output.fields"))
    if est["wall_seconds"] > lim["max_wall_seconds"]:
        out.append(("time.t_end", f"about {est['wall_seconds']:.3g} s of wall time exceed the limit "
                    f"max_wall_seconds = {lim['max_wall_seconds']:.0f} s"))
    mem = est.get("memory", {}).get("peak_bytes")
    if mem is not None and memory_available is not None and mem > memory_available:
        out.append(("resolution.dx", f"about {mem / 2**30:.3g} GiB of memory for {n:,} particles exceed the "
                    f"{memory_available / 2**30:.3g} GiB available; use a coarser resolution.dx"))
    return out
