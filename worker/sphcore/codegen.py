"""Generate the hot loop for exactly one physics plan.

The generator writes a Python module ``plan_<key>.py`` with module-level ``@njit(cache=True)``
functions: the right-hand side (one or two gather passes over cell lists), the per-stage
corrections (plasticity, damage cap, walls, kinematic sets), the guards and the time-step loop.
Effects the plan does not switch on are not in the source at all, so they are never compiled,
allocated or run.  Vector and tensor components are unrolled for the plan's dimension.

Generated modules live in the Numba cache directory, are written atomically and never rewritten
(the Numba cache index is stamped with the source's mtime), and carry a hash of the core sources so
that an edited core yields a new module.

Equations (see docs/physics.md for sources):

* continuity      drho_i/dt = m_i sum_j (v_ij . grad_i W_ij + dW_ij/dh_ij dh_ij/dt)   (number density, grad-h)
* momentum        m_i dv_i/dt = sum_j (m_i^2 T_i + m_j^2 T_j + m_i m_j (f_ij^n (R_i + R_j) - Pi_ij I)) . grad_i W_ij
                  + m_i g, with T = sigma / rho^2 and sigma = -P_hat I + (1 - D) S   (Hu & Adams 2006)
* energy          m_i de_i/dt = -sum_j (m_i^2 T_i + 1/2 m_i m_j (f^n (R_i + R_j) - Pi_ij I)) : (v_ij (x) grad_i W_ij)
* velocity grad.  (dv_a/dx_b)_i = -sum_j (m_j/rho_j) v_ij,a grad_b W_ij  [times M_i^-1 if corrected]
* Hooke/Jaumann   dS/dt = 2 mu (eps_dot - tr(eps_dot)/3 I) + W S - S W
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib.util
import math
import os
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

from filelock import FileLock

from .fields import state_arrays
from .kernels import KERNELS
from .neighbours import WIDE_H
from .physics.conservation import continuity, momentum_energy, summation, velocity_gradient
from .physics.conservation.continuity import ipow as _ipow
from .physics.scheme import Ctx
from .schema.plan import Plan

# indices into the runtime parameter vector ``prm`` (values may differ between runs of one plan)
PRM = [
    "alpha",
    "beta",
    "eta2",
    "as_eps",
    "as_n",
    "xsph_eps",
    "g0",
    "g1",
    "g2",
    "courant",
    "force_factor",
    "damage_factor",
    "dt_max",
    "fixed_dt",
    "dt_min",
    "periodic_lo0",
    "periodic_lo1",
    "periodic_lo2",
    "periodic_hi0",
    "periodic_hi1",
    "periodic_hi2",
    "min_nb",
    "max_nb",
    "box_lo0",
    "box_lo1",
    "box_lo2",
    "box_hi0",
    "box_hi1",
    "box_hi2",
]
P = {name: k for k, name in enumerate(PRM)}


def periodic_bounds(prm):
    """(lo[3], hi[3]) of the periodic domain from a parameter vector (hi > lo on the periodic axes only)."""
    return prm[P["periodic_lo0"]:P["periodic_lo0"] + 3], prm[P["periodic_hi0"]:P["periodic_hi0"] + 3]

#: columns of the per-step history table
HISTORY = [
    "time",
    "dt",
    "kinetic_energy",
    "internal_energy",
    "potential_energy",
    "total_energy",
    "momentum_0",
    "momentum_1",
    "momentum_2",
    "angular_momentum_0",
    "angular_momentum_1",
    "angular_momentum_2",
    "max_density_change",
    "min_pair_distance_over_h",
    "min_neighbours",
    "max_neighbours",
    "damaged_fraction",
]
H = {name: k for k, name in enumerate(HISTORY)}

#: history columns of plans with boundaries (walls, kinematic sets), after HISTORY: the work the boundaries did
#: on the particles and the impulse and angular impulse they gave them since t = 0 (runner's accounts)
BOUNDARY_HISTORY = [
    "boundary_work",
    "boundary_impulse_0",
    "boundary_impulse_1",
    "boundary_impulse_2",
    "boundary_angular_impulse_0",
    "boundary_angular_impulse_1",
    "boundary_angular_impulse_2",
]
H.update({name: len(HISTORY) + k for k, name in enumerate(BOUNDARY_HISTORY)})


def has_boundaries(plan: Plan) -> bool:
    """Walls or kinematic sets: work and impulses from outside the particle system."""
    return plan.walls or plan.kinematic


def history_columns(plan: Plan) -> list[str]:
    """Columns of the plan's history table."""
    return HISTORY + (BOUNDARY_HISTORY if has_boundaries(plan) else [])

#: guard trip codes -> quantity names
TRIPS = {
    1: "position",
    2: "velocity",
    3: "density",
    4: "internal_energy",
    5: "deviatoric_stress",
    6: "damage",
    7: "density_nonpositive",
    8: "time_step_collapse",
    9: "neighbour_count_low",
    10: "neighbour_count_high",
    11: "left_domain",
    12: "smoothing_length",
    13: "kernel_wider_than_periodic_domain",
}

GEN_VERSION = "7"

#: LLVM fast-math flags of the pair loop: contraction (FMA), reciprocal, reassociation, no signed zeros,
#: approximate functions -- but not nnan/ninf, so NaN still propagates to the guards
PAIR_FASTMATH = {"contract", "arcp", "reassoc", "nsz", "afn"}
#: fixed chunks of the per-step reductions (guard, record): their results do not depend on the thread count
NCHUNK = 64


@functools.cache
def core_hash() -> str:
    """Hash of the core sources the generated code calls (numba does not track callee edits); once a process,
    so that a module's name and its lock's name always agree."""
    here = Path(__file__).parent
    h = hashlib.sha256(GEN_VERSION.encode())
    names = ["codegen.py", "jit.py", "kernels.py", "neighbours.py", "tensors.py", "corrections.py"]
    names += sorted(str(f.relative_to(here)) for f in (here / "physics").rglob("*.py"))
    for name in names:
        f = here / name
        if f.exists():
            h.update(f.read_bytes())
    return h.hexdigest()[:12]


# ---------------------------------------------------------------------------------------------
class _Src:
    """Indented source accumulator."""

    def __init__(self):
        self.lines: list[str] = []
        self.ind = 0

    def __call__(self, *lines: str):
        for line in lines:
            self.lines.append("    " * self.ind + line if line else "")

    def indent(self, k: int = 1):
        self.ind += k

    def dedent(self, k: int = 1):
        self.ind -= k

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


# the cell grid (sphcore.neighbours.cell_grid), as the pair passes take it
GRID_ARRAYS = ("start", "order", "cell_of", "ncell", "lo", "size")
MATERIAL_ARRAYS = ["mat_eos_kind", "mat_eos", "mat_mu", "mat_strength_kind", "mat_strength", "mat_K", "mat_law", "mat_cg", "mat_dmgS"]


def argument_names(plan: Plan) -> list[str]:
    """Argument order of the generated ``advance`` (after the scalar loop controls)."""
    names = state_arrays(plan) + MATERIAL_ARRAYS + ["prm", "hist"]
    if plan.walls:
        names += ["wall_p", "wall_n"]
    if has_boundaries(plan):
        names += ["bacc"]
    return names


