"""A roofline for the pair pass (issue #21): work per pair from the generated code, the machine's peaks, the
fraction reached, and variants of the pass that show what limits it.

    NUMBA_NUM_THREADS=1 NUMBA_CACHE_DIR=.numba_cache PYTHONPATH=worker .venv/bin/python benchmarks/roofline.py \
        [--cases elastic:2:1e5 fracture:3:1e5] [--cases rings:2:0] [--rounds 7] [--out benchmarks/results/roofline.json]
    ... roofline.py --count-only [--cases ...]     # the counts of the generated source only (seconds)

Cases are ``scene:dim:N`` of ``core_bench.py`` (``rings:2:0`` = the PySPH rubber rings), prepared as in
``step_phases.py`` (3 steps from a perturbed lattice). One process, 1 thread; the variants below run one after another in each
round, and every time is the minimum over ``--rounds`` rounds of the process CPU time (wall time
alongside), with the load average before and after.

**Counting** (``count_pair_pass``): the generated source is parsed with ``ast``; in ``pair_pass`` the
innermost ``for kk in range(ka, kb)`` loop is split at ``if r2 >= SUPPORT^2 h^2: continue`` into the
*candidate* part (run for every j in the scanned cells) and the *pair body* (run once per unordered pair
within the support = 2 pair interactions). Per part:

* flops: ``+ - *`` 1 each, ``a*b + c`` / ``acc += a*b`` (an add or subtract with an unfused product as an
  operand) 1 FMA = 2 flops, ``/`` and ``math.sqrt`` 1 flop each but also listed apart (each ~ 4-5x the
  throughput cost of an FMA); ``min``/``max`` and float compares listed apart, not in the flop total.
  Operations LLVM removes are not counted: operands that are constants or zero (``X01 = 0.0`` folds
  ``t + X01``), copies (``vg00 = G00``), loop-invariant subexpressions (only names defined outside the kk
  loop or constants: hoisted) and dead assignments. ``count``/``nnb`` increments are integer, not flops.
  The called kernel functions (``kernel_w``, ``kernel_dwdq``) are counted by parsing their definitions in
  ``sphcore/kernels.py`` with the same rules (they are inlined). An ``if`` statement counts its first arm
  (``as_n == 4`` in the rings: the arm the shipped plans take).
* bytes: 8 per load of a float64/int64 element of an array indexed by j (a gather from j) and 16 per
  read-modify-write of an element indexed by j (``dvdt[j, 0] -= F0``, ``mumax[j] = max(mumax[j], .)``:
  load + store); ``order[kk]`` (8 B, contiguous) is counted apart. The i-side loads and stores run once per
  particle, not per pair, and are not counted.
* branches: ``if`` statements and conditional expressions (the loop back-edge not counted).

**Peaks** (``peaks``): a numba FMA loop with independent accumulators, scalar (no fastmath: a mul and an
add each, LLVM keeps them scalar) and vector (fastmath: contracted to FMAs, SLP-vectorised to 256-bit
AVX2), GFLOP/s of one core; a copy and a triad (``a = b + s c``) over arrays in L1, L2 and far above the
L3 (bytes = 8 per element read or written, no write-allocate counted), GB/s of one thread; and the clock
from a single dependent FMA chain (4 cycles latency on Zen 2/3/4).

**Variants** of ``pair_pass`` (the generated function, transformed with ``ast`` and compiled without cache;
all on the same state and cells):

* ``base``: the pass as generated (``base_exec``: the same source compiled like the variants, a control).
* ``traverse``: the pair body replaced by ``count += 1``: the cost of scanning candidates (order[kk], x[j],
  r2, the cutoff test) plus the per-particle parts.
* ``allin``: the cutoff test removed, the body runs for every candidate (the kernel clips to 0 outside the
  support): the same code with no data-dependent branch in the loop. Time per body without the branch =
  (allin - traverse) / candidates; the branch's cost in ``base`` is what is left over:
  base - traverse - bodies x that.
* ``noscatter``: each read-modify-write to j goes to a register accumulator (flushed to i's element once per
  particle): the same flops, no stores to j.
* ``gather_kk``: the loads from j in the body read element kk instead (the same array, a sequential
  address that does not wait for ``order[kk]``); with cell-sorted particles order[kk] ~ kk, so this
  isolates the indirection, not the locality.
* ``nodiv``: in the body every ``/`` becomes ``*`` and ``math.sqrt(r2)`` becomes ``r2`` (wrong values,
  all finite): what the divisions and the square root cost.
* ``shuffled`` (not a code variant): ``base`` on the particles in random memory order (every per-particle
  array permuted, cells rebuilt): what the cell sort's locality is worth.

Writes the counts, peaks, times, rates, fractions and variants with the load average, the commit and the
date to ``--out``.
"""

