"""Fake steps and a tiny accelerometer campaign for the pipeline and report tests."""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from suwave_analysis.errors import FitError
from suwave_analysis.models.params import Parameter
from suwave_analysis.models.results import error_entry, param_block, parameter_entry, with_schema
from suwave_analysis.pipeline import Step, register_step, registered_steps, unregister_step

EVENTS: list[tuple[str, str, float]] = []  # (what, trial, time) — in-process clusters share this list
_LOCK = threading.Lock()


class Result:
    def __init__(self, d: dict[str, Any]) -> None:
        self.d = d

    def to_dict(self) -> dict[str, Any]:
        return self.d


def _est(name: str, value: float, stderr: float, unit: str = "1") -> Parameter:
    return Parameter(name, value, unit, 0.0, 1e4).estimated(value, stderr, (value - 2 * stderr, value + 2 * stderr),
                                                         source="fake fit")


def _typed(doc: dict[str, Any], params: list[Parameter], rmse: float | None = None,
           scope: str = "campaign") -> dict[str, Any]:
    """A fake result as the real ones are written: a block per parameter and the typed records."""
    doc.update({p.name: param_block(p) for p in params})
    errors = [] if rmse is None else [error_entry("rmse", rmse, "m/s^2", scope=scope)]
    return with_schema(doc, [parameter_entry(p, scope=scope) for p in params], errors)


def _log(what: str, who: str) -> None:
    with _LOCK:
        EVENTS.append((what, who, time.perf_counter()))


def fake_fit(trials, settings):
    (t,) = trials
    if "bad" in t.name:
        raise FitError(f"{t.name}: no water entry found in accel/a_x, expected a rise above 2 g")
    a = np.asarray(t.recording.tables["accel"].columns["a_x"], float)
    time.sleep(settings.get("options", {}).get("sleep_s", 0.0))
    _log("trial", t.name)
    if "nofit" in t.name:  # a batch-style library result: nothing fitted, the reason in "failures"
        return Result(_typed({"drops": [], "failures": [{"file": str(t.path),
                                                         "error": f"{t.name}: no free fall found"}]}, []))
    inner = [{"file": f"{t.path}#2", "error": "step 2: record ends 0.1 s after the command"}] \
        if "partial" in t.name else []
    return Result(_typed({"failures": inner, "drops": [{"file": str(t.path), "peak_decel_mps2": float(a.max())}]},
                         [_est("C_B", float(abs(a.mean())), 0.01)], rmse=0.05))  # a dive log is in FRD axes


def fake_pooled(trials, settings):
    _log("pooled", ",".join(t.name for t in trials))
    return Result(_typed({"n": len(trials)}, [_est("C_B", 0.6, 0.01), _est("C_V", 50.0, 0.5, "kg/m^3")]))


def fake_diagnose(trials, settings):
    _log("diagnose", ",".join(t.name for t in trials))
    mu = _est("added_mass.mu_a", 0.31, 0.02)
    return Result(with_schema({
        "model": "impact", "trials": [t.name for t in trials], "noise_rms": 0.2,
        "baseline": {"rmse": 1.0, "bic": 100.0, "params": {}},
        "candidates": [{"effect": "added_mass", "description": "water moving with the wing", "rmse": 0.21,
                        "delta_bic": -250.0, "params": {"added_mass.mu_a": {"value": 0.31, "stderr": 0.02}},
                        "significant": True},
                       {"effect": "skin_friction", "description": "", "rmse": 0.9, "delta_bic": -3.0,
                        "params": {}, "significant": False}],
        "discovered": [], "verdict": {"missing_effect": "added_mass",
                                      "explanation": "an added mass of water <b>explains</b> the peak"},
        "ladder": [{"model": "base", "rmse": 1.0, "bic": 100.0},
                   {"model": "base + added_mass", "rmse": 0.21, "bic": -150.0}],
        "findings": [{"phase": "peak", "t_start_s": 0.01, "t_end_s": 0.05, "channel": "accel/a_x",
                      "rmse": 1.5, "noise_rms": 0.2, "ratio": 7.5, "significant": True}],
    }, [parameter_entry(mu, scope="added_mass", path="candidates.[added_mass].params.added_mass.mu_a")],
        [error_entry("rmse", 1.0, "m/s^2", scope="baseline", path="baseline.rmse")]))


def fake_figures(result, trials, scope, settings):
    from suwave_analysis.report.specs import figure_spec, panel, series
    names = "-".join(t.name for t in trials)
    t = np.linspace(0.0, 2.0, 50)
    return [figure_spec(f"fake-{scope}-{names}", f"fake {scope} figure <fig>",
                        [panel("a", "m/s^2", [series("measured </script><b>x</b>", t, np.sin(t), "dots"),
                                              series("model", t, np.sin(t) * 0.9)]),
                         panel("residual", "m/s^2", [series("residual", t, np.sin(t) * 0.1)],
                               bands=[{"y0": -0.05, "y1": 0.05}])])]


class FakeSteps:
    """Context manager: replace the impact steps by fakes, restore the registry afterwards."""

    def __init__(self, figures: bool = False, extra: list[Step] | None = None) -> None:
        self.figures = figures
        self.extra = extra or []

    def __enter__(self) -> "FakeSteps":
        self.saved = registered_steps()
        EVENTS.clear()
        figs = fake_figures if self.figures else None
        register_step(Step("impact", "fit", trial=fake_fit, pooled=fake_pooled, figures=figs))
        register_step(Step("impact", "diagnose", pooled=fake_diagnose, figures=figs))
        for s in self.extra:
            register_step(s)
        return self

    def __exit__(self, *exc: Any) -> None:
        for key in list(registered_steps()):
            unregister_step(*key)
        for step in self.saved.values():
            register_step(step)


def write_drop(path: Path, seed: int, n: int = 256) -> Path:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 512.0
    a = np.where(t > 0.2, 3.0 * np.exp(-(t - 0.2) / 0.05), 0.0) + rng.normal(0, 0.02, n)
    lines = ["# sample_rate_hz: 512", "t_s,a_x [g],a_y [g],a_z [g]"]
    lines += [f"{ti:.6f},{ai:.4f},0.0000,0.0000" for ti, ai in zip(t, a)]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def make_campaign(root: Path, n: int = 3, notes: str = "drop tests") -> Path:
    """``root/camp/impact/drop<i>.csv`` with sidecars and a campaign.toml; returns the campaign dir."""
    camp = root / "camp"
    for i in range(n):
        f = write_drop(camp / "impact" / f"drop{i}.csv", seed=i)
        f.with_suffix(".toml").write_text(f'notes = "drop {i}"\nimpact_velocity_mps = {2.0 + i}\n',
                                          encoding="utf-8")
    (camp / "campaign.toml").write_text(f'notes = "{notes}"\n', encoding="utf-8")
    return camp


def write_pipeline(root: Path, body: str = "", name: str = "fake") -> Path:
    p = root / f"{name}.toml"
    p.write_text(f'[pipeline]\nname = "{name}"\ntitle = "Fake run"\n[inputs]\npaths = ["camp"]\n'
                 f"[impact.fit]\n[impact.diagnose]\n{body}", encoding="utf-8")
    return p
