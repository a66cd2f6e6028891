"""``suwave history PARAM``: a fitted parameter's trend across runs, from the results catalogue."""

from __future__ import annotations

from pathlib import Path

import click

from ..kinds.registry import kind_names
from ._common import json_option, write_json


@click.command("history")
@click.argument("param")
@click.option("--catalogue", "catalogue", type=click.Path(path_type=Path), default=Path("reports/catalogue.parquet"),
              show_default=True, help="The results catalogue (a Parquet dataset directory).")
@click.option("--kind", type=click.Choice(kind_names()), default=None,
              help="Only this trial kind.")
@click.option("--scope", type=click.Choice(["pooled", "trial"]), default=None,
              help="Only pooled (campaign) values or only per-trial values.")
@click.option("--step", type=click.Choice(["fit", "compare", "diagnose", "any"]), default=None,
              help="Only values from this step (default: the fit step when it has the parameter, else any).")
@click.option("--plot", "plot", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write the trend figure to this PNG.")
@json_option
def command(param: str, catalogue: Path, kind: str | None, scope: str | None, step: str | None,
            plot: Path | None, json_path: str | None) -> None:
    """Show PARAM (e.g. C_V, T_ss_N, tau_s) across campaigns and dates, as a table and a figure."""
    from rich.console import Console
    from rich.table import Table

    from ..errors import InputError
    from ..report.catalogue import history, read

    if not catalogue.exists():
        raise InputError(catalogue, found="no catalogue", expected="a catalogue written by `suwave run`")
    frame = history(catalogue, param, kind=kind, scope=scope, step=step)
    if frame.empty:
        known = sorted(set(read(catalogue)["param"]))
        shown = ", ".join(known[:30]) + (" ..." if len(known) > 30 else "")
        raise InputError(catalogue, found=f"no values of {param!r}", expected=f"one of {shown or 'none'}")
    table = Table(title=f"{param}: {len(frame)} values from {frame['run_id'].nunique()} runs")
    for col in ("date (UTC)", "pipeline", "campaign", "kind", "step", "scope", "trial", "value", "stderr",
                "95 % interval"):
        table.add_column(col, justify="right" if col in ("value", "stderr") else "left")

    def g(x: float) -> str:
        return "" if x != x else f"{x:.5g}"

    for r in frame.itertuples():
        ci = "" if r.ci95_lo != r.ci95_lo else f"[{g(r.ci95_lo)}, {g(r.ci95_hi)}]"
        table.add_row(f"{r.date_utc:%Y-%m-%d %H:%M}", r.pipeline, r.campaign, r.kind, r.step, r.scope,
                      r.trial if r.scope == "trial" else "", g(r.value), g(r.stderr), ci)
    if json_path != "-":
        console = Console()
        if not console.is_terminal:  # a pipe or a file: do not squeeze the table into 80 columns
            console = Console(width=160)
        console.print(table)
    if plot is not None:
        from ..report.figures_pipeline import history_figure
        fig = history_figure(frame, param)
        plot.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(plot, dpi=110)
        click.echo(f"figure: {plot}", err=True)
    records = frame.assign(date_utc=frame["date_utc"].map(lambda d: d.isoformat())).to_dict(orient="records")
    write_json({"param": param, "catalogue": str(catalogue), "values": records}, json_path)
