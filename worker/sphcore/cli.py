"""``sphlab``: run, validate and inspect scenarios; talk to the service.

    sphlab run SCENARIO.json --out RESULT.h5
    sphlab validate SCENARIO.json
    sphlab info RESULT.h5
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from .cli_client import register as _register_client

app = typer.Typer(add_completion=False, no_args_is_help=True, help="sphlab: SPH for brittle solids, impacts and fracture")
console = Console(stderr=True, soft_wrap=True)


def say(where, message: str) -> None:
    """One error line on stderr: the field (or file, or option) in red, the message as plain text."""
    console.print(f"[red]{escape(str(where))}[/red]: {escape(message)}")


def load_scenario(path: Path):
    """Parse and validate a scenario file; exits with the field-named errors on failure."""
    from pydantic import ValidationError

    from .schema import Scenario
    from .schema.errors import bare_message, scenario_errors

    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        say(path, str(exc))
        raise typer.Exit(2)
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        for err in scenario_errors(exc, data):
            say(err['path'] or '(scenario)', bare_message(err['msg']))
        raise typer.Exit(2)


def geometry_rejected(exc) -> None:
    """Exit 2 with a ``GeometryError`` (overlapping bodies, an empty deposit) named like a schema error."""
    from .schema.errors import bare_message

    for loc, msg in exc.problems:
        say(f"{'.'.join(str(p) for p in loc)}", f"{bare_message(msg)}")
    raise typer.Exit(2)


def check_size(sc, no_limits: bool) -> dict:
    """The scene's estimate from its geometry (no particle is built); exit 2 naming the field when it exceeds
    the service's limits or the memory available (``--no-limits`` lifts the service's limits, not memory)."""
    from .cost import available_memory_bytes, limit_violations, scene_estimate

    try:
        est = scene_estimate(sc)
    except (ValueError, OverflowError, ZeroDivisionError) as exc:
        say("(scenario)", f"cannot estimate this scenario: {exc}")
        raise typer.Exit(2)
    limits = {k: math.inf for k in ("max_particles", "max_steps", "max_sim_time", "max_output_bytes", "max_wall_seconds")} \
        if no_limits else None
    bad = limit_violations(sc, est, limits, available_memory_bytes())
    for path, msg in bad:
        say(path, msg)
    if bad:
        if not no_limits:
            console.print("(the service's limits; --no-limits lifts them for a local run)")
        raise typer.Exit(2)
    return est


NO_LIMITS = typer.Option(False, "--no-limits", help="do not apply the service's submission limits (memory is still checked)")


@app.command()
def validate(scenario: Path = typer.Argument(..., help="scenario JSON file"), no_limits: bool = NO_LIMITS):
    """Validate a scenario; print its physics plan and cost estimate."""
    from .particles import GeometryError, check_geometry
    from .schema import resolve_plan

    sc = load_scenario(scenario)
    est = check_size(sc, no_limits)
    try:
        check_geometry(sc)  # overlaps, empty bodies, deposits, slab by slab (no particle built)
    except GeometryError as exc:
        geometry_rejected(exc)
    plan = resolve_plan(sc)
    from .cost import plan_cached, scene_estimate

    cached = plan_cached(sc)
    est = scene_estimate(sc, cached=cached)
    print(f"{scenario}: valid")
    print("effects: " + "; ".join(plan.effects()))
    print(f"particles: {est['particles']:,}, memory ~ {est['memory']['peak_bytes'] / 2**20:.0f} MiB")
    print(format_estimate(est))


def format_estimate(est: dict) -> str:
    lo, hi = est.get("wall_seconds_range", (est["wall_seconds"], est["wall_seconds"]))
    steps = est.get("steps_range", (est["steps"], est["steps"]))
    st = f"{steps[0]:,}" if steps[0] == steps[1] else f"{steps[0]:,}-{steps[1]:,}"
    out = (f"steps ~ {st} (dt ~ {est['dt_estimate']:.3g} s, set by {est.get('dt_criterion', 'courant')}), "
           f"wall ~ {_seconds(est['wall_seconds'])} (range {_seconds(lo)} - {_seconds(hi)}")
    if est.get("compile_seconds"):
        out += f", compiling the plan {_seconds(est['compile_seconds'])} if it is not cached"
    out += ")"
    if est.get("threads"):
        out += f" on {est['threads']} thread{'s' if est['threads'] > 1 else ''}"
    return out + f", output ~ {est['output_bytes'] / 1e6:.3g} MB"


def _seconds(s: float) -> str:
    if s < 60:
        return f"{s:.2g} s"
    if s < 3600:
        return f"{int(s // 60)} min {int(s % 60):02d} s"
    return f"{s / 3600:.3g} h"


@app.command()
def run(
    scenario: Path = typer.Argument(..., help="scenario JSON file"),
    out: Path = typer.Option(..., "--out", "-o", help="result HDF5 file"),
    resume: Path | None = typer.Option(None, help="resume from the last snapshot of this earlier result"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar"),
    overwrite: bool = typer.Option(False, "--overwrite", help="replace an existing --out file"),
    no_limits: bool = NO_LIMITS,
):
    """Run a scenario and write its HDF5 result (with an XDMF sidecar for ParaView)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from .particles import GeometryError
    from .runner import RunControl, run_scenario

    sc = load_scenario(scenario)
    if resume is not None and not resume.is_file():
        say("--resume", f"{resume} is not a file")
        raise typer.Exit(2)
    if resume is not None and out.exists() and out.resolve() == resume.resolve():
        say("--out", f"{out} is the --resume file; write the resumed run to another file")
        raise typer.Exit(2)
    if out.is_dir():
        say("--out", f"{out} is a directory; give a file name")
        raise typer.Exit(2)
    if out.exists() and not overwrite:
        say("--out", f"{out} exists; choose another file or pass --overwrite to replace it")
        raise typer.Exit(2)
    check_size(sc, no_limits)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        if out.exists():
            out.unlink()
    except OSError as exc:
        say("--out", f"cannot write {out}: {exc.strerror or exc}")
        raise typer.Exit(2)
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.fields[info]}"),
        TimeRemainingColumn(),
        console=console,
        disable=quiet,
    ) as bar:
        task = bar.add_task(sc.name, total=sc.time.t_end, info="compiling")

        def progress(p):
            bar.update(task, completed=p["time"], info=f"step {p['step']}  t = {p['time']:.4g} s  dE/E = {p['energy_error']:.2e}")

        try:  # the particles are built (and the geometry checked) before the result file is created
            result = run_scenario(sc, out, control=RunControl(on_progress=progress), resume_from=resume)
        except GeometryError as exc:
            bar.stop()
            geometry_rejected(exc)
        except (OSError, ValueError, KeyError, MemoryError) as exc:  # unreadable resume file, full disk, ...
            bar.stop()
            say("run failed", f"{type(exc).__name__}: {exc}")
            raise typer.Exit(1)
    c, a = result.cost, result.accuracy
    print(f"{result.status}: {result.n_particles} particles, {result.steps} steps, t = {result.time:.6g} s, {result.snapshots} snapshots -> {out}")
    print(f"cost: wall {c['wall_seconds']:.2f} s (compile {c['compile_seconds']:.2f}, setup {c['setup_seconds']:.2f}, "
          f"stepping {c['stepping_seconds']:.2f}, output {c['output_seconds']:.2f}); {c['particle_steps_per_second']:.3g} particle-steps/s; "
          f"peak memory {c['peak_memory_bytes'] / 2**20:.0f} MiB")
    print(f"accuracy: energy error {a['energy_error']:.2e}, momentum drift {a['momentum_drift']:.2e}, "
          f"angular momentum drift {a['angular_momentum_drift']:.2e}, max density change per step {a['max_density_change']:.2e}")
    if a.get("reference_error"):
        print("reference: " + json.dumps(a["reference_error"]))
    if result.status != "succeeded":
        console.print(f"[red]{escape(str(result.error))}[/red]")
        if result.diagnostic:
            console.print(escape(json.dumps(result.diagnostic, indent=1)))
        raise typer.Exit(1)


