"""Synthetic campaigns: the models (plus an optional hidden effect) seen through simulated sensors, written
in the real file formats with sidecars and a ``campaign.toml``.

>>> import tempfile
>>> with tempfile.TemporaryDirectory() as d:
...     man = make_campaign(d, "thrust", 2, seed=1)
...     [f.path.name for f in man.trials]
['stand_01.csv', 'stand_02.csv']

Everything is deterministic from ``seed``: each trial draws from its own generator seeded by
``(seed, kind, index)``, recorded in the manifest, so one trial can be regenerated alone.

The hidden effect is the truth a diagnosis must find. It is composed into the simulated model
(``model + effect``) and written to each sidecar's ``[hidden_effect]`` table (which the analysis never
reads) and to the manifest; it may be a catalogue effect or a test-only :class:`Effect` subclass that is in
no catalogue.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from ..errors import ModelError
from ..kinds.registry import get_kind, make_model
from ..ingest.sidecar import DEFAULT_MARKERS  # docs/model.md §6 default marker set, defined once
from . import sensors, writers
from .sensors import Noise
from .takeoff_mcap import MCAP_START_NS, THROTTLE_TOPIC, marker_positions_of, write_takeoff_mcap

__all__ = ["make_campaign", "CampaignManifest", "TrialTruth", "resolve_effect", "effect_truth",
           "DEFAULT_MARKERS", "KINDS", "marker_positions_of"]

#: kind -> (seed code, trial generator, its campaign.toml entries or None), each set by :func:`_generator`
GENERATORS: dict[str, tuple[int, Callable[..., Any], Callable[[Mapping[str, Any]], dict] | None]] = {}
G_N = 9.81  #: gravity of the models [m/s^2] (docs/model.md)

# ---------------------------------------------------------------------------------------------------------- manifest
@dataclass(frozen=True)
class TrialTruth:
    """One generated trial and the truth behind it.

    Attributes
    ----------
    path : Path
        The measurement file.
    sidecar : Path
        Its ``<stem>.toml``.
    kind : str
        ``"takeoff"``, ``"impact"`` or ``"thrust"``.
    seed : int
        Seed of this trial's generator.
    params : dict
        Every model parameter value used (SI, namespaced effect parameters included).
    truth : dict
        Kind-specific truth: events in the file's clock (``t_command_s``, ``t_entry_s``, ...), sensor
        imperfections drawn (bias, tare), the format written, outcome/latch for takeoffs.
    """

    path: Path
    sidecar: Path
    kind: str
    seed: int
    params: dict[str, float]
    truth: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: file, sidecar, kind, seed, parameters and true values."""
        return {"path": str(self.path), "sidecar": str(self.sidecar), "kind": self.kind, "seed": self.seed,
                "params": dict(self.params), "truth": _jsonable(self.truth)}