# ---------------------------------------------------------------------------------------------
def generate(plan: Plan) -> str:
    """Source text of the plan's module."""
    D = plan.dim
    C = range(D)
    kern = KERNELS[plan.kernel]
    wname, dwname = kern.funcs(D)
    sigma = kern.sigma[D]
    state = state_arrays(plan)
    ctx = Ctx(plan)
    s = _Src()
    s(
        f"# generated by sphcore.codegen: plan {plan.key}, core {core_hash()} -- do not edit",
        "# plan: " + plan.model_dump_json(),
        "import math",
        "import numpy as np",
        "from numba import njit, prange",
        f"from sphcore.kernels import {wname} as kernel_w, {dwname} as kernel_dwdq",
        "from sphcore.neighbours import cell_grid",
    )
    s("from sphcore.jit import compiled", *ctx.eos.imports(ctx), *ctx.strength.imports(ctx))
    if plan.quadratic_correction:
        s("from sphcore.corrections import gradient_weights, QUAD_MIN_SHEPARD")
    s(*ctx.artificial_stress.imports(ctx), *ctx.fracture.imports(ctx))
    s("", f"D = {D}", f"SUPPORT = {kern.support!r}", "WIDE_H = " + ("math.inf" if math.isinf(wide_ratio(plan)) else repr(wide_ratio(plan))), f"SIGMA = {sigma!r}", "PAIR_FASTMATH = {" + ", ".join(repr(f) for f in sorted(PAIR_FASTMATH)) + "}", f"NCHUNK = {NCHUNK}", "")
    for name, k in P.items():
        s(f"P_{name.upper()} = {k}")
    for name in history_columns(plan):
        s(f"H_{name.upper()} = {H[name]}")
    s("")

    state_args = ", ".join(state)
    mat_args = ", ".join(MATERIAL_ARRAYS)
    wall_args = ", wall_p, wall_n" if plan.walls else ""

    # ---------------- per-particle: EOS, damaged stress, artificial stress, damage rate -------
    s("@njit(parallel=True, cache=True)")
    s(f"def particle_update(t, {state_args}, {mat_args}, prm):")
    s.indent()
    s("n = x.shape[0]", "for i in prange(n):")
    s.indent()
    s("k = mat[i]", "rhoi = rho[i]", "ei = e[i]")
    s(*ctx.eos.particle(ctx))
    s(*ctx.strength.particle(ctx, ctx.fracture.damaged_stress(ctx)))
    if plan.strength:
        s(*ctx.artificial_stress.particle(ctx), *ctx.fracture.particle(ctx))
    s.dedent(2)
    s("")

    # ---------------- gather pass helper ------------------------------------------------------
    def neighbour_loop(body: list[str]):
        """Emit the loops over the 3^D cells around particle i with j in them (periodic along plan.periodic).

        The cells c0 - 1 .. c0 + 1 of one row (fixed c1, c2) are adjacent in the cell-sorted order, so each
        row is one contiguous index range (two where a periodic row wraps), visited in the same order as
        cell by cell: 3^(D-1) range loops instead of 3^D cell loops.
        """
        s("rem = cell_of[i]")
        for a in C:
            s(f"ci{a} = rem % ncell[{a}]", "rem //= ncell[" + str(a) + "]")
        # x extent of the rows relative to the row start: [xa0, xb0) and (periodic wrap only) [xa1, xb1)
        if 0 in plan.periodic:
            s(
                "nc0 = ncell[0]",
                "xa1 = 0",
                "xb1 = 0",
                "if nc0 == 1:",
                "    xa0 = 0",
                "    xb0 = 1",
                "elif ci0 == 0:",
                "    xa0 = nc0 - 1",
                "    xb0 = nc0",
                "    xa1 = 0",
                "    xb1 = 2",
                "elif ci0 == nc0 - 1:",
                "    xa0 = nc0 - 2",
                "    xb0 = nc0",
                "    xa1 = 0",
                "    xb1 = 1",
                "else:",
                "    xa0 = ci0 - 1",
                "    xb0 = ci0 + 2",
            )
        else:
            s("xa0 = ci0 - 1 if ci0 > 0 else 0", "xb0 = ci0 + 2 if ci0 + 2 <= ncell[0] else ncell[0]")
        depth = 0
        for a in reversed(range(1, D)):
            s(f"for o{a} in range(-1, 2):")
            s.indent()
            depth += 1
            s(f"c{a} = ci{a} + o{a}")
            if a in plan.periodic:  # one cell: every particle along this axis is in it, visit it once
                s(f"if ncell[{a}] == 1 and o{a} != 0:", "    continue", f"c{a} = c{a} % ncell[{a}]")
            else:
                s(f"if c{a} < 0 or c{a} >= ncell[{a}]:", "    continue")
        row = {1: "0", 2: "ncell[0] * c1", 3: "ncell[0] * (c1 + ncell[1] * c2)"}[D]
        s(f"row = {row}")
        if 0 in plan.periodic:
            s("for sg in range(2):")
            s.indent()
            depth += 1
            s("ka = start[row + xa0] if sg == 0 else start[row + xa1]", "kb = start[row + xb0] if sg == 0 else start[row + xb1]")
            s("for kk in range(ka, kb):")
        else:
            s("for kk in range(start[row + xa0], start[row + xb0]):")
        s.indent()
        s("j = order[kk]", "if j == i:", "    continue")
        for a in C:
            s(f"dx{a} = xi{a} - x[j, {a}]")
        for a in plan.periodic:  # minimum image
            s(f"if dx{a} > 0.5 * plen{a}:", f"    dx{a} -= plen{a}", f"elif dx{a} < -0.5 * plen{a}:", f"    dx{a} += plen{a}")
        s("r2 = " + " + ".join(f"dx{a} * dx{a}" for a in C))
        s(*_pair_h(plan), "if r2 >= SUPPORT * SUPPORT * hij * hij:", "    continue")
        for line in body:
            s(line)
        s.dedent(depth + 1)

    grid_args = ", ".join(GRID_ARRAYS)

    # ---------------- optional first pass: summation density, Balsara switch -------------------
    first_pass = has_first_pass(plan)
    if first_pass:
        s("@njit(parallel=True, cache=True)")
        s(f"def first_pass({state_args}, {mat_args}, prm, {grid_args}):")
        s.indent()
        s("n = x.shape[0]", *_periodic_lengths(plan), "for i in prange(n):")
        s.indent()
        for a in C:
            s(f"xi{a} = x[i, {a}]", f"vi{a} = v[i, {a}]")
        s("hi = h[i]")
        s("ihi = 1.0 / hi")
        s(*summation.first_pass_particle(ctx), *ctx.viscosity.first_pass_particle(ctx))
        body = ["r = math.sqrt(r2)"] + _inverse_h(plan, D + 1) + ["q = r * ihij"]
        neighbour_loop(body + summation.first_pass_pair(ctx) + ctx.viscosity.first_pass_pair(ctx))
        s(*summation.first_pass_end(ctx), *ctx.viscosity.first_pass_end(ctx))
        s.dedent(2)
        s("")

    # ---------------- kernel-gradient correction matrices ------------------------------------
    if plan.kernel_gradient_correction:
        s("@njit(parallel=True, cache=True)")
        s(f"def correction_pass({state_args}, {mat_args}, prm, {grid_args}):")
        s.indent()
        s("n = x.shape[0]", *_periodic_lengths(plan))
        if plan.quadratic_correction:
            # fixed chunks, so that the moment matrix and the solver's work arrays are allocated once a chunk
            nm = D + len(QUAD[D])
            s("for ck in prange(NCHUNK):")
            s.indent()
            s(f"mq = np.empty(({nm}, {nm}))", f"qwork = np.empty(({nm}, {nm + D}))", f"qrows = np.empty(({D}, {nm}))")
            s("for i in range(ck * n // NCHUNK, (ck + 1) * n // NCHUNK):")
        else:
            s("for i in prange(n):")
        s.indent()
        for a in C:
            s(f"xi{a} = x[i, {a}]")
        s("hi = h[i]", "ihi = 1.0 / hi")
        if plan.quadratic_correction:
            _emit_quadratic_correction(s, plan, neighbour_loop)
        else:
            for a in C:
                for b in C:
                    s(f"mc{a}{b} = 0.0")
            body = ["r = math.sqrt(r2)"] + _inverse_h(plan, D + 1)
            body += [f"fac = SIGMA * kernel_dwdq(r * ihij) * ih{D + 1} / r if r > 1e-12 * hij else 0.0", "vj_ = m[j] / rho[j]"]
            for a in C:
                for b in C:
                    body += [f"mc{a}{b} -= vj_ * dx{a} * fac * dx{b}"]
            neighbour_loop(body)
            # identity where M is singular (isolated particles)
            for a in C:
                for b in C:
                    s(f"l{a}{b} = {1.0 if a == b else 0.0}")
            _emit_corrected_gradient(s, D)
            for a in C:
                for b in C:
                    s(f"kgc[i, {a}, {b}] = l{a}{b}")
            for a in C:
                for b in C:
                    s(f"tc[i, {a}, {b}] = " + " + ".join(f"tau[i, {a}, {c}] * l{c}{b}" for c in C))
        s.dedent(3 if plan.quadratic_correction else 2)
        s("")

    if symmetric_pairs(plan):
        _emit_symmetric_pair_pass(s, ctx.pair_pass(symmetric=True), state_args, mat_args, grid_args)
    else:
        # ---------------- main pass: continuity, momentum, energy, velocity gradient, XSPH ---------
        s("@njit(parallel=True, cache=True, fastmath=PAIR_FASTMATH)")
        s(f"def pair_pass(t, {state_args}, {mat_args}, prm, {grid_args}):")
        s.indent()
        s("n = x.shape[0]", *_periodic_lengths(plan))
        gather = ctx.pair_pass(symmetric=False)
        _emit_pair_parameters(s, gather)
        s("for i in prange(n):")
        s.indent()
        for a in C:
            s(f"xi{a} = x[i, {a}]", f"vi{a} = v[i, {a}]")
        s("hi = h[i]", "ihi = 1.0 / hi", "rhoi = rho[i]", "ci = cs[i]", "mi = m[i]")
        # per-particle stress T_i of the momentum and energy sums: tau = V^2 sigma, or tau M^-1 (KGC)
        tname = "tc" if plan.kernel_gradient_correction else "tau"
        _emit_particle_sums(s, gather, tname)
        if plan.needs_velocity_gradient:
            for a in C:
                for b in C:
                    s(f"l{a}{b} = 0.0")
        if plan.quadratic_correction:
            for a in C:
                for m_ in range(len(QUAD[D])):
                    s(f"tqi{a}{m_} = tq[i, {a}, {m_}]", f"lq{a}{m_} = 0.0")
        if plan.velocity_gradient_correction and not plan.kernel_gradient_correction:
            for a in C:
                for b in C:
                    s(f"mc{a}{b} = 0.0")
        s(*gather.xsph.pair_particle(gather))

        body = ["count += 1", "r = math.sqrt(r2)"] + _inverse_h(plan, D + 1) + ["q = r * ihij", "qmin = min(qmin, q)"]
        body += _kernel_gradient(plan)
        body += [f"gw{a} = fac * dx{a}" for a in C]
        body += [f"vij{a} = vi{a} - v[j, {a}]" for a in C]
        body += ["vgw = " + " + ".join(f"vij{a} * gw{a}" for a in C)]
        body += ["mj = m[j]", "rhoj = rho[j]", "vj_ = mj / rhoj", "mij = mi * mj"]
        if plan.xsph:
            body += ["irhob = 2.0 / (rhoi + rhoj)"]  # 1 / mean density, shared by AV and XSPH
        if plan.artificial_stress or plan.xsph or plan.quadratic_correction or plan.variable_h:
            body += ["wq = kernel_w(q)"]  # W(q) once per pair: artificial stress, XSPH, quadratic weights, grad-h
        if not plan.quadratic_correction:  # second order: the density rate is the trace of the corrected gradient
            body += continuity.pair(gather)
        if plan.quadratic_correction:
            # W_ij d_a d_b: the quadratic test functions of the correction (d = x_i - x_j; even, so the sign is moot)
            body += [f"wd{m_} = SIGMA * wq * ih{D} * dx{a} * dx{b}" for m_, (a, b) in enumerate(QUAD[D])]
        body += gather.viscosity.pair(gather)
        body += momentum_energy.pair(gather, tname)
        if plan.strength:
            if plan.quadratic_correction:
                # the pair's quadratic weight terms: m_i a_i = sum V_i V_j (sigma_i G_ij - sigma_j G_ji) (physics.md 4)
                nq = len(QUAD[D])
                for a in C:
                    body += [f"acc{a} += mij * (" + " + ".join(f"(tqi{a}{m_} - tq[j, {a}, {m_}]) * wd{m_}" for m_ in range(nq)) + ")"]
                body += ["de -= mij * (" + " + ".join(f"tqi{a}{m_} * vij{a} * wd{m_}" for a in C for m_ in range(nq)) + ")"]
        if plan.needs_velocity_gradient:
            body += velocity_gradient.pair(gather)
        if plan.quadratic_correction:
            for a in C:
                for m_ in range(len(QUAD[D])):
                    body += [f"lq{a}{m_} -= vj_ * vij{a} * wd{m_}"]
        if plan.velocity_gradient_correction and not plan.kernel_gradient_correction:
            for a in C:
                for b in C:
                    body += [f"mc{a}{b} -= vj_ * dx{a} * gw{b}"]
        body += gather.xsph.pair(gather)
        neighbour_loop(body)

        # epilogue for particle i
        g = [f"prm[P_G{a}]" for a in C] if plan.gravity else ["0.0"] * D
        s("imi = 1.0 / mi")
        for a in C:
            s(f"dvdt[i, {a}] = acc{a} * imi" + (f" + {g[a]}" if plan.gravity else ""))
            s(f"dxdt[i, {a}] = " + gather.xsph.position_rate(gather, f"vi{a}", a))
        if not plan.quadratic_correction:
            s(*continuity.density_rate(gather, dhdt_out="omg"))
        s("dedt[i] = de * imi", "nnb[i] = count", "rmin[i] = qmin", "mumax[i] = mu_max")
        if plan.needs_velocity_gradient and plan.strength:
            if plan.kernel_gradient_correction:
                # L <- l M^-1; the second-order weights add the quadratic sums, L_ab = sum_c l_ac kgc_bc +
                # sum_m lq_am kgq_bm (their kgc is not symmetric: its transpose is applied)
                nq = len(QUAD[D]) if plan.quadratic_correction else 0
                for a in C:
                    for b in C:
                        terms = [f"l{a}{c} * kgc[i, {b}, {c}]" if nq else f"l{a}{c} * kgc[i, {c}, {b}]" for c in C]
                        terms += [f"lq{a}{m_} * kgq[i, {b}, {m_}]" for m_ in range(nq)]
                        s(f"a{a}{b} = " + " + ".join(terms))
                for a in C:
                    for b in C:
                        s(f"l{a}{b} = a{a}{b}")
            elif plan.velocity_gradient_correction:
                _emit_corrected_gradient(s, D)
            for a in C:
                for b in C:
                    s(f"gradv[i, {a}, {b}] = l{a}{b}")
            if plan.quadratic_correction:
                # drho/dt = -rho tr(L) with the same weights: the linearised operator is then B^T C B, symmetric
                # (with the plain continuity sum the quadratic weights have growing modes, docs/physics.md 4)
                s("drho = -(" + " + ".join(f"l{a}{a}" for a in C) + ")")
                s("drhodt[i] = rhoi * drho")
                if plan.variable_h:
                    s(f"dhdt[i] = -hi * drho / {D}.0")  # dh/dt = (h/D) div v (Benz 1990)
        for b in ctx.boundaries:
            s(*b.hold(gather))
        s.dedent()
        if plan.variable_h and not plan.quadratic_correction:
            s("for i in prange(n):", "    dhdt[i] = omg[i]")
        s.dedent()
        s("")

    # ---------------- stress rate (Hooke + Jaumann) ------------------------------------------
    if plan.strength:
        s("@njit(parallel=True, cache=True)")
        s(f"def stress_rate({state_args}, {mat_args}):")
        s.indent()
        s("n = x.shape[0]", "for i in prange(n):")
        s.indent()
        s(*ctx.strength.stress_rate(ctx))
        s.dedent(2)
        s("")

    # ---------------- right-hand side -------------------------------------------------------
    s("@njit(cache=True)")
    s(f"def rhs(t, {state_args}, {mat_args}, prm):")
    s.indent()
    s(f"{', '.join(GRID_ARRAYS)} = cell_grid(x, h, WIDE_H, SUPPORT, prm[P_PERIODIC_LO0:P_PERIODIC_LO0 + 3], "
      "prm[P_PERIODIC_HI0:P_PERIODIC_HI0 + 3])")
    if first_pass and plan.density == "summation":
        s(f"first_pass({state_args}, {mat_args}, prm, {grid_args})")
    s(f"particle_update(t, {state_args}, {mat_args}, prm)")
    if first_pass and plan.density != "summation":
        s(f"first_pass({state_args}, {mat_args}, prm, {grid_args})")
    if plan.kernel_gradient_correction:
        s(f"correction_pass({state_args}, {mat_args}, prm, {grid_args})")
    s(f"pair_pass(t, {state_args}, {mat_args}, prm, {grid_args})")
    if plan.strength:
        s(f"stress_rate({state_args}, {mat_args})")
    if plan.density == "summation":
        s("drhodt[:] = 0.0")
    s.dedent()
    s("")

    # ---------------- time step -------------------------------------------------------------
    # each slot's vote for particle i (physics.md §8): Courant on the signal speed (the strength slot's wave
    # speed, the viscosity's share), the force and density-change criteria, the damage growth
    s("@njit(cache=True)")
    s(f"def particle_time_step(i, {state_args}, {mat_args}, prm):")
    s.indent()
    s("dti = 1e300", "hi = h[i]", "c2 = cs[i] * cs[i]")
    s(*ctx.strength.time_step(ctx, ctx.fracture.shear_modulus_factor(ctx)))
    s("cl = math.sqrt(c2)", *ctx.viscosity.signal(ctx), "if sig > 0.0:", "    dti = prm[P_COURANT] * hi / sig")
    s(*momentum_energy.time_step(ctx), *continuity.time_step(ctx), *ctx.fracture.time_step(ctx))
    s("return dti")
    s.dedent()
    s("")
    s("@njit(parallel=True, cache=True)")
    s(f"def time_step({state_args}, {mat_args}, prm):")
    s.indent()
    s("if prm[P_FIXED_DT] > 0.0:", "    return prm[P_FIXED_DT]")
    s("dt = 1e300", "for i in prange(x.shape[0]):  # a min reduction: the same dt for any thread count")
    s(f"    dt = min(dt, particle_time_step(i, {state_args}, {mat_args}, prm))")
    s("if prm[P_DT_MAX] > 0.0:", "    dt = min(dt, prm[P_DT_MAX])")
    s("return dt")
    s.dedent()
    s("")
    s("@njit(parallel=True, cache=True)")
    s(f"def time_step_votes(out, {state_args}, {mat_args}, prm):")
    s("    \"\"\"Each particle's time step (without dt_max and fixed_dt): the diagnostic's limiting particle.\"\"\"")
    s("    for i in prange(x.shape[0]):")
    s(f"        out[i] = particle_time_step(i, {state_args}, {mat_args}, prm)")
    s("")

    # ---------------- stage update and corrections --------------------------------------------
    # y = y0 + c0 f_a + c1 f_b over every evolved array
    evolved = [("x", "x0", "dxdt", "f_dxdt"), ("v", "v0", "dvdt", "f_dvdt"), ("e", "e0", "dedt", "f_dedt")]
    if plan.density == "continuity":
        evolved.append(("rho", "rho0", "drhodt", "f_drhodt"))
    if plan.variable_h:
        evolved.append(("h", "h0", "dhdt", "f_dhdt"))
    if plan.strength:
        evolved.append(("S", "S0", "dSdt", "f_dSdt"))
    if plan.fracture:
        evolved.append(("dmg", "dmg0", "ddmgdt", "f_ddmgdt"))
    ranks = {"x": 1, "v": 1, "S": 2}

    def components(y):
        return {0: ["i"], 1: [f"i, {a}" for a in C], 2: [f"i, {a}, {b}" for a in C for b in C]}[ranks.get(y, 0)]

    with _particle_loop(s, f"save_start({state_args}, c_start)",
                        "# y0 = y, f0 = f and the first stage y = y0 + c_start f0, in one pass over the state"):
        for y, y0, f, f0 in evolved:
            for k in components(y):
                s(f"{y0}[{k}] = {y}[{k}]", f"{f0}[{k}] = {f}[{k}]", f"{y}[{k}] += c_start * {f}[{k}]")
    with _particle_loop(s, f"stage({state_args}, c_start, c_new)", "# y = y0 + c_start * f(y0) + c_new * f(current), one "
                        "loop (an array expression would allocate y-sized temporaries)"):
        for y, y0, f, f0 in evolved:
            for k in components(y):
                s(f"{y}[{k}] = {y0}[{k}] + c_start * {f0}[{k}] + c_new * {f}[{k}]")

    if plan.integrator == "leapfrog":
        _emit_leapfrog_stages(s, state_args, evolved, components)

    s("@njit(parallel=True, cache=True)")
    s(f"def correct(t, final, {state_args}, {mat_args}, prm{wall_args}):")
    s.indent()
    s("n = x.shape[0]", "for i in prange(n):")
    s.indent()
    s("k = mat[i]")
    s(*ctx.strength.correct(ctx, ctx.fracture.damage(ctx)), *ctx.fracture.correct(ctx))
    for b in ctx.boundaries:
        s(*b.correct(ctx))
    s("pass")
    s.dedent(2)
    s("")

    # ---------------- guards -----------------------------------------------------------------
    # fixed chunks, the first tripped particle of the first tripped chunk: the particle a serial scan would
    # name, for any thread count
    checks = []
    for a in C:
        checks += [(f"not math.isfinite(x[i, {a}])", 1), (f"not math.isfinite(v[i, {a}])", 2)]
    checks += [("not math.isfinite(rho[i])", 3), ("not math.isfinite(e[i])", 4)]
    checks += ctx.strength.guards(ctx) + ctx.fracture.guards(ctx)
    checks += [("rho[i] <= 0.0", 7), ("not (h[i] > 0.0 and math.isfinite(h[i]))", 12),
               ("nnb[i] < prm[P_MIN_NB]", 9), ("nnb[i] > prm[P_MAX_NB]", 10)]
    checks += [(f"x[i, {a}] < prm[P_BOX_LO{a}] or x[i, {a}] > prm[P_BOX_HI{a}]", 11) for a in C]
    for b in ctx.boundaries:
        checks += b.guards(ctx)
    s("@njit(parallel=True, cache=True)")
    s(f"def guard({state_args}, prm):")
    s.indent()
    s("n = x.shape[0]", "codes = np.zeros(NCHUNK, np.int64)", "first = np.full(NCHUNK, -1, np.int64)")
    s("for c in prange(NCHUNK):")
    s.indent()
    s("for i in range(c * n // NCHUNK, (c + 1) * n // NCHUNK):")
    s.indent()
    s("code = 0")
    for k, (cond, code) in enumerate(checks):
        s(f"{'if' if k == 0 else 'elif'} {cond}:", f"    code = {code}")
    s("if code != 0:", "    codes[c] = code", "    first[c] = i", "    break")
    s.dedent(2)
    s("for c in range(NCHUNK):", "    if codes[c] != 0:", "        return codes[c], first[c]")
    s("return 0, -1")
    s.dedent()
    s("")

    # a non-finite position after the first stage would reach the cell build of the second right-hand
    # side (NaN/inf cell indices crash the process): stop the step there with trip code 1
    s("@njit(cache=True)")
    s("def positions_finite(x):")
    s.indent()
    s("for i in range(x.shape[0]):")
    for a in C:
        s(f"    if not math.isfinite(x[i, {a}]):", "        return 1, i")
    s("return 0, -1")
    s.dedent()
    s("")

    # ---------------- diagnostics row --------------------------------------------------------
    # sums over fixed chunks, added in chunk order: the same row for any thread count
    sums = ["ke", "ie", "pe", "p0", "p1", "p2", "l0", "l1", "l2", "mtot", "dsum"]
    s("@njit(parallel=True, cache=True)")
    s(f"def record(row, t, dt, {state_args}, prm):")
    s.indent()
    s("n = x.shape[0]", f"part = np.zeros((NCHUNK, {len(sums)}))", "part_drmax = np.zeros(NCHUNK)",
      "part_qmin = np.full(NCHUNK, 1e300)", "part_nbmin = np.full(NCHUNK, 1 << 60, np.int64)",
      "part_nbmax = np.zeros(NCHUNK, np.int64)")
    s("for c in prange(NCHUNK):")
    s.indent()
    s(*[f"{v} = 0.0" for v in sums], "drmax = 0.0", "qmin = 1e300", "nbmin = 1 << 60", "nbmax = 0")
    s("for i in range(c * n // NCHUNK, (c + 1) * n // NCHUNK):")
    s.indent()
    s("mi = m[i]")
    xs = [f"x[i, {a}]" for a in C] + ["0.0"] * (3 - D)
    vs = [f"v[i, {a}]" for a in C] + ["0.0"] * (3 - D)
    s("v2 = " + " + ".join(f"v[i, {a}] * v[i, {a}]" for a in C))
    s("ke += 0.5 * mi * v2", "ie += mi * e[i]", "mtot += mi")
    if plan.gravity:
        s("pe -= mi * (" + " + ".join(f"prm[P_G{a}] * x[i, {a}]" for a in C) + ")")
    s(f"p0 += mi * {vs[0]}", f"p1 += mi * {vs[1]}", f"p2 += mi * {vs[2]}")
    s(
        f"l0 += mi * ({xs[1]} * {vs[2]} - {xs[2]} * {vs[1]})",
        f"l1 += mi * ({xs[2]} * {vs[0]} - {xs[0]} * {vs[2]})",
        f"l2 += mi * ({xs[0]} * {vs[1]} - {xs[1]} * {vs[0]})",
    )
    s("drmax = max(drmax, abs(drhodt[i]) * dt / rho[i])", "qmin = min(qmin, rmin[i])",
      "nbmin = min(nbmin, nnb[i])", "nbmax = max(nbmax, nnb[i])")
    if plan.fracture:
        s(f"dsum += mi * min(dmg[i] ** {D}, 1.0)")
    s.dedent()
    s(*[f"part[c, {k}] = {v}" for k, v in enumerate(sums)], "part_drmax[c] = drmax", "part_qmin[c] = qmin",
      "part_nbmin[c] = nbmin", "part_nbmax[c] = nbmax")
    s.dedent()
    s(*[f"{v} = 0.0" for v in sums], "drmax = 0.0", "qmin = 1e300", "nbmin = 1 << 60", "nbmax = 0")
    s("for c in range(NCHUNK):")
    s.indent()
    s(*[f"{v} += part[c, {k}]" for k, v in enumerate(sums)], "drmax = max(drmax, part_drmax[c])",
      "qmin = min(qmin, part_qmin[c])", "nbmin = min(nbmin, part_nbmin[c])", "nbmax = max(nbmax, part_nbmax[c])")
    s.dedent()
    s(
        "row[H_TIME] = t",
        "row[H_DT] = dt",
        "row[H_KINETIC_ENERGY] = ke",
        "row[H_INTERNAL_ENERGY] = ie",
        "row[H_POTENTIAL_ENERGY] = pe",
        "row[H_TOTAL_ENERGY] = ke + ie + pe",
        "row[H_MOMENTUM_0] = p0",
        "row[H_MOMENTUM_1] = p1",
        "row[H_MOMENTUM_2] = p2",
        "row[H_ANGULAR_MOMENTUM_0] = l0",
        "row[H_ANGULAR_MOMENTUM_1] = l1",
        "row[H_ANGULAR_MOMENTUM_2] = l2",
        "row[H_MAX_DENSITY_CHANGE] = drmax",
        "row[H_MIN_PAIR_DISTANCE_OVER_H] = qmin",
        "row[H_MIN_NEIGHBOURS] = nbmin",
        "row[H_MAX_NEIGHBOURS] = nbmax",
        "row[H_DAMAGED_FRACTION] = dsum / mtot",
    )
    s.dedent()
    s("")

    if has_boundaries(plan):
        _emit_boundary_sums(s, plan)

    # ---------------- the step loop ----------------------------------------------------------
    s("@njit(cache=True)")
    s(f"def advance(max_steps, t, t_stop, {', '.join(argument_names(plan))}):")
    s.indent()
    s('"""Advance until t_stop or max_steps; returns (steps, t, trip code, particle)."""')
    s("steps = 0", "code = 0", "bad = -1")
    s("while steps < max_steps and t < t_stop * (1.0 - 1e-14) and t_stop - t > 1e-300:")
    s.indent()
    if plan.integrator != "leapfrog":
        s(f"rhs(t, {state_args}, {mat_args}, prm)")
    # leapfrog: the rates are those of the current state (the previous step ends with them, Simulation.advance
    # evaluates them on a fresh or restored state)
    s(f"dt = time_step({state_args}, {mat_args}, prm)")
    s("if dt < prm[P_DT_MIN] or not math.isfinite(dt):", "    code = 8", "    break")
    s("if t + dt > t_stop:", "    dt = t_stop - t", "elif t + 1.5 * dt > t_stop:", "    dt = 0.5 * (t_stop - t)")
    # kinematic sets: the boundaries' power and force, integrated with the weights the integrator gives the
    # velocity rates of each right-hand side (start of the step, then each substage)
    weights = {"predictor_corrector": (0.5, (0.5,)), "rk2_midpoint": (0.0, (1.0,)), "leapfrog": (0.5, (0.0, 0.5))}
    w_start, w_sub = weights[plan.integrator]
    sub_index = iter(w_sub)

    def boundary_rates(weight: float):
        if plan.kinematic and weight:
            s("brate = boundary_rates(x, v, m, kin, kacc)", "for k in range(7):", f"    bacc[k] += {weight!r} * dt * brate[k]")

    boundary_rates(w_start)

    def substage(update: str, t_at: str, final: bool):
        """A state update, its corrections at t_at, the position check and the right-hand side there."""
        s(update, f"correct({t_at}, {final}, {state_args}, {mat_args}, prm{wall_args})")
        s("code, bad = positions_finite(x)", "if code != 0:", "    break")
        s(f"rhs({t_at}, {state_args}, {mat_args}, prm)")
        boundary_rates(next(sub_index))

    def last_correct():
        """The correction that the step's state keeps; with boundaries, the change of kinetic energy, momentum and
        angular momentum it makes (walls' impulses, prescribed velocities) enters the boundary accounts."""
        if has_boundaries(plan):
            s("before = momenta(x, v, m)")
        s(f"correct(t, {plan.integrator != 'leapfrog'}, {state_args}, {mat_args}, prm{wall_args})")
        if has_boundaries(plan):
            s("after = momenta(x, v, m)", "for k in range(7):", "    bacc[k] += after[k] - before[k]")

    if plan.integrator == "leapfrog":
        # kick-drift-kick with the state variables (rho, e, S, h, D) drifted by their rates at the half step
        substage(f"leapfrog_open({state_args}, dt)", "t + 0.5 * dt", False)
        substage(f"leapfrog_drift({state_args}, dt)", "t + dt", True)
        s(f"leapfrog_kick({state_args}, dt)")
        s("t += dt")
        last_correct()
    elif plan.integrator == "predictor_corrector":
        # Heun: y* = y0 + dt f(y0); y1 = y0 + dt/2 (f(y0) + f(y*))
        substage(f"save_start({state_args}, dt)", "t + dt", False)
        s(f"stage({state_args}, 0.5 * dt, 0.5 * dt)")
    else:
        # RK2 midpoint: y1/2 = y0 + dt/2 f(y0); y1 = y0 + dt f(y1/2)
        substage(f"save_start({state_args}, 0.5 * dt)", "t + 0.5 * dt", False)
        s(f"stage({state_args}, 0.0, dt)")
    if plan.integrator != "leapfrog":
        s("t += dt")
        last_correct()
    s(f"record(hist[steps], t, dt, {state_args}, prm)")
    if has_boundaries(plan):
        s("for k in range(7):", "    hist[steps, H_BOUNDARY_WORK + k] = bacc[k]")
    s("steps += 1")
    s(f"code, bad = guard({state_args}, prm)")
    s("if code != 0:", "    break")
    s.dedent()
    s("return steps, t, code, bad")
    s.dedent()
    s("")

    s("@njit(cache=True)")
    s(f"def evaluate(t, {state_args}, {mat_args}, prm):")
    s("    \"\"\"One right-hand-side evaluation (initial diagnostics and tests).\"\"\"")
    s(f"    rhs(t, {state_args}, {mat_args}, prm)")
    s(f"    return time_step({state_args}, {mat_args}, prm)")
    return with_used_parameters(s.text(), keep=("advance", "evaluate"))