from __future__ import annotations

import argparse
import ast
import copy
import datetime
import inspect
import json
import os
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from numba import njit

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from step_phases import prepare  # noqa: E402  (the state step_phases.py times, set up the same way)

INT_ARRAYS = {"nnb", "order", "start", "mat", "cell_of", "ncell"}
FLOP_KEYS = ("add", "mul", "fma", "div", "sqrt")


def load() -> list[float]:
    return [round(v, 2) for v in os.getloadavg()]


# ----------------------------------------------------------------------------------------------- counting
def _names(node) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def _uses_j(sub: ast.Subscript, idx: str = "j") -> bool:
    return idx in _names(sub.slice)


def _const(node):
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        c = _const(node.operand)
        return None if c is None else -c
    return None


class Counter_:
    """Counts one straight-line block (see the module docstring): ops, j-bytes and branches.

    ``env`` maps a name to 'const' (a known value in ``vals``), 'inv' (loop-invariant), 'var' or 'int'."""

    def __init__(self, env: dict, vals: dict, kernels: dict):
        self.env, self.vals, self.kernels = env, vals, kernels
        self.ops: Counter = Counter()
        self.gather: list[str] = []
        self.rmw: list[str] = []
        self.index: list[str] = []
        self.branches = 0
        self.calls: Counter = Counter()

    # returns (kind, fusable): kind in const/inv/var/int; fusable = the value is an unfused product
    def expr(self, e) -> tuple[str, bool]:
        c = _const(e)
        if c is not None:
            return ("int" if isinstance(c, int) else "const"), False
        if isinstance(e, ast.Name):
            k = self.env.get(e.id, "inv")  # globals (SUPPORT, SIGMA) and function arguments: invariant
            return k, False
        if isinstance(e, ast.Subscript):
            arr = e.value.id if isinstance(e.value, ast.Name) else "?"
            if _uses_j(e):
                self.gather.append(ast.unparse(e))
                return ("int" if arr in INT_ARRAYS else "var"), False
            if "kk" in _names(e.slice):
                self.index.append(ast.unparse(e))
                return ("int" if arr in INT_ARRAYS else "var"), False
            return ("int" if arr in INT_ARRAYS else "inv"), False
        if isinstance(e, ast.UnaryOp):
            k, _ = self.expr(e.operand)
            return k, False  # negation folds into the consumer (a sign flip of an FMA or a subtract)
        if isinstance(e, ast.BinOp):
            return self.binop(e.left, e.op, e.right)
        if isinstance(e, ast.Compare):
            kinds = [self.expr(e.left)[0]] + [self.expr(x)[0] for x in e.comparators]
            if "var" in kinds:
                self.ops["cmp"] += 1
                return "var", False
            return ("int" if "int" in kinds else "inv"), False
        if isinstance(e, ast.BoolOp):
            kinds = [self.expr(x)[0] for x in e.values]
            return ("var" if "var" in kinds else "inv"), False
        if isinstance(e, ast.IfExp):
            self.branches += 1
            kt, _ = self.expr(e.test)
            k1, _ = self.expr(e.body)  # the arm taken (r > 0 for distinct particles)
            return ("var" if "var" in (kt, k1) else k1), False
        if isinstance(e, ast.Call):
            fname = ast.unparse(e.func)
            kinds = [self.expr(a)[0] for a in e.args]
            var = "var" in kinds
            if fname in ("min", "max"):
                if var:
                    self.ops["minmax"] += len(e.args) - 1
                return ("var" if var else "inv"), False
            if fname == "math.sqrt":
                if var:
                    self.ops["sqrt"] += 1
                return ("var" if var else "inv"), False
            if fname in self.kernels and var:
                self.calls[fname] += 1
                self.ops.update(self.kernels[fname])
                return "var", False
            return ("var" if var else "inv"), False
        raise NotImplementedError(ast.unparse(e))

    def binop(self, left, op, right, lk=None) -> tuple[str, bool]:
        a, fa = lk if lk is not None else self.expr(left)
        b, fb = self.expr(right)
        if "int" in (a, b) and "var" not in (a, b) or (a == "int" and b == "int"):
            return "int", False
        if a == "int" or b == "int":  # int op float: the float operand decides
            return "var", False
        if a != "var" and b != "var":
            return ("const" if a == b == "const" else "inv"), False
        ca, cb = self._value(left, a), self._value(right, b)
        if isinstance(op, (ast.Add, ast.Sub)):
            if ca == 0 or cb == 0:
                return "var", (fa if cb == 0 else fb)
            if fa or fb:
                self.ops["fma"] += 1
                self.ops["mul"] -= 1
                return "var", False
            self.ops["add"] += 1
            return "var", False
        if isinstance(op, ast.Mult):
            if ca == 0 or cb == 0:
                return "const", False
            if ca in (1, -1) or cb in (1, -1):
                return "var", (fa or fb)
            self.ops["mul"] += 1
            return "var", True
        if isinstance(op, ast.Div):
            self.ops["div"] += 1
            return "var", False
        if isinstance(op, ast.Pow):
            p = _const(right)
            self.ops["mul"] += max(int(p) - 1, 1) if p is not None else 1
            return "var", True
        raise NotImplementedError(ast.dump(op))

    def _value(self, node, kind):
        c = _const(node)
        if c is not None:
            return c
        if isinstance(node, ast.Name) and kind == "const":
            return self.vals.get(node.id)
        return None

    def stmt(self, s) -> None:
        if isinstance(s, ast.Assign):
            (t,) = s.targets
            if isinstance(t, ast.Name):
                c = _const(s.value)
                if c is not None:
                    self.env[t.id] = "int" if isinstance(c, int) else "const"
                    self.vals[t.id] = c
                    return
                if isinstance(s.value, ast.Name) and self.env.get(s.value.id) == "const":
                    self.env[t.id], self.vals[t.id] = "const", self.vals[s.value.id]
                    return
                k, _ = self.expr(s.value)
                self.env[t.id] = k
                return
            if isinstance(t, ast.Subscript) and _uses_j(t):  # T = max(T, e): a read-modify-write of j
                self.rmw.append(ast.unparse(t))
                before = len(self.gather)
                self.expr(s.value)
                del self.gather[before:before + 1]  # T's own load is part of the read-modify-write
                return
            self.expr(s.value)
            return
        if isinstance(s, ast.AugAssign):
            t = s.target
            if isinstance(t, ast.Subscript):
                arr = t.value.id
                if _uses_j(t):
                    self.rmw.append(ast.unparse(t))
                kind = "int" if arr in INT_ARRAYS else "var"
            else:
                kind = self.env.get(t.id, "var")
            if kind == "int":
                self.expr(s.value)
                return
            k, _ = self.binop(t, s.op, s.value, lk=("var", False))
            if isinstance(t, ast.Name):
                self.env[t.id] = "var"
            return
        if isinstance(s, ast.If):
            self.branches += 1
            self.expr(s.test)
            for x in s.body:  # the first arm (see the docstring)
                self.stmt(x)
            return
        if isinstance(s, (ast.Continue, ast.Pass, ast.Expr)):
            return
        if isinstance(s, ast.For):
            return
        raise NotImplementedError(ast.unparse(s))

    def summary(self) -> dict:
        ops = {k: v for k, v in self.ops.items() if v}
        flops = ops.get("add", 0) + ops.get("mul", 0) + 2 * ops.get("fma", 0) + ops.get("div", 0) + ops.get("sqrt", 0)
        return {
            "ops": ops,
            "flops": flops,
            "fp_instructions": sum(ops.get(k, 0) for k in FLOP_KEYS),
            "gathers_from_j": len(self.gather),
            "rmw_to_j": len(self.rmw),
            "bytes_gathered": 8 * len(self.gather),
            "bytes_rmw": 16 * len(self.rmw),
            "bytes_j": 8 * len(self.gather) + 16 * len(self.rmw),
            "index_loads": self.index,
            "branches": self.branches,
            "kernel_calls": dict(self.calls),
            "gather_list": self.gather,
            "rmw_list": self.rmw,
        }


