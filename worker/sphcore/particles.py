"""Initial particle sets: bodies filled on cubic lattices (numpy only, no numba).

Lattice points sit at the centres of cubes of side dx aligned with the shape's centre (for spheres,
rings, cylinders) or its lower corner (boxes), so that symmetric shapes give symmetric particle sets.
Each particle carries the mass rho0 dx^dim of its cube.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .schema.scenario import Body, Scenario


class GeometryError(ValueError):
    """A scenario whose geometry cannot be built; ``loc`` is the offending field's path.

    ``problems`` lists every geometry problem found as (loc, message); the first is ``loc`` and the message.
    """

    def __init__(self, loc: tuple, message: str, problems: list[tuple[tuple, str]] | None = None):
        super().__init__(message)
        self.loc = loc
        self.problems = problems or [(loc, message)]


def _lattice(lo, hi, dx, dim, anchor=None, offset=0.5):
    """Cubic lattice points anchor + (k + offset) dx covering [lo, hi] (offset 0.5: cell centres)."""
    axes = []
    for d in range(dim):
        if anchor is None:
            n = max(int(round((hi[d] - lo[d]) / dx)), 1)
            axes.append(lo[d] + (np.arange(n) + 0.5) * dx)
        else:
            k0 = int(math.floor((lo[d] - anchor[d]) / dx)) - 1
            k1 = int(math.ceil((hi[d] - anchor[d]) / dx)) + 1
            axes.append(anchor[d] + (np.arange(k0, k1) + offset) * dx)
    grids = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1)


def _inside(shape, x: np.ndarray, dim: int) -> np.ndarray:
    """Mask of points inside a shape."""
    k = shape.kind
    if k == "box":
        lo = np.asarray(shape.min)
        hi = np.asarray(shape.max)
        return np.all((x >= lo) & (x <= hi), axis=1)
    c = np.asarray(shape.center)
    if k == "sphere":
        return np.sum((x - c) ** 2, axis=1) < shape.radius**2
    if k == "cylinder":
        ax = "xyz".index(shape.axis)
        other = [d for d in range(3) if d != ax]
        r2 = np.sum((x[:, other] - c[other]) ** 2, axis=1)
        return (r2 < shape.radius**2) & (np.abs(x[:, ax] - c[ax]) < 0.5 * shape.length)
    # ring: annulus in the xy plane (and |z - cz| < length/2 in 3D)
    r2 = np.sum((x[:, :2] - c[:2]) ** 2, axis=1)
    m = (r2 < shape.outer_radius**2) & (r2 >= shape.inner_radius**2)
    if dim == 3:
        m &= np.abs(x[:, 2] - c[2]) < 0.5 * shape.length
    return m


def _bounds(shape, dim):
    k = shape.kind
    if k == "box":
        return np.asarray(shape.min, float), np.asarray(shape.max, float), None
    c = np.asarray(shape.center, float)
    if k == "sphere":
        r = shape.radius
        return c - r, c + r, c
    # axial direction anchored at the lower end: round(length/dx) layers for any length
    if k == "cylinder":
        ax = "xyz".index(shape.axis)
        half = np.full(3, shape.radius)
        half[ax] = 0.5 * shape.length
        anchor = c.copy()
        anchor[ax] -= half[ax]
        return c - half, c + half, anchor
    r = shape.outer_radius
    half = np.full(dim, r)
    anchor = c.copy()
    if dim == 3:
        half[2] = 0.5 * shape.length
        anchor[2] -= half[2]
    return c - half, c + half, anchor


def cantilever_mode(x: np.ndarray, length: float) -> np.ndarray:
    """First bending mode of a clamped-free beam, normalised to 1 at x = L (Gray et al. 2001)."""
    kl = 1.87510407
    k = kl / length
    M = math.sin(kl) + math.sinh(kl)
    N = math.cos(kl) + math.cosh(kl)
    Q = 2.0 * (math.cos(kl) * math.sinh(kl) - math.sin(kl) * math.cosh(kl))
    xs = np.clip(x, 0.0, None)
    f = (M * (np.cos(k * xs) - np.cosh(k * xs)) - N * (np.sin(k * xs) - np.sinh(k * xs))) / Q
    return f


def shape_centre(shape, dim) -> np.ndarray:
    lo, hi, _ = _bounds(shape, dim)
    return 0.5 * (lo + hi)


def body_points(body: Body, dx: float, dim: int) -> np.ndarray:
    lo, hi, anchor = _bounds(body.shape, dim)
    if body.lattice == "nodes":  # points on the shape's centre (PySPH's mgrid convention)
        pts = _lattice(lo, hi, dx, dim, 0.5 * (lo + hi) if anchor is None else shape_centre(body.shape, dim), offset=0.0)
    else:
        pts = _lattice(lo, hi, dx, dim, anchor)
    return pts[_inside(body.shape, pts, dim)]


@dataclass
class ParticleSet:
    """Initial per-particle arrays in original order, plus body bookkeeping."""

    x: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    e: np.ndarray
    h: np.ndarray
    m: np.ndarray
    mat: np.ndarray
    dp: np.ndarray
    body: np.ndarray
    S: np.ndarray | None = None
    kin: np.ndarray | None = None
    kin_v: np.ndarray | None = None
    kin_c: np.ndarray | None = None
    kin_w: np.ndarray | None = None
    damage: np.ndarray | None = None
    material_names: list[str] = field(default_factory=list)
    body_measure: list[float] = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.m)


def build_particles(sc: Scenario) -> ParticleSet:
    """Fill every body; reject overlapping bodies, empty bodies and deposits without a particle with a message
    naming the field (a :class:`GeometryError` listing every such problem; deposits are checked once no body is
    empty)."""
    dim = sc.dim
    names = sorted(sc.materials)
    xs, vs, rhos, es, hs, ms, mats, dps, bids, Ss = [], [], [], [], [], [], [], [], [], []
    kins, kvs, kcs, kws, dmgs = [], [], [], [], []
    measures = []
    problems: list[tuple[tuple, str]] = []
    empty = False  # a deposit meant for an empty body finds no particle: not a second problem
    for bi, b in enumerate(sc.bodies):
        mat = sc.materials[b.material]
        dx = b.dx or sc.resolution.dx
        pts = body_points(b, dx, dim)
        if len(pts) == 0:
            problems.append((("bodies", bi, "shape"), f"bodies[{bi}].shape: no particle fits in the body at dx = {dx:g} m"))
            empty = True
            continue
        for bj in range(bi):
            other = sc.bodies[bj]
            inside = _inside(other.shape, pts, dim)
            if inside.any():
                problems.append((
                    ("bodies", bi, "shape"),
                    f"bodies[{bi}].shape: body {b.name!r} overlaps body {other.name!r} ({int(inside.sum())} particles inside it)",
                ))
        n = len(pts)
        rho0 = mat.density
        c = shape_centre(b.shape, dim)
        v0 = np.asarray(b.velocity if b.velocity is not None else [0.0] * dim, float)
        w = np.zeros(3)
        if b.angular_velocity is not None:
            if dim == 2:
                w[2] = b.angular_velocity[0]
            elif dim == 3:
                w[:] = b.angular_velocity
        rel = np.zeros((n, 3))
        rel[:, :dim] = pts - c
        vel = np.tile(v0, (n, 1)) + np.cross(w, rel)[:, :dim]
        if b.velocity_gradient is not None:
            vel += (pts - c) @ np.asarray(b.velocity_gradient, float).T
        if b.velocity_mode is not None:
            vel[:, 1] += cantilever_mode(pts[:, 0] - b.velocity_mode.clamp_x, b.velocity_mode.length) * b.velocity_mode.tip_velocity
        if b.velocity_field is not None:
            vc = np.asarray(b.velocity_field.center, float) if b.velocity_field.center is not None else c
            r = pts - vc
            rn = np.sqrt(np.sum(r * r, axis=1))
            unit = np.divide(r, rn[:, None], out=np.zeros_like(r), where=rn[:, None] > 1e-12 * dx)
            vel += b.velocity_field.speed * unit
        if b.internal_energy is not None:
            e0 = b.internal_energy
        elif b.pressure is not None and mat.eos.kind == "ideal_gas":
            e0 = b.pressure / ((mat.eos.gamma - 1.0) * rho0)
        elif mat.eos.kind == "stiffened_gas":
            p0 = b.pressure or 0.0
            e0 = (p0 + mat.eos.gamma * mat.eos.p_inf) / ((mat.eos.gamma - 1.0) * rho0)
        else:
            e0 = 0.0
        xs.append(pts)
        vs.append(vel)
        rhos.append(np.full(n, rho0))
        es.append(np.full(n, e0))
        hs.append(np.full(n, sc.resolution.h_over_dx * dx))
        ms.append(np.full(n, rho0 * dx**dim))
        mats.append(np.full(n, names.index(b.material), dtype=np.int64))
        dps.append(np.full(n, dx))
        bids.append(np.full(n, bi, dtype=np.int64))
        S = np.zeros((n, dim, dim))
        if b.initial_deviatoric_stress is not None:
            S[:] = np.asarray(b.initial_deviatoric_stress, float)
        Ss.append(S)
        kins.append(np.full(n, b.motion == "kinematic"))
        kvs.append(np.tile(v0, (n, 1)))
        kcs.append(np.tile(c, (n, 1)))
        kws.append(np.tile(w, (n, 1)))
        dmgs.append(np.full(n, b.initial_damage or 0.0))
        measures.append(n * dx**dim)
    if empty:
        raise GeometryError(*problems[0], problems)
    e_all = np.concatenate(es)
    x_all = np.concatenate(xs)
    m_all = np.concatenate(ms)
    for k, dep in enumerate(sc.deposits):
        inside = np.sum((x_all - np.asarray(dep.center, float)) ** 2, axis=1) < dep.radius**2
        if not inside.any():
            problems.append((("deposits", k, "radius"), f"deposits[{k}].radius: no particle lies within {dep.radius:g} m of the centre"))
            continue
        if dep.profile == "kernel":
            q = np.sqrt(np.sum((x_all - np.asarray(dep.center, float)) ** 2, axis=1)) / dep.radius
            w = np.where(q <= 0.5, 1.0 - 6.0 * q**2 + 6.0 * q**3, 2.0 * np.clip(1.0 - q, 0.0, None) ** 3) * inside
        else:
            w = inside.astype(float)
        e_all += dep.energy * w / float(np.sum(m_all * w))
    if problems:
        raise GeometryError(*problems[0], problems)
    ps = ParticleSet(
        x=x_all,
        v=np.concatenate(vs),
        rho=np.concatenate(rhos),
        e=e_all,
        h=np.concatenate(hs),
        m=m_all,
        mat=np.concatenate(mats),
        dp=np.concatenate(dps),
        body=np.concatenate(bids),
        S=np.concatenate(Ss),
        kin=np.concatenate(kins),
        kin_v=np.concatenate(kvs),
        kin_c=np.concatenate(kcs),
        kin_w=np.concatenate(kws),
        damage=np.concatenate(dmgs),
        material_names=names,
        body_measure=measures,
    )
    return ps