def with_used_parameters(src: str, keep: tuple[str, ...]) -> str:
    """The module with each function's unused parameters dropped, with the matching positional arguments at its calls
    in the module, to a fixed point (a function that only passed an array on loses it too), and ``PARAMETERS``, each
    function's parameter names, appended. The skeletons are written over the whole state; a kernel that is handed
    only what it reads or writes types faster (Numba spends about 0.3 s a function on 50 unused arrays, 15-25 % of
    a plan's compile) and shows what it touches. ``keep``: the entry points, whose order ``argument_names`` fixes."""
    while True:
        tree = ast.parse(src)
        funcs = [f for f in tree.body if isinstance(f, ast.FunctionDef)]
        drop = {}
        for f in funcs:
            used = {n.id for n in ast.walk(f) if isinstance(n, ast.Name)}
            gone = {k for k, a in enumerate(f.args.args) if a.arg not in used}
            if gone and f.name not in keep:
                drop[f.name] = gone
        if not drop:
            break
        starts = [0]
        for line in src.splitlines(keepends=True):
            starts.append(starts[-1] + len(line))
        begin = lambda node: starts[node.lineno - 1] + node.col_offset  # noqa: E731
        end = lambda node: starts[node.end_lineno - 1] + node.end_col_offset  # noqa: E731
        edits = []
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and node.name in drop:
                gone, args, names = drop[node.name], node.args.args, [a.arg for a in node.args.args]
            elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in drop:
                assert not node.keywords and not any(isinstance(a, ast.Starred) for a in node.args), ast.unparse(node)
                gone, args, names = drop[node.func.id], node.args, [src[begin(a):end(a)] for a in node.args]
            else:
                continue
            edits.append((begin(args[0]), end(args[-1]), ", ".join(n for k, n in enumerate(names) if k not in gone)))
        for a, b, text in sorted(edits, reverse=True):
            src = src[:a] + text + src[b:]
    table = "".join(f"    {f.name!r}: {tuple(a.arg for a in f.args.args)!r},\n" for f in funcs)
    return src + "\n# each function's parameters, for callers outside the module (Simulation.call)\nPARAMETERS = {\n" + table + "}\n"