def kernel_costs(src: str) -> dict:
    """Ops of the kernel functions the module imports (``from sphcore.kernels import a as kernel_w, ...``),
    counted from their definitions in sphcore/kernels.py."""
    import sphcore.kernels as K

    out = {}
    for node in ast.parse(src).body:
        if isinstance(node, ast.ImportFrom) and node.module == "sphcore.kernels":
            for al in node.names:
                fdef = ast.parse(inspect.getsource(getattr(K, al.name))).body[0]
                arg = fdef.args.args[0].arg
                c = Counter_({arg: "var"}, {}, {})
                for s in fdef.body:
                    if isinstance(s, ast.Return):
                        c.expr(s.value)
                    else:
                        c.stmt(s)
                out[al.asname or al.name] = Counter({k: v for k, v in c.ops.items() if v})
    return out


def _pair_pass(tree: ast.Module) -> ast.FunctionDef:
    return next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "pair_pass")


def _kk_loop(fdef: ast.FunctionDef) -> ast.For:
    """The first candidate loop in the source: the cells' pass (the wide particles' pass follows it)."""
    return min((n for n in ast.walk(fdef) if isinstance(n, ast.For) and isinstance(n.target, ast.Name)
                and n.target.id == "kk"), key=lambda n: n.lineno)


def _split(loop: ast.For) -> int:
    """Index of the cutoff ``if ...: continue`` in the kk loop's body."""
    return next(i for i, s in enumerate(loop.body) if isinstance(s, ast.If) and isinstance(s.body[0], ast.Continue))


