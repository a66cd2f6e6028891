"""Synthetic data from a known truth, in the real file formats (docs/model.md §6).

* :mod:`.writers` -- Vicon Nexus CSV, drop-accelerometer CSV, RCbenchmark and plain thrust-stand CSV,
  sidecar/campaign TOML, ROS 2 MCAP.
* :mod:`.sensors` -- what the instruments record of the truth: motion capture (frame convention,
  noise, underwater occlusion, dropouts), a 512 Hz drop accelerometer (free fall, bias, noise,
  quantisation, clipping), thrust stands (tare, noise, propeller vibration; 1 kHz and RCbenchmark-like).
* :mod:`.flight`, :mod:`.flight_writers` -- flight logs (DataFlash, tlog, MCAP, ULog) holding dives or thrust
  steps made by the models: :func:`~.flight.make_dive_log`, :func:`~.flight.make_thrust_log`.
* :mod:`.campaign` -- :func:`make_campaign`: the models plus an optional hidden effect, through the
  sensors, into trial files + sidecars + ``campaign.toml``, with a manifest of the truth.
* :mod:`.righting` -- :func:`make_righting_campaign`: righting trials (docs/model.md §8) as Vicon Nexus CSV,
  with the same sidecars, hidden effects and manifest.

``synth`` sits above ``compare`` in the layers (it may use ingest, signals, models, fit, compare);
nothing in the package below it imports it.
"""

from .campaign import CampaignManifest, TrialTruth, effect_truth, make_campaign, resolve_effect
from .righting import make_righting_campaign
from .sensors import Noise

__all__ = ["make_campaign", "make_righting_campaign", "CampaignManifest", "TrialTruth", "resolve_effect",
           "effect_truth", "Noise"]