def open_result(result: Path):
    """Exit 2 with a sentence when ``result`` is not a readable sphlab HDF5 file."""
    if not result.is_file():
        say(result, "no such file")
        raise typer.Exit(2)


@app.command()
def info(
    result: Path = typer.Argument(..., help="result HDF5 file"),
    as_json: bool = typer.Option(False, "--json", help="the whole summary as JSON (for scripts)"),
):
    """Summarise a result file: particles, snapshots, status, cost, accuracy, energies, fragments."""
    from .io import summary

    open_result(result)
    try:
        from .io import ResultReader

        s = summary(result)
        with ResultReader(result) as r:
            s["scenario_name"] = r.scenario.get("name", "")
    except Exception as exc:  # not HDF5, not a sphlab result, truncated
        say(result, f"not a readable sphlab result ({type(exc).__name__}: {exc})")
        raise typer.Exit(2)
    if as_json:
        print(json.dumps(s, indent=1, default=_jsonable))
        return
    print(format_summary(s))


def _jsonable(v):
    try:
        import numpy as np

        if isinstance(v, np.generic):
            return v.item()
        if isinstance(v, np.ndarray):
            return v.tolist()
    except ImportError:  # pragma: no cover
        pass
    return str(v)


def format_summary(s: dict) -> str:
    """The readable ``sphlab info`` text of an ``io.summary`` dict."""
    attrs = s.get("attrs", {})
    lines = [f"{s['path']}"]
    name = s.get("scenario_name", "")
    status = s.get("status") or attrs.get("status") or "unknown"
    lines.append(f"  scenario   {name or '?'} ({s['dim']}D), status {status}")
    if attrs.get("error"):
        lines.append(f"  error      {attrs['error']}")
    times = s.get("times") or []
    span = f", t = {times[0]:.4g} .. {times[-1]:.4g} s" if times else ""
    steps = s.get("steps") or []
    lines.append(f"  particles  {s['n_particles']:,}, {s['n_snapshots']} snapshots{span}"
                 + (f", {steps[-1]:,} steps" if steps else "") + f", {s['precision']}")
    fields = s.get("fields") or {}
    lines.append("  fields     " + ", ".join(fields))
    cost = attrs.get("cost") or {}
    if cost:
        lines.append(f"  cost       wall {cost.get('wall_seconds', 0):.3g} s (compile {cost.get('compile_seconds', 0):.3g}, "
                     f"stepping {cost.get('stepping_seconds', 0):.3g}, output {cost.get('output_seconds', 0):.3g}) on "
                     f"{cost.get('threads', '?')} thread(s); peak memory {cost.get('peak_memory_bytes', 0) / 2**20:.0f} MiB")
    acc = attrs.get("accuracy") or {}
    if acc:
        lines.append(f"  accuracy   energy error {acc.get('energy_error', float('nan')):.3g}, momentum drift "
                     f"{acc.get('momentum_drift', float('nan')):.3g}, angular momentum drift "
                     f"{acc.get('angular_momentum_drift', float('nan')):.3g}")
        if acc.get("boundary_work") is not None:
            lines.append(f"  boundaries work done {acc['boundary_work']:.4g} J, impulse "
                         f"{', '.join(f'{x:.4g}' for x in acc.get('boundary_impulse', []))} N s")
        ref = acc.get("reference_error")
        if ref:
            lines.append("  reference  " + ", ".join(f"{k} {v:.4g}" if isinstance(v, (int, float)) else f"{k} {v}"
                                                     for k, v in ref.items()))
    ser = s.get("series") or {}
    if "total_energy" in ser:
        e0, e1 = ser["total_energy"]["first"], ser["total_energy"]["last"]
        lines.append(f"  energy     total {e0:.6g} -> {e1:.6g} J")
    fr = s.get("fragments")
    if fr:
        lines.append(f"  fragments  {fr['count']} at snapshot {fr['snapshot']}, largest fraction {fr['largest_fraction']:.4g}")
    diag = s.get("diagnostic")
    if diag:
        lines.append(f"  diagnostic {diag.get('message', diag) if isinstance(diag, dict) else diag}")
    return "\n".join(lines)


@app.command()
def plan(
    scenario: Path = typer.Argument(..., help="scenario JSON file with an analytic reference"),
    error: float | None = typer.Option(None, "--error", help="target relative error of the reference's metric, e.g. 0.01"),
    budget: float | None = typer.Option(None, "--budget", help="wall-time budget [s]: the finest resolution that fits"),
    threads: int = typer.Option(1, "--threads", min=1, help="threads the run will use"),
    write: Path | None = typer.Option(None, "--write", help="write the proposed scenario to this JSON file"),
    as_json: bool = typer.Option(False, "--json", help="the proposal as JSON"),
):
    """Propose the resolution for an error target (or a time budget): dx, predicted error and cost, confidence."""
    from .study import plan_resolution

    sc = load_scenario(scenario)
    if (error is None) == (budget is None):
        say("--error/--budget", "give one of them")
        raise typer.Exit(2)
    try:
        p = plan_resolution(sc, error=error, budget=budget, threads=threads)
    except ValueError as exc:
        msg = str(exc)
        where, _, rest = msg.partition(": ")
        say({"error": "--error", "budget": "--budget"}.get(where, where), rest or msg)
        raise typer.Exit(2)
    if write is not None:
        write.write_text(json.dumps(p["scenario"], indent=1))
    if as_json:
        print(json.dumps({k: v for k, v in p.items() if k != "scenario" or write is None}, indent=1, default=list))
        return
    lo, hi = p["predicted_error_range"]
    wlo, whi = p["wall_seconds_range"]
    print(f"{scenario}: {p['reference']} ({p['metric']})")
    print(f"  resolution.dx = {p['dx']:.4g} m ({p['dx_factor']:.3g} x the scene's), {p['particles']:,} particles, ~{p['steps']:,} steps")
    print(f"  predicted error {p['predicted_error']:.3g} (range {lo:.3g} - {hi:.3g}); order {p['order']:.2f}, floor {p['error_floor']:.3g}")
    print(f"  predicted wall {_seconds(p['wall_seconds'])} (range {_seconds(wlo)} - {_seconds(whi)}) on {p['threads']} thread(s)")
    print(f"  confidence {p['confidence']}: " + "; ".join(p["notes"]))
    if write is not None:
        print(f"  scenario written to {write}")


@app.command()
def fragments(
    result: Path = typer.Argument(..., help="result HDF5 file of a fracture run"),
    snapshot: int = typer.Option(-1, help="snapshot index (negative counts from the end)"),
    linking_length: float = typer.Option(1.0, help="friends-of-friends linking length in units of the median h"),
):
    """Fragments of one snapshot (recomputed from the file): count, largest fraction, N(>m)."""
    import numpy as np

    from .physics.fracture.fragments import find_fragments
    from .io import ResultReader

    open_result(result)
    try:
        with ResultReader(result) as r:
            if not -r.n_snapshots <= snapshot < r.n_snapshots:
                say("--snapshot", f"{snapshot} is not one of the file's {r.n_snapshots} snapshots")
                raise typer.Exit(2)
            if "damage" not in r.fields:
                say(result, "not a fracture run (no damage field)")
                raise typer.Exit(2)
            s = r.snapshot(snapshot, ["position", "mass", "velocity", "damage", "smoothing_length"])
            t = float(r.times()[snapshot])
    except typer.Exit:
        raise
    except Exception as exc:
        say(result, f"not a readable sphlab result ({type(exc).__name__}: {exc})")
        raise typer.Exit(2)
    fr = find_fragments(s["position"], s["mass"], s["velocity"], s["damage"], linking_length * float(np.median(s["smoothing_length"])))
    m, n_ge = fr.cumulative_distribution()
    print(f"t = {t:.6g} s: {fr.count} fragments, largest fraction {fr.largest_fraction:.4f}")
    t = Table("rank", "mass (kg)", "N(>=m)", "|v_com| (m/s)")
    for k in range(min(fr.count, 20)):
        t.add_row(str(k + 1), f"{m[k]:.4g}", str(int(n_ge[k])), f"{float(np.linalg.norm(fr.com_velocities[k])):.4g}")
    Console().print(t)


_register_client(app)  # service client commands: submit, jobs, fetch, study


def main():  # pragma: no cover
    sys.exit(app())


if __name__ == "__main__":  # pragma: no cover
    main()
