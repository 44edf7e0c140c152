"""HTTP client commands for scripts: ``sphlab submit``, ``sphlab jobs``, ``sphlab fetch``.

The lead's ``sphcore/cli.py`` calls ``register(app)``.  Server and token come from
``--url/--token`` or ``SPHLAB_URL`` / ``SPHLAB_TOKEN``.  Imports httpx/typer/rich only (no numba).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Optional

import typer

URL_HELP = "server URL (env SPHLAB_URL, default http://127.0.0.1:8000)"
TOKEN_HELP = "API token (env SPHLAB_TOKEN)"


def _client(url: str | None, token: str | None):
    import httpx

    url = (url or os.environ.get("SPHLAB_URL") or "http://127.0.0.1:8000").rstrip("/")
    token = token or os.environ.get("SPHLAB_TOKEN")
    if not token:
        typer.echo("error: no token; pass --token or set SPHLAB_TOKEN", err=True)
        raise typer.Exit(2)
    return httpx.Client(base_url=url + "/api/v1", headers={"Authorization": f"Bearer {token}"}, timeout=60)


def _fail(r) -> None:
    try:
        detail = r.json().get("detail")
    except ValueError:
        detail = r.text
    if isinstance(detail, list):
        for e in detail:
            typer.echo(f"error: {e.get('path') or '.'.join(map(str, e.get('loc', [])))}: {e.get('msg')}", err=True)
    else:
        typer.echo(f"error {r.status_code}: {detail}", err=True)
    raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    @app.command("submit")
    def submit(scenario: Path = typer.Argument(..., exists=True, dir_okay=False, help="scenario JSON file"),
               name: Optional[str] = typer.Option(None, help="job name"),
               tag: list[str] = typer.Option([], "--tag", "-t", help="tag (repeatable)"),
               wait: bool = typer.Option(False, "--wait", help="follow progress until the job ends"),
               url: Optional[str] = typer.Option(None, "--url", help=URL_HELP),
               token: Optional[str] = typer.Option(None, "--token", help=TOKEN_HELP)):
        """Submit a scenario; with --wait show a progress bar and exit 0 only if it succeeded."""
        sc = json.loads(scenario.read_text())
        body = {"scenario": sc, "tags": tag}
        if name:
            body["name"] = name
        with _client(url, token) as c:
            r = c.post("/jobs", json=body)
            if r.status_code != 201:
                _fail(r)
            job = r.json()
            typer.echo(job["id"])
            if not wait:
                return
            _follow(c, job)

    @app.command("jobs")
    def jobs(status: Optional[str] = typer.Option(None, help="queued|running|succeeded|failed|cancelled"),
             owner: Optional[str] = typer.Option(None), tag: Optional[str] = typer.Option(None),
             q: Optional[str] = typer.Option(None, help="name contains"),
             limit: int = typer.Option(20), as_json: bool = typer.Option(False, "--json"),
             url: Optional[str] = typer.Option(None, "--url", help=URL_HELP),
             token: Optional[str] = typer.Option(None, "--token", help=TOKEN_HELP)):
        """List jobs (newest first)."""
        params = {k: v for k, v in dict(status=status, owner=owner, tag=tag, q=q, limit=limit).items() if v is not None}
        with _client(url, token) as c:
            r = c.get("/jobs", params=params)
            if r.status_code != 200:
                _fail(r)
            data = r.json()
        if as_json:
            typer.echo(json.dumps(data, indent=2))
            return
        from rich.console import Console
        from rich.table import Table

        t = Table(title=f"{len(data['items'])} of {data['total']} jobs")
        for col in ("id", "name", "owner", "status", "particles", "wall s", "energy err", "created"):
            t.add_column(col)
        for j in data["items"]:
            t.add_row(j["id"], j["name"], j["owner"], j["status"], str(j.get("n_particles") or ""),
                      f"{j['wall_seconds']:.1f}" if j.get("wall_seconds") else "",
                      f"{j['energy_error']:.2e}" if j.get("energy_error") is not None else "", j["created_at"][:19])
        Console().print(t)

    @app.command("fetch")
    def fetch(job: str = typer.Argument(..., help="job id"),
              out: Optional[Path] = typer.Option(None, "-o", "--out", help="file (default <job>.h5)"),
              url: Optional[str] = typer.Option(None, "--url", help=URL_HELP),
              token: Optional[str] = typer.Option(None, "--token", help=TOKEN_HELP)):
        """Download a job's HDF5 result."""
        out = out or Path(f"{job}.h5")
        with _client(url, token) as c, c.stream("GET", f"/jobs/{job}/result.h5") as r:
            if r.status_code != 200:
                r.read()
                _fail(r)
            tmp = out.with_suffix(out.suffix + ".part")
            with open(tmp, "wb") as f:
                for chunk in r.iter_bytes(1 << 20):
                    f.write(chunk)
            tmp.replace(out)
        typer.echo(str(out))

    _register_study(app)


