"""Campaigns: trial files with their sidecars, resolved into :class:`Trial` records (docs/model.md §6).

A campaign is a directory of measurement files. A file ``drop01.csv`` may have a sidecar
``drop01.toml``; the nearest ``campaign.toml`` in the file's directory or above gives defaults. Every
key is resolved with the precedence

    overrides (command line)  >  sidecar  >  campaign.toml  >  docs/model.md defaults

and :attr:`Trial.sources` records where each resolved key came from. The trial kind comes from that
chain, else from the parent directory's name (``takeoff/``, ``impact/``, ``thrust/``); with neither the
file is refused with a message saying so.

>>> from suwave_analysis.ingest.campaign import is_data_file
>>> is_data_file(Path("campaign.toml")), is_data_file(Path("README.md")), is_data_file(Path("d.csv"))
(False, False, True)
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from types import MappingProxyType
from typing import Any, Iterable, Literal, Mapping, overload


from ..data import Recording, shift_clock
from ..errors import InputError, SchemaError, SuwaveError
from . import registry
from .channels import FLIGHT_FORMATS, map_channels
from .sidecar import DEFAULT_MARKERS, DEFAULTS, KINDS, load_toml, validate

__all__ = ["Trial", "ResolvedConfig", "load_trials", "resolve_config", "iter_data_files", "is_data_file",
           "find_campaign_file", "read_trial", "parse_overrides", "segment_trials", "find_log_segments", "log_trials",
           "split_selector", "crop_segment", "companion_files"]

CAMPAIGN_FILE = "campaign.toml"
#: suffixes that are never measurement files
NON_DATA_SUFFIXES = frozenset({
    ".toml", ".md", ".rst", ".json", ".yaml", ".yml", ".png", ".jpg", ".jpeg", ".svg", ".pdf", ".html",
    ".htm", ".py", ".pyc", ".pyo", ".ipynb", ".zip", ".gz", ".tmp", ".bak", ".swp", ".lock",
})
NON_DATA_STEMS = ("readme", "notes", "license", "changelog", "provenance")

# ingester options that sidecar keys feed (passed only to ingesters whose read() accepts them)
_READ_OPTIONS = ("sample_rate_hz", "accel_range_g", "thrust_capacity_N")


def is_data_file(path: Path) -> bool:
    """True unless ``path`` is a sidecar/campaign TOML, README/notes, hidden or another non-data file."""
    name = path.name
    if name.startswith(".") or name.startswith("~"):
        return False
    if path.suffix.lower() in NON_DATA_SUFFIXES:
        return False
    return not name.lower().startswith(NON_DATA_STEMS)


def iter_data_files(paths: Iterable[str | PathLike[str]] | str | PathLike[str]) -> list[Path]:
    """Measurement files named by ``paths`` (files, or directories searched recursively), sorted.

    A file given explicitly is kept even if it looks like a non-data file, except TOML sidecars.

    Raises
    ------
    InputError
        A path that does not exist.
    """
    if isinstance(paths, (str, PathLike)):
        paths = [paths]
    out: list[Path] = []
    seen: set[Path] = set()
    for p in paths:
        p = Path(p)
        if p.is_dir():
            found = sorted(f for f in p.rglob("*") if f.is_file() and is_data_file(f)
                           and not any(part.startswith((".", "__")) for part in f.relative_to(p).parts[:-1]))
        elif p.is_file():
            found = [p] if p.suffix.lower() != ".toml" else []
        elif split_selector(p)[1] is not None and split_selector(p)[0].is_file():
            found = [p]  # LOG#SELECTOR: segments of a flight log
        else:
            raise InputError(p, problem="no such file or directory")
        for f in found:
            key = f if "#" in f.name and not f.exists() else f.resolve()
            if key not in seen:
                seen.add(key)
                out.append(f)
    return out


def companion_files(files: Iterable[Path]) -> set[Path]:
    """The files that a file of ``files`` names in its ``companions`` key: recordings of another file's trial,
    aligned onto it by the comparison, not trials of their own.

    Parameters
    ----------
    files : iterable of Path
        Measurement files (``LOG#SELECTOR`` accepted); one whose configuration cannot be resolved is skipped.

    Returns
    -------
    set of Path
        The named companions, resolved (relative to the naming file's folder), not the naming files themselves.
    """
    out: set[Path] = set()
    for f in files:
        base = split_selector(f)[0]
        try:
            names = resolve_config(base, require_kind=False).config.get("companions") or ()
        except SuwaveError:
            continue
        named = {(p if p.is_absolute() else base.parent / p).resolve() for p in map(Path, names)}
        out.update(named - {base.resolve()})
    return out


def find_campaign_file(path: Path) -> Path | None:
    """The nearest ``campaign.toml`` in the directory of ``path`` or any directory above it."""
    d = path.resolve().parent
    for cand in (d, *d.parents):
        f = cand / CAMPAIGN_FILE
        if f.is_file():
            return f
    return None


def parse_overrides(items: Iterable[str]) -> dict[str, Any]:
    """Command-line ``KEY=VALUE`` items -> an overrides mapping (checked later against the schema).

    VALUE is read as a TOML value when it is one (``0.6``, ``true``, ``"text"``), else as a string;
    ``vehicle.NAME=VALUE`` and ``markers.NAME.FIELD=VALUE`` fill the tables.

    >>> parse_overrides(["mass_kg=0.6", "kind=impact", "vehicle.T_ss=8.3"])
    {'mass_kg': 0.6, 'kind': 'impact', 'vehicle': {'T_ss': 8.3}}
    """
    import tomllib

    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise SchemaError("overrides", f"item {item!r}", found="no KEY=VALUE", expected="KEY=VALUE, e.g. mass_kg=0.6")
        try:
            value: Any = tomllib.loads(f"v = {raw.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw.strip()
        parts = key.split(".")
        target = out
        for part in parts[:-1]:
            target = target.setdefault(part, {})
            if not isinstance(target, dict):
                raise SchemaError("overrides", f"item {item!r}", found=f"{part!r} set twice",
                                  expected="a table key or a value, not both")
        target[parts[-1]] = value
    return out


@dataclass(frozen=True)
class ResolvedConfig:
    """A trial's resolved keys, where each came from, its vehicle overrides, notes and kind."""

    config: Mapping[str, Any]
    sources: Mapping[str, str]
    vehicle: Mapping[str, float]
    notes: str
    kind: str | None
    sidecar: Path | None
    campaign: Path | None


def _merge_markers(layers: list[tuple[str, Mapping[str, Any]]], sources: dict[str, str]) -> dict[str, dict]:
    markers = {k: dict(v) for k, v in DEFAULT_MARKERS.items()}
    for src, doc in layers:
        for name, spec in doc.get("markers", {}).items():
            entry = dict(markers.get(name, {}))
            entry.update(spec)
            missing = {"body", "u_mm", "v_mm", "z_mm"} - set(entry)
            if missing:
                raise SchemaError(src.partition(":")[2] or src, f"key 'markers.{name}'",
                                  found=f"no {', '.join(sorted(missing))}",
                                  expected="body, u_mm, v_mm and z_mm for a marker not in the default set")
            markers[name] = entry
            sources[f"markers.{name}"] = src
    return markers


def resolve_config(
    path: str | PathLike[str],
    overrides: Mapping[str, Any] | None = None,
    *,
    require_kind: bool = True,
) -> ResolvedConfig:
    """Resolve the configuration of one measurement file.

    Parameters
    ----------
    path : str or PathLike
        The measurement file.
    overrides : mapping, optional
        Command-line values (same keys as a sidecar); they win over everything.
    require_kind : bool
        Raise when no kind can be determined (``suwave ingest`` passes False).

    Returns
    -------
    ResolvedConfig
        The kind, settings, vehicle values and where each came from.

    Raises
    ------
    SchemaError
        A sidecar, campaign file or the overrides break the schema.
    InputError
        ``require_kind`` and neither the keys nor the parent directory give the kind.
    """
    path = Path(path)
    sidecar = path.with_suffix(".toml")
    sidecar = sidecar if sidecar.is_file() and sidecar.name != CAMPAIGN_FILE else None
    camp = find_campaign_file(path)
    layers: list[tuple[str, dict[str, Any]]] = [("default", dict(DEFAULTS))]
    if camp is not None:
        layers.append((f"campaign:{camp}", load_toml(camp, campaign=True)))
    if sidecar is not None:
        layers.append((f"sidecar:{sidecar}", load_toml(sidecar)))
    if overrides:
        layers.append(("override", validate(dict(overrides), "overrides")))
    config: dict[str, Any] = {}
    sources: dict[str, str] = {}
    vehicle: dict[str, float] = {}
    for src, doc in layers:
        for key, value in doc.items():
            if key == "vehicle":
                for name, v in value.items():
                    vehicle[name] = v
                    sources[f"vehicle.{name}"] = src
            elif key == "channels":
                chans = dict(config.get("channels", {}))
                chans.update(value)
                config["channels"] = chans
                for name in value:
                    sources[f"channels.{name}"] = src
            elif key in ("markers", "name", "description"):
                continue
            else:
                config[key] = value
                sources[key] = src
    config["markers"] = _merge_markers(layers, sources)
    sources.setdefault("markers", "default")
    kind = config.get("kind")
    if kind is None and path.parent.name.lower() in KINDS:
        kind = path.parent.name.lower()
        config["kind"] = kind
        sources["kind"] = f"directory:{path.parent}"
    if kind is None and require_kind:
        raise InputError(path, problem="trial kind unknown",
                         expected=f"kind = {' | '.join(repr(k) for k in KINDS)} in {path.with_suffix('.toml').name} "
                                  f"or campaign.toml, or the file inside a takeoff/, impact/ or thrust/ directory")
    return ResolvedConfig(
        config=MappingProxyType(config), sources=MappingProxyType(sources),
        vehicle=MappingProxyType(vehicle), notes=str(config.get("notes", "")), kind=kind,
        sidecar=sidecar, campaign=camp,
    )


@dataclass(frozen=True)
class Trial:
    """One measurement file with its resolved configuration.

    Attributes
    ----------
    path : Path
        The measurement file.
    name : str
        Its stem (the path relative to the campaign directory when stems clash).
    kind : {"takeoff", "impact", "thrust"}
    recording : Recording
        The file, read.
    config : mapping
        Resolved keys (overrides > sidecar > campaign.toml > docs/model.md defaults), ``markers`` included.
    vehicle : mapping of str to float
        Model-parameter overrides by docs/model.md symbol, SI.
    notes : str
        Free text.
    sources : mapping of str to str
        Where each resolved key came from: ``"override"``, ``"sidecar:<path>"``, ``"campaign:<path>"``,
        ``"directory:<path>"``, ``"default"``, or for a flight-log segment ``"segment:..."`` /
        ``"log state ..."``.
    segment : Segment, optional
        For a trial cut from a flight log: its segment (kind, number, time window); ``name`` is then
        ``"<log>#<kind><n>"`` and ``recording`` holds the standard tables over the window only.
    clocks : tuple
        The clock offsets of the trial's ``companions`` onto its clock
        (:class:`~suwave_analysis.signals.clock.ClockOffset`, set by
        :func:`~suwave_analysis.kinds.clocks.align_trial`); empty until aligned.
    """

    path: Path
    name: str
    kind: str
    recording: Recording
    config: Mapping[str, Any]
    vehicle: Mapping[str, float] = field(default_factory=dict)
    notes: str = ""
    sources: Mapping[str, str] = field(default_factory=dict)
    segment: Any = None
    clocks: tuple = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", Path(self.path))
        for name in ("config", "vehicle", "sources"):
            value = getattr(self, name)
            if not isinstance(value, MappingProxyType):
                object.__setattr__(self, name, MappingProxyType(dict(value)))

    def get(self, key: str, default: Any = None) -> Any:
        """A resolved key, or ``default`` when it is not set."""
        return self.config.get(key, default)

    def __reduce__(self):  # mapping proxies do not pickle (process pools): rebuild from plain dicts
        return (Trial, (self.path, self.name, self.kind, self.recording, _plain(self.config), dict(self.vehicle),
                        self.notes, dict(self.sources), self.segment, tuple(self.clocks)))

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly summary: the recording summary plus name, kind, config, sources, vehicle."""
        out = self.recording.summary()
        out.update(name=self.name, kind=self.kind, config=_plain(self.config), sources=dict(self.sources),
                   vehicle=dict(self.vehicle), notes=self.notes)
        if self.segment is not None:
            out["segment"] = self.segment.to_dict()
        if self.clocks:
            out["clocks"] = [c.to_dict() for c in self.clocks]
        return out


def _plain(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {k: _plain(v) for k, v in obj.items()}
    return obj


def read_recording(path: Path, config: Mapping[str, Any], format: str | None = None,
                   sources: Mapping[str, str] | None = None) -> Recording:
    """Read ``path`` with the ingester forced by ``format`` (or the config's ``format`` key), or detected.

    Sidecar keys that are ingester options (``sample_rate_hz``, ``accel_range_g``, ``thrust_capacity_N``)
    are passed to ingesters whose ``read`` accepts them. A flight log gets the standard analysed tables of
    :func:`~.channels.map_channels` (``[channels]`` declarations from the config; ``sources`` say where
    they came from).
    """
    fmt = format or config.get("format")
    ing = registry.get(fmt) if fmt else registry.detect(path)
    try:
        params = inspect.signature(ing.read).parameters
        accepts_any = any(p.kind is p.VAR_KEYWORD for p in params.values())
    except (TypeError, ValueError):  # pragma: no cover - builtins without a signature
        params, accepts_any = {}, False
    opts = {k: config[k] for k in _READ_OPTIONS if k in config and (k in params or accepts_any)}
    rec = ing.read(Path(path), **opts)
    if config.get("clock_offset_s"):
        rec = shift_clock(rec, float(config["clock_offset_s"]))
    if rec.format in FLIGHT_FORMATS:
        rec = map_channels(rec, config.get("channels"), where=_channels_where(config, sources),
                           accel_range_g=config.get("accel_range_g"))
    return rec


def _channels_where(config: Mapping[str, Any], sources: Mapping[str, str] | None) -> str:
    srcs = sorted({v for k, v in (sources or {}).items() if k.startswith("channels.")})
    return ", ".join(srcs) if srcs else "channels"


def split_selector(path: str | PathLike[str]) -> tuple[Path, str | None]:
    """``"flight.bin#impact2"`` -> ``(Path("flight.bin"), "impact2")``; a path without ``#`` -> ``(path, None)``.

    A name that contains ``#`` and exists as a file is a file, not a selector.
    """
    text = str(path)
    if "#" not in text or Path(text).exists():
        return Path(text), None
    base, _, sel = text.rpartition("#")
    return Path(base), sel or None


def find_log_segments(path: Path, overrides: Mapping[str, Any] | None = None, name: str | None = None
                      ) -> tuple[ResolvedConfig, Recording, list[Any]]:
    """A flight log's resolved keys, its recording (standard tables) and every segment found in it.

    Parameters
    ----------
    path : Path
        The flight log (DataFlash, tlog, MCAP or ULog); a large binary DataFlash log is cut chunk by chunk.
    overrides : mapping, optional
        Command-line keys, same as a sidecar's; they win over sidecar and campaign values.
    name : str, optional
        Prefix of the segments' names (default: the log's stem).

    Returns
    -------
    tuple of (ResolvedConfig, Recording, list of Segment)
        The resolved configuration, the recording and the segments found.

    Raises
    ------
    InputError
        The file is not a flight log.
    """
    from . import segments as seg

    res = resolve_config(path, overrides, require_kind=False)
    if _streamable(path, res.config):
        from .segments_stream import stream_segments

        found, rec = stream_segments(path, name or path.stem, res.config.get("channels"),
                                     where=_channels_where(res.config, res.sources),
                                     accel_range_g=res.config.get("accel_range_g"),
                                     clock_offset_s=float(res.config.get("clock_offset_s") or 0.0))
        return res, rec, found
    rec = read_recording(path, res.config, sources=res.sources)
    if rec.format not in FLIGHT_FORMATS:
        raise InputError(path, problem=f"not a flight log (format {rec.format})",
                         expected="a DataFlash, tlog, MCAP or ULog file to cut into segments")
    return res, rec, seg.find_segments(rec, name or path.stem)


def segment_trials(path: str | PathLike[str], overrides: Mapping[str, Any] | None = None,
                   selector: str | None = None, name: str | None = None,
                   loaded: tuple[ResolvedConfig, Recording, list[Any]] | None = None) -> list[Trial]:
    """The trials cut from one flight log: one per segment, ``<log>#<kind><n>`` (see :mod:`.segments`).

    Parameters
    ----------
    path : path
        The log (``LOG#SELECTOR`` also accepted).
    overrides : mapping, optional
        Command-line keys; ``kind`` (or a sidecar's ``kind``) keeps only segments of that kind,
        ``segment`` chooses segments (``"impact2"``, ``"impact1-4,thrust"``).
    selector : str, optional
        Segment selector; wins over the ``segment`` key.
    name : str, optional
        Prefix of the trial names (default: the log's stem).
    loaded : tuple, optional
        :func:`find_log_segments` of this log, when already read.

    Returns
    -------
    list of Trial
        One per chosen segment, cropped to it.

    Raises
    ------
    InputError
        The log gives no segment (the reason says what is missing), or the selector chooses none.
    """
    from . import segments as seg

    path, sel_in_path = split_selector(path)
    res, rec, found = loaded or find_log_segments(path, overrides, name)
    if not found:
        raise InputError(path, problem="refused: no segment", found=seg.refusal(rec),
                         expected="dives (free fall + entry) or throttle steps")
    selector = selector or sel_in_path or res.config.get("segment")
    chosen = seg.select(found, selector)
    if res.kind is not None:
        chosen = [s for s in chosen if s.kind == res.kind]
    if not chosen:
        have = ", ".join(s.label for s in found)
        raise InputError(path, problem="no segment chosen",
                         found=f"selector {selector!r}, kind {res.kind!r}", expected=f"one of {have}")
    extra = tuple(n for n, tb in rec.tables.items() if tb.meta.get("schema") in
                  ("geometry_msgs/msg/PoseStamped", "nav_msgs/msg/Odometry"))
    out = []
    for s in chosen:
        config, sources = dict(res.config), dict(res.sources)
        config["kind"], sources["kind"] = s.kind, f"segment:{s.info.get('trigger', 'free fall and entry')}"
        if s.kind == "impact":  # its entry speed: the impact kind's step 5 reads the log's state itself
            if sources.get("decel_axis") == "default":
                config["decel_axis"] = "-x"
                sources["decel_axis"] = "segment: vehicle axes FRD, nose-first dive (-x reads +g at rest)"
        elif s.kind == "takeoff" and "t_command_s" not in config:
            config["t_command_s"], sources["t_command_s"] = s.t_event_s, f"segment:{s.info.get('trigger')}"
        cropped = crop_segment(rec, s, extra if s.kind == "takeoff" else ())
        out.append(Trial(path=path, name=s.name, kind=s.kind, recording=cropped, config=config,
                         vehicle=res.vehicle, notes=res.notes, sources=sources, segment=s))
    return out


def crop_segment(rec: Recording, segment: Any, extra: tuple[str, ...] = ()) -> Recording:
    """The recording of one segment: standard tables (and ``extra`` ones) over its window."""
    from .segments import crop

    return crop(rec, segment.t0_s, segment.t1_s, extra)


def _streamable(path: Path, config: Mapping[str, Any]) -> bool:
    """A binary DataFlash log large enough to be segmented chunk by chunk (bounded memory)."""
    from .segments_stream import STREAM_MIN_BYTES

    if config.get("format") not in (None, "dataflash") or path.stat().st_size < STREAM_MIN_BYTES:
        return False
    with open(path, "rb") as fh:
        return fh.read(3) == b"\xa3\x95\x80"


def is_flight_log(path: Path) -> bool:
    """Whether ``path`` is read by a flight-log ingester (autopilot or ROS logs need no trial kind)."""
    try:
        return registry.detect(path).name in FLIGHT_FORMATS
    except SuwaveError:
        return False


def read_trial(path: str | PathLike[str], overrides: Mapping[str, Any] | None = None,
               name: str | None = None) -> Trial:
    """Resolve the configuration of ``path`` and read it into a :class:`Trial`."""
    path, sel = split_selector(path)
    if sel is not None or is_flight_log(path):
        prefix = name.rsplit("#", 1)[0] if name and "#" in name else name
        trials = log_trials(path, overrides, sel, name=prefix)
        if len(trials) > 1:
            raise InputError(path, problem=f"{len(trials)} segments", expected="one: choose it with LOG#KINDn")
        return trials[0]
    return _whole_trial(path, overrides, name)


def log_trials(path: Path, overrides: Mapping[str, Any] | None = None, selector: str | None = None,
               name: str | None = None) -> list[Trial]:
    """The trials of a flight log: its segments; a log without segments (of the kind its sidecar, campaign or
    directory gives) is one trial of that kind, as before (a takeoff MCAP with ``wing_topic``/``body_topic``),
    unless segments were asked for (a selector, or a ``segment`` key: ``--segment``): then the error stands."""
    try:
        return segment_trials(path, overrides, selector, name=name)
    except InputError as exc:
        if selector is None and exc.fields.get("problem") in ("refused: no segment", "no segment chosen"):
            res = resolve_config(path, overrides, require_kind=False)
            if res.kind is not None and res.config.get("segment") is None:
                return [_whole_trial(path, overrides, name)]
        raise


def _whole_trial(path: Path, overrides: Mapping[str, Any] | None, name: str | None) -> Trial:
    res = resolve_config(path, overrides)
    rec = read_recording(path, res.config, sources=res.sources)
    return Trial(path=path, name=name or path.stem, kind=str(res.kind), recording=rec, config=res.config,
                 vehicle=res.vehicle, notes=res.notes, sources=res.sources)


@overload
def load_trials(paths: Any, overrides: Mapping[str, Any] | None = None, *,
                on_error: Literal["raise"] = "raise") -> list[Trial]: ...
@overload
def load_trials(paths: Any, overrides: Mapping[str, Any] | None = None, *,
                on_error: Literal["collect"]) -> tuple[list[Trial], list[tuple[Path, SuwaveError]]]: ...


def load_trials(paths, overrides=None, *, on_error="raise"):
    """Load every trial under ``paths`` (a file another one names in ``companions`` is not a trial of its own).

    Parameters
    ----------
    paths : path or iterable of paths
        Files or directories (recursed; TOML sidecars, ``campaign.toml`` and README/notes files are
        skipped).
    overrides : mapping, optional
        Command-line values, same keys as a sidecar; they win over sidecar and campaign values.
    on_error : {"raise", "collect"}
        ``"raise"``: the first failing file raises its :class:`SuwaveError`. ``"collect"``: return
        ``(trials, failures)`` with ``failures`` a list of ``(path, error)``.

    Returns
    -------
    list of Trial, or (list of Trial, list of (Path, SuwaveError))
    """
    if on_error not in ("raise", "collect"):
        raise ValueError(f"on_error must be 'raise' or 'collect', got {on_error!r}")
    files = iter_data_files(paths)
    comps = companion_files(files)
    files = [f for f in files if f.resolve() not in comps]  # another trial's companion is not a trial
    stems: dict[str, int] = {}
    for f in files:
        stem = split_selector(f)[0].stem
        stems[stem] = stems.get(stem, 0) + 1
    trials: list[Trial] = []
    failures: list[tuple[Path, SuwaveError]] = []
    for f in files:
        base, sel = split_selector(f)
        name = base.stem if stems[base.stem] == 1 else str(base.with_suffix("")).replace("\\", "/")
        try:
            if sel is not None or is_flight_log(base):
                trials.extend(log_trials(base, overrides, sel, name=name))
                continue
            trials.append(read_trial(f, overrides, name=name))
        except SuwaveError as exc:
            if on_error == "raise":
                raise
            failures.append((f, exc))
    return (trials, failures) if on_error == "collect" else trials