def _emit_leapfrog_stages(s: _Src, state_args: str, evolved: list, components) -> None:
    """The three updates of the kick-drift-kick leapfrog (velocity Verlet; Verlet 1967, Swope et al. 1982).

    The velocity is the only kicked variable. Positions and every rate-form state variable q (rho, e, S, h, D)
    are drifted over the whole step by their rates at the half step, evaluated with the half-step velocity and
    q predicted to the half step, so that for linear elasticity (S' = K v, v' = D S) the scheme is
    Stoermer-Verlet in (S, v): no amplitude growth for omega dt < 2, where Heun's method grows by
    (1 + (omega dt)^4 / 4)^(1/2) per step. The predicted q only enters rates that depend on q (the pdV and
    shear heating, the Jaumann terms, damage growth); without it the heating would pair S(t) with v(t + dt/2)
    and drain energy at O(dt) per step.
    """
    drifted = [e for e in evolved if e[0] not in ("x", "v")]
    with _particle_loop(s, f"leapfrog_open({state_args}, dt)",
                        "# y0 = y for every evolved array, a0 = a; half kick v = v0 + dt/2 a0, half drift x = x0 + dt/2 v and",
                        "# q = q0 + dt/2 dq/dt for the drifted state q: the half step's rates see it time-centred"):
        for y, y0, f, f0 in evolved:
            for k in components(y):
                s(f"{y0}[{k}] = {y}[{k}]")
        for y, y0, f, f0 in drifted:
            for k in components(y):
                s(f"{y}[{k}] += 0.5 * dt * {f}[{k}]")
        for k in components("v"):
            s(f"f_dvdt[{k}] = dvdt[{k}]", f"v[{k}] = v0[{k}] + 0.5 * dt * dvdt[{k}]", f"x[{k}] = x0[{k}] + 0.5 * dt * v[{k}]")
    with _particle_loop(s, f"leapfrog_drift({state_args}, dt)",
                        "# full drift with the half-step rates (dx/dt includes XSPH); v = v0 + dt a0 predicts v(t + dt) for the",
                        "# viscosity of the closing right-hand side"):
        for k in components("x"):
            s(f"x[{k}] = x0[{k}] + dt * dxdt[{k}]", f"v[{k}] = v0[{k}] + dt * f_dvdt[{k}]")
        for y, y0, f, f0 in drifted:
            for k in components(y):
                s(f"{y}[{k}] = {y0}[{k}] + dt * {f}[{k}]")
    with _particle_loop(s, f"leapfrog_kick({state_args}, dt)", "# v = v0 + dt/2 (a0 + a1), a1 from the drifted state"):
        for k in components("v"):
            s(f"v[{k}] = v0[{k}] + 0.5 * dt * (f_dvdt[{k}] + dvdt[{k}])")


