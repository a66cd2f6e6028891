"""Segmenting a long flight log into trials of the existing kinds.

A flight log holds many trials: dives, thrust steps, takeoffs. :func:`find_segments` cuts it, on the
standard tables of :mod:`.channels`, into :class:`Segment` records named ``<log>#<kind><n>`` (``n`` from 1
per kind, in time order), each with its time window in the log's clock:

* **impact** -- a free fall (``|f| < FREE_FALL_MPS2`` for at least ``MIN_FALL_S``) that ends in a rise
  of the specific force (water entry). Window: ``PRE_FALL_S`` before the release (at most back to the end
  of the previous dive) to ``POST_ENTRY_S`` after the entry (at most to the next release). The entry
  speed comes from the log's own state: the velocity table (EKF, local position, GPS, odometry) at its
  last sample before the entry, carried on by ``g`` over the rest of the fall when that sample lies in
  the fall; the segment says which source it used. Without one the impact kind takes it from the barometer
  or the free-fall duration (its step 5).
* **thrust** -- an up-step of the throttle (a jump of at least ``MIN_STEP`` in one sample) in a log with
  a thrust table. Window: ``PRE_STEP_S`` before the step (after the previous step) to ``POST_STEP_GAP_S``
  before the next up-step (or the end of the log).
* **takeoff** -- a throttle up-step or a flight-mode change in a log with ROS 2 pose topics (the
  takeoff kind reads poses); the step time becomes the trial's ``t_command_s``.

A log in which nothing is found is refused by :func:`refusal` with the reason (which tables are missing
or that no event was found). The detection is vectorised (numpy over whole columns) so a 100 MB log is
cut in seconds; it lives in ``ingest`` because cutting a file into trials is part of loading them (ingest
may not import ``signals``).

>>> sel = parse_selector("impact1-3,thrust")
>>> [matches(sel, k, n) for k, n in [("impact", 2), ("impact", 4), ("thrust", 7)]]
[True, False, True]
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from typing import Any, Mapping

import numpy as np

from ..data import Recording, Table
from ..errors import SchemaError
from .channels import STANDARD_TABLES

__all__ = ["Segment", "find_segments", "find_dives", "find_up_steps", "entry_speed", "impact_info", "crop", "parse_selector",
           "matches", "select", "refusal", "FREE_FALL_MPS2", "MIN_FALL_S", "PRE_FALL_S", "POST_ENTRY_S",
           "MIN_STEP", "PRE_STEP_S", "POST_STEP_GAP_S", "G_N"]

G_N = 9.80665  #: standard gravity [m/s^2]
FREE_FALL_MPS2 = 2.0  #: |specific force| below this is free fall [m/s^2] (as the impact fit)
MIN_FALL_S = 0.1  #: shortest free fall that makes a dive [s] (a 5 cm drop)
GLITCH_SAMPLES = 2  #: a free fall interrupted by at most this many samples above the threshold goes on
PRE_FALL_S = 0.5  #: window start before the release [s]
POST_ENTRY_S = 1.0  #: window end after the water entry [s]
MIN_STEP = 0.1  #: smallest throttle up-step that makes a thrust step or takeoff [1] (10 % throttle)
PRE_STEP_S = 1.0  #: window start before a throttle step [s] (the thrust fit tares over 0.3 s before it)
POST_STEP_GAP_S = 0.4  #: window end before the next up-step [s]


@dataclass(frozen=True)
class Segment:
    """One trial found in a log.

    Attributes
    ----------
    log : str
        The log's stem.
    kind : str
        ``"impact"``, ``"thrust"`` or ``"takeoff"``.
    n : int
        Number within its kind, from 1 in time order.
    t0_s, t1_s : float
        Window in the log's clock [s].
    t_event_s : float
        Release (impact), step (thrust, takeoff) time [s].
    info : mapping
        Details: ``t_entry_s``, ``entry_speed_mps`` and ``entry_speed_source`` (impact), ``level`` (step).
    """

    log: str
    kind: str
    n: int
    t0_s: float
    t1_s: float
    t_event_s: float
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """``"<kind><n>"``, e.g. ``"impact3"``."""
        return f"{self.kind}{self.n}"

    @property
    def name(self) -> str:
        """``"<log>#<kind><n>"``: the trial's name."""
        return f"{self.log}#{self.label}"

    def to_dict(self) -> dict[str, Any]:
        """The segment as a JSON-ready dict (its detector's details included)."""
        return {"name": self.name, "kind": self.kind, "n": self.n, "t0_s": self.t0_s, "t1_s": self.t1_s,
                "t_event_s": self.t_event_s, **{k: v for k, v in self.info.items()}}


