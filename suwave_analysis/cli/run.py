"""``suwave run PIPELINE``: run a declarative pipeline and write its report."""

from __future__ import annotations

from pathlib import Path

import click

from ._common import json_option, write_json


@click.command("run")
@click.argument("pipeline", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Output directory (default: reports/<pipeline name>/ under the current directory).")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Local worker processes, one thread each (default: min(2, CPUs)).")
@click.option("--scheduler", metavar="ADDRESS", default=None,
              help="Use a running dask scheduler (tcp://host:port) instead of a local cluster.")
@click.option("--force", is_flag=True, help="Recompute every step, ignoring cached results.")
@click.option("--catalogue", "catalogue", metavar="PATH", default=None,
              help="Results catalogue to append to (default: the pipeline's, else <out>/../catalogue.parquet; "
                   "'none' to skip).")
@click.option("--progress/--no-progress", default=None, help="Progress bar on stderr (default: on a terminal).")
@click.option("--static", "static", type=click.Choice(["png", "svg"]), default=None, is_flag=False,
              flag_value="png", help="Also write every figure as a static PNG (default) or SVG file under "
                                     "<out>/figures/, in the paper's style (default: the pipeline's report.static).")
@json_option
def command(pipeline: Path, out: Path | None, workers: int | None, scheduler: str | None, force: bool,
            catalogue: str | None, progress: bool | None, static: str | None, json_path: str | None) -> None:
    """Run PIPELINE (a pipelines/*.toml file): fits, comparisons and diagnoses per trial kind.

    Writes index.html (self-contained report), results.json and params.csv, and appends the fitted
    parameters to the results catalogue. Exit code 0 when everything ran, 1 when some trial or step
    failed or a result is flagged (a parameter on its bound, a window without its feature; all listed in the
    report), 2 when the pipeline itself is invalid.
    """
    if workers is not None and scheduler:
        raise click.UsageError("give --workers or --scheduler, not both")
    from ..pipeline import run_pipeline

    res = run_pipeline(pipeline, out=out, workers=workers, scheduler=scheduler, force=force,
                       progress=progress, catalogue=catalogue, static=static)
    summ = res.results["summary"]
    c = summ["counts"]
    click.echo(f"{res.results['pipeline']['name']}: {c['trials']} trials, {c['steps']} step results "
               f"({c['steps_failed']} failed, {c['steps_skipped']} skipped, {c['steps_cached']} cached) "
               f"in {res.results['run']['elapsed_s']:.1f} s", err=True)
    for line in summ["headline"]:
        click.echo(f"  {line}", err=True)
    for f in res.flags:
        click.echo(f"  flagged: {f['trial']} ({f['kind']} {f['step']}): {f['flag']}", err=True)
    for f in res.failures:
        what = " ".join(str(x) for x in (f["kind"], f["step"]) if x)
        click.echo(f"  failed: {f['trial']} ({what}): {(f['error'] or {}).get('message')}", err=True)
    click.echo(f"report: {res.index_html}", err=True)
    write_json(res.results, json_path)
    raise SystemExit(res.exit_code)