@contextmanager
def _particle_loop(s: _Src, signature: str, *comments: str):
    """An @njit(parallel) function over the particles: decorator, ``def signature:``, comments and the prange
    loop header; the body the caller emits inside the ``with`` is the loop's."""
    s("@njit(parallel=True, cache=True)", f"def {signature}:")
    s.indent()
    s(*comments, "for i in prange(x.shape[0]):")
    s.indent()
    yield
    s.dedent(2)
    s("")


def _periodic_lengths(plan: Plan) -> list[str]:
    """plen<a> = the periodic domain's length along each periodic axis a (minimum-image distances)."""
    return [f"plen{a} = prm[P_PERIODIC_HI{a}] - prm[P_PERIODIC_LO{a}]" for a in plan.periodic]


def symmetric_pairs(plan: Plan) -> bool:
    """Whether the plan's pair pass visits each pair once (Newton's third law, cell-slab colouring).

    Not for the corrected gradients (the correction matrix M_i would need its own scatter array) nor for
    periodic axes (the half stencil would wrap); those plans keep the full-list gather pass.
    """
    return not plan.velocity_gradient_correction and not plan.periodic


def has_first_pass(plan: Plan) -> bool:
    """Whether a gather pass before the pair pass sums the density or the Balsara switch."""
    return plan.density == "summation" or plan.balsara