@dataclass(frozen=True)
class CampaignManifest:
    """What :func:`make_campaign` wrote: the files, the truth, the seeds.

    Attributes
    ----------
    out_dir : Path
        Campaign root (holds ``campaign.toml`` and one sub-directory per kind).
    campaign_file : Path
        The ``campaign.toml``.
    trials : list of TrialTruth
        One per measurement file, in generation order.
    hidden_effect : dict or None
        ``{"name", "class", "in_catalogue", "kind", "params"}`` per kind (mapping kind -> record).
    seed : int
        The campaign seed.
    noise : dict
        The :class:`~suwave_analysis.synth.sensors.Noise` used.
    """

    out_dir: Path
    campaign_file: Path
    trials: list[TrialTruth]
    hidden_effect: dict[str, dict[str, Any]]
    seed: int
    noise: dict[str, Any]
    variation: dict[str, Any] = field(default_factory=dict)

    @property
    def files(self) -> list[Path]:
        """Every file written (measurements, sidecars, campaign.toml)."""
        out = [self.campaign_file]
        for t in self.trials:
            out += [t.path, t.sidecar]
        return out

    def of_kind(self, kind: str) -> list[TrialTruth]:
        """The trials of one kind."""
        return [t for t in self.trials if t.kind == kind]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form, as written to ``manifest.json``."""
        return {"out_dir": str(self.out_dir), "campaign_file": str(self.campaign_file), "seed": self.seed,
                "noise": _jsonable(self.noise), "variation": _jsonable(self.variation),
                "hidden_effect": _jsonable(self.hidden_effect), "trials": [t.to_dict() for t in self.trials]}


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [_jsonable(v) for v in obj.tolist()]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


# ---------------------------------------------------------------------------------------------------------- effects
def resolve_effect(spec: Any, kind: str) -> Any:
    """An Effect instance from a specification, for a model of ``kind``.

    ``spec`` may be an Effect instance (test-only effects in no catalogue included), an Effect subclass
    (default parameters), a catalogue name or any :func:`~suwave_analysis.models.effects.load_effect`
    spec (``"file.py:Class"``), a ``(spec, {param: value})`` pair or ``{"name": spec, "params": {...}}``.
    Parameter names may be short (``chi``) or namespaced (``water_inertia.chi``).
    """
    from ..models.effects import Effect, load_effect

    params: Mapping[str, float] = {}
    if isinstance(spec, Mapping):
        params = spec.get("params", {}) or {}
        spec = spec.get("name") or spec.get("effect")
    elif isinstance(spec, (tuple, list)) and len(spec) == 2 and isinstance(spec[1], Mapping):
        spec, params = spec
    if isinstance(spec, Effect):
        eff = spec
        if params:
            eff = type(spec)(**{**{k: p.value for k, p in spec._defaults.items()}, **_short(spec, params)})
    else:
        cls = spec if isinstance(spec, type) else load_effect(str(spec), kind)
        if not (isinstance(cls, type) and issubclass(cls, Effect)):
            raise ModelError(f"hidden effect {spec!r}: expected an Effect, its class or a catalogue name")
        eff = cls(**_short(cls, params))
    from ..models.effects.base import applies

    if not applies(eff, kind):
        raise ModelError(f"hidden effect {eff.name!r} applies to {', '.join(eff.kinds)} models, not {kind}")
    return eff


def _short(cls_or_eff: Any, params: Mapping[str, float]) -> dict[str, float]:
    prefix = cls_or_eff.name + "."
    return {(k[len(prefix):] if k.startswith(prefix) else k): float(v) for k, v in params.items()}


def effect_truth(effect: Any, kind: str) -> dict[str, Any]:
    """The ``[hidden_effect]`` record of an effect: name, class, catalogue membership, parameter values."""
    from ..models.effects import catalogue

    cls = type(effect)
    in_cat = catalogue(kind, plugins=False).get(effect.name) is cls
    return {"name": effect.name, "kind": kind, "class": f"{cls.__module__}:{cls.__qualname__}",
            "in_catalogue": bool(in_cat), "sensor": bool(getattr(effect, "sensor", False)),
            "params": {k: float(v) for k, v in effect.params().valuesdict().items()}}


def kind_model(kind: str, effect: Any) -> Any:
    """The kind's model (the registry's factory) with the hidden effect, if any, composed into it."""
    return make_model(kind, [effect] if effect is not None else ())


def _generator(kind: str, code: int, campaign: Callable[[Mapping[str, Any]], dict] | None = None) -> Callable:
    """Register a trial generator of a registered kind (``code``, in every trial's seed, never changes)."""
    get_kind(kind, where="synth generator")

    def deco(fn: Callable[..., Any]) -> Callable[..., Any]:
        GENERATORS[kind] = (code, fn, campaign)
        return fn
    return deco


# ---------------------------------------------------------------------------------------------------------- the generator
def _trial_seed(seed: int, kind: str, i: int) -> int:
    return int(np.random.SeedSequence([int(seed), GENERATORS[kind][0], i]).generate_state(1, dtype=np.uint32)[0])


def make_campaign(
    out_dir: str | PathLike[str],
    kind: str | Mapping[str, int],
    n_trials: int | None = None,
    hidden_effect: Any = None,
    seed: int = 0,
    noise: str | Noise = "realistic",
    *,
    name: str | None = None,
    write_manifest: bool = True,
    **variation: Any,
) -> CampaignManifest:
    """Write a synthetic campaign: trial files, their sidecars and ``campaign.toml``.

    Parameters
    ----------
    out_dir : str or PathLike
        Campaign root. Trials go to ``out_dir/<kind>/`` (``takeoff_NN.csv``, ``drop_NN.csv``,
        ``stand_NN.csv``); ``campaign.toml`` (and ``manifest.json``, which the loader ignores) at the root.
    kind : {"takeoff", "impact", "thrust"} or mapping
        Trial kind, or ``{kind: n_trials}`` for a mixed campaign (then ``n_trials`` is None).
    n_trials : int
        Number of trials of ``kind``.
    hidden_effect : optional
        Effect composed into the simulated model (see :func:`resolve_effect`); for a mixed campaign a
        mapping ``{kind: spec}``, or one spec that goes to the kinds it applies to. Never written where the
        analysis looks, only to ``[hidden_effect]`` and the manifest.
    seed : int
        Campaign seed; everything is deterministic from it.
    noise : str or Noise
        ``"realistic"`` (default), ``"low"``, ``"high"``, ``"none"`` or a :class:`Noise`.
    name : str, optional
        Campaign name in ``campaign.toml``.
    write_manifest : bool
        Also write ``manifest.json`` (the returned manifest) at the root.
    **variation
        Trial-to-trial variation and settings (defaults in brackets):

        * all kinds: ``vehicle`` ({}): truth overrides of model parameters (SI), written to each
          sidecar's ``[vehicle]`` unless ``declare_vehicle=False``; ``notes``.
        * takeoff: ``motor_angle_deg`` (-5.12), ``motor_angle_sd_deg`` (0.15), ``rate_hz`` (200),
          ``water_level_mm`` (0), ``t_end_s`` (1.2), ``pre_s`` ((0.3, 0.7) still time before the
          command), ``write_t_command`` (True), ``markers`` (docs/model.md §6 set), ``subject`` ("SUWAVE"),
          ``takeoff_format`` ("vicon": Nexus CSV; "mcap": ROS 2 PoseStamped of wing and body + body IMU),
          ``throttle_topic`` (False; "mcap": also the throttle command on ``/throttle``, declared in the
          sidecar's ``[channels]``, so the log is cut into a ``takeoff1`` segment at its step).
        * impact: ``velocities`` (spread over 2-10 m/s), ``rate_hz`` (512), ``decel_axis`` ("+x"),
          ``accel_range_g`` (16), ``write_velocity`` (True), ``mass_kg`` (model's m).
        * thrust: ``thrust_format`` ("mixed": every third log an RCbenchmark export, others plain 1 kHz;
          or "plain" / "rcbenchmark"), ``thrust_unit`` ("gf"), ``rate_hz`` (1000), ``rcb_rate_hz`` (50),
          ``t_command_s`` (0.5), ``duration_s`` (3.0), ``write_t_command`` (False).
        * ``takeoff={...}``, ``impact={...}``, ``thrust={...}``: settings for one kind of a mixed campaign
          (over the common ones), e.g. ``takeoff={"rate_hz": 100}, impact={"rate_hz": 1024}``.

    Returns
    -------
    CampaignManifest
    """
    out = Path(out_dir)
    counts = dict(kind) if isinstance(kind, Mapping) else {kind: n_trials}
    if isinstance(kind, Mapping) and n_trials is not None:
        raise ValueError("give n_trials inside the kind mapping for a mixed campaign")
    for k, n in counts.items():
        if k not in KINDS:
            raise ValueError(f"unknown trial kind {k!r}; expected one of {', '.join(KINDS)}")
        if n is None or int(n) < 0:
            raise ValueError(f"n_trials for {k}: found {n!r}, expected a count >= 0")
    by_kind = isinstance(hidden_effect, Mapping) and bool(hidden_effect) and set(hidden_effect) <= set(KINDS)
    effects_in = dict(hidden_effect) if by_kind else {k: hidden_effect for k in counts}
    if not by_kind and hidden_effect is not None and len(counts) > 1:
        # one effect for a mixed campaign: it goes to the kinds it applies to
        fits = {}
        for k in counts:
            try:
                resolve_effect(hidden_effect, k)
                fits[k] = hidden_effect
            except ModelError:
                pass
        if not fits:
            resolve_effect(hidden_effect, next(iter(counts)))  # raises the informative error
        effects_in = fits
    nz = Noise.preset(noise)
    common = {k: v for k, v in variation.items() if k not in KINDS}
    per_kind = {k: dict(variation.get(k) or {}) for k in KINDS}
    for where, keys in [("", common)] + [(f"{k}=", per_kind[k]) for k in KINDS]:
        unknown = sorted(set(keys) - _KNOWN_VARIATION)
        if unknown:
            raise ValueError(f"unknown variation key(s) {where}{', '.join(unknown)}; expected some of "
                             f"{', '.join(sorted(_KNOWN_VARIATION))}")

    trials: list[TrialTruth] = []
    hidden: dict[str, dict[str, Any]] = {}
    for k, n in counts.items():
        spec = effects_in.get(k)
        eff = resolve_effect(spec, k) if spec is not None else None
        if eff is not None:
            hidden[k] = effect_truth(eff, k)
        model = kind_model(k, eff)
        gen = GENERATORS[k][1]
        for i in range(int(n)):
            s = _trial_seed(seed, k, i)
            trials.append(gen(out / k, i, int(n), model, hidden.get(k), np.random.default_rng(s), s, nz,
                              {**common, **per_kind[k]}, int(seed)))
    camp: dict[str, Any] = {"name": name or out.name, "description":
                            "synthetic campaign written by suwave_analysis.synth.make_campaign "
                            f"(seed {seed}, noise {noise if isinstance(noise, str) else 'custom'})"}
    for k in KINDS:
        if k in counts and GENERATORS[k][2] is not None:
            camp.update(GENERATORS[k][2]({**common, **per_kind[k]}))
    campaign_file = writers.write_campaign_toml(out, camp)
    manifest = CampaignManifest(out, campaign_file, trials, hidden, int(seed), nz.to_dict(),
                                _jsonable({k: v for k, v in variation.items() if k != "markers"}))
    if write_manifest:
        (out / "manifest.json").write_text(json.dumps(relative_manifest(manifest.to_dict(), out), indent=1,
                                                      sort_keys=True) + "\n", encoding="utf-8")
    return manifest


def relative_manifest(d: dict[str, Any], root: Path) -> dict[str, Any]:
    """The manifest with paths relative to the campaign root (so it is reproducible byte for byte)."""
    d = dict(d)
    d["out_dir"] = "."
    d["campaign_file"] = str(Path(d["campaign_file"]).relative_to(root))
    d["trials"] = [dict(t, path=str(Path(t["path"]).relative_to(root)),
                        sidecar=str(Path(t["sidecar"]).relative_to(root))) for t in d["trials"]]
    return d


_KNOWN_VARIATION = {
    "vehicle", "declare_vehicle", "notes",
    "motor_angle_deg", "motor_angle_sd_deg", "rate_hz", "water_level_mm", "t_end_s", "pre_s", "write_t_command",
    "markers", "subject", "takeoff_format", "throttle_topic",
    "velocities", "decel_axis", "accel_range_g", "write_velocity", "mass_kg",
    "thrust_format", "thrust_unit", "rcb_rate_hz", "t_command_s", "duration_s",
}


def sidecar_common(kind: str, hidden: dict[str, Any] | None, variation: Mapping[str, Any],
                   notes: str) -> dict[str, Any]:
    """The sidecar keys every kind writes: ``kind``, ``notes``, ``[vehicle]`` and ``[hidden_effect]``."""
    doc: dict[str, Any] = {"kind": kind, "notes": variation.get("notes", notes)}
    vehicle = dict(variation.get("vehicle", {}))
    if vehicle and variation.get("declare_vehicle", True):
        doc["vehicle"] = {k: float(v) for k, v in vehicle.items()}
    if hidden is not None:
        doc["hidden_effect"] = {"name": hidden["name"], "class": hidden["class"],
                                "in_catalogue": hidden["in_catalogue"], "params": dict(hidden["params"])}
    return doc


def trial_values(model: Any, overrides: Mapping[str, float]) -> dict[str, float]:
    """Every parameter value of the model (effects' namespaced ones included) as simulated, before any
    effect's ``adjust`` hook: the truth in the model's own terms (``t0`` stays the base onset when
    ``dead_time`` adds its ``dt``)."""
    model.resolve(dict(overrides))  # validates names and bounds (ParameterError)
    return {k: float(v) for k, v in model.params().update_values(dict(overrides)).valuesdict().items()}


# ---------------------------------------------------------------------------------------------------------- thrust
@_generator("thrust", 3)
def _thrust_trial(folder: Path, i: int, n: int, model: Any, hidden: dict | None, rng: np.random.Generator,
                  seed: int, noise: Noise, var: Mapping[str, Any], campaign_seed: int) -> TrialTruth:
    fmt = var.get("thrust_format", "mixed")
    if fmt == "mixed":
        fmt = "rcbenchmark" if i % 3 == 2 else "plain"
    if fmt not in ("plain", "rcbenchmark"):
        raise ValueError(f"thrust_format {fmt!r}; expected 'plain', 'rcbenchmark' or 'mixed'")
    overrides = dict(var.get("vehicle", {}))
    values = trial_values(model, overrides)

    def thrust_of_t(t: np.ndarray) -> np.ndarray:
        return np.asarray(model.simulate(overrides, t).thrust_N, dtype=float)

    path = folder / f"stand_{i + 1:02d}.csv"
    T_full = float(values.get("T_ss", 8.5))
    if fmt == "plain":
        t_cmd = float(var.get("t_command_s", 0.5))
        t, cmd, meas, truth = sensors.thrust_stand(
            thrust_of_t, noise=noise, rng=rng, rate_hz=float(var.get("rate_hz", 1000.0)), t_command_s=t_cmd,
            duration_s=float(var.get("duration_s", 3.0)), T_full_N=T_full)
        writers.write_thrust_plain(path, t, cmd, meas)
    else:
        t_cmd = float(rng.uniform(1.0, 1.5))
        cols, truth = sensors.thrust_stand_rcbenchmark(
            thrust_of_t, noise=noise, rng=rng, rate_hz=float(var.get("rcb_rate_hz", 50.0)), t_command_s=t_cmd,
            duration_s=float(var.get("duration_s", 3.0)) + 1.5, T_full_N=T_full)
        writers.write_thrust_rcbenchmark(
            path, cols["t_s"], cols["esc_us"], cols["thrust_N"], thrust_unit=var.get("thrust_unit", "gf"),
            torque_Nm=cols["torque_Nm"], voltage_V=cols["voltage_V"], current_A=cols["current_A"],
            rpm_electrical=cols["rpm_electrical"], accel_g=cols["accel_g"], vibration_g=cols["vibration_g"])
    doc = sidecar_common("thrust", hidden, var, f"synthetic stand log {i + 1} of {n} ({fmt})")
    if var.get("write_t_command", False):
        doc["t_command_s"] = t_cmd
    side = writers.write_sidecar(path, doc)
    truth = dict(truth, format=fmt, t_command_s=t_cmd)
    return TrialTruth(path, side, "thrust", seed, values, truth)


# ---------------------------------------------------------------------------------------------------------- impact
def _velocities(n: int, rng: np.random.Generator, given: Any) -> np.ndarray:
    if given is not None:
        v = np.asarray(given, dtype=float)
        if v.shape != (n,):
            raise ValueError(f"velocities: {v.size} values for {n} drops")
        return v
    base = np.linspace(2.0, 10.0, n) if n > 1 else np.array([6.0])
    step = 8.0 / max(n - 1, 1)
    return np.clip(base + rng.uniform(-0.25, 0.25, n) * min(step, 1.0), 2.0, 10.0)


@_generator("impact", 2)
def _impact_trial(folder: Path, i: int, n: int, model: Any, hidden: dict | None, rng: np.random.Generator,
                  seed: int, noise: Noise, var: Mapping[str, Any], campaign_seed: int) -> TrialTruth:
    # the velocities of the whole series come from a generator of their own, so trial i is reproducible alone
    vs = _velocities(n, np.random.default_rng([campaign_seed, GENERATORS["impact"][0], n, 7]), var.get("velocities"))
    v0 = float(vs[i])
    overrides = dict(var.get("vehicle", {}))
    if "mass_kg" in var:
        overrides["m"] = float(var["mass_kg"])
    values = trial_values(model, overrides)
    first = model.simulate(overrides, v0)
    t_C = float(first.t_C_s)
    # past C the model goes on (the wing rises, |v| v drag): follow it until the specific force is back at
    # 1 g (a_dec = 0), where a floating vehicle comes to rest, so that the file agrees with the model over
    # any comparison window that ends after C
    after = model.simulate(overrides, v0, t_end=t_C + 0.5)
    ta, fa = np.asarray(after.t_s, float), np.asarray(after.specific_force_mps2, float)
    back = np.flatnonzero((ta > t_C) & (fa <= values.get("g", G_N)))
    t_follow = float(ta[back[0]]) if back.size else float(ta[-1])

    def force(t_rel: np.ndarray) -> np.ndarray:
        t_rel = np.asarray(t_rel, dtype=float)
        grid = np.unique(np.clip(np.append(t_rel, 0.0), 0.0, t_follow))
        res = model.simulate(overrides, v0, t_end=t_follow, t_eval=grid)
        return np.interp(t_rel, np.asarray(res.t_s, float), np.asarray(res.specific_force_mps2, float))

    rate = float(var.get("rate_hz", 512.0))
    t, f, events = sensors.drop_timeline(v0, force, t_C, t_model_end_s=t_follow, rate_hz=rate,
                                         rest_before_s=float(rng.uniform(0.3, 0.6)),
                                         rest_after_s=float(rng.uniform(0.5, 0.8)), t_phase=float(rng.random()))
    axis = var.get("decel_axis", "+x")
    rng_g = var.get("accel_range_g", 16.0)
    tilt = var.get("tilts_deg")  # per drop: (tilt, azimuth) of the entry attitude [deg]
    tilt = (0.0, 0.0) if tilt is None else tuple(map(math.radians, tilt[i]))
    a, sens = sensors.accelerometer(f, decel_axis=axis, noise=noise, rng=rng, range_g=rng_g, tilt_rad=tilt[0],
                                    tilt_azimuth_rad=tilt[1])
    path = folder / f"drop_{i + 1:02d}.csv"
    writers.write_accel_csv(path, t, a, sample_rate_hz=rate,
                            metadata={"device": "synthetic 3-axis MEMS logger",
                                      "accel_range_g": "none" if rng_g is None else f"{rng_g:g}"})
    v_meas = v0 + (float(rng.normal(0.0, noise.speed_mps)) if noise.speed_mps else 0.0)
    doc = sidecar_common("impact", hidden, var, f"synthetic drop {i + 1} of {n} at {v0:.2f} m/s")
    if var.get("write_velocity", True):
        doc["impact_velocity_mps"] = round(v_meas, 3)
    doc["drop_height_m"] = round(events["drop_height_m"], 4)
    doc["decel_axis"] = axis
    if "mass_kg" in var:
        doc["mass_kg"] = float(var["mass_kg"])
    if rng_g is not None:
        doc["accel_range_g"] = float(rng_g)
    side = writers.write_sidecar(path, doc)
    truth = dict(events, v_impact_mps=v0, v_measured_mps=round(v_meas, 3), t_C_s=t_C,
                 max_depth_m=float(np.max(first.x_m)), peak_decel_mps2=float(np.max(first.a_dec_mps2)),
                 decel_axis=axis, bias_mps2=sens["bias_mps2"], lsb_mps2=sens["lsb_mps2"], clipped=sens["clipped"],
                 format="accel_csv", rate_hz=rate)
    return TrialTruth(path, side, "impact", seed, values, truth)


# ---------------------------------------------------------------------------------------------------------- takeoff
@_generator("takeoff", 1, lambda s: {"subject": s.get("subject", "SUWAVE"),  # campaign.toml entries
                                     "water_level_mm": float(s.get("water_level_mm", 0.0))})
def _takeoff_trial(folder: Path, i: int, n: int, model: Any, hidden: dict | None, rng: np.random.Generator,
                   seed: int, noise: Noise, var: Mapping[str, Any], campaign_seed: int) -> TrialTruth:
    rate = float(var.get("rate_hz", 200.0))
    t_end = float(var.get("t_end_s", 1.2))
    fmt = var.get("takeoff_format", "vicon")
    if fmt not in ("vicon", "mcap"):
        raise ValueError(f"takeoff_format {fmt!r}; expected 'vicon' or 'mcap'")
    qc_deg = float(var.get("motor_angle_deg", -5.12)) + float(rng.normal(0.0, var.get("motor_angle_sd_deg", 0.15)))
    qc_deg = round(qc_deg, 3)
    lo, hi = var.get("pre_s", (0.3, 0.7))
    t_cmd = round(float(rng.uniform(lo, hi)) + float(rng.random()) / rate, 6)
    markers = {k: dict(v) for k, v in (var.get("markers") or DEFAULT_MARKERS).items()}
    subject = var.get("subject", "SUWAVE")
    water = float(var.get("water_level_mm", 0.0)) * 1e-3
    overrides = dict(var.get("vehicle", {}))
    overrides["qC"] = math.radians(qc_deg)
    values = trial_values(model, overrides)
    sub = 2 if fmt == "mcap" else 1  # the IMU samples at twice the capture rate
    t_file, t_model = sensors.capture_frames(rate * sub, t_cmd, t_end)
    grid = np.unique(t_model)
    res = model.simulate(overrides, t_end=t_end, t_eval=grid)
    t_sim = np.asarray(res.t_s, dtype=float)
    keep = t_model <= t_sim[-1] + 1e-12  # a run that stops early (sunk, over-rotated) ends the capture
    t_file, t_model = t_file[keep], t_model[keep]
    idx = np.clip(np.searchsorted(t_sim, t_model - 1e-12), 0, t_sim.size - 1)
    pos_u = marker_positions_of(res, markers, t_sim)
    pos = {f"{subject}:{m}": p[idx][::sub] for m, p in pos_u.items()}
    seen = sensors.capture_markers(pos, rate_hz=rate, water_level_m=water, noise=noise, rng=rng)
    doc = sidecar_common("takeoff", hidden, var, f"synthetic takeoff {i + 1} of {n}, qC = {qc_deg:.3f} deg")
    doc["motor_angle_deg"] = qc_deg
    if var.get("write_t_command", True):
        doc["t_command_s"] = t_cmd
    if var.get("markers"):
        doc["markers"] = markers
    if fmt == "vicon":
        path = folder / f"takeoff_{i + 1:02d}.csv"
        writers.write_vicon_nexus(path, rate, seen)
    else:
        path = folder / f"takeoff_{i + 1:02d}.mcap"
        thr = sensors.throttle_step(t_file[0], t_file[-1], t_cmd) if var.get("throttle_topic") else None
        doc.update(write_takeoff_mcap(path, res, t_sim, idx, t_file, sub, markers, seen, subject, water, noise, rng, thr,
                                      g=G_N))
        if thr is not None:  # the autopilot's throttle, declared: the log's takeoff segment comes from its step
            doc["channels"] = {"throttle": f"{THROTTLE_TOPIC}.data"}
        if "t_command_s" in doc:  # the MCAP clock is the log time, ns since the UNIX epoch
            doc["t_command_s"] = MCAP_START_NS / 1e9 + t_cmd
    side = writers.write_sidecar(path, doc)
    gaps = {k: int(np.count_nonzero(np.isnan(v[:, 0]))) for k, v in seen.items()}
    truth = {"t_command_s": t_cmd, "t_command_file_s": doc.get("t_command_s", t_cmd), "motor_angle_deg": qc_deg, "rate_hz": rate, "water_level_mm": water * 1e3,
             "outcome": getattr(res, "outcome", None),
             "latch_time_s": optional_float(getattr(res, "latch_time_s", None)),
             "latch_angle_deg": optional_float(getattr(res, "latch_angle_deg", None)), "n_frames": int(t_file[::sub].size),
             "gap_frames": gaps, "format": "vicon_nexus" if fmt == "vicon" else "mcap"}
    return TrialTruth(path, side, "takeoff", seed, values, truth)


def optional_float(x: Any) -> float | None:
    """``float(x)``, or None for None or a value that is not a number."""
    try:
        return None if x is None else float(x)
    except (TypeError, ValueError):
        return None


KINDS = tuple(sorted(GENERATORS, key=lambda k: GENERATORS[k][0]))  #: the kinds it writes, in seed-code order
