"""``suwave ingest PATH...``: read recordings and campaigns; print channels, defects and resolved sidecars."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from ..errors import SuwaveError
from ..ingest.campaign import iter_data_files, parse_overrides, read_recording, resolve_config, split_selector
from ..ingest.channels import FLIGHT_FORMATS
from ..ingest.segments import find_segments, refusal, select
from ._common import json_option, segment_option, write_json

_MAX_ROWS = 60  # channels/defects shown per file in the human output (JSON has them all)


def ingest_file(path: Path, format: str | None = None, overrides: dict[str, Any] | None = None,
                segments: bool = False, segment: str | None = None, plot_dir: Path | None = None) -> dict[str, Any]:
    """The ``--json`` record of one file: ``Recording.summary()`` plus the resolved ``config``.

    A flight log also gets ``"analysed"``: which source fed each standard analysed channel; with
    ``segments`` (or a ``segment`` selector, or a ``LOG#SELECTOR`` path) ``"segments"``: the trials cut
    from it (name, kind, window, entry speed and its source), or ``"refused"``: why there are none.

    Raises
    ------
    SuwaveError
        The file (or its sidecar) cannot be read.
    """
    path, sel = split_selector(path)
    segment = sel or segment  # a path's own #SELECTOR wins, as in every command
    res = resolve_config(path, overrides, require_kind=False)
    rec = read_recording(path, res.config, format=format, sources=res.sources)
    out = rec.summary()
    if rec.format in FLIGHT_FORMATS:
        out["analysed"] = dict(rec.meta.get("channel_sources", {}))
        if segments or segment:
            found = find_segments(rec, path.stem)
            chosen = select(found, segment or res.config.get("segment"))
            out["segments"] = [s.to_dict() for s in chosen]
            if not found:
                out["refused"] = refusal(rec)
            if plot_dir is not None:
                from ..report.figures_segments import segment_timeline_figure

                plot_dir.mkdir(parents=True, exist_ok=True)
                fig_path = plot_dir / f"{path.stem}_segments.png"
                why = f"not chosen by the selector {segment or res.config.get('segment')!r}"
                status = {s.name: ("" if s in chosen else why) for s in found}
                segment_timeline_figure(rec, found, status=status).savefig(fig_path, dpi=100)
                out["figure"] = str(fig_path)
    out["kind"] = res.kind or rec.kind
    config = {k: (dict(v) if isinstance(v, dict) else v) for k, v in res.config.items()}
    out["config"] = config
    out["sources"] = dict(res.sources)
    out["vehicle"] = dict(res.vehicle)
    out["sidecar"] = str(res.sidecar) if res.sidecar else None
    out["campaign"] = str(res.campaign) if res.campaign else None
    return out


def _fmt(x: Any, digits: int = 6) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


class _Out:
    """Plain lines to stdout (or stderr when the JSON goes to stdout); rich is not needed for this output
    and its import would cost a sixth of the command's start-up."""

    def __init__(self, err: bool) -> None:
        self.err = err

    def print(self, text: str = "", **_: Any) -> None:
        click.echo(text, err=self.err)


def _columns(header: tuple[str, ...], rows: list[tuple[str, ...]], left: int = 2) -> list[str]:
    """Rows as text columns two spaces apart: the first ``left`` columns left-aligned, the others right."""
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    return ["  ".join(c.ljust(w) if i < left else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))).rstrip()
            for r in [header, *rows]]


def _print_file(console: Any, rec: dict[str, Any]) -> None:
    console.print(f"{rec['path']}  format={rec['format']}  kind={rec['kind'] or '-'}")
    # samples and rate are the table's (rows, median time step); valid counts finite samples, whose
    # first and last times are start and end
    chans = rec["channels"]
    rows = [(c["name"], c["unit"], str(c["n"]), str(c.get("n_valid", c["n"])), _fmt(c["rate_hz"]), _fmt(c["t0_s"]),
             _fmt(c["t1_s"])) for c in chans[:_MAX_ROWS]]
    for line in _columns(("channel", "unit", "samples", "valid", "rate [Hz]", "start [s]", "end [s]"), rows):
        console.print(line)
    if len(chans) > _MAX_ROWS:
        console.print(f"  ... {len(chans) - _MAX_ROWS} more channels (see --json)")
    defects = rec["defects"]
    if defects:
        console.print(f"  defects ({len(defects)}):")
        for d in defects[:_MAX_ROWS]:
            where = f" [{d['location']}]" if d.get("location") else ""
            console.print(f"    {d['kind']}: {d['message']}{where}", markup=False)
        if len(defects) > _MAX_ROWS:
            console.print(f"    ... {len(defects) - _MAX_ROWS} more (see --json)")
    else:
        console.print("  defects: none")
    if rec.get("analysed"):
        console.print("  analysed channels:")
        for ch, info in rec["analysed"].items():
            console.print(f"    {ch:<18} <- {info['source']}  [{info['how']}]", markup=False)
    if "segments" in rec:
        if rec.get("refused"):
            console.print(f"  segments: none (refused: {rec['refused']})", markup=False)
        else:
            console.print(f"  segments ({len(rec['segments'])}):")
        for sg in rec["segments"]:
            extra = ""
            if "entry_speed_mps" in sg:
                extra = f"  entry {sg['entry_speed_mps']:.3f} m/s ({sg['entry_speed_source']})"
            elif "entry_speed_source" in sg:  # a drop segment whose log holds no speed
                extra = f"  entry speed: {sg['entry_speed_source']}"
            console.print(f"    {sg['name']:<28} {sg['kind']:<8} {sg['t0_s']:.3f} .. {sg['t1_s']:.3f} s{extra}",
                          markup=False)
    console.print("  config:")
    for key, value in rec["config"].items():
        if key == "markers":
            value = ", ".join(f"{n}({m['body']})" for n, m in value.items())
        src = rec["sources"].get(key, "")
        console.print(f"    {key} = {value!r}  [{src}]" if key != "markers" else f"    markers = {value}  [{src}]",
                      markup=False)
    for key, value in rec["vehicle"].items():
        console.print(f"    vehicle.{key} = {value!r}  [{rec['sources'].get('vehicle.' + key, '')}]", markup=False)
    console.print()


@click.command("ingest")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--format", "format_", metavar="NAME", default=None,
              help="Force an ingester by name instead of detecting it from content.")
@click.option("--set", "set_", metavar="KEY=VALUE", multiple=True,
              help="Override a sidecar key for every file (repeatable): mass_kg=0.6, kind=impact, vehicle.T_ss=8.3.")
@click.option("--segments", "list_segments", is_flag=True,
              help="Flight logs: list the trials cut from each log (<log>#<kind><n>, time window, entry speed).")
@segment_option("Implies --segments.")
@click.option("--plot", "plot_dir", type=click.Path(path_type=Path, file_okay=False), default=None,
              metavar="DIR", help="Flight logs: save each log's segments on its timeline as DIR/<log>_segments.png.")
@json_option
def command(paths: tuple[Path, ...], format_: str | None, set_: tuple[str, ...], list_segments: bool,
            segment: str | None, plot_dir: Path | None, json_path: str | None) -> None:
    """Read recordings (files, or campaign directories searched recursively).

    Prints, per file, the detected format, every channel (name, unit, samples and rate of its table,
    valid samples, start and end of the valid samples), the defects found and the resolved sidecar
    configuration with the source of each key (``--set`` values win over sidecars and campaign.toml). A file that fails is reported in one line and the exit code is
    2 at the end; the other files still print. A flight log also shows which log channel fed each analysed
    channel, and with ``--segments`` the trials cut from it (``LOG#SELECTOR`` paths choose segments too).
    """
    console = _Out(err=json_path == "-")
    files: list[Path] = []
    failures: list[dict[str, str]] = []
    for p in paths:
        try:
            files.extend(iter_data_files([p]))
        except SuwaveError as exc:
            failures.append({"path": str(p), "error": str(exc), "type": type(exc).__name__})
            click.echo(f"error: {exc}", err=True)
    if format_:
        from ..ingest import registry

        registry.get(format_)  # unknown format name: one error for the whole command
    overrides = parse_overrides(set_) if set_ else None
    records = []
    for f in files:
        try:
            rec = ingest_file(f, format_, overrides, segments=list_segments or plot_dir is not None,
                              segment=segment, plot_dir=plot_dir)
        except SuwaveError as exc:
            failures.append({"path": str(f), "error": str(exc), "type": type(exc).__name__})
            click.echo(f"error: {exc}", err=True)
            continue
        records.append(rec)
        if json_path != "-":
            _print_file(console, rec)
    if not files and not failures:
        msg = f"{', '.join(map(str, paths))}: no data files found (TOML sidecars, campaign.toml and notes are skipped)"
        click.echo(f"error: {msg}", err=True)
        failures.append({"path": " ".join(map(str, paths)), "error": msg, "type": "InputError"})
    write_json({"files": records, "failures": failures}, json_path)
    if failures:
        raise SystemExit(2)