def _dead_code(stmts: list, live_after: set[str]) -> list:
    """Drops assignments to names never read later in the block nor after it (iterated to a fixpoint)."""
    stmts = list(stmts)
    while True:
        keep, changed = [], False
        for i, s in enumerate(stmts):
            if isinstance(s, ast.Assign) and isinstance(s.targets[0], ast.Name):
                name = s.targets[0].id
                later = set().union(*[_names(x) for x in stmts[i + 1:]]) if i + 1 < len(stmts) else set()
                if name not in later and name not in live_after:
                    changed = True
                    continue
            keep.append(s)
        stmts = keep
        if not changed:
            return stmts


def count_pair_pass(src: str) -> dict:
    tree = ast.parse(src)
    fdef = _pair_pass(tree)
    loop = _kk_loop(fdef)
    k = _split(loop)
    inside = set()  # names assigned in the kk loop: loop-variant
    for s in ast.walk(loop):
        if isinstance(s, (ast.Assign, ast.AugAssign)):
            for t in (s.targets if isinstance(s, ast.Assign) else [s.target]):
                if isinstance(t, ast.Name):
                    inside.add(t.id)
    env, vals = {}, {}
    for s in ast.walk(fdef):  # integer and float literals assigned outside the loop (count = 0, acc0 = 0.0)
        if isinstance(s, ast.Assign) and isinstance(s.targets[0], ast.Name) and _const(s.value) is not None:
            if isinstance(_const(s.value), int):
                env[s.targets[0].id] = "int"
    for n in inside:
        env.setdefault(n, "var")
    env.update({"kk": "int", "j": "int"})
    # names read after the kk loop (the accumulators) stay live
    live = set()
    for s in ast.walk(fdef):
        if isinstance(s, (ast.AugAssign, ast.Assign)) and not any(s is x for x in ast.walk(loop)):
            live |= _names(s.value)
    live |= {n for s in loop.body for n in _names(s) if isinstance(s, ast.AugAssign)}
    kern = kernel_costs(src)
    cand = Counter_(dict(env), dict(vals), kern)
    for s in loop.body[:k + 1]:
        cand.stmt(s)
    body = Counter_(dict(cand.env), dict(cand.vals), kern)
    stmts = _dead_code(loop.body[k + 1:], live)
    for s in stmts:
        body.stmt(s)
    raw = Counter(type(n.op).__name__ for n in ast.walk(ast.Module(loop.body[k + 1:], [])) if isinstance(n, (ast.BinOp, ast.AugAssign)))
    return {
        "candidate": cand.summary(),
        "body": body.summary(),
        "body_source_binops": dict(raw),
        "body_source_lines": len(loop.body) - k - 1,
        "kernels": {n: dict(c) for n, c in kern.items()},
    }