def wide_split(plan: Plan) -> bool:
    """Whether the cell grid may leave the particles of large h out (sphcore.neighbours): only the symmetric pair
    pass searches for them, so every pass over pairs must be that one; with one h for all there are none."""
    return (symmetric_pairs(plan) and not has_first_pass(plan) and not plan.kernel_gradient_correction
            and not plan.uniform_h)


def wide_ratio(plan: Plan) -> float:
    """The plan's ``wide_ratio`` for sphcore.neighbours.grid_h (inf: no particle is wide)."""
    return WIDE_H if wide_split(plan) else math.inf


def _emit_symmetric_pair_pass(s: _Src, ctx: Ctx, state_args: str, mat_args: str, grid_args: str):
    """The pair pass with each pair evaluated once and its antisymmetric parts scattered to both particles.

    Particle i (cell c) takes the pairs with j later in the same cell-row range (j after i in the sorted
    order, up to the end of cell c0 + 1) and in the forward rows (c1 + 1 in 2D; (c1 + 1, c2) and
    (c1 - 1 .. c1 + 1, c2 + 1) in 3D): every unordered pair once.  Writes to j reach the cells of i's slab
    (the cells with i's last coordinate) and of the next slab only, so the slabs of one parity run in
    parallel without races: even slabs, then odd slabs.  Then, on one thread, each wide particle (not in the
    cells: sphcore.neighbours) takes its pairs with the narrow particles in the cells its support reaches and
    with the wide particles after it.  The contributions to a particle arrive in an order that does not
    depend on the thread count, so the result is the same for any number of threads.
    """
    plan = ctx.plan
    D = plan.dim
    C = range(D)
    tname = "tau"
    s("@njit(parallel=True, cache=True, fastmath=PAIR_FASTMATH)")
    s(f"def pair_pass(t, {state_args}, {mat_args}, prm, {grid_args}):")
    s.indent()
    s("n = x.shape[0]")
    _emit_pair_parameters(s, ctx)
    # accumulators: dvdt, drhodt (sum v_ij . grad W + grad-h), omg, dedt, nnb, rmin, mumax, gradv, dxdt (XSPH)
    s("for i in prange(n):")
    s.indent()
    for a in C:
        s(f"dvdt[i, {a}] = 0.0")
        if plan.xsph:
            s(f"dxdt[i, {a}] = 0.0")
    s("drhodt[i] = 0.0", "dedt[i] = 0.0", "nnb[i] = 0", "mumax[i] = 0.0")
    if plan.variable_h:
        s("omg[i] = 0.0")
    if plan.strength:  # gradv exists with strength only
        for a in C:
            for b in C:
                s(f"gradv[i, {a}, {b}] = 0.0")
    s.dedent()
    last = D - 1
    cps = {1: "1", 2: "ncell[0]", 3: "ncell[0] * ncell[1]"}[D]
    s(f"nslab = ncell[{last}]", f"cps = {cps}")
    s("for colour in range(2):")
    s.indent()
    s("for ts in prange((nslab - colour + 1) // 2):")
    s.indent()
    s("sl = 2 * ts + colour")
    s("for c in range(sl * cps, (sl + 1) * cps):")
    s.indent()
    s("if start[c] == start[c + 1]:", "    continue")
    s("rem = c")
    for a in C:
        s(f"ci{a} = rem % ncell[{a}]", f"rem //= ncell[{a}]")
    s("rowc = c - ci0")
    s("xa0 = ci0 - 1 if ci0 > 0 else 0", "xb0 = ci0 + 2 if ci0 + 2 <= ncell[0] else ncell[0]")
    s("for ki in range(start[c], start[c + 1]):")
    s.indent()
    s("i = order[ki]")
    _emit_pair_particle(s, ctx, tname)
    nseg = {1: 1, 2: 2, 3: 5}[D]
    if D == 1:  # one segment: the rest of i's row
        s("ka = ki + 1", "kb = start[xb0]")
    else:
        s(f"for sg in range({nseg}):")
        s.indent()
        s("if sg == 0:", "    ka = ki + 1", "    kb = start[rowc + xb0]")
    if D >= 2:
        s("else:")
        s.indent()
        if D == 2:
            s("if ci1 + 1 >= ncell[1]:", "    break", "r_ = rowc + ncell[0]")
        else:
            s("if sg == 1:", "    o1 = 1", "    o2 = 0", "else:", "    o1 = sg - 3", "    o2 = 1")
            s("c1 = ci1 + o1", "c2 = ci2 + o2")
            s("if c1 < 0 or c1 >= ncell[1] or c2 >= ncell[2]:", "    continue")
            s("r_ = ncell[0] * (c1 + ncell[1] * c2)")
        s("ka = start[r_ + xa0]", "kb = start[r_ + xb0]")
        s.dedent()
    s("for kk in range(ka, kb):")
    s.indent()
    s(*_symmetric_pair(ctx, tname))
    s.dedent(2 if D > 1 else 1)  # kk (and sg)
    _emit_pair_particle_sums(s, ctx)
    s.dedent(4)  # ki, c, ts, colour
    if wide_split(plan):
        _emit_wide_pairs(s, ctx, tname)
    # epilogue per particle
    s("for i in prange(n):")
    s.indent()
    s("mi = m[i]", "rhoi = rho[i]", "imi = 1.0 / mi", "drho = drhodt[i]")
    if plan.variable_h:
        s("hi = h[i]", "ihi = 1.0 / hi", "omgi = omg[i]")
    s(*continuity.density_rate(ctx))
    s("dedt[i] *= imi")
    for a in C:
        s(f"dxdt[i, {a}] = " + ctx.xsph.position_rate(ctx, f"v[i, {a}]", a))
        s(f"dvdt[i, {a}] = dvdt[i, {a}] * imi" + (f" + prm[P_G{a}]" if plan.gravity else ""))
    for b in ctx.boundaries:
        s(*b.hold(ctx))
    s.dedent(2)
    s("")