def _register_study(app: typer.Typer) -> None:
    @app.command("study")
    def study(spec: Path = typer.Argument(..., exists=True, dir_okay=False, help="study JSON file (base scenario + axes)"),
              wait: bool = typer.Option(False, "--wait", help="wait for every run, then print the table"),
              local: bool = typer.Option(False, "--local", help="run the study in this process (no server)"),
              out: Path = typer.Option(Path("study-runs"), "--out", help="with --local: folder for the runs' HDF5 files"),
              estimate_only: bool = typer.Option(False, "--estimate", help="only predict each run's wall time (in process)"),
              csv_out: Optional[Path] = typer.Option(None, "--csv", help="also write the table as CSV"),
              tag: list[str] = typer.Option([], "--tag", "-t", help="tag for every run (repeatable)"),
              url: Optional[str] = typer.Option(None, "--url", help=URL_HELP),
              token: Optional[str] = typer.Option(None, "--token", help=TOKEN_HELP)):
        """Submit a study (its runs fan out over the workers); with --wait print the table of error against cost."""
        from pydantic import ValidationError

        from .study import Study, format_table, table_csv

        try:
            st = Study.model_validate(json.loads(spec.read_text()))
        except (ValidationError, json.JSONDecodeError) as exc:
            typer.echo(f"error: {spec}: {exc}", err=True)
            raise typer.Exit(2)
        if estimate_only or local:
            from .study import coarsest, predict, probe_cost, run_local

            if estimate_only:
                probe = probe_cost(coarsest(st))
                typer.echo(f"probe: {probe['seconds_per_particle_step']:.3g} s per particle-step "
                           f"({probe['n_particles']} particles, {probe['steps']} steps)")
                total = 0.0
                for p in predict(st, probe):
                    total += p["predicted_wall_seconds"]
                    typer.echo(f"  {p['params']}: {p['n_particles']} particles x {p['steps']} steps -> "
                               f"~{p['predicted_wall_seconds']:.1f} s")
                typer.echo(f"total ~{total:.1f} s")
                return
            res = run_local(st, out, log=lambda m: typer.echo(m, err=True))
            table = res["table"]
        else:
            with _client(url, token) as c:
                r = c.post("/studies", json={"study": json.loads(spec.read_text()), "tags": tag})
                if r.status_code != 201:
                    _fail(r)
                s = r.json()
                typer.echo(s["id"])
                if not wait:
                    return
                while s["status"] == "running":
                    time.sleep(1.0)
                    s = c.get(f"/studies/{s['id']}").json()
                    done = sum(1 for x in s["runs"] if x["status"] not in ("queued", "running"))
                    typer.echo(f"\r{done}/{s['n_runs']} runs done", nl=False, err=True)
                typer.echo("", err=True)
                table = s["table"]
                if table is None:
                    typer.echo(f"error: {s.get('error') or 'no table'}", err=True)
                    raise typer.Exit(1)
        typer.echo(format_table(table))
        if csv_out:
            csv_out.write_text(table_csv(table))
        if table["n_succeeded"] < table["n_runs"]:
            raise typer.Exit(1)


def _follow(c, job) -> None:
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    jid = job["id"]
    t_end = float(job["scenario"]["time"]["t_end"])
    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
                  TimeRemainingColumn(), transient=False) as bar:
        task = bar.add_task("queued", total=t_end)
        while True:
            j = c.get(f"/jobs/{jid}").json()
            p = j.get("progress") or {}
            bar.update(task, completed=min(float(p.get("time") or 0.0), t_end),
                       description=f"{j['status']} step {p.get('step', 0)}")
            if j["status"] in ("succeeded", "failed", "cancelled"):
                break
            time.sleep(0.5)
    typer.echo(f"{j['status']}" + (f": {j['error']}" if j.get("error") else ""))
    if j["status"] != "succeeded":
        raise typer.Exit(1)


def main() -> None:  # standalone: python -m sphcore.cli_client ...
    app = typer.Typer(help="sphlab HTTP client")
    register(app)
    app()


if __name__ == "__main__":
    main()