# ----------------------------------------------------------------------------------------------- variants
def variant_source(src: str, name: str) -> ast.Module:
    tree = ast.parse(src)
    fdef = copy.deepcopy(_pair_pass(tree))
    for d in fdef.decorator_list:  # no cache: the variant is not a module file
        for kw in getattr(d, "keywords", []):
            if kw.arg == "cache":
                kw.value = ast.Constant(False)
    loop = _kk_loop(fdef)
    k = _split(loop)
    cand, body = loop.body[:k + 1], loop.body[k + 1:]
    if name == "traverse":
        loop.body = cand + [ast.parse("count += 1").body[0]]
    elif name == "allin":
        loop.body = cand[:k] + body
    elif name == "gather_kk":
        targets = {t.value.id for s in body for t in ([s.target] if isinstance(s, ast.AugAssign) else s.targets if isinstance(s, ast.Assign) else [])
                   if isinstance(t, ast.Subscript)}

        class KK(ast.NodeTransformer):
            def visit_Subscript(self, n):
                self.generic_visit(n)
                if isinstance(n.ctx, ast.Load) and isinstance(n.value, ast.Name) and n.value.id not in targets and _uses_j(n):
                    n.slice = ast.parse(ast.unparse(n.slice).replace("j", "kk"), mode="eval").body
                return n

        loop.body = cand + [KK().visit(s) for s in body]
    elif name == "noscatter":
        ki = next(n for n in ast.walk(fdef) if isinstance(n, ast.For) and isinstance(n.target, ast.Name) and n.target.id == "ki")
        inits, flush, new = [], [], []
        for s in body:
            if isinstance(s, ast.AugAssign) and isinstance(s.target, ast.Subscript) and _uses_j(s.target):
                acc = f"sj_{len(inits)}"
                tgt_i = ast.unparse(s.target).replace("j", "i")
                zero = "0" if s.target.value.id in INT_ARRAYS else "0.0"
                inits.append(ast.parse(f"{acc} = {zero}").body[0])
                flush.append(ast.parse(f"{tgt_i} += {acc}").body[0])
                new.append(ast.AugAssign(ast.Name(acc, ast.Store()), s.op, s.value))
            elif isinstance(s, ast.Assign) and isinstance(s.targets[0], ast.Subscript) and _uses_j(s.targets[0]):
                t = ast.unparse(s.targets[0])
                v = ast.unparse(s.value)
                assert v.startswith(f"max({t}, "), v  # T = max(T, e)
                acc = f"sj_{len(inits)}"
                inits.append(ast.parse(f"{acc} = 0.0").body[0])
                ti = t.replace("j", "i")
                flush.append(ast.parse(f"{ti} = max({ti}, {acc})").body[0])
                new.append(ast.parse(v.replace(t, acc, 1).join([f"{acc} = ", ""])).body[0])
            else:
                new.append(s)
        loop.body = cand + new
        ki.body = inits + ki.body + flush
    elif name == "nodiv":

        class NoDiv(ast.NodeTransformer):
            def visit_BinOp(self, n):
                self.generic_visit(n)
                if isinstance(n.op, ast.Div):
                    n.op = ast.Mult()
                return n

            def visit_Call(self, n):
                self.generic_visit(n)
                return n.args[0] if ast.unparse(n.func) == "math.sqrt" else n

        loop.body = cand + [NoDiv().visit(s) for s in body]
    elif name not in ("base", "base_exec"):
        raise ValueError(name)
    mod = ast.Module([fdef], [])
    ast.fix_missing_locations(mod)
    return mod


