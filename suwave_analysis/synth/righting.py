"""Synthetic righting campaigns (docs/model.md §8): Vicon Nexus trajectories of a capsized vehicle righting itself.

>>> import tempfile
>>> with tempfile.TemporaryDirectory() as d:
...     man = make_righting_campaign(d, 1, seed=1)
...     t = man.trials[0]
...     t.path.name, t.truth["outcome"], t.truth["latch_face"]
('righting_01.csv', 'righted', 'lower')

Each trial: the righting model (plus an optional hidden effect) from its capsized start, the §8.4 throttle
pulse at a drawn command time, the docs/model.md §6 markers seen by the simulated cameras (noise, dropouts,
markers under water as gaps: on the inverted wing the upper-side markers start under water), written as a
Nexus CSV with a sidecar (``kind = "righting"``, ``motor_angle_deg``, ``t_command_s``, ``[vehicle]``,
``[hidden_effect]``) and a ``campaign.toml``. The truth (start state, outcome, t_V, t_U, latch face and
time in the file's clock) goes to the manifest only.

The campaign loader reads these trials as the ``righting`` kind (:mod:`suwave_analysis.kinds.righting`), which
``compare`` and ``diagnose`` take.
"""

from __future__ import annotations

import json
import math
from os import PathLike
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import sensors, writers
from .campaign import (DEFAULT_MARKERS, CampaignManifest, TrialTruth, effect_truth, optional_float, relative_manifest,
                       resolve_effect, sidecar_common, trial_values)
from .sensors import Noise

__all__ = ["make_righting_campaign", "RIGHTING_VARIATION"]

KIND = "righting"
KIND_CODE = 4   #: seed code of the kind (takeoff 1, impact 2, thrust 3)
#: variation keys of :func:`make_righting_campaign`
RIGHTING_VARIATION = {"vehicle", "declare_vehicle", "notes", "motor_angle_deg", "motor_angle_sd_deg",
                      "throttle_cut_s", "start", "rate_hz", "water_level_mm", "t_end_s", "pre_s",
                      "write_t_command", "markers", "subject"}


def _trial_seed(seed: int, i: int) -> int:
    return int(np.random.SeedSequence([int(seed), KIND_CODE, i]).generate_state(1, dtype=np.uint32)[0])


def make_righting_campaign(out_dir: str | PathLike[str], n_trials: int, hidden_effect: Any = None, seed: int = 0,
                           noise: str | Noise = "realistic", *, name: str | None = None,
                           write_manifest: bool = True, **variation: Any) -> CampaignManifest:
    """Write a synthetic righting campaign: ``out_dir/righting/righting_NN.csv`` + sidecars + ``campaign.toml``.

    Parameters
    ----------
    out_dir : str or PathLike  campaign root
    n_trials : int  number of trials (>= 0)
    hidden_effect : optional  an effect for the righting model (any takeoff or righting effect; see
        :func:`~suwave_analysis.synth.campaign.resolve_effect`), written only to ``[hidden_effect]`` and the manifest
    seed, noise, name, write_manifest : as :func:`~suwave_analysis.synth.make_campaign`
    **variation
        ``motor_angle_deg`` (−5.12) and ``motor_angle_sd_deg`` (0.15) per trial; ``throttle_cut_s`` (the
        model's t_c, 0.30 s from the command; written to ``[vehicle]`` as ``t_c``); ``start`` ("hanging");
        ``rate_hz`` (200); ``water_level_mm`` (0); ``t_end_s`` (4.0, the §8.6 run); ``pre_s`` ((0.3, 0.7) still
        time before the command); ``write_t_command`` (True); ``markers``; ``subject`` ("SUWAVE");
        ``vehicle`` ({}) truth overrides (SI) and ``declare_vehicle`` (True); ``notes``.

    Returns
    -------
    CampaignManifest
        The trials written and the truth behind them.
    """
    unknown = sorted(set(variation) - RIGHTING_VARIATION)
    if unknown:
        raise ValueError(f"unknown variation key(s) {', '.join(unknown)}; expected some of "
                         f"{', '.join(sorted(RIGHTING_VARIATION))}")
    if n_trials is None or int(n_trials) < 0:
        raise ValueError(f"n_trials: found {n_trials!r}, expected a count >= 0")
    from ..models.righting import RightingModel

    out = Path(out_dir)
    nz = Noise.preset(noise)
    eff = resolve_effect(hidden_effect, KIND) if hidden_effect is not None else None
    hidden = {KIND: effect_truth(eff, KIND)} if eff is not None else {}
    model = RightingModel() + eff if eff is not None else RightingModel()
    trials = []
    for i in range(int(n_trials)):
        s = _trial_seed(seed, i)
        trials.append(_trial(out / KIND, i, int(n_trials), model, hidden.get(KIND), np.random.default_rng(s), s, nz,
                             variation))
    camp = {"name": name or out.name, "subject": variation.get("subject", "SUWAVE"),
            "water_level_mm": float(variation.get("water_level_mm", 0.0)),
            "description": "synthetic righting campaign written by suwave_analysis.synth.make_righting_campaign "
                           f"(seed {seed}, noise {noise if isinstance(noise, str) else 'custom'})"}
    campaign_file = writers.write_campaign_toml(out, camp)
    manifest = CampaignManifest(out, campaign_file, trials, hidden, int(seed), nz.to_dict(),
                                {k: v for k, v in variation.items() if k != "markers"})
    if write_manifest:
        (out / "manifest.json").write_text(json.dumps(relative_manifest(manifest.to_dict(), out), indent=1,
                                                      sort_keys=True) + "\n", encoding="utf-8")
    return manifest


