"""The user's acceptance test of ``suwave diagnose`` (issue 6): a matrix of synthetic campaigns.

Each campaign is written in the real file formats by ``suwave_analysis.synth.make_campaign`` from the
models plus ONE hidden effect (every catalogue effect, and test-only effects that are in no catalogue),
at realistic noise, with the effect's strength and the seed varied across the matrix; plus clean
campaigns. Each is read back with ``load_trials`` and diagnosed in the default configuration (the
kind's default fitted parameters, free command times, no exact command times in the sidecars).
Printed per kind and overall:

* the fraction of campaigns whose TOP verdict names the hidden effect (never through ``tied_with``,
  never by substring) - target >= 90 %; for non-catalogue effects "right" = the top verdict is a
  catalogue effect of that signature, or a discovered term is on the ladder's best model and the
  error after it is <= 1.2x the noise floor (the scoring of ``bench_generalization.py``);
* the error after adding the found effect relative to the error of the TRUE model refitted (the
  achievable floor: the stand's rotor vibration is in the synthetic noise and no model explains it)
  and to the white-noise floor - target <= 1.2x;
* the false-positive rate on clean campaigns - target 0 of N;
* the time one diagnosis takes (takeoff: three trials) - target < 60 s on 2 cores.

Usage: ``python benchmarks/bench_diagnose_matrix.py [--kinds thrust,impact,takeoff] [--seeds 2] [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from suwave_analysis.models.effects import Effect
from suwave_analysis.models.effects.filters import resonator2
from suwave_analysis.models.params import Parameter


# ------------------------------------------------------------------------------ test-only effects
class QuadraticHingeDamping(Effect):
    """TEST-ONLY (in no catalogue): hinge torque -c |qB_dot| qB_dot."""

    name = "quad_hinge"
    kinds = ("takeoff",)
    PARAMS = (Parameter("c", 1e-4, "N*m*s^2/rad^2", 0.0, 1.0, doc="quadratic hinge damping"),)

    def forces(self, state: Any, p: Mapping[str, float]) -> Any:
        Q = np.zeros(5)
        if not state.latched:
            Q[3] = -p["c"] * abs(state.qd[3]) * state.qd[3]
        return Q


class ThrustImmersion(Effect):
    """TEST-ONLY: the thrust falls with the immersion depth, dT = -a (L_I / L_BS) T along the thrust line."""

    name = "thrust_immersion"
    kinds = ("takeoff",)
    PARAMS = (Parameter("a", 0.3, "1", 0.0, 1.0, doc="fractional thrust loss when fully immersed"),)

    def forces(self, state: Any, p: Mapping[str, float]) -> Any:
        v = state.params
        xb, _ = state.unit("B")
        ang = state.thetaB + v["qC"]
        F = -p["a"] * state.L_I / v["L_BS"] * state.T * np.array([math.cos(ang), math.sin(ang)])
        return state.point_force(F, v["L_BM"] * xb, "B")


class StandResonance23(Effect):
    """TEST-ONLY: a 23 Hz stand mode (zeta 0.03) rings after the step."""

    name = "stand_23hz"
    kinds = ("thrust",)
    sensor = True
    PARAMS = (Parameter("g", 0.3, "1", 0.0, 3.0, doc="fraction of the mode seen"),)

    def measure(self, result: Any, p: Mapping[str, float]) -> Any:
        T = np.asarray(result.thrust_N, float)
        return result.replace(thrust_N=T + p["g"] * (resonator2(result.t_s, T, 23.0, 0.03) - T))


class MountResonance23(Effect):
    """TEST-ONLY: the accelerometer mount rings at 23 Hz (zeta 0.05)."""

    name = "mount_23hz"
    kinds = ("impact",)
    sensor = True
    PARAMS = (Parameter("g", 0.4, "1", 0.0, 3.0, doc="fraction of the mount's motion sensed"),)

    def measure(self, result: Any, p: Mapping[str, float]) -> Any:
        f = np.asarray(result.specific_force_mps2, float)
        return result.replace(specific_force_mps2=f + p["g"] * (resonator2(result.t_s, f, 23.0, 0.05) - f))


class WettedViscousDrag(Effect):
    """TEST-ONLY: a laminar drag growing with the wetted length, F = -c x v while the nose is wet.

    Not in the catalogue and not a term of the discovery library (which has x, v, x |v| v, ...)."""

    name = "wetted_viscous"
    kinds = ("impact",)
    PARAMS = (Parameter("c", 20.0, "N*s/m^2", 0.0, 1e3, doc="laminar drag per wetted length and speed"),)

    def forces(self, state: Any, p: Mapping[str, float]) -> float:
        return -p["c"] * state.x * state.v if state.x > 0.0 else 0.0


class InflowOvershoot(Effect):
    """TEST-ONLY: dynamic inflow, the thrust overshoots after the step before the wake settles,
    dT = a T_ss (s / tau_i) e^(1 - s/tau_i) for s = t - t0 >= 0 (peak a T_ss at s = tau_i)."""

    name = "inflow_overshoot"
    kinds = ("thrust",)
    PARAMS = (Parameter("a", 0.08, "1", 0.0, 1.0, doc="overshoot as a fraction of the steady thrust"),
              Parameter("tau_i", 0.15, "s", 0.01, 2.0, vary=False, doc="time of the overshoot peak"))

    def forces(self, state: Any, p: Mapping[str, float]) -> Any:
        v = state.params
        s = np.maximum(np.asarray(state.t, float) - v["t0"], 0.0) / p["tau_i"]
        return p["a"] * v["T_ss"] * s * np.exp(1.0 - s)


# ------------------------------------------------------------------------------ the matrix
#: kind -> catalogue effect -> typical strength {param: value}; each campaign scales it by U(0.6, 1.4)
TYPICAL: dict[str, dict[str, dict[str, float]]] = {
    "thrust": {"dead_time": {"dt": 0.03}, "second_order": {"tau2": 0.03}, "slew_limit": {"t_ramp": 0.08},
               "battery_sag": {"k_sag": 0.02}, "esc_deadband": {"T_db": 0.8}, "prop_wash": {"eps": 0.05},
               "loadcell_lowpass": {"tau_s": 0.015}, "loadcell_resonance": {"g": 1.0}},
    "impact": {"added_mass": {"mu_a": 0.3}, "skin_friction": {"C_f": 0.003}, "cavity": {"kappa": 0.3},
               "entry_angle": {"beta": math.radians(12.0)}, "bias_drift": {"b_1": 4.0},
               "accel_lowpass": {"tau_s": 0.004}, "mount_resonance": {"g": 1.0}},
    "takeoff": {"wing_aero": {"A_W": 0.12}, "water_inertia": {"chi": 0.3}, "slosh": {"f_s": 4.0},
                "hinge_viscous": {"c_h": 0.0005}, "hinge_coulomb": {"tau_c": 0.002},
                "hinge_spring": {"k_h": 0.005}, "wing_suction": {"c_s": 10.0}, "surface_drag": {"c_w": 0.5},
                "thrust_near_water": {"eps": -0.15}, "body_drag_air": {"CdA": 0.05}},
}
#: kind -> (test-only effect class, typical strength, substrings one of which the top discovered term's
#: depends_on must hold, catalogue effects of the same signature that also count as naming it). The
#: 23 Hz resonances are catalogue physics (a mount or stand mode) far from the catalogue's typical
#: frequency; the other four are in no catalogue.
NON_CATALOGUE: dict[str, list[tuple[type, dict[str, float], tuple[str, ...], tuple[str, ...]]]] = {
    "thrust": [(StandResonance23, {"g": 0.3}, ("resonance 2",), ("loadcell_resonance",)),
               # an overshoot decaying as the wake builds up is the signature prop_wash models
               (InflowOvershoot, {"a": 0.08}, ("lag", "d2T"), ("prop_wash",))],
    "impact": [(MountResonance23, {"g": 0.4}, ("resonance 2",), ("mount_resonance",)),
               (WettedViscousDrag, {"c": 4.0}, ("x*v",), ())],
    "takeoff": [(QuadraticHingeDamping, {"c": 1e-4}, ("qB_dot",), ("hinge_viscous", "hinge_coulomb")),
                (ThrustImmersion, {"a": 0.3}, ("L_I",), ("thrust_near_water",))],
}
N_TRIALS = {"thrust": 3, "impact": 6, "takeoff": 3}
EXPLAINED = 1.2  #: a discovered term counts when the error after it is at most this x the noise floor


@dataclass
class Case:
    kind: str
    label: str
    hidden: Any
    truth: dict[str, float] = field(default_factory=dict)
    expect: str | None = None        # catalogue name, or None for clean
    expect_signal: tuple[str, ...] = ()  # non-empty for non-catalogue effects (the signal they act on)
    expect_names: tuple[str, ...] = ()   # ... and catalogue effects of the same signature
    seed: int = 0


def cases(kinds: list[str], seeds: int, quick: bool = False) -> list[Case]:
    out: list[Case] = []
    for kind in kinds:
        for s in range(seeds):
            rng = np.random.default_rng([7, s, len(kind)])
            out.append(Case(kind, "clean", None, seed=100 + s))
            for name, typ in TYPICAL[kind].items():
                if quick and s > 0:
                    continue
                scale = float(rng.uniform(0.6, 1.4))
                params = {k: v * scale for k, v in typ.items()}
                if name in ("loadcell_resonance", "mount_resonance"):
                    params[("f_n")] = (40.0 if kind == "thrust" else 80.0) * float(rng.uniform(0.92, 1.08))
                out.append(Case(kind, name, (name, params), params, expect=name, seed=200 + 17 * s))
            for cls, typ, signal, names in NON_CATALOGUE[kind]:
                scale = float(rng.uniform(0.7, 1.3))
                params = {k: v * scale for k, v in typ.items()}
                out.append(Case(kind, cls.name, cls(**params), params, expect_signal=signal, expect_names=names,
                                seed=300 + 11 * s))
    return out


def run_case(case: Case, workdir: Path) -> dict[str, Any]:
    from suwave_analysis.compare.diagnose.core import diagnose, fit_hypothesis
    from suwave_analysis.compare.diagnose.adapters import comparison_builder
    from suwave_analysis.ingest.campaign import load_trials
    from suwave_analysis.kinds.registry import get_kind
    from suwave_analysis.synth import make_campaign

    d = workdir / f"{case.kind}_{case.label}_{case.seed}"
    make_campaign(d, case.kind, N_TRIALS[case.kind], hidden_effect=case.hidden, seed=case.seed)
    trials = load_trials([d])
    t0 = time.perf_counter()
    rep = diagnose(trials, case.kind)
    seconds = time.perf_counter() - t0
    dd = rep.to_dict()
    verdict = dd["verdict"]["missing_effect"]
    top = dd["discovered"][0]["depends_on"] if dd["discovered"] else None
    best = dd["ladder"][-1]["effects"] if dd["ladder"] else []
    remaining = dd.get("remaining_over_noise")
    if case.expect_signal:
        discovered = any(str(e).startswith("discovered:") for e in best)
        right = verdict in case.expect_names or (discovered and remaining is not None and remaining <= EXPLAINED)
    elif case.expect is None:
        right = dd["status"] == "clean"
    else:
        right = verdict == case.expect
    after = dd["ladder"][-1]["rmse"]
    # the achievable floor: the true model (hidden effect at its truth, catalogue or test-only) refitted
    # with the nuisance parameters
    floor = dd["noise_rms"]
    if case.hidden is not None:
        from suwave_analysis.synth.campaign import resolve_effect

        eff = resolve_effect(case.hidden, case.kind)
        fitted = list(get_kind(case.kind).fitted)
        build, *_ = comparison_builder(trials, case.kind, fit=fitted)
        prob = build((eff,))
        spec = {k: p for k, p in prob.params.items()}
        free = [k for k, p in spec.items() if p.vary and k in fitted or ":" in k and p.vary]
        floor = fit_hypothesis(prob, "truth", free=free).rmse
    return {"kind": case.kind, "label": case.label, "seed": case.seed, "truth": case.truth, "verdict": verdict,
            "tied_with": dd["verdict"]["tied_with"], "discovered": top, "right": bool(right),
            "rmse_base": dd["baseline"]["rmse"], "rmse_after": after, "noise_rms": dd["noise_rms"],
            "truth_floor": floor, "after_over_floor": after / floor if floor else float("nan"),
            "after_over_noise": after / dd["noise_rms"], "seconds": seconds,
            "confidence": dd["verdict"]["confidence"]}


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for kind in sorted({r["kind"] for r in rows}) + ["all"]:
        rs = [r for r in rows if kind in ("all", r["kind"])]
        eff = [r for r in rs if r["label"] != "clean"]
        clean = [r for r in rs if r["label"] == "clean"]
        noncat = [r for r in eff if r["label"] not in TYPICAL.get(r["kind"], {})]
        found = [r for r in eff if r["right"]]
        # identifiable: the true model refitted beats the baseline by more than 5 % (else the fitted
        # parameters and nuisances absorb the effect and no data can call it missing)
        ident = [r for r in eff if r.get("truth_floor") and r.get("rmse_base", 0) > 1.05 * r["truth_floor"]]
        cat = [r for r in found if r["after_over_floor"] == r["after_over_floor"] and r["label"] in
               TYPICAL.get(r["kind"], {})]
        nc = [r for r in noncat if r["right"] and r["after_over_floor"] == r["after_over_floor"]]
        out[kind] = {
            "campaigns_with_effect": len(eff), "named_right": len(found),
            "non_catalogue": len(noncat), "non_catalogue_right": sum(1 for r in noncat if r["right"]),
            "fraction_right": len(found) / len(eff) if eff else float("nan"),
            "identifiable": len(ident), "identifiable_right": sum(1 for r in ident if r["right"]),
            "clean": len(clean), "false_positives": sum(1 for r in clean if not r["right"]),
            "median_after_over_truth_floor": float(np.median([r["after_over_floor"] for r in cat])) if cat else None,
            "max_after_over_truth_floor": float(np.max([r["after_over_floor"] for r in cat])) if cat else None,
            "max_after_over_truth_floor_non_catalogue": float(np.max([r["after_over_floor"] for r in nc])) if nc else None,
            "max_after_over_noise": max((r["after_over_noise"] for r in found if "after_over_noise" in r), default=None),
            "median_seconds": float(np.median([r["seconds"] for r in rs])) if rs else None,
            "max_seconds": float(np.max([r["seconds"] for r in rs])) if rs else None,
        }
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kinds", default="thrust,impact,takeoff")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="one seed for the catalogue effects, clean for all seeds")
    ap.add_argument("--json", default=None, help="write every row and the summary to this file")
    args = ap.parse_args(argv)
    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases(kinds, args.seeds, args.quick):
            try:
                row = run_case(case, Path(tmp))
            except Exception as exc:  # a benchmark reports every case, failures included
                row = {"kind": case.kind, "label": case.label, "seed": case.seed, "right": False,
                       "error": f"{type(exc).__name__}: {exc}", "after_over_floor": float("nan"), "seconds": 0.0}
            rows.append(row)
            print(json.dumps({k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items()
                              if k not in ("truth",)}), flush=True)
    summary = summarise(rows)
    print("SUMMARY", json.dumps(summary, indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": rows, "summary": summary}, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