def compile_variant(m, src: str, name: str):
    ns = dict(vars(m))
    exec(compile(variant_source(src, name), f"<pair_pass:{name}>", "exec"), ns)
    return ns["pair_pass"]


# ----------------------------------------------------------------------------------------------- peaks
@njit(cache=True)
def _fma_scalar(n, b, c):
    a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = a8 = a9 = a10 = a11 = 1.0
    for _ in range(n):
        a0 = a0 * b + c
        a1 = a1 * b + c
        a2 = a2 * b + c
        a3 = a3 * b + c
        a4 = a4 * b + c
        a5 = a5 * b + c
        a6 = a6 * b + c
        a7 = a7 * b + c
        a8 = a8 * b + c
        a9 = a9 * b + c
        a10 = a10 * b + c
        a11 = a11 * b + c
    return a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7 + a8 + a9 + a10 + a11


def _make_fma_vector(fastmath: bool):
    """8 dependent FMAs per element of an L1-resident array: the loop over elements is vectorised (256-bit
    AVX2, 4 doubles) and unrolled by LLVM, and out-of-order execution overlaps the elements' chains. With
    fastmath each a*b + c is contracted to one vfmadd; without, a vmulpd and a vaddpd."""

    def f(a, reps, b, c):
        for _ in range(reps):
            for k in range(a.size):
                x = a[k]
                x = x * b + c
                x = x * b + c
                x = x * b + c
                x = x * b + c
                x = x * b + c
                x = x * b + c
                x = x * b + c
                x = x * b + c
                a[k] = x

    return njit(fastmath=fastmath)(f)


@njit(fastmath=True)
def _fma_chain_fm(n, b, c):
    a = 1.0
    for _ in range(n):
        a = a * b + c
    return a


@njit(cache=True)
def _copy(a, b, reps):
    for _ in range(reps):
        for k in range(a.size):
            a[k] = b[k]


@njit(cache=True)
def _triad(a, b, c, s, reps):
    for _ in range(reps):
        for k in range(a.size):
            a[k] = b[k] + s * c[k]


def _best(f, reps: int, *args) -> float:
    f(*args)
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f(*args)
        ts.append(time.perf_counter() - t0)
    return min(ts)


