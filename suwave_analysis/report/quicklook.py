"""A quick look at any log the project reads (``suwave plot``), in the manner of PX4 Flight Review.

One offline HTML page: a summary per file (format, duration, messages per type, defects, modes and
events, text messages), then the standard panels, each built by one function from the plot-definition
list :data:`PLOTS` (attitude, rates, accelerations, vibration, battery, outputs, position), plus any
channel asked for. Every panel of every file shares one time axis (time since the start of each
file), so zooming one zooms all and several files stack for comparison. Series are decimated for
display (MinMaxLTTB, :mod:`.specs`); a binary DataFlash log is read chunk by chunk and each table keeps
only its per-bucket extremes as it comes in (:mod:`.decimate`), so a 100 MB log stays well under 300 MB
of memory. Nothing is computed beyond unit scaling and, for a quaternion attitude, the Euler angles.

>>> # html = quicklook_html([read("flight.BIN")], channels=["IMU[0].AccX"])
"""

from __future__ import annotations

import difflib
import html
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..data import Recording
from ..errors import ChannelNotFoundError
from .html_parts import CSP, CSS, HEAD_SCRIPT, SORT_SCRIPT, fmt, sortable, table
from .specs import figure_spec, panel, series

__all__ = ["PlotDef", "PLOTS", "EVENTS", "resolve_channel", "plot_specs", "summary_html", "quicklook_html",
           "wanted_tables", "display_keys", "write_quicklook"]

Source = tuple[str, str]  # (table regex, column regex), both full matches


@dataclass(frozen=True)
class PlotDef:
    """A standard panel: its title, what the y axis shows and where to find it, in order of preference.

    The first source whose table has matching numeric columns is drawn (other sources are the same
    quantity in another format); its series are split into one panel per unit.
    """

    key: str
    title: str
    y_label: str
    sources: tuple[Source, ...]
    max_series: int = 8
    drop_constant: bool = False


PLOTS: tuple[PlotDef, ...] = (
    PlotDef("attitude", "Attitude", "angle", (
        (r"ATT", r"Roll|Pitch|Yaw|DesRoll|DesPitch"), (r"ATTITUDE", r"roll|pitch|yaw"),
        (r"AHRS2|AHR2", r"(?i:roll|pitch|yaw)"), (r"vehicle_attitude", r"q\[[0-3]\]"),
        (r".*", r"orientation\.[xyzw]"))),
    PlotDef("rates", "Angular rates", "rate", (
        (r"RATE", r"R|P|Y|RDes|PDes|YDes"), (r"IMU(\[0\])?", r"Gyr[XYZ]"),
        (r"ATTITUDE", r"rollspeed|pitchspeed|yawspeed"), (r"vehicle_angular_velocity", r"xyz\[[0-2]\]"),
        (r"sensor_combined", r"gyro_rad\[[0-2]\]"), (r".*", r"angular_velocity\.[xyz]"),
        (r"gyro|accel", r"g_[xyz]|gyro_[xyz]"))),
    PlotDef("accel", "Accelerations", "acceleration", (
        (r"IMU(\[0\])?", r"Acc[XYZ]"), (r"RAW_IMU|SCALED_IMU\d?|HIGHRES_IMU", r"[xyz]acc"),
        (r"sensor_combined", r"accelerometer_m_s2\[[0-2]\]"), (r".*", r"linear_acceleration\.[xyz]"),
        (r"accel|SR\d+", r"a_[xyz]"), (r"thrust", r"acc_[xyz]"))),
    PlotDef("vibration", "Vibration", "vibration", (
        (r"VIBE(\[0\])?", r"Vibe[XYZ]"), (r"VIBRATION", r"vibration_[xyz]"),
        (r"vehicle_imu_status(\[0\])?", r"accel_vibration_metric|gyro_vibration_metric"))),
    PlotDef("battery", "Battery", "battery", (
        (r"BAT(\[0\])?|CURR|BATT", r"Volt|Curr"), (r"SYS_STATUS", r"voltage_battery|current_battery"),
        (r"battery_status(\[0\])?", r"voltage_v|current_a"), (r"BATTERY_STATUS", r"current_battery"),
        (r".*[Bb]attery.*", r"voltage|current"), (r"thrust", r"voltage|current"))),
    PlotDef("outputs", "Outputs (RC/servo, ESC)", "output", (
        (r"RCOU", r"C\d+"), (r"SERVO_OUTPUT_RAW", r"servo\d+_raw"), (r"actuator_outputs(\[0\])?", r"output\[\d+\]"),
        (r"ESC(\[\d+\])?", r"RPM"), (r"thrust", r"esc|speed|speed_optical"), (r"RCIN", r"C\d+"),
        (r"RC_CHANNELS", r"chan\d+_raw")), drop_constant=True),
    PlotDef("thrust", "Thrust and torque", "load", ((r"thrust", r"thrust|torque"),)),
    PlotDef("position", "GPS or pose", "position", (
        (r"GPS(\[0\])?", r"Lat|Lng|Alt"), (r"GPS_RAW_INT|GLOBAL_POSITION_INT", r"lat|lon|alt|relative_alt"),
        (r"vehicle_gps_position", r"lat|lon|alt"), (r"POS", r"Lat|Lng|Alt"),
        (r"LOCAL_POSITION_NED|vehicle_local_position", r"x|y|z"), (r".*", r"(pose\.)?pose\.position\.[xyz]"),
        (r".*", r"latitude|longitude|altitude"), (r"trajectories", r".*\.[xyz]"),
        (r".*joint_states", r"position\..*"))),
)


def _numeric(a: Any) -> bool:
    return isinstance(a, np.ndarray) and a.dtype.kind in "fiub" and a.ndim == 1


def _t0(rec: Recording) -> float:
    starts = [float(tb.t_s[0]) for tb in rec.tables.values() if len(tb) and np.isfinite(tb.t_s[0])]
    return min(starts) if starts else 0.0


def _quat_euler(q: Sequence[np.ndarray]) -> dict[str, np.ndarray]:
    w, x, y, z = (np.asarray(a, float) for a in q)
    return {"roll": np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)),
            "pitch": np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0)),
            "yaw": np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))}


def _find(rec: Recording, pdef: PlotDef) -> tuple[str, dict[str, tuple[np.ndarray, str]]] | None:
    for tab_re, col_re in pdef.sources:
        tre, cre = re.compile(tab_re), re.compile(col_re)
        for name in sorted(rec.tables):
            if not tre.fullmatch(name):
                continue
            tb = rec.tables[name]
            cols = {c: (np.asarray(v), tb.units.get(c, "")) for c, v in tb.columns.items()
                    if cre.fullmatch(c) and _numeric(np.asarray(v))}
            if pdef.drop_constant:
                cols = {c: v for c, v in cols.items() if np.nanmax(v[0]) > np.nanmin(v[0])} if len(tb) else {}
            if cols:
                if set(cols) == {"q[0]", "q[1]", "q[2]", "q[3]"}:
                    cols = {k: (v, "rad") for k, v in _quat_euler([cols[f"q[{i}]"][0] for i in range(4)]).items()}
                return name, dict(list(cols.items())[:pdef.max_series])
    return None


def _display(values: np.ndarray, unit: str) -> tuple[np.ndarray, str]:
    """PWM pulse widths (s) in µs; other units as :func:`~.specs.display_scale` shows them."""
    v = np.asarray(values, float)
    if unit == "s" and np.nanmax(np.abs(v), initial=0.0) < 0.01:
        return v * 1e6, "µs"
    return v, unit


def _panels_for(rec: Recording, label: str, pdef: PlotDef, t0: float) -> list[dict[str, Any]]:
    found = _find(rec, pdef)
    if found is None:
        return []
    name, cols = found
    t = np.asarray(rec.tables[name].t_s, float) - t0
    by_unit: dict[str, list[dict[str, Any]]] = {}
    for c, (v, unit) in cols.items():
        vals, u = _display(v, unit)
        by_unit.setdefault(u, []).append(series(c, t, vals))
    return [panel(f"{pdef.y_label}", u, ss, title=f"{label} · {pdef.title}: {name}", height=190)
            for u, ss in by_unit.items()]


def resolve_channel(rec: Recording, spec: str) -> tuple[str, str]:
    """``(table, column)`` of ``'IMU[0].AccX'`` or ``'IMU[0]/AccX'`` (table names may hold dots and slashes).

    Raises
    ------
    ChannelNotFoundError
        With the closest channel names of the file.
    """
    for i, ch in enumerate(spec):
        if ch in "./" and spec[:i] in rec.tables and spec[i + 1:] in rec.tables[spec[:i]].columns:
            return spec[:i], spec[i + 1:]
    names = [f"{t}.{c}" for t, tb in rec.tables.items() for c in tb.columns]
    close = difflib.get_close_matches(spec, names, n=5, cutoff=0.5)
    raise ChannelNotFoundError(f"{rec.path}: no channel {spec!r}; expected 'TABLE.COLUMN'"
                               + (f", e.g. {', '.join(close)}" if close else f" (tables: {', '.join(list(rec.tables)[:12])})"))


def _rows(rec: Recording, name: str) -> int:
    """Rows of a table as read (a decimated table knows them from ``meta["spans"]``)."""
    return int((rec.meta.get("spans") or {}).get(name, {}).get("n", len(rec.tables[name])))


def _fallback(rec: Recording, label: str, t0: float, n: int = 3) -> list[dict[str, Any]]:
    """The largest tables' numeric columns, for files no standard panel fits."""
    out = []
    for name in sorted(rec.tables, key=lambda k: -_rows(rec, k))[:n]:
        tb = rec.tables[name]
        cols = [c for c, v in tb.columns.items() if _numeric(np.asarray(v))][:6]
        if cols and len(tb) > 1:
            t = np.asarray(tb.t_s, float) - t0
            by_unit: dict[str, list[dict[str, Any]]] = {}
            for c in cols:
                vals, u = _display(tb.columns[c], tb.units.get(c, ""))
                by_unit.setdefault(u, []).append(series(c, t, vals))
            out += [panel("value", u, ss, title=f"{label} · {name}", height=190) for u, ss in by_unit.items()]
    return out


def plot_specs(recs: Sequence[Recording], channels: Sequence[str] = (),
               plots: Sequence[PlotDef] = PLOTS) -> dict[str, Any]:
    """One figure spec: the requested channels, then every standard panel, file after file per panel."""
    labels = [Path(r.path).name for r in recs]
    t0s = [_t0(r) for r in recs]
    panels: list[dict[str, Any]] = []
    for spec in channels:
        for r, label, t0 in zip(recs, labels, t0s):
            tab, col = resolve_channel(r, spec)
            tb = r.tables[tab]
            vals, u = _display(tb.columns[col], tb.units.get(col, ""))
            panels.append(panel(col, u, [series(f"{label}: {spec}", np.asarray(tb.t_s, float) - t0, vals)],
                                title=f"{label} · {spec}", height=190))
    for pdef in plots:
        for r, label, t0 in zip(recs, labels, t0s):
            panels += _panels_for(r, label, pdef, t0)
    for r, label, t0 in zip(recs, labels, t0s):
        if not any(p["title"].startswith(f"{label} ·") for p in panels):
            panels += _fallback(r, label, t0)
    return figure_spec("quicklook", ", ".join(labels), panels, x_label="time since the start of the file")


#: (table, column, what) of modes, events and text messages; these tables are never decimated
EVENTS: tuple[tuple[str, str, str], ...] = (
    ("MODE", "Mode", "mode"), ("EV", "Id", "event"), ("MSG", "Message", "message"),
    ("STATUSTEXT", "text", "message"), ("vehicle_status", "nav_state", "nav state"),
    ("HEARTBEAT", "custom_mode", "mode"))


def _events(rec: Recording, t0: float) -> list[tuple[float | None, str, str]]:
    """Modes, events and text messages with their time (s since the start), when the format has them."""
    out: list[tuple[float | None, str, str]] = []
    for name, col, what in EVENTS[:-1]:
        tb = rec.tables.get(name)
        if tb is None or col not in tb.columns:
            continue
        vals = np.asarray(tb.columns[col])
        prev = object()
        for t, v in zip(np.asarray(tb.t_s, float), vals):
            v = v.item() if hasattr(v, "item") else v
            if v != prev:
                out.append((t - t0, what, str(v)))
            prev = v
    if not any(w == "message" for _, w, _ in out):
        for m in list(rec.meta.get("messages_text") or rec.meta.get("logged_messages") or [])[:200]:
            out.append((None, "message", str(m)))
    if "HEARTBEAT" in rec.tables and "custom_mode" in rec.tables["HEARTBEAT"].columns:
        tb, prev = rec.tables["HEARTBEAT"], None
        for t, v in zip(np.asarray(tb.t_s, float), np.asarray(tb.columns["custom_mode"])):
            if v != prev:
                out.append((t - t0, "mode", f"custom_mode {int(v)}"))
            prev = v
    return out[:300]


def summary_html(rec: Recording) -> str:
    """The summary of one file: format, duration, messages per type, defects, modes and events."""
    e = lambda s: html.escape(str(s), quote=True)  # noqa: E731
    t0 = _t0(rec)
    ends = [float(tb.t_s[-1]) for tb in rec.tables.values() if len(tb) and np.isfinite(tb.t_s[-1])]
    duration = max(ends) - t0 if ends else 0.0
    size = Path(rec.path).stat().st_size if Path(rec.path).exists() else None
    counts = {name: int(rec.messages.get(name, _rows(rec, name))) for name in rec.tables}
    rates = rec.meta.get("rates_hz") or {}
    rows = [[n, c, rates[n] if n in rates else rec.tables[n].rate_hz, len(rec.tables[n].columns)]
            for n, c in counts.items()]
    shown = {str(tb.meta.get("message", n)) for n, tb in rec.tables.items()}
    rows += [[n, int(c), None, "not decoded"] for n, c in rec.messages.items() if n not in shown and n not in counts]
    rows.sort(key=lambda r: -r[1])
    out = [f'<h2 id="{e(Path(rec.path).name)}">{e(Path(rec.path).name)}</h2>',
           table(["", ""], [["format", f"{rec.format}" + (f" ({rec.meta['decoder']})" if rec.meta.get("decoder") else "")],
                            ["file size", f"{size / 1e6:.2f} MB" if size is not None else ""],
                            ["duration", f"{fmt(duration)} s"], ["message types / tables", len(rows)],
                            ["messages", sum(r[1] for r in rows)], ["defects", len(rec.defects)],
                            ["sha256", rec.sha256[:16] + "…"]])]
    out.append(f"<details><summary>Messages per type ({len(rows)})</summary>")
    out.append(sortable(["type", "messages", "rate [Hz]", "columns"], rows, [False, True, True, True]))
    out.append("</details>")
    if rec.defects:
        out.append(f"<details open><summary>Defects ({len(rec.defects)})</summary>")
        out.append(table(["kind", "where", "from [s]", "to [s]", "count", "message"],
                         ([d.kind, d.channel or d.location or "", None if d.t_start_s is None else d.t_start_s - t0,
                           None if d.t_end_s is None else d.t_end_s - t0, d.count, d.message]
                          for d in rec.defects[:200]), [False, False, True, True, True, False]))
        out.append("</details>")
    ev = _events(rec, t0)
    if ev:
        out.append(f"<details><summary>Modes, events and messages ({len(ev)})</summary>")
        out.append(table(["time [s]", "what", "value"], ([t, w, v] for t, w, v in ev), [True, False, False]))
        out.append("</details>")
    return "".join(out)


def quicklook_html(recs: Sequence[Recording], channels: Sequence[str] = (),
                   plots: Sequence[PlotDef] = PLOTS, title: str | None = None) -> str:
    """The quick-look page of one or more recordings (self-contained, offline, one Bokeh script)."""
    from .interactive import EMBED_SCRIPT, bokeh_js, embed_html, figure_items

    spec = plot_specs(recs, channels, plots)
    title = title or f"suwave plot: {spec['title']}"
    e = lambda s: html.escape(str(s), quote=True)  # noqa: E731
    fig = ""
    if spec["panels"]:
        item = figure_items([spec])[spec["id"]]
        height = sum(int(p["height"]) + 30 for p in spec["panels"])
        fig = (f'<h2 id="panels">Panels</h2><p class="small">{len(spec["panels"])} panels on one time axis '
               "(zoom or pan one, all follow; click a legend entry to hide its series; hover for values with "
               "units).</p>" + embed_html("quicklook", item, height))
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             f'<meta http-equiv="Content-Security-Policy" content="{CSP}">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">',
             f"<title>{e(title)}</title><style>{CSS}</style><script>{HEAD_SCRIPT}</script></head>",
             '<body data-figures-loaded="pending" data-script-errors="">', f"<h1>{e(title)}</h1>",
             *(summary_html(r) for r in recs), fig,
             f"<script>{bokeh_js()}</script>" if fig else "",
             f"<script>{SORT_SCRIPT}{EMBED_SCRIPT}</script></body></html>"]
    return "\n".join(p for p in parts if p)


def wanted_tables(channels: Sequence[str] = (), plots: Sequence[PlotDef] = PLOTS) -> Any:
    """``wanted(type_name) -> bool``: the message types the panels and ``channels`` can use.

    Catch-all table patterns (``.*``) are left out: a log whose reader honours the filter (DataFlash)
    names its types, and the fallback panels of a file no standard panel fits read every table.
    """
    pats = [re.compile(t) for pd in plots for t, _ in pd.sources if not re.fullmatch(t, "zz_no_such_table")]
    heads = {re.split(r"[.\[/]", c, maxsplit=1)[0] for c in channels}

    def wanted(name: str) -> bool:
        return name in heads or any(p.fullmatch(name) or p.fullmatch(f"{name}[0]") for p in pats)

    return wanted


def display_keys(channels: Sequence[str] = (), plots: Sequence[PlotDef] = PLOTS) -> Any:
    """``keys(table_name, table) -> columns`` the panels and ``channels`` draw from that table.

    Those are the columns :class:`~.decimate.BucketExtremes` keeps the extremes of; none for the event tables.

    Parameters
    ----------
    channels : sequence of str
        Extra channels asked for, as ``table.column`` or ``table/column``.
    plots : sequence of PlotDef
        The panel definitions whose ``sources`` (table and column patterns) are matched.

    Returns
    -------
    callable
        ``keys(name, table) -> list of str``: the table's numeric columns that a panel or ``channels`` draws
        (memoised per table name and column set).
    """
    pats = [(re.compile(t), re.compile(c)) for pd in plots for t, c in pd.sources]
    events = {name for name, _, _ in EVENTS}
    known: dict[tuple[str, tuple[str, ...]], list[str]] = {}  # asked again for every chunk of a table

    def keys(name: str, tab: Any) -> list[str]:
        key = (name, tuple(tab.columns))
        if name in events:
            return []
        if key not in known:
            out = [c for c, v in tab.columns.items() if _numeric(np.asarray(v))
                   and any(tre.fullmatch(name) and cre.fullmatch(c) for tre, cre in pats)]
            out += [spec[len(name) + 1:] for spec in channels if spec[:len(name)] == name
                    and spec[len(name):][:1] in (".", "/") and spec[len(name) + 1:] in tab.columns]
            known[key] = out
        return known[key]

    return keys


def _every_numeric(name: str, tab: Any) -> list[str]:
    """Keys for the fallback panels: every numeric column of a table that is not a mode or event table."""
    return [] if name in {n for n, _, _ in EVENTS} else [c for c, v in tab.columns.items() if _numeric(np.asarray(v))]


def _read(path: Path, format: str | None, channels: Sequence[str]) -> Recording:
    """Read a file; formats whose reader takes ``tables`` (DataFlash) decode only what the panels use, and
    those with a chunked reader (binary DataFlash) keep only what is drawn (:mod:`.decimate`)."""
    import inspect

    from ..ingest import registry
    from .decimate import BucketExtremes

    ing = registry.get(format) if format else registry.detect(path)
    if ing.name == "dataflash":
        from ..ingest.dataflash_stream import read_chunked as chunked

        rec = chunked(path, tables=wanted_tables(channels), reduce=BucketExtremes(display_keys(channels)))
        if any(_find(rec, pd) for pd in PLOTS) or channels:
            return rec
        return chunked(path, reduce=BucketExtremes(_every_numeric))
    if "tables" in inspect.signature(ing.read).parameters:
        rec = ing.read(path, tables=wanted_tables(channels))
        if any(_find(rec, pd) for pd in PLOTS) or channels:
            return rec
    return ing.read(path)


def write_quicklook(paths: Sequence[str | Path], out: str | Path | None = None, channels: Sequence[str] = (),
                    format: str | None = None) -> Path:
    """Read ``paths`` (any format the ingest registry detects) and write their quick-look page.

    Parameters
    ----------
    paths : sequence of path
        Log files; several are stacked on one time axis.
    out : path, optional
        The HTML file (default ``<first file's stem>.html`` in the current directory).
    channels : sequence of str
        Extra channels to draw first (``'IMU[0].AccX'``).
    format : str, optional
        Force an ingester by name instead of detecting each file's format.

    Returns
    -------
    Path
        The page written (atomically: a temporary file renamed).
    """
    recs = [_read(Path(p), format, channels) for p in paths]
    target = Path(out) if out is not None else Path.cwd() / f"{Path(paths[0]).stem}.html"
    page = quicklook_html(recs, channels)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(target.name + ".tmp")
    tmp.write_text(page, encoding="utf-8")
    tmp.replace(target)
    return target