# --------------------------------------------------------------------------------------------------- detectors
def runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) indices of the runs of True."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return edges[::2], edges[1::2]


def find_dives(t_s: np.ndarray, mag_mps2: np.ndarray) -> list[tuple[float, float]]:
    """``(t_release, t_entry)`` of every free fall of at least ``MIN_FALL_S`` that ends in a rise.

    Parameters
    ----------
    t_s : ndarray
        Sample times [s], increasing.
    mag_mps2 : ndarray
        Specific-force magnitude [m/s^2] (0 in free fall, g at rest).

    Returns
    -------
    list of (float, float)
        Release and entry times [s] of each dive, in time order.
    """
    t = np.asarray(t_s, float)
    m = np.asarray(mag_mps2, float)
    low = np.isfinite(m) & (m < FREE_FALL_MPS2)
    a, b = runs(low)
    if a.size == 0:
        return []
    # join runs broken by a glitch of a few samples
    keep_a, keep_b = [int(a[0])], [int(b[0])]
    for s, e in zip(a[1:], b[1:]):
        if s - keep_b[-1] <= GLITCH_SAMPLES:
            keep_b[-1] = int(e)
        else:
            keep_a.append(int(s))
            keep_b.append(int(e))
    out = []
    for s, e in zip(keep_a, keep_b):
        if e >= t.size:  # the log ends in free fall: no entry
            continue
        if t[e - 1] - t[s] < MIN_FALL_S or s == 0:
            continue
        out.append((float(t[s]), _entry_time(t, m, s, e)))
    return out


def _entry_time(t: np.ndarray, m: np.ndarray, s: int, e: int) -> float:
    """Water entry: the rise after the fall run ``[s, e)`` extrapolated back to the free-fall level.

    The force on an entering nose grows from zero, so the threshold is crossed some ms after the entry;
    the line through the crossings of ``FREE_FALL_MPS2`` and ``3 FREE_FALL_MPS2`` (linear interpolation
    between samples) is carried back to the fall's mean level. Without a clean rise: the first crossing.
    """
    base = float(np.mean(m[s:e]))

    def cross(level: float) -> float | None:
        hit = np.flatnonzero(m[e - 1:e + 200] >= level)
        if hit.size == 0:
            return None
        k = e - 1 + int(hit[0])
        if k == 0 or m[k] == m[k - 1]:
            return float(t[k])
        return float(t[k - 1] + (level - m[k - 1]) / (m[k] - m[k - 1]) * (t[k] - t[k - 1]))

    t1, t2 = cross(FREE_FALL_MPS2), cross(3.0 * FREE_FALL_MPS2)
    if t1 is None:
        return float(t[e])
    if t2 is None or not t2 > t1:
        return t1
    slope = 2.0 * FREE_FALL_MPS2 / (t2 - t1)
    return max(float(t[e - 1]) - (t2 - t1), t1 - (FREE_FALL_MPS2 - base) / slope)


def find_up_steps(t_s: np.ndarray, command: np.ndarray, min_step: float = MIN_STEP) -> list[tuple[float, float]]:
    """``(t, level)`` of every up-step of a throttle: a jump of at least ``min_step`` from one sample to the next.

    The time is that of the first sample at the new level (a sample-and-hold output takes effect there).
    """
    t = np.asarray(t_s, float)
    c = np.asarray(command, float)
    ok = np.isfinite(c)
    t, c = t[ok], c[ok]
    if c.size < 2:
        return []
    idx = np.flatnonzero(np.diff(c) >= min_step) + 1
    return [(float(t[i]), float(c[i])) for i in idx]