def _trial(folder: Path, i: int, n: int, model: Any, hidden: dict | None, rng: np.random.Generator, seed: int,
           noise: Noise, var: Mapping[str, Any]) -> TrialTruth:
    rate = float(var.get("rate_hz", 200.0))
    t_end = float(var.get("t_end_s", 4.0))
    qc_deg = round(float(var.get("motor_angle_deg", -5.12)) + float(rng.normal(0.0, var.get("motor_angle_sd_deg",
                                                                                            0.15))), 3)
    lo, hi = var.get("pre_s", (0.3, 0.7))
    t_cmd = round(float(rng.uniform(lo, hi)) + float(rng.random()) / rate, 6)
    markers = {k: dict(v) for k, v in (var.get("markers") or DEFAULT_MARKERS).items()}
    subject = var.get("subject", "SUWAVE")
    water = float(var.get("water_level_mm", 0.0)) * 1e-3
    vehicle = dict(var.get("vehicle", {}))
    if "throttle_cut_s" in var:
        vehicle["t_c"] = float(var["throttle_cut_s"])
    overrides = {**vehicle, "qC": math.radians(qc_deg)}
    values = trial_values(model, overrides)
    start = var.get("start", "hanging")
    res = model.simulate(overrides, t_end=t_end, start=start)
    t_file, t_model = sensors.capture_frames(rate, t_cmd, t_end)
    keep = t_model <= float(res.t_s[-1]) + 1e-12   # a dive ends the run and the capture
    t_file, t_model = t_file[keep], t_model[keep]
    pos = res.marker_positions(markers, t_model)   # cubic Hermite between the 1 ms outputs
    seen = sensors.capture_markers(
        {f"{subject}:{m}": pos[[f"{m}.x", f"{m}.y", f"{m}.z"]].to_numpy() for m in markers},
        rate_hz=rate, water_level_m=water, noise=noise, rng=rng)
    if vehicle and var.get("declare_vehicle", True):
        var = {**var, "vehicle": vehicle}
    doc = sidecar_common(KIND, hidden, var, f"synthetic righting {i + 1} of {n}, qC = {qc_deg:.3f} deg")
    doc["motor_angle_deg"] = qc_deg
    if var.get("write_t_command", True):
        doc["t_command_s"] = t_cmd
    if var.get("markers"):
        doc["markers"] = markers
    path = folder / f"righting_{i + 1:02d}.csv"
    writers.write_vicon_nexus(path, rate, seen)
    side = writers.write_sidecar(path, doc)

    def clock(t: float) -> float | None:  # model time -> file clock
        return None if not math.isfinite(t) else t + t_cmd

    truth = {"t_command_s": t_cmd, "motor_angle_deg": qc_deg, "rate_hz": rate, "water_level_mm": water * 1e3,
             "start": start, "initial_state": res.initial_state(), "outcome": res.outcome,
             "t_vertical_s": clock(res.t_vertical_s), "t_righted_s": clock(res.t_righted_s),
             "latch_face": res.latch_face, "latch_time_s": clock(res.latch_time_s),
             "latch_angle_deg": optional_float(res.latch_angle_deg) if res.latched else None,
             "n_frames": int(t_file.size), "gap_frames": {k: int(np.count_nonzero(np.isnan(v[:, 0])))
                                                          for k, v in seen.items()},
             "format": "vicon_nexus"}
    return TrialTruth(path, side, KIND, seed, values, truth)

