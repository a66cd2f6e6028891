"""Trials recorded by several sources, each on its own clock: companions aligned onto the trial's clock.

A trial file (a Vicon takeoff, a drop logger's file, a thrust stand's log) names the other recordings of
the same trial in its sidecar or ``campaign.toml``::

    companions = ["ap.bin"]        # relative to the trial file's directory
    clock_marker = "B1"            # Vicon marker nearest the autopilot (optional)

:func:`align_trial` reads each companion (its own sidecar and campaign resolved as for any file, flight-log
channels mapped, :func:`~suwave_analysis.ingest.campaign.read_recording`), finds the offset that maps its
time stamps onto the trial file's clock, ``t_trial = t_companion + offset_s``, and returns the trial with
the offsets in :attr:`~suwave_analysis.ingest.campaign.Trial.clocks` and what the kind takes from a
companion, read on the aligned clock:

* takeoff: ``t_command_s``, the companion's first throttle up-step inside the trial file's time span
  (:func:`~suwave_analysis.ingest.segments.find_up_steps`), unless the trial's own keys give it, with
  ``t_command_stderr_s`` the offset's standard error (the comparison fits the command time within ±3 of it);
* impact: ``impact_velocity_mps``, the companion's velocity at the trial's water entry
  (:func:`~suwave_analysis.ingest.segments.entry_speed` at the first dive the trial's own accelerometer
  shows), unless the trial's own keys give it.

Where each offset comes from, first that applies (:data:`PRECEDENCE`):

1. ``clock_offset_s`` resolved for the companion (its sidecar, the campaign, a directory's campaign):
   declared, used as it is (no uncertainty is known);
2. ``TIMESYNC`` / ``SYSTEM_TIME``: one file is a tlog whose messages carry the autopilot's boot time and the
   other a log on that boot clock (DataFlash, ULog): :func:`~suwave_analysis.signals.clock.boot_to_log_offset`;
3. cross-correlation of a signal both see (:mod:`suwave_analysis.signals.clock`): the companion's
   accelerometer ``|f|`` against ``|p'' + g ẑ|`` of the trial's tracked position (``clock_marker``, else the
   marker or pose topic seen in the most frames); accelerometer against accelerometer (a drop logger and
   an autopilot); throttle against a stand's thrust (the offset then includes the motor's response delay).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..data import Recording, shift_clock
from ..errors import InputError, ParameterError, SuwaveError
from ..ingest.campaign import Trial, read_recording, resolve_config
from ..signals.clock import (ClockOffset, align_imu_to_positions, align_throttle_to_thrust, boot_to_log_offset,
                             clock_offset, specific_force_magnitude)
from ..signals.derivatives import savgol_smooth
from ..signals.resample import resample

__all__ = ["align_trial", "align_trials", "companion_offset", "PRECEDENCE", "BOOT_CLOCK_FORMATS", "SMOOTH_S",
           "BRIDGE_S"]

PRECEDENCE = ("clock_offset_s", "TIMESYNC/SYSTEM_TIME", "cross-correlation")  #: where an offset comes from
BOOT_CLOCK_FORMATS = frozenset({"dataflash", "ulog"})  #: logs stamped with the autopilot's boot clock
BRIDGE_S = 0.1  #: marker dropouts up to this long are bridged before the positions are differentiated [s]
SMOOTH_S = 0.2  #: Savitzky-Golay window of the accelerometer magnitudes correlated [s] (as signals.clock)
_ACCEL_COLUMNS = ("a_x", "a_y", "a_z")


def _positions(rec: Recording, config: Mapping[str, Any]) -> tuple[str, np.ndarray, np.ndarray] | None:
    """``(name, t, p (n, 3))`` of the tracked position: ``clock_marker``, else the marker (or pose topic) whose
    seen stretch moves most.

    Vicon trajectories (``<subject>:<marker>.x/.y/.z``) or pose topics (``position.x/.y/.z``); the longest
    stretch of frames where it is seen with the most motion (``sum (|p'' + g| - median)^2``), gaps up to
    ``BRIDGE_S`` bridged linearly (a derivative does not cross a longer gap).
    """
    cands: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    tab = rec.tables.get("trajectories")
    if tab is not None:
        for col in tab.columns:
            if col.endswith(".x") and f"{col[:-2]}.z" in tab.columns:
                p = np.stack([np.asarray(tab.columns[f"{col[:-2]}.{a}"], float) for a in "xyz"], 1)
                cands[col[:-2]] = (np.asarray(tab.t_s, float), p)
    for name, t in rec.tables.items():
        if "position.x" in t.columns and "position.z" in t.columns:
            p = np.stack([np.asarray(t.columns[f"position.{a}"], float) for a in "xyz"], 1)
            cands[name] = (np.asarray(t.t_s, float), p)
    if not cands:
        return None
    want = config.get("clock_marker")
    if want:
        hit = [k for k in cands if k == want or k.rpartition(":")[2] == want]
        if not hit:
            raise ParameterError(f"clock_marker {want!r}: not in the trial file; expected one of "
                                 f"{', '.join(sorted(cands))}", option="clock_marker", found=str(want))
        cands = {hit[0]: cands[hit[0]]}
    best: tuple[float, str, np.ndarray, np.ndarray] | None = None
    for name, (t, p) in cands.items():
        p = np.stack([resample(t, p[:, i], t, max_gap_s=BRIDGE_S) for i in range(3)], 1)  # dropouts bridged
        ok = np.all(np.isfinite(p), axis=1)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            if t[b - 1] - t[a] < 2.0 * SMOOTH_S or b - a < 10:
                continue
            f = specific_force_magnitude(t[a:b], p[a:b], window_s=SMOOTH_S)
            content = float(np.sum((f - np.median(f)) ** 2))  # what a correlation can lock on
            if best is None or content > best[0]:
                best = (content, name, t[a:b], p[a:b])
    return None if best is None else (best[1], best[2], best[3])


def _accel(rec: Recording) -> tuple[np.ndarray, np.ndarray] | None:
    """``(t, a (n, k))`` of the recording's accelerometer (the standard ``accel`` table, else one with
    ``meta["sensor"] == "accel"``), the columns it has of ``a_x, a_y, a_z``."""
    tabs = [rec.tables["accel"]] if "accel" in rec.tables else []
    tabs += [t for t in rec.tables.values() if t.meta.get("sensor") == "accel" and t.name != "accel"]
    for tab in tabs:
        cols = [c for c in _ACCEL_COLUMNS if c in tab.columns]
        if cols and len(tab) >= 10:
            return np.asarray(tab.t_s, float), np.stack([np.asarray(tab.columns[c], float) for c in cols], 1)
    return None


def _magnitude(t: np.ndarray, a: np.ndarray) -> np.ndarray:
    return savgol_smooth(t, np.linalg.norm(a, axis=1), window_s=SMOOTH_S)


def _boot_clock(rec: Recording, comp: Recording, names: tuple[str, str]) -> ClockOffset | None:
    """The boot-clock offset when one file is a tlog with TIMESYNC/SYSTEM_TIME and the other on the boot clock."""
    src, ref = names
    if comp.format in BOOT_CLOCK_FORMATS and rec.format == "tlog":
        off = _try_boot(rec)
        return None if off is None else ClockOffset(src, ref, off.offset_s, off.stderr_s, 1.0, off.method, 1e-3)
    if rec.format in BOOT_CLOCK_FORMATS and comp.format == "tlog":
        off = _try_boot(comp)
        return None if off is None else ClockOffset(src, ref, -off.offset_s, off.stderr_s, 1.0, off.method, 1e-3)
    return None


def _try_boot(rec: Recording) -> ClockOffset | None:
    try:
        return boot_to_log_offset(rec)
    except ParameterError:
        return None


def companion_offset(rec: Recording, config: Mapping[str, Any], comp: Recording, names: tuple[str, str]
                     ) -> ClockOffset:
    """The offset of a companion's clock onto the trial file's, from TIMESYNC/SYSTEM_TIME or a shared signal.

    Parameters
    ----------
    rec, config : Recording, mapping
        The trial file's recording (on the clock the comparison uses) and its resolved keys.
    comp : Recording
        The companion, on its own clock.
    names : (str, str)
        The companion's and the trial's names (``source``, ``reference`` of the result).

    Returns
    -------
    ClockOffset
        ``t_trial = t_companion + offset_s`` [s], with its standard error, the method and the correlation.

    Raises
    ------
    ParameterError
        No pair of signals both recordings see (what each has is said).
    """
    boot = _boot_clock(rec, comp, names)
    if boot is not None:
        return boot
    src, ref = names
    acc_c = _accel(comp)
    pos = _positions(rec, config)
    if acc_c is not None and pos is not None:
        off = align_imu_to_positions(pos[1], pos[2], acc_c[0], acc_c[1], window_s=SMOOTH_S, source=src,
                                     reference=ref)
        return replace(off, method=f"{off.method} ({pos[0]})")
    acc_r = _accel(rec)
    if acc_c is not None and acc_r is not None:
        return clock_offset(acc_r[0], _magnitude(*acc_r), acc_c[0], _magnitude(*acc_c), source=src, reference=ref,
                            method="|specific force| of both accelerometers")
    thrust, thr = rec.tables.get("thrust"), comp.tables.get("throttle")
    if thrust is not None and thr is not None and "thrust" in thrust.columns:
        return align_throttle_to_thrust(thrust.t_s, thrust.columns["thrust"], thr.t_s, thr.columns["command"],
                                        source=src, reference=ref)
    have_r = [n for n, ok in (("tracked positions", pos), ("accelerometer", acc_r),
                              ("thrust", thrust)) if ok is not None]
    have_c = [n for n, ok in (("accelerometer", acc_c), ("throttle", thr)) if ok is not None]
    raise ParameterError(f"clock offset of companion {src} onto {ref}: no shared signal (the trial file has "
                         f"{', '.join(have_r) or 'none of them'}; the companion has {', '.join(have_c) or 'neither'}); "
                         "expected an accelerometer in the companion against tracked positions or an accelerometer, "
                         "or a throttle against a thrust, or give clock_offset_s in the companion's sidecar",
                         found=src)


def _companion_paths(trial: Trial) -> list[Path]:
    out = []
    for name in trial.get("companions") or ():
        p = Path(name)
        p = p if p.is_absolute() else trial.path.parent / p
        if not p.is_file():
            raise InputError(p, problem="companion not found",
                             expected=f"a file named by 'companions' of trial {trial.name!r} (relative to "
                                      f"{trial.path.parent})")
        out.append(p)
    return out


def _command_from(comp: Recording, rec: Recording) -> tuple[float, float] | None:
    """``(t, level)`` of the companion's first throttle up-step inside the trial file's time span."""
    from ..ingest.segments import find_up_steps

    thr = comp.tables.get("throttle")
    if thr is None:
        return None
    lo = min(float(t.t_s[0]) for t in rec.tables.values() if len(t))
    hi = max(float(t.t_s[-1]) for t in rec.tables.values() if len(t))
    steps = [s for s in find_up_steps(thr.t_s, thr.columns["command"]) if lo <= s[0] <= hi]
    return steps[0] if steps else None


def _entry_speed_from(comp: Recording, rec: Recording) -> tuple[float, str] | None:
    """The companion's speed at the first water entry the trial's own accelerometer shows."""
    from ..ingest.segments import entry_speed, find_dives

    acc = _accel(rec)
    if acc is None:
        return None
    dives = find_dives(acc[0], np.linalg.norm(acc[1], axis=1))
    return entry_speed(comp, *dives[0]) if dives else None


def _describe(off: ClockOffset) -> str:
    se = "declared" if not math.isfinite(off.stderr_s) else f"± {off.stderr_s:.2g} s"
    return f"clock offset {off.offset_s:.6g} s ({se}, {off.method})"


def align_trial(trial: Trial) -> Trial:
    """The trial with its companions' clock offsets (``clocks``) and the keys read from them (module docstring).

    A trial without ``companions`` is returned as it is.

    Parameters
    ----------
    trial : Trial
        A loaded trial; its ``companions`` key names the other recordings of it (relative to its file).

    Returns
    -------
    Trial
        A copy with ``clocks`` (one :class:`ClockOffset` per companion) and, for a takeoff or an impact
        without them, ``t_command_s`` / ``impact_velocity_mps`` taken from a companion (their sources say so).

    Raises
    ------
    InputError
        A companion file is missing or unreadable.
    ParameterError
        A companion shares no signal with the trial file and declares no ``clock_offset_s``.
    """
    paths = _companion_paths(trial)
    if not paths:
        return trial
    config, sources = dict(trial.config), dict(trial.sources)
    clocks = []
    for path in paths:
        res = resolve_config(path, require_kind=False)
        comp = read_recording(path, res.config, sources=res.sources)
        names = (path.name, trial.name)
        if res.config.get("clock_offset_s") is not None:
            off = ClockOffset(*names, float(res.config["clock_offset_s"]), math.nan, math.nan,
                              f"clock_offset_s ({res.sources.get('clock_offset_s', 'declared')})", math.nan)
        else:
            off = companion_offset(trial.recording, trial.config, comp, names)
            comp = shift_clock(comp, off.offset_s)
        clocks.append(off)
        where = f"companion {path.name}, {_describe(off)}"
        if trial.kind == "takeoff" and "t_command_s" not in config:
            step = _command_from(comp, trial.recording)
            if step is not None:
                config["t_command_s"] = step[0]
                sources["t_command_s"] = f"{where}: throttle step to {step[1]:.3g}"
                if math.isfinite(off.stderr_s):
                    config["t_command_stderr_s"] = off.stderr_s
                    sources["t_command_stderr_s"] = f"companion {path.name}: the clock offset's standard error"
        if trial.kind == "impact" and "impact_velocity_mps" not in config:
            sp = _entry_speed_from(comp, trial.recording)
            if sp is not None:
                config["impact_velocity_mps"] = sp[0]
                sources["impact_velocity_mps"] = f"{where}: {sp[1]}"
    return replace(trial, config=config, sources=sources, clocks=tuple(clocks))


def align_trials(trials: Sequence[Trial], failures: list[tuple[str, SuwaveError]] | None = None) -> list[Trial]:
    """:func:`align_trial` of every trial with companions not aligned yet.

    Parameters
    ----------
    trials : sequence of Trial
        Loaded trials; one without ``companions``, or already aligned, is kept as it is.
    failures : list, optional
        When given, a trial that cannot be aligned is appended to it as ``(file, error)`` and left out;
        without it the error is raised.

    Returns
    -------
    list of Trial
        The trials, in their order, aligned onto their companions.
    """
    out = []
    for t in trials:
        if not getattr(t, "clocks", ()) and hasattr(t, "config") and t.get("companions"):
            try:
                t = align_trial(t)
            except SuwaveError as exc:
                if failures is None:
                    raise
                failures.append((str(t.path), exc))
                continue
        out.append(t)
    return out