def entry_speed(rec: Recording, t_release: float, t_entry: float) -> tuple[float, str] | None:
    """Entry speed [m/s] from the log's velocity table at the entry, and a sentence saying where it came from.

    The last velocity sample at or before the entry is carried on by gravity over the remaining fall when
    it lies inside the fall (the EKF is usually 10-50 Hz); a NED table adds ``g dt`` to the down
    component, another frame adds it to the speed. None when the log has no velocity or its last sample
    before the entry is before the release.
    """
    vel = rec.tables.get("velocity")
    if vel is None or not len(vel):
        return None
    t = np.asarray(vel.t_s, float)
    k = int(np.searchsorted(t, t_entry, side="right")) - 1
    if k < 0 or t[k] < t_release:
        return None
    dt = float(t_entry - t[k])
    cs = dict(rec.meta.get("channel_sources", {}))
    src = ", ".join(cs.get(f"velocity/{c}", {}).get("source", c) for c in ("v_x", "v_y", "v_z"))
    vx, vy, vz = (float(vel.columns[c][k]) for c in ("v_x", "v_y", "v_z"))
    if not all(map(math.isfinite, (vx, vy, vz))):
        return None
    ned = "NED" in str(cs.get("velocity/v_z", {}).get("how", ""))
    v = math.sqrt(vx * vx + vy * vy + (vz + G_N * dt) ** 2) if ned else math.hypot(vx, vy, vz) + G_N * dt
    return v, (f"log state ({src}) at t = {t[k]:.4f} s, carried on by g over the last {dt * 1e3:.1f} ms of the "
               "fall (no impact_velocity_mps given)")


def impact_info(rec: Recording, t_release: float, t_entry: float) -> dict[str, Any]:
    """A dive segment's details: ``t_entry_s``, ``fall_s``, ``entry_speed_mps`` (EKF) and ``entry_speed_source``.

    Without a velocity table the source says what the impact kind will use instead (its step 5): the
    barometer, differentiated before the entry, or the free fall.

    Parameters
    ----------
    rec : Recording
        The flight log's standard tables.
    t_release : float
        Release time of the dive [s], log clock.
    t_entry : float
        Water-entry time [s], log clock.

    Returns
    -------
    dict
        ``t_entry_s`` and ``fall_s`` [s]; ``entry_speed_mps`` [m/s] when the EKF velocity gives it; always
        ``entry_speed_source``.
    """
    info: dict[str, Any] = {"t_entry_s": t_entry, "fall_s": t_entry - t_release}
    sp = entry_speed(rec, t_release, t_entry)
    if sp is not None:
        info["entry_speed_mps"], info["entry_speed_source"] = sp
    elif "altitude" in rec.tables and len(rec.tables["altitude"]):
        info["entry_speed_source"] = "no EKF velocity: the impact kind takes it from the barometer's rate"
    else:
        info["entry_speed_source"] = "none in the log's state: the fit estimates it from the free fall"
    return info


# ---------------------------------------------------------------------------------------------------- segments
def find_segments(rec: Recording, log: str) -> list[Segment]:
    """Every segment of a log (standard tables of :func:`~.channels.map_channels` required)."""
    segs: list[Segment] = []
    acc = rec.tables.get("accel")
    if acc is not None and len(acc) > 10:
        t = np.asarray(acc.t_s, float)
        mag = np.sqrt(sum(np.square(np.asarray(acc.columns[c], float)) for c in ("a_x", "a_y", "a_z")))
        dives = find_dives(t, mag)
        for i, (t_rel, t_ent) in enumerate(dives):
            lo = t_rel - PRE_FALL_S if i == 0 else max(t_rel - PRE_FALL_S, 0.5 * (dives[i - 1][1] + t_rel))
            hi = t_ent + POST_ENTRY_S if i + 1 == len(dives) else min(t_ent + POST_ENTRY_S, dives[i + 1][0] - 0.05)
            info = impact_info(rec, t_rel, t_ent)
            segs.append(Segment(log, "impact", i + 1, max(lo, float(t[0])), min(hi, float(t[-1])), t_rel, info))
    thr = rec.tables.get("throttle")
    poses = [n for n, tb in rec.tables.items() if tb.meta.get("schema") in
             ("geometry_msgs/msg/PoseStamped", "nav_msgs/msg/Odometry")]
    step_kind = "thrust" if "thrust" in rec.tables else ("takeoff" if poses else None)
    if thr is not None and step_kind is not None:
        src = rec.tables["thrust"] if step_kind == "thrust" else thr
        t_end = float(np.asarray(src.t_s)[-1])
        steps = find_up_steps(thr.t_s, thr.columns["command"])
        for i, (ts, level) in enumerate(steps):
            lo = ts - PRE_STEP_S if i == 0 else max(ts - PRE_STEP_S, 0.5 * (steps[i - 1][0] + ts))
            hi = t_end if i + 1 == len(steps) else steps[i + 1][0] - POST_STEP_GAP_S
            segs.append(Segment(log, step_kind, i + 1, lo, hi, ts, {"level": level, "trigger": "throttle step"}))
    if step_kind == "takeoff" and not any(s.kind == "takeoff" for s in segs):
        md = rec.tables.get("mode")
        if md is not None and len(md) > 1:
            m = np.asarray(md.columns["mode"], float)
            ch = np.flatnonzero(np.diff(m) != 0) + 1
            for i, k in enumerate(ch):
                ts = float(md.t_s[k])
                hi = float(md.t_s[ch[i + 1]]) if i + 1 < ch.size else float(md.t_s[-1])
                segs.append(Segment(log, "takeoff", i + 1, ts - PRE_STEP_S, hi, ts,
                                    {"trigger": f"mode change {m[k - 1]:g} -> {m[k]:g}"}))
    return segs


