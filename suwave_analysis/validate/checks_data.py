"""Data checks: is this recording fit to be analysed? (See ``docs/validate.md`` for every threshold.)"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..data import Table
from ..ingest.timing import flat_top_runs, rail_stands_out
from ..kinds.registry import DataLayout, get_kind, kind_names
from ..units import to_si
from .checks import DeclaredKinds, Emit, register_check
from .submerged import marker_gaps
from .target import Target

__all__: list[str] = []

G0 = to_si(1.0, "g")[0]  #: standard gravity: what a sensor range "16 g" means [m/s^2]
_DECLARED = DeclaredKinds("data")  #: kinds declaring a DataLayout (kinds.registry.TrialKind.data)
_TIME_WORDS = ("monoton", "increas", "duplicate", "decreas", "out of order", "backwards")


def _layout(t: Target) -> DataLayout | None:
    """The data layout the target's kind declares (None for flight logs, unknown kinds and kinds without one)."""
    return get_kind(t.kind).data if t.kind in kind_names() else None


def _mocap(t: Target) -> bool:
    """Whether the target's kind is recorded by motion capture, whose markers are under water by design."""
    return bool(getattr(_layout(t), "gaps_by_design", False))


def _primary_tables(t: Target) -> list[Table]:
    """The tables a trial is analysed from (its kind's :class:`DataLayout`; all tables otherwise)."""
    layout = _layout(t)
    return layout.tables(t.recording) if layout is not None else list(t.recording)


def _numeric(tab: Table) -> dict[str, np.ndarray]:
    return {k: v.astype(float) for k, v in tab.columns.items() if v.ndim == 1 and v.dtype.kind in "fiub"}


def _loc(t: Target, tab: Table, i: int) -> dict[str, Any]:
    layout = _layout(t)
    line = t.line_of_row(i) if len(t.recording.tables) == 1 or (layout and layout.rows_are_lines) else None
    return {"line": line, "location": f"t = {tab.t_s[i]:.4f} s (row {i + 1})"}


def _accel_range_g(t: Target, tab: Table, s: Mapping[str, Any]) -> tuple[float, str, bool]:
    """Accelerometer full scale [g], where it comes from, and whether it was declared (not the default).

    Order: the sidecar's ``accel_range_g``, the range the file declares (``Table.meta["full_scale"]``, set
    by the ingester from a CSV comment, a MATLAB variable, an enDAQ channel name...), the rules' default.
    """
    if t.config.get("accel_range_g"):
        return float(t.config["accel_range_g"]), "sidecar accel_range_g", True
    fs = (tab.meta.get("full_scale") or {}).get("accel")
    if fs:
        return float(fs) / G0, f"declared by {tab.meta.get('full_scale_source') or 'the file'}", True
    return float(s["accel_range_g"]), "the rules' default: the file declares no range, set accel_range_g in the " \
        "sidecar", False


def _nominal_rate_hz(t: Target, tab: Table, s: Mapping[str, Any]) -> tuple[float, str, bool]:
    """Nominal sampling rate [Hz] (0: none), where it comes from, and whether it was declared.

    Order: the sidecar's ``sample_rate_hz``, the rate the file declares (``Table.meta["declared_rate_hz"]``:
    a CSV or LabVIEW header, a MATLAB variable, an enDAQ channel definition), the rules' ``nominal_hz``.
    """
    if t.config.get("sample_rate_hz"):
        return float(t.config["sample_rate_hz"]), "sidecar sample_rate_hz", True
    declared = tab.meta.get("declared_rate_hz")
    if declared:
        return float(declared), f"declared by {tab.meta.get('declared_rate_source') or 'the file'}", True
    nominal = float(s.get("nominal_hz", 0.0))
    return nominal, f"the rules' default for {t.kind} trials: the file declares no rate, set sample_rate_hz in the " \
        "sidecar", False


@register_check("ingest", 2, needs_recording=False)
def _ingest(t: Target, s: Mapping[str, Any], e: Emit) -> None:
    """The file can be read by one of the registered ingesters."""
    err = t.error
    if err is None:
        rec = t.recording
        rows = sum(len(x) for x in rec)
        if rows == 0:  # read, but nothing in it could be decoded: nothing to analyse
            lost = [d for d in rec.defects if d.kind == "undecodable"]
            n_msg = sum(rec.messages.values())
            why = f"; {len(lost)} undecodable channel(s), first: {lost[0].message}" if lost else ""
            e.fail(f"read as {rec.format} but no decodable data: 0 rows from {n_msg} records{why}", value=0.0,
                   limit=1.0, unit="rows")
            return
        e.ok(f"read as {rec.format}: {len(rec.tables)} tables, {rows} rows")
        return
    if any(w in str(err).lower() for w in _TIME_WORDS):
        return  # reported by time_monotonic, with the same location
    loc = getattr(err, "location", None)
    line = _line_from(loc)
    message = str(err)  # the finding names the file and the place already: do not repeat them
    for prefix in (str(getattr(err, "path", "") or ""), str(loc or "")):
        if prefix and message.startswith(prefix + ": "):
            message = message[len(prefix) + 2:]
    e.fail(message, location=loc, line=line)


def _line_from(loc: Any) -> int | None:
    if isinstance(loc, str) and loc.startswith("line "):
        try:
            return int(loc.split()[1].rstrip(",:"))
        except (IndexError, ValueError):
            return None
    return None


@register_check("time_monotonic", 1, needs="a time base", needs_recording=False)
def _time(t: Target, s: Mapping[str, Any], e: Emit) -> None:
    """Time stamps strictly increase (no reversal, no duplicate)."""
    err = t.error
    if err is not None:
        if any(w in str(err).lower() for w in _TIME_WORDS):
            loc = getattr(err, "location", None)
            e.fail(str(err), location=loc, line=_line_from(loc))
        return
    bad = [d for d in t.recording.defects if d.kind in ("non_monotonic", "duplicate_time")]
    for d in bad:
        e.fail(d.message, location=d.location, line=_line_from(d.location), channel=d.channel)
    flagged = {(d.channel or "").split("/")[0] for d in bad}
    for tab in _primary_tables(t):
        if len(tab) < 2 or tab.name in flagged:
            continue
        dt = np.diff(tab.t_s)
        idx = np.flatnonzero(dt < 0 if s.get("allow_duplicates") else dt <= 0)
        if idx.size:
            i = int(idx[0]) + 1
            what = "duplicated" if dt[idx[0]] == 0 else "decreasing"
            e.fail(f"table {tab.name}: {idx.size} {what} time stamps, first at row {i + 1} "
                   f"({tab.t_s[i - 1]:.6g} s then {tab.t_s[i]:.6g} s)", value=float(idx.size), limit=0.0,
                   channel=tab.name, **_loc(t, tab, i))
    if not e.findings:
        e.ok("time strictly increasing in every analysed table")


@register_check("sampling_rate", 2, kinds=kind_names(), needs="a table with >= 3 samples")
def _rate(t: Target, s: Mapping[str, Any], e: Emit) -> None:
    """The sampling rate is the nominal one and its jitter is small.

    The nominal is the sidecar's, else the file's declared rate, else the rules' default (512 Hz for drops);
    a rate off a declared nominal fails, one off the default only warns (the default is an assumption).
    """
    for tab in _primary_tables(t):
        if len(tab) < 3:
            continue
        dt = np.diff(tab.t_s)
        dt = dt[dt > 0]
        med = float(np.median(dt))
        rate = 1.0 / med
        nominal, source, declared = _nominal_rate_hz(t, tab, s)
        if nominal > 0:
            rel = abs(rate - nominal) / nominal
            msg = f"table {tab.name}: {rate:.2f} Hz against the nominal {nominal:g} Hz ({source})"
            off = e.fail if declared else e.warn
            (off if rel > s["rel_tolerance"] else e.ok)(msg, value=rate, limit=nominal, unit="Hz", channel=tab.name)
        regular = dt[dt < s.get("dropout_factor", 3.0) * med]
        jitter = float(np.std(regular) / med) if regular.size else 0.0
        (e.fail if jitter > s["max_jitter"] else e.ok)(
            f"table {tab.name}: time-step jitter {100 * jitter:.2f} % of the {1e3 * med:.4g} ms step",
            value=jitter, limit=float(s["max_jitter"]), unit="1", channel=tab.name)


@register_check("gaps", 2, kinds=kind_names(), needs="numeric channels")
def _gaps(t: Target, s: Mapping[str, Any], e: Emit) -> None:
    """Missing samples (NaN runs) and dropouts (time steps far longer than the median).

    A marker frame missing while the marker is under water is no capture drop-out (Vicon cannot see
    through water, docs/model.md §6): such frames (:mod:`.submerged`) are reported apart and not counted.
    """
    for tab in _primary_tables(t):
        if len(tab) < 3:
            continue
        dt = np.diff(tab.t_s)
        med = float(np.median(dt[dt > 0])) if np.any(dt > 0) else 0.0
        drops = np.flatnonzero(dt > s["dropout_factor"] * med) if med > 0 else np.array([], int)
        if drops.size > s["max_dropouts"]:
            i = int(drops[0])
            e.fail(f"table {tab.name}: {drops.size} dropouts (steps > {s['dropout_factor']:g}x the median "
                   f"{1e3 * med:.3g} ms), longest {1e3 * dt[drops].max():.4g} ms", value=float(drops.size),
                   limit=float(s["max_dropouts"]), channel=tab.name, **_loc(t, tab, i))
        else:
            e.ok(f"table {tab.name}: no dropouts", value=float(drops.size), limit=float(s["max_dropouts"]),
                 channel=tab.name)
        _missing(t, tab, s, e)
        if _mocap(t) and "min_visible_before_command" in s:
            _visible_before(t, tab, s, e)


def _missing(t: Target, tab: Table, s: Mapping[str, Any], e: Emit) -> None:
    """The channel missing most samples that the water does not explain, against ``max_missing_fraction``."""
    cols = _numeric(tab)
    water = _submerged_columns(t, cols)
    worst, worst_col, first = 0.0, None, 0
    for col, arr in cols.items():
        gone = ~np.isfinite(arr)
        if col in water:
            gone &= ~water[col]
        frac = float(np.mean(gone))
        if frac > worst:
            worst, worst_col, first = frac, col, int(np.flatnonzero(gone)[0])
    under = {col.rsplit(".", 1)[0]: float(np.mean(m)) for col, m in water.items()
             if col.endswith(".x") and m.any()}
    details = {"submerged_fraction": under} if under else None
    note = ("; under water, not counted: " + ", ".join(f"{m} {100 * f:.1f} %" for m, f in sorted(under.items()))
            if under else "")
    lim = float(s["max_missing_fraction"])
    if worst_col is not None and worst > lim:
        e.fail(f"{tab.name}/{worst_col}: {100 * worst:.1f} % of samples missing" +
               (" above the water" if worst_col in water else "") + note, value=worst, limit=lim, unit="1",
               channel=f"{tab.name}/{worst_col}", details=details, **_loc(t, tab, first))
    else:
        e.ok(f"table {tab.name}: at most {100 * worst:.1f} % missing per channel{note}", value=worst, limit=lim,
             unit="1", channel=tab.name, details=details)


def _submerged_columns(t: Target, cols: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Marker columns (``<subject>:<marker>.x/.y/.z``) -> frames where the marker is missing under water."""
    if not _mocap(t):
        return {}
    subject = str(t.config.get("subject", "SUWAVE") or "SUWAVE")
    names = {c[len(subject) + 1:].rsplit(".", 1)[0] for c in cols if c.startswith(subject + ":")}
    pos = {m: np.column_stack([cols[f"{subject}:{m}.{a}"] for a in "xyz"]) for m in sorted(names)
           if all(f"{subject}:{m}.{a}" in cols for a in "xyz")}
    if not pos:
        return {}
    gaps = marker_gaps(pos, t.config.get("markers"), float(t.config.get("water_level_mm", 0.0) or 0.0) * 1e-3)
    return {f"{subject}:{m}.{a}": g.submerged for m, g in gaps.items() for a in "xyz"}


def _visible_before(t: Target, tab: Table, s: Mapping[str, Any], e: Emit) -> None:
    """Markers seen before the command must be seen steadily then (nothing moves yet; flicker = tracking loss).

    Markers never seen before the command are under water by design (docs/model.md §6) and are not held to it.
    """
    t_cmd = t.config.get("t_command_s")
    end = float(t_cmd) if t_cmd is not None else tab.t_s[0] + 0.3
    still = tab.t_s < end
    if still.sum() < 2:
        return
    cols = _numeric(tab)
    markers = sorted({c.rsplit(".", 1)[0] for c in cols})
    for m in markers:
        xs = cols.get(f"{m}.x")
        if xs is None:
            continue
        vis = float(np.mean(np.isfinite(xs[still])))
        if 0 < vis < s["min_visible_before_command"]:  # never seen = under water by design (docs/model.md §6)
            e.fail(f"marker {m}: visible in {100 * vis:.0f} % of the frames before the command", value=vis,
                   limit=float(s["min_visible_before_command"]), unit="1", channel=f"{tab.name}/{m}")


@register_check("clipping", 2, needs="accelerometer, gyro or thrust channels")
def _clipping(t: Target, s: Mapping[str, Any], e: Emit) -> None:
    """Flat tops at a rail: runs of equal samples at a channel's extreme, at the range or an inferred rail.

    A smooth peak is never clipping, however high (the range check reports a peak beyond the range).
    """
    reported = set()
    for d in t.recording.defects:  # the ingester saw it first (it knows the declared full scale)
        if d.kind == "clipping":
            tname = (d.channel or "").split("/")[0]
            tab = t.recording.tables.get(tname)
            where = _loc(t, tab, int(np.searchsorted(tab.t_s, d.t_start_s))) if tab is not None and \
                d.t_start_s is not None else {"location": d.location}
            e.fail(f"{d.channel}: {d.message}", channel=d.channel, value=float(d.count), unit="samples", **where)
            reported.add(d.channel)
    for tab in _primary_tables(t):
        for col, arr in _numeric(tab).items():
            is_accel = tab.meta.get("sensor") == "accel" and col in ("a_x", "a_y", "a_z")
            if not (is_accel or col in ("g_x", "g_y", "g_z", "thrust")) or f"{tab.name}/{col}" in reported:
                continue
            if np.count_nonzero(np.isfinite(arr)) < 10:
                continue
            rail, src, rng_g = np.inf, "", 0.0
            if is_accel:
                rng_g, src, _ = _accel_range_g(t, tab, s)
                rail = s["rail_fraction"] * rng_g * G0
            runs = flat_top_runs(arr, int(s["min_run"]))
            many = bool(runs) and np.unique(arr[np.isfinite(arr)]).size >= 50  # not a coarse or stepped channel
            at_rail = [r for r in runs if abs(r[2]) >= rail]
            inferred = [r for r in runs if abs(r[2]) < rail and many and rail_stands_out(arr, r[2])]
            keep = at_rail + inferred
            if not keep:
                e.ok(f"{tab.name}/{col}: no clipping (no flat top at a rail)", channel=f"{tab.name}/{col}")
                continue
            i, n, val = longest = max(keep, key=lambda r: r[1])
            on_rail = longest in at_rail
            where = f"the {rng_g:.4g} g rail ({src})" if on_rail else "an inferred rail (a flat top at the extreme)"
            e.fail(f"{tab.name}/{col}: {len(keep)} clipped run(s) at {val:.6g} {tab.units[col]}, longest {n} "
                   f"consecutive equal samples, at {where}", value=float(abs(val)),
                   limit=float(rail if on_rail else abs(val)), unit=tab.units[col], channel=f"{tab.name}/{col}",
                   **_loc(t, tab, i))


@register_check("range", 2, kinds=_DECLARED, needs="thrust, acceleration or marker channels")
def _range(t: Target, s: Mapping[str, Any], e: Emit) -> None:
    """Values are physically plausible: thrust within the stand's capacity, decelerations within range."""
    for tab in _primary_tables(t):
        cols = _numeric(tab)
        if "thrust" in cols:
            cap = float(t.config.get("thrust_capacity_N") or s["thrust_capacity_N"])
            thr = cols["thrust"]
            hi, lo = np.nanargmax(thr), np.nanargmin(thr)
            (e.fail if thr[hi] > cap else e.ok)(f"peak thrust {thr[hi]:.3f} N against the stand's {cap:g} N",
                                                value=float(thr[hi]), limit=cap, unit="N", channel=f"{tab.name}/thrust",
                                                **_loc(t, tab, int(hi)))
            (e.fail if thr[lo] < s["min_thrust_N"] else e.ok)(
                f"lowest thrust {thr[lo]:.3f} N (tare or reversed load cell below {s['min_thrust_N']:g} N)",
                value=float(thr[lo]), limit=float(s["min_thrust_N"]), unit="N", channel=f"{tab.name}/thrust",
                **_loc(t, tab, int(lo)))
        if tab.meta.get("sensor") == "accel":
            rng_g, src, declared = _accel_range_g(t, tab, s)
            rng = rng_g * G0
            mags = np.sqrt(sum(cols[c] ** 2 for c in ("a_x", "a_y", "a_z") if c in cols))
            if np.isfinite(mags).any():
                i = int(np.nanargmax(mags))
                beyond = e.fail if declared else e.warn  # beyond an assumed range: the assumption is wrong
                (beyond if mags[i] > 1.001 * rng else e.ok)(
                    f"peak specific force {mags[i] / G0:.2f} g against the accelerometer's {rng_g:.4g} g ({src})",
                    value=float(mags[i]), limit=rng, unit="m/s^2", channel=tab.name, **_loc(t, tab, i))
        if tab.name == "trajectories" and len(tab) > 2:
            dt = np.diff(tab.t_s)
            worst, where = 0.0, None
            for col in [c for c in cols if c.endswith(".x")]:
                m = col[:-2]
                p = np.stack([cols[f"{m}.{a}"] for a in "xyz" if f"{m}.{a}" in cols])
                v = np.sqrt(np.nansum(np.diff(p, axis=1) ** 2, axis=0)) / dt
                v[~np.isfinite(np.diff(p, axis=1)).all(axis=0)] = 0.0
                if v.size and v.max() > worst:
                    worst, where = float(v.max()), (m, int(np.argmax(v)) + 1)
            if where:
                (e.fail if worst > s["max_speed_mps"] else e.ok)(
                    f"fastest marker {where[0]}: {worst:.2f} m/s (above {s['max_speed_mps']:g} m/s means a "
                    f"tracking swap)", value=worst, limit=float(s["max_speed_mps"]), unit="m/s",
                    channel=f"{tab.name}/{where[0]}", **_loc(t, tab, where[1]))


@register_check("bad_data", 2, kinds=("flight",), needs="a MAVLink, DataFlash, MCAP or ULog file")
def _bad_data(t: Target, s: Mapping[str, Any], e: Emit) -> None:
    """The fraction of corrupt frames (BAD_DATA, skipped bytes, corruption) is small."""
    rec = t.recording
    bad = [d for d in rec.defects if d.kind in ("bad_data", "corrupt")]  # one per corrupt frame/run, or a summary
    n_bad = sum(d.merged for d in bad)  # a summary record stands for every defect it summarises
    # MAVLink counts its BAD_DATA among the messages (as pymavlink does); other formats count only good records
    total = sum(rec.messages.values()) - int(rec.messages.get("BAD_DATA", 0)) + n_bad
    if total == 0:
        return
    nbytes = sum(d.count for d in bad if d.kind == "bad_data")  # bad_data counts the bytes it skipped
    size = max(t.path.stat().st_size, 1)
    frac = max(n_bad / total, nbytes / size)
    first = bad[0].location if bad else None
    (e.fail if frac > s["max_fraction"] else e.ok)(
        f"{n_bad} corrupt frames among {total} records, {nbytes} of {size} bytes skipped "
        f"({100 * frac:.3f} %)" + (f", first at {first}" if first else ""), value=frac,
        limit=float(s["max_fraction"]), unit="1", location=first)


@register_check("defects", 1, needs="a recording")
def _defects(t: Target, s: Mapping[str, Any], e: Emit) -> None:
    """Other defects the ingester recorded (truncation, clock jumps, undecodable channels, jitter)."""
    handled = {"non_monotonic", "duplicate_time", "clipping", "bad_data", "gap"}
    others = [d for d in t.recording.defects if d.kind not in handled]
    for d in others:
        e.fail(f"{d.kind}: {d.message}", location=d.location, line=_line_from(d.location), channel=d.channel)
    if not others:
        e.ok("no other ingest defects")


@register_check("sidecar", 2, kinds=("any",), needs="a sidecar or campaign file", needs_recording=False)
def _sidecar(t: Target, s: Mapping[str, Any], e: Emit) -> None:
    """The sidecar and campaign files follow the schema and the kind's required keys are present."""
    if t.sidecar_error is not None:
        err = t.sidecar_error
        e.fail(str(err), location=getattr(err, "location", None))
        return
    if t.error is not None or t.kind is None:
        return
    layout = _layout(t)
    tables = _primary_tables(t) if t.recording is not None else []
    problem = layout.settings(t.trial, t.config, tables) if layout and layout.settings else None
    if problem is not None:
        e.fail(problem)
        return
    e.ok(f"{t.kind} trial settings complete")


@register_check("schema", 1, kinds=_DECLARED, needs="the kind's table")
def _schema(t: Target, s: Mapping[str, Any], e: Emit) -> None:
    """The analysed table has the columns the kind needs, with finite numbers (a pandera schema)."""
    import pandera.pandas as pa  # heavy: imported only when the check runs

    layout = _layout(t)
    for tab in _primary_tables(t):
        cols = _numeric(tab)
        need = layout.required(tab, cols)
        if not need:
            continue
        nullable = layout.gaps_by_design
        schema = pa.DataFrameSchema({c: pa.Column(float, pa.Check(lambda x: ~np.isinf(x), element_wise=False),
                                                  nullable=nullable) for c in need})
        frame = tab.frame().reset_index(drop=True)
        try:
            schema.validate(frame, lazy=True)
        except pa.errors.SchemaErrors as exc:
            cases = exc.failure_cases
            row = cases["index"].dropna()
            i = int(row.iloc[0]) if len(row) else None
            msg = "; ".join(sorted({f"{c}: {chk}" for c, chk in zip(cases["column"].astype(str),
                                                                    cases["check"].astype(str))}))
            e.fail(f"table {tab.name} breaks the {t.kind} schema ({len(cases)} failure cases): {msg}",
                   channel=tab.name, **(_loc(t, tab, i) if i is not None else {}))
            continue
        e.ok(f"table {tab.name} matches the {t.kind} schema ({', '.join(need)})", channel=tab.name)