def _emit_pair_particle(s: _Src, ctx: Ctx, tname: str) -> None:
    """Particle i's reads and zeroed sums in the symmetric pair pass."""
    plan = ctx.plan
    C = ctx.C
    for a in C:
        s(f"xi{a} = x[i, {a}]", f"vi{a} = v[i, {a}]")
    s("hi = h[i]", "ihi = 1.0 / hi", "rhoi = rho[i]", "ci = cs[i]", "mi = m[i]", "vi_ = mi / rhoi")
    _emit_particle_sums(s, ctx, tname)
    if plan.variable_h:
        s("hdi = dhdt[i]")
    if plan.strength:  # gradv exists with strength only
        for a in C:
            for b in C:
                s(f"l{a}{b} = 0.0")
    s(*ctx.xsph.pair_particle(ctx))


def _symmetric_pair(ctx: Ctx, tname: str, after_j: tuple[str, ...] = ()) -> list[str]:
    """Candidate j = order[kk] of particle i (then ``after_j``): the cutoff test, then the pair's terms on i's
    sums and on j."""
    plan = ctx.plan
    C = ctx.C
    D = plan.dim
    body = ["j = order[kk]", *after_j]
    body += [f"dx{a} = xi{a} - x[j, {a}]" for a in C]
    body += ["r2 = " + " + ".join(f"dx{a} * dx{a}" for a in C)]
    body += _pair_h(plan) + ["if r2 >= SUPPORT * SUPPORT * hij * hij:", "    continue"]
    body += ["count += 1", "nnb[j] += 1", "r = math.sqrt(r2)"] + _inverse_h(plan, D + 1) + ["q = r * ihij"]
    # q_min of the pairs i visits: each pair once, so the minimum over particles (all that `record` reports) is exact
    body += ["qmin = min(qmin, q)"]
    body += _kernel_gradient(plan)
    body += [f"gw{a} = fac * dx{a}" for a in C]
    body += [f"vij{a} = vi{a} - v[j, {a}]" for a in C]
    body += ["vgw = " + " + ".join(f"vij{a} * gw{a}" for a in C)]
    body += ["mj = m[j]", "rhoj = rho[j]", "vj_ = mj / rhoj", "mij = mi * mj"]
    if plan.xsph:
        body += ["irhob = 2.0 / (rhoi + rhoj)"]
    if plan.artificial_stress or plan.xsph or plan.variable_h:
        body += ["wq = kernel_w(q)"]
    body += continuity.pair(ctx)
    body += ctx.viscosity.pair(ctx)
    body += momentum_energy.pair(ctx, tname)
    if plan.strength:  # gradv exists with strength only
        body += velocity_gradient.pair(ctx)
    body += ctx.xsph.pair(ctx)
    return body


def _emit_pair_particle_sums(s: _Src, ctx: Ctx) -> None:
    """Particle i's own sums onto its rates, after its pairs."""
    plan = ctx.plan
    C = ctx.C
    for a in C:
        s(f"dvdt[i, {a}] += acc{a}")
        if plan.xsph:
            s(f"dxdt[i, {a}] += xs{a}")
    s("drhodt[i] += drho", "dedt[i] += de", "nnb[i] += count")
    if plan.variable_h:
        s("omg[i] += omgi")
    s("rmin[i] = qmin", "mumax[i] = max(mumax[i], mu_max)")
    if plan.strength:  # gradv exists with strength only
        for a in C:
            for b in C:
                s(f"gradv[i, {a}, {b}] += l{a}{b}")


def _emit_wide_pairs(s: _Src, ctx: Ctx, tname: str) -> None:
    """The wide particles' pairs (one thread, after the cells): with the narrow particles in the cells within
    SUPPORT (h_i + h_j)/2 <= (SUPPORT h_i + cell side)/2 of i, and with the wide particles after it in their
    range, which is sorted by x_0: up to the first one SUPPORT (h_i + largest wide h)/2 or more ahead along x_0."""
    D = ctx.plan.dim
    C = ctx.C
    s("ntot = " + " * ".join(f"ncell[{a}]" for a in range(3)))
    s("hwmax = 0.0", "for kw in range(start[ntot], start[ntot + 1]):", "    hwmax = max(hwmax, h[order[kw]])")
    s("for kw in range(start[ntot], start[ntot + 1]):")
    s.indent()
    s("i = order[kw]")
    _emit_pair_particle(s, ctx, tname)
    s("wreach = 0.5 * SUPPORT * (hi + hwmax) * (1.0 + 1e-9)")
    s("empty = False")
    for a in C:  # the cells i's support reaches (a hair wider: rounding drops no pair), clamped to the grid
        s(f"reach = 0.5 * (SUPPORT * hi + size[{a}]) * (1.0 + 1e-9)",
          f"fa = (xi{a} - reach - lo[{a}]) / size[{a}]", f"fb = (xi{a} + reach - lo[{a}]) / size[{a}]",
          f"if not (fb >= 0.0 and fa < ncell[{a}]):", "    empty = True",
          f"ka{a} = int(fa) if fa > 0.0 else 0", f"kb{a} = int(fb) if fb < ncell[{a}] - 1 else ncell[{a}] - 1")
    s("for sg in range(2):")
    s.indent()
    s("if sg == 0:")
    s.indent()
    s("if empty:", "    continue")
    depth = 0
    for a in reversed(range(1, D)):
        s(f"for c{a} in range(ka{a}, kb{a} + 1):")
        s.indent()
        depth += 1
    row = {1: "0", 2: "ncell[0] * c1", 3: "ncell[0] * (c1 + ncell[1] * c2)"}[D]
    s(f"row = {row}")
    s("for kk in range(start[row + ka0], start[row + kb0 + 1]):")
    s.indent()
    s(*_symmetric_pair(ctx, tname))
    s.dedent(depth + 2)
    s("else:")
    s.indent()
    s("for kk in range(kw + 1, start[ntot + 1]):")
    s.indent()
    s(*_symmetric_pair(ctx, tname, ("if x[j, 0] - xi0 >= wreach:", "    break")))
    s.dedent(3)
    _emit_pair_particle_sums(s, ctx)
    s.dedent()


def _pair_h(plan: Plan) -> list[str]:
    """h_ij = (h_i + h_j)/2; with one h for all particles (``uniform_h``) no h_j is read."""
    return ["hij = hi"] if plan.uniform_h else ["hj = h[j]", "hij = 0.5 * (hi + hj)"]


def _inverse_h(plan: Plan, kmax: int) -> list[str]:
    """ihij = 1/hij (the particle's own 1/h when h_j == h_i: exact, no division) and ih2 .. ih<kmax>."""
    lines = ["ihij = ihi"] if plan.uniform_h else ["if hj == hi:", "    ihij = ihi", "else:", "    ihij = 1.0 / hij"]
    if kmax >= 1:
        lines.append("ih1 = ihij")
    if kmax >= 2:
        lines.append("ih2 = ihij * ihij")
    if kmax >= 3:
        lines.append("ih3 = ih2 * ihij")
    if kmax >= 4:
        lines.append("ih4 = ih2 * ih2")
    return lines


def _emit_boundary_sums(s: _Src, plan: Plan) -> None:
    """Sums of the boundary accounts over fixed chunks (the same for any thread count).

    ``momenta``: kinetic energy, momentum and angular momentum of the state. ``boundary_rates`` (kinematic sets):
    the power, force and torque the held particles exert on the others, -sum m v.a, -sum m a, -sum m x x a, with
    a the acceleration the pair forces (and gravity) would give a held particle: with pair forces that cancel
    in pairs, what the held set gives the free particles.
    """
    D = plan.dim
    C = range(D)
    xs = [f"x[i, {a}]" for a in C] + ["0.0"] * (3 - D)

    def reduction(name: str, args: str, guard: str | None, vec: list[str], scalar: str, sign: str):
        s("@njit(parallel=True, cache=True)", f"def {name}({args}):")
        s.indent()
        s("n = x.shape[0]", "part = np.zeros((NCHUNK, 7))", "for c in prange(NCHUNK):")
        s.indent()
        s("acc = np.zeros(7)", "for i in range(c * n // NCHUNK, (c + 1) * n // NCHUNK):")
        s.indent()
        if guard:
            s(f"if not {guard}:", "    continue")
        s("mi = m[i]")
        s(f"acc[0] += {sign}mi * ({scalar})")
        for a in range(3):
            s(f"acc[{1 + a}] += {sign}mi * {vec[a]}")
        s(f"acc[4] += {sign}mi * ({xs[1]} * {vec[2]} - {xs[2]} * {vec[1]})",
          f"acc[5] += {sign}mi * ({xs[2]} * {vec[0]} - {xs[0]} * {vec[2]})",
          f"acc[6] += {sign}mi * ({xs[0]} * {vec[1]} - {xs[1]} * {vec[0]})")
        s.dedent()
        s("part[c, :] = acc")
        s.dedent()
        s("out = np.zeros(7)", "for c in range(NCHUNK):", "    out += part[c, :]", "return out")
        s.dedent()
        s("")

    vs = [f"v[i, {a}]" for a in C] + ["0.0"] * (3 - D)
    reduction("momenta", "x, v, m", None, vs, "0.5 * (" + " + ".join(f"v[i, {a}] * v[i, {a}]" for a in C) + ")", "")
    if plan.kinematic:
        ks = [f"kacc[i, {a}]" for a in C] + ["0.0"] * (3 - D)
        reduction("boundary_rates", "x, v, m, kin, kacc", "kin[i]", ks,
                  " + ".join(f"v[i, {a}] * kacc[i, {a}]" for a in C), "-")


