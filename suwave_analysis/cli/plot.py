"""``suwave plot LOG...``: a quick look at any log the project reads (summary and standard panels)."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("plot")
@click.argument("logs", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("-o", "--out", "out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="HTML file to write (default: <first log's name>.html in the current directory).")
@click.option("--channel", "channels", multiple=True, metavar="TABLE.COLUMN",
              help="Also draw this channel, e.g. 'IMU[0].AccX' (repeatable; 'TABLE/COLUMN' works too).")
@click.option("--format", "fmt", default=None, metavar="NAME",
              help="Force an ingester (e.g. dataflash, tlog, ulog, mcap) instead of detecting the format.")
def command(logs: tuple[Path, ...], out: Path | None, channels: tuple[str, ...], fmt: str | None) -> None:
    """Write one offline HTML page for LOG... like PX4 Flight Review: per file a summary (duration,
    messages per type, defects, modes and events), then attitude, rates, accelerations, vibration,
    battery, outputs and position panels on one linked time axis (several files stack on it).
    """
    from ..report.quicklook import write_quicklook

    path = write_quicklook(list(logs), out, channels, fmt)
    click.echo(f"plot: {path}", err=True)