def refusal(rec: Recording) -> str:
    """Why a log gives no segment, in one line."""
    have = [n for n in STANDARD_TABLES if n in rec.tables]
    if "accel" not in rec.tables and "throttle" not in rec.tables:
        return (f"no accelerometer and no throttle channel (analysed tables found: {', '.join(have) or 'none'}); "
                "declare them in [channels] of a sidecar")
    parts = []
    if "accel" in rec.tables:
        parts.append(f"no free fall of >= {MIN_FALL_S:g} s (|f| < {FREE_FALL_MPS2:g} m/s²) ending in an entry")
    if "throttle" in rec.tables:
        if "thrust" not in rec.tables and not any(t.meta.get("schema") == "geometry_msgs/msg/PoseStamped"
                                                  for t in rec.tables.values()):
            parts.append("a throttle but no thrust and no pose channel to analyse its steps with")
        else:
            parts.append(f"no throttle up-step of >= {MIN_STEP:g}")
    return "; ".join(parts)


def crop(rec: Recording, t0: float, t1: float, extra: tuple[str, ...] = ()) -> Recording:
    """The standard tables (and ``extra`` tables) of ``rec`` between ``t0`` and ``t1`` [s], as a new Recording."""
    tables: dict[str, Table] = {}
    for name in (*STANDARD_TABLES, *extra):
        tab = rec.tables.get(name)
        if tab is None:
            continue
        t = np.asarray(tab.t_s)
        i, j = int(np.searchsorted(t, t0, "left")), int(np.searchsorted(t, t1, "right"))
        tables[name] = Table(name, t[i:j], {c: np.asarray(v)[i:j] for c, v in tab.columns.items()}, dict(tab.units),
                             dict(tab.meta))
    defects = tuple(d for d in rec.defects if d.t_start_s is None or (t0 <= d.t_start_s <= t1))
    meta = {"channel_sources": dict(rec.meta.get("channel_sources", {})), "window_s": [t0, t1],
            "log_format": rec.format}
    return replace(rec, tables=tables, defects=defects, meta=meta, messages={})


# --------------------------------------------------------------------------------------------------- selectors
_SEL = re.compile(r"^(all|impact|thrust|takeoff)?(\d+)?(?:-(\d+))?$")


def parse_selector(text: str) -> list[tuple[str | None, int | None, int | None]]:
    """``"impact2"``, ``"impact1-4,thrust"``, ``"3"``, ``"all"`` -> ``[(kind, first, last), ...]``.

    Raises
    ------
    SchemaError
        An item that is not ``[kind][n[-m]]``.
    """
    out = []
    for item in str(text).split(","):
        item = item.strip().lower()
        m = _SEL.match(item)
        if not item or m is None or (m.group(1) is None and m.group(2) is None):
            raise SchemaError("segment selector", repr(item), found="not a segment selector",
                              expected="KIND, KINDn or KINDn-m (KIND impact|thrust|takeoff), n, or all; "
                                       "comma-separated")
        kind = None if m.group(1) in (None, "all") else m.group(1)
        lo = int(m.group(2)) if m.group(2) else None
        hi = int(m.group(3)) if m.group(3) else lo
        out.append((kind, lo, hi))
    return out


def matches(sel: list[tuple[str | None, int | None, int | None]], kind: str, n: int) -> bool:
    """Whether segment ``kind``/``n`` is chosen by a parsed selector."""
    return any((k is None or k == kind) and (lo is None or lo <= n <= hi) for k, lo, hi in sel)


def select(segments: list[Segment], selector: str | None) -> list[Segment]:
    """The segments a selector chooses (all of them for None)."""
    if not selector:
        return list(segments)
    sel = parse_selector(selector)
    return [s for s in segments if matches(sel, s.kind, s.n)]