def _emit_pair_parameters(s: _Src, ctx: Ctx) -> None:
    """Run-time parameters a pair pass reads from ``prm`` (AV, artificial-stress exponent, XSPH)."""
    s(*ctx.viscosity.pair_setup(ctx), *ctx.artificial_stress.pair_setup(ctx), *ctx.xsph.pair_setup(ctx))


def _emit_particle_sums(s: _Src, ctx: Ctx, tname: str) -> None:
    """Per-particle reads of a pair pass (T_i, R_i, 1/W(dp_i/h_i), Balsara factor) and zeroed sums."""
    s(*ctx.strength.pair_particle(ctx, tname), *ctx.artificial_stress.pair_particle(ctx), *ctx.viscosity.pair_particle(ctx))
    for a in ctx.C:
        s(f"acc{a} = 0.0")
    s("drho = 0.0", "de = 0.0", "mu_max = 0.0", "count = 0", "qmin = 1e300")
    if ctx.plan.variable_h:
        s("omgi = 0.0")


def _kernel_gradient(plan: Plan) -> list[str]:
    """fac = |grad W| / r for the pair (with variable h also dw/dq itself, for the grad-h term)."""
    ih = f"ih{plan.dim + 1}"
    if plan.variable_h:
        return ["dwq = kernel_dwdq(q)", f"fac = SIGMA * dwq * {ih} / r if r > 1e-12 * hij else 0.0"]
    return [f"fac = SIGMA * kernel_dwdq(q) * {ih} / r if r > 1e-12 * hij else 0.0"]


#: the index pairs (a <= b) of the quadratic monomials d_a d_b, per dimension
QUAD = {D: [(a, b) for a in range(D) for b in range(a, D)] for D in (1, 2, 3)}


def _emit_quadratic_correction(s: _Src, plan: Plan, neighbour_loop) -> None:
    """Moment matrix of the quadratic-consistent gradient and its weights kgc, kgq; tc = tau kgc, tq = tau kgq.

    Unknowns c = (h grad f, h^2 H) with basis p = (d/h, s_ab d_a d_b/h^2), s = 1/2 on the diagonal; test
    functions psi = (h grad_i W, W d_a d_b/h^2); M_kl = sum_j V_j psi_k p_l (sphcore.corrections)."""
    D = plan.dim
    C = range(D)
    quad = QUAD[D]
    n = D + len(quad)
    s("ihi2 = ihi * ihi", *[f"qm{k}_{l_} = 0.0" for k in range(n) for l_ in range(n)], f"shep = m[i] / rho[i] * SIGMA * kernel_w(0.0) * {_ipow('ihi', D)}")
    body = ["r = math.sqrt(r2)"] + _inverse_h(plan, D + 1) + ["qq = r * ihij"]
    body += [f"fac = SIGMA * kernel_dwdq(qq) * ih{D + 1} / r if r > 1e-12 * hij else 0.0", f"wk = SIGMA * kernel_w(qq) * ih{D}"]
    body += ["vj_ = m[j] / rho[j]", "shep += vj_ * wk"]
    # d = x_j - x_i = -dx
    body += [f"pb{a} = -dx{a} * ihi" for a in C]
    body += [f"pb{D + m_} = {'0.5 * ' if a == b else ''}dx{a} * dx{b} * ihi2" for m_, (a, b) in enumerate(quad)]
    body += [f"ps{a} = vj_ * hi * fac * dx{a}" for a in C]
    body += [f"ps{D + m_} = vj_ * wk * dx{a} * dx{b} * ihi2" for m_, (a, b) in enumerate(quad)]
    for k in range(n):
        for l_ in range(n):
            body += [f"qm{k}_{l_} += ps{k} * pb{l_}"]
    neighbour_loop(body)
    s(*[f"mq[{k}, {l_}] = qm{k}_{l_}" for k in range(n) for l_ in range(n)])
    # edges and corners (Shepard sum below QUAD_MIN_SHEPARD) keep the first-order weights, see sphcore.corrections
    s(f"gradient_weights(mq, {D}, ihi2 * ihi, kgc[i], kgq[i], shep >= QUAD_MIN_SHEPARD, qwork, qrows)")
    for a in C:
        for c in C:
            s(f"tc[i, {a}, {c}] = " + " + ".join(f"tau[i, {a}, {b}] * kgc[i, {b}, {c}]" for b in C))
        for m_ in range(len(quad)):  # sigma/rho^2 (tau carries m_i^2): the pair term multiplies by m_i m_j
            s(f"tq[i, {a}, {m_}] = (" + " + ".join(f"tau[i, {a}, {b}] * kgq[i, {b}, {m_}]" for b in C) + ") / (m[i] * m[i])")


def _emit_corrected_gradient(s: _Src, D: int):
    """l <- l M^-1 with M = sum_j V_j (x_j - x_i) (x) grad W (Randles & Libersky 1996)."""
    if D == 1:
        s("if abs(mc00) > 1e-12:", "    l00 = l00 / mc00")
        return
    if D == 2:
        s("det = mc00 * mc11 - mc01 * mc10")
        s("if abs(det) > 1e-6:")
        s.indent()
        s("i00 = mc11 / det", "i01 = -mc01 / det", "i10 = -mc10 / det", "i11 = mc00 / det")
        s(
            "a00 = l00 * i00 + l01 * i10",
            "a01 = l00 * i01 + l01 * i11",
            "a10 = l10 * i00 + l11 * i10",
            "a11 = l10 * i01 + l11 * i11",
            "l00 = a00",
            "l01 = a01",
            "l10 = a10",
            "l11 = a11",
        )
        s.dedent()
        return
    s(
        "det = mc00 * (mc11 * mc22 - mc12 * mc21) - mc01 * (mc10 * mc22 - mc12 * mc20) + mc02 * (mc10 * mc21 - mc11 * mc20)"
    )
    s("if abs(det) > 1e-6:")
    s.indent()
    s(
        "i00 = (mc11 * mc22 - mc12 * mc21) / det",
        "i01 = (mc02 * mc21 - mc01 * mc22) / det",
        "i02 = (mc01 * mc12 - mc02 * mc11) / det",
        "i10 = (mc12 * mc20 - mc10 * mc22) / det",
        "i11 = (mc00 * mc22 - mc02 * mc20) / det",
        "i12 = (mc02 * mc10 - mc00 * mc12) / det",
        "i20 = (mc10 * mc21 - mc11 * mc20) / det",
        "i21 = (mc01 * mc20 - mc00 * mc21) / det",
        "i22 = (mc00 * mc11 - mc01 * mc10) / det",
    )
    for a in range(3):
        for b in range(3):
            s(f"a{a}{b} = l{a}0 * i0{b} + l{a}1 * i1{b} + l{a}2 * i2{b}")
    for a in range(3):
        for b in range(3):
            s(f"l{a}{b} = a{a}{b}")
    s.dedent()


# ---------------------------------------------------------------------------------------------
def generated_dir() -> Path:
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(tempfile.gettempdir(), "sphlab-numba")
    d = Path(base) / "sphlab_plans"
    d.mkdir(parents=True, exist_ok=True)
    return d


def module_name(plan: Plan) -> str:
    return f"sphlab_plan_{plan.key}_{core_hash()}"


def plan_lock(plan: Plan) -> FileLock:
    """Inter-process lock of one plan's module and Numba cache entries.

    Numba writes a function's cache in several files, and two processes compiling the same function at once
    can leave entries that crash (segfault) every later process that loads them (numba#4807, numba#10128;
    seen here when two runs of one new plan started together). Writing the module and compiling it hold this
    lock, so a second worker waits for the first and then loads its cache."""
    return FileLock(generated_dir() / f"{module_name(plan)}.lock")


def load_plan_module(plan: Plan):
    """Write (once, atomically) and import the plan's generated module."""
    name = module_name(plan)
    if name in sys.modules:
        return sys.modules[name]
    path = generated_dir() / f"{name}.py"
    with plan_lock(plan):
        if not path.exists():
            src = generate(plan)
            fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
            with os.fdopen(fd, "w") as f:
                f.write(src)
            os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod
