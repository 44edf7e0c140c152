"""``sphlab``: run, validate and inspect scenarios; talk to the service.

    sphlab run SCENARIO.json --out RESULT.h5
    sphlab validate SCENARIO.json
    sphlab info RESULT.h5
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from .cli_client import register as _register_client

app = typer.Typer(add_completion=False, no_args_is_help=True, help="sphlab: SPH for brittle solids, impacts and fracture")
console = Console(stderr=True)


def load_scenario(path: Path):
    """Parse and validate a scenario file; exits with the field-named errors on failure."""
    from pydantic import ValidationError

    from .schema import Scenario
    from .schema.errors import bare_message, scenario_errors

    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        console.print(f"[red]{path}: {exc}[/red]")
        raise typer.Exit(2)
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        for err in scenario_errors(exc, data):
            console.print(f"[red]{err['path'] or '(scenario)'}[/red]: {bare_message(err['msg'])}")
        raise typer.Exit(2)


def geometry_rejected(exc) -> None:
    """Exit 2 with a ``GeometryError`` (overlapping bodies, an empty deposit) named like a schema error."""
    from .schema.errors import bare_message

    console.print(f"[red]{'.'.join(str(p) for p in exc.loc)}[/red]: {bare_message(str(exc))}")
    raise typer.Exit(2)


@app.command()
def validate(scenario: Path = typer.Argument(..., help="scenario JSON file")):
    """Validate a scenario; print its physics plan and cost estimate."""
    from .particles import GeometryError, build_particles
    from .schema import estimate_cost, resolve_plan

    sc = load_scenario(scenario)
    try:
        ps = build_particles(sc)
    except GeometryError as exc:
        geometry_rejected(exc)
    plan = resolve_plan(sc)
    est = estimate_cost(sc)
    print(f"{scenario}: valid")
    print("effects: " + "; ".join(plan.effects()))
    print(f"particles: {ps.n}, steps ~ {est['steps']}, dt ~ {est['dt_estimate']:.3g} s, "
          f"estimated wall ~ {est['wall_seconds']:.3g} s, output ~ {est['output_bytes'] / 1e6:.3g} MB")


@app.command()
def run(
    scenario: Path = typer.Argument(..., help="scenario JSON file"),
    out: Path = typer.Option(..., "--out", "-o", help="result HDF5 file"),
    resume: Path | None = typer.Option(None, help="resume from the last snapshot of this earlier result"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar"),
):
    """Run a scenario and write its HDF5 result (with an XDMF sidecar for ParaView)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from .particles import GeometryError
    from .runner import RunControl, run_scenario

    sc = load_scenario(scenario)
    out.parent.mkdir(parents=True, exist_ok=True)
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
        console.print(f"[red]{result.error}[/red]")
        if result.diagnostic:
            console.print(json.dumps(result.diagnostic, indent=1))
        raise typer.Exit(1)


@app.command()
def info(result: Path = typer.Argument(..., help="result HDF5 file")):
    """Summarise a result file: particles, snapshots, energies, fragments, status."""
    from .io import summary

    s = summary(result)
    t = Table(title=str(result), show_header=False)
    for k, v in s.items():
        t.add_row(str(k), json.dumps(v, default=str) if not isinstance(v, str) else v)
    Console().print(t)


@app.command()
def fragments(
    result: Path = typer.Argument(..., help="result HDF5 file of a fracture run"),
    snapshot: int = typer.Option(-1, help="snapshot index (negative counts from the end)"),
    linking_length: float = typer.Option(1.0, help="friends-of-friends linking length in units of the median h"),
):
    """Fragments of one snapshot (recomputed from the file): count, largest fraction, N(>m)."""
    import numpy as np

    from .fracture.fragments import find_fragments
    from .io import ResultReader

    with ResultReader(result) as r:
        s = r.snapshot(snapshot, ["position", "mass", "velocity", "damage", "smoothing_length"])
        t = float(r.times()[snapshot])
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