def peaks(reps: int = 7) -> dict:
    out: dict = {"load_before": load()}
    b, c = 0.999999, 1e-7
    n = 20_000_000
    t = _best(_fma_scalar, reps, n, b, c)
    out["fma_scalar_nofastmath_gflops"] = round(12 * 2 * n / t / 1e9, 2)
    for fm in (False, True):
        f = _make_fma_vector(fm)
        arr = np.ones(2048)
        t = _best(f, reps, arr, 2000, b, c)
        key = "fastmath" if fm else "nofastmath"
        out[f"fma_vector_{key}_gflops"] = round(16 * arr.size * 2000 / t / 1e9, 2)
        asm = f.inspect_asm(f.signatures[0]).splitlines()
        out[f"fma_vector_{key}_asm"] = {op: sum(1 for ln in asm if op in ln and "ymm" in ln) for op in ("vfmadd", "vmulpd", "vaddpd")}
    t = _best(_fma_chain_fm, reps, n, b, c)
    out["clock_ghz_from_fma_latency4"] = round(n * 4 / t / 1e9, 2)  # n dependent FMAs of 4 cycles each
    stream = {}
    for label, nel in (("L1_16KiB", 2048), ("L2_256KiB", 32768), ("DRAM_256MiB", 1 << 25)):
        a, bb, cc = np.zeros(nel), np.random.rand(nel), np.random.rand(nel)
        rep_in = max(1, (1 << 25) // nel)
        tc = _best(_copy, reps, a, bb, rep_in) / rep_in
        tt = _best(_triad, reps, a, bb, cc, 1.0001, rep_in) / rep_in
        stream[label] = {"copy_gbs": round(16 * nel / tc / 1e9, 2), "triad_gbs": round(24 * nel / tt / 1e9, 2)}
    out["stream_1thread"] = stream
    out["load_after"] = load()
    return out


# ----------------------------------------------------------------------------------------------- the pass
def time_passes(calls: dict, rounds: int) -> dict:
    """Every call once per round, round after round (drifts of the machine's load hit all alike); the
    minimum over rounds of the process CPU time (and of the wall time)."""
    for f in calls.values():
        f()
    cpu = {k: [] for k in calls}
    wall = {k: [] for k in calls}
    ld0 = load()
    for _ in range(rounds):
        for k, f in calls.items():
            w0, c0 = time.perf_counter(), time.process_time()
            f()
            cpu[k].append(time.process_time() - c0)
            wall[k].append(time.perf_counter() - w0)
    ld1 = load()
    return {k: {"cpu_ms_min": round(min(cpu[k]) * 1e3, 3), "wall_ms_min": round(min(wall[k]) * 1e3, 3),
                "cpu_ms_all": [round(v * 1e3, 2) for v in cpu[k]], "load_before": ld0, "load_after": ld1}
            for k in calls}


def measure_case(case: str, rounds: int, variants: list[str]) -> dict:
    from sphcore import codegen

    sim = prepare(case)
    a, m = sim.arrays, sim.mod
    src = codegen.generate(sim.plan)
    g = sim.cell_grid()
    args = sim.arguments("pair_pass", **g)
    out: dict = {"particles": int(sim.n), "symmetric": bool(codegen.symmetric_pairs(sim.plan)),
                 "counts": count_pair_pass(src), "variants": {}}
    order = g["order"]
    out["order_identity_fraction"] = round(float(np.mean(order == np.arange(order.size))), 4)
    fs = {name: (m.pair_pass if name == "base" else compile_variant(m, src, name)) for name in variants}
    execs = {}
    for name in ("base", "allin"):
        fs[name](*args)
        execs[name] = int(a["nnb"].sum()) // 2  # nnb[i] and nnb[j] each += 1 per execution
    # shuffled: the base pass on a random memory order of the particles (every per-particle array permuted)
    n = sim.n
    perm = np.random.default_rng(0).permutation(n)
    shuffled = {k: np.ascontiguousarray(v[perm]) for k, v in a.items() if k in codegen.state_arrays(sim.plan) and v.shape[:1] == (n,)}
    args2 = sim.arguments("pair_pass", **shuffled, **sim.cell_grid(shuffled["x"], shuffled["h"]))
    calls = {name: (lambda f=f: f(*args)) for name, f in fs.items()}
    calls["shuffled"] = lambda: m.pair_pass(*args2)
    out["variants"] = time_passes(calls, rounds)
    for name, r in out["variants"].items():
        if name in execs:
            r["executions"] = execs[name]
        print(f"  {case} {name:10s} {r['cpu_ms_min']:9.2f} ms cpu {r['wall_ms_min']:9.2f} ms wall", flush=True)
    m.pair_pass(*args)  # the state's own rates back
    return out


def analyse(case: dict, pk: dict) -> dict:
    c, v = case["counts"], case["variants"]
    bodies = v["base"]["executions"]
    cands = v["allin"]["executions"]
    t = {k: x["cpu_ms_min"] * 1e-3 for k, x in v.items()}
    flops_body = c["body"]["flops"] + c["candidate"]["flops"] * cands / bodies
    bytes_body = c["body"]["bytes_j"] + (c["candidate"]["bytes_j"] + 8) * cands / bodies  # + order[kk]
    per_body_ns = t["base"] / bodies * 1e9
    body_nobranch_ns = (t["allin"] - t["traverse"]) / cands * 1e9
    branch_ms = (t["base"] - t["traverse"] - bodies * body_nobranch_ns * 1e-9) * 1e3
    ghz = pk["clock_ghz_from_fma_latency4"]
    gflops = flops_body * bodies / t["base"] / 1e9
    gbs = bytes_body * bodies / t["base"] / 1e9
    return {
        "bodies": bodies, "candidates": cands, "candidates_per_body": round(cands / bodies, 3),
        "pair_interactions": 2 * bodies,
        "flops_per_body_incl_candidates": round(flops_body, 1),
        "flops_per_pair_interaction": round(flops_body / 2, 1),
        "bytes_j_per_body_incl_candidates": round(bytes_body, 1),
        "bytes_j_per_pair_interaction": round(bytes_body / 2, 1),
        "arithmetic_intensity_flop_per_byte": round(flops_body / bytes_body, 2),
        "ns_per_body": round(per_body_ns, 2), "cycles_per_body": round(per_body_ns * ghz, 1),
        "ns_per_pair_interaction": round(per_body_ns / 2, 2),
        "achieved_gflops": round(gflops, 2), "achieved_gbs_j": round(gbs, 2),
        "fraction_of_vector_fma_peak": round(gflops / pk["fma_vector_fastmath_gflops"], 3),
        "fraction_of_scalar_peak": round(gflops / pk["fma_scalar_nofastmath_gflops"], 3),
        "fraction_of_L2_copy": round(gbs / pk["stream_1thread"]["L2_256KiB"]["copy_gbs"], 3),
        "fraction_of_dram_copy": round(gbs / pk["stream_1thread"]["DRAM_256MiB"]["copy_gbs"], 3),
        "split_ms": {
            "traverse_candidates": round(t["traverse"] * 1e3, 2),
            "bodies_without_branch": round(bodies * body_nobranch_ns * 1e-6, 2),
            "cutoff_branch_remainder": round(branch_ms, 2),
        },
        "ns_per_body_without_branch": round(body_nobranch_ns, 2),
        "ns_per_candidate_traverse": round(t["traverse"] / cands * 1e9, 2),
        "noscatter_saves_pct": round(100 * (1 - t["noscatter"] / t["base"]), 1),
        "gather_kk_saves_pct": round(100 * (1 - t["gather_kk"] / t["base"]), 1),
        "nodiv_saves_pct": round(100 * (1 - t["nodiv"] / t["base"]), 1),
        "shuffled_slowdown": round(t["shuffled"] / t["base"], 2),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", nargs="+", default=["elastic:2:1e5", "fracture:3:1e5"])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--count-only", action="store_true")
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results" / "roofline.json"))
    args = ap.parse_args()
    if args.count_only:
        from core_bench import scenario
        from sphcore import codegen
        from sphcore.runner import setup
        from sphcore.schema import Scenario

        for case in args.cases:
            scene, dim, n = case.split(":")
            sim = setup(Scenario.model_validate(scenario(scene, int(dim), float(n))))
            c = count_pair_pass(codegen.generate(sim.plan))
            print(case, json.dumps({k: {kk: vv for kk, vv in v.items() if not kk.endswith("_list")} if isinstance(v, dict) else v for k, v in c.items()}, indent=1))
        return
    res: dict = {
        "commit": subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True).stdout.strip(),
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "threads": os.environ.get("NUMBA_NUM_THREADS"), "rounds": args.rounds,
        "cpu": next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")), "?"),
        "perf_counters": "perf stat: hardware events <not supported> in this VM (KVM): no branch-miss counts",
    }
    print("peaks ...", flush=True)
    res["peaks"] = peaks()
    print(json.dumps(res["peaks"]), flush=True)
    res["cases"] = {}
    for case in args.cases:
        r = measure_case(case, args.rounds, ["base", "base_exec", "traverse", "allin", "noscatter", "gather_kk", "nodiv"])
        r["roofline"] = analyse(r, res["peaks"])
        print(case, json.dumps(r["roofline"]), flush=True)
        res["cases"][case] = r
    Path(args.out).write_text(json.dumps(res, indent=1) + "\n")
    print("->", args.out)


if __name__ == "__main__":
    main()
