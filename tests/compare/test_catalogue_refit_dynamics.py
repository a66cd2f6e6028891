"""A catalogue effect's refit finds its global optimum (issue 13 item 2), drops and takeoffs: data made
with the effect at seeded points of its documented range (the parameter's bounds: each edge away from
the null, and one interior point), plus the trial-to-trial variation of real campaigns
(benchmarks/_families.py: ±1 % drop speed and entry tilts of U(0, 5°) per drop; ±0.5° body angle at
rest and ±1 % thrust per takeoff), is refitted with that effect to <= 1.05x the noise floor.

The refit is the diagnosis's own (``run_diagnosis`` with the one candidate: screening start, multi-starts,
continuation and cold restarts, refinement), without the discovery that would follow a failure. The
points that still fail are marked ``xfail(strict=True)`` with the reason: they are known, reported
failures, and the test says so when one starts to pass.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from _families import Drawn, write_campaign  # noqa: E402

from suwave_analysis.compare.diagnose.adapters import comparison_builder  # noqa: E402
from suwave_analysis.compare.diagnose.catalogue import candidate_from_effect, candidates_for  # noqa: E402
from suwave_analysis.compare.diagnose.core import run_diagnosis  # noqa: E402
from suwave_analysis.compare.problem import load_trials_for  # noqa: E402
from suwave_analysis.kinds.registry import get_kind  # noqa: E402
from suwave_analysis.models.effects import catalogue  # noqa: E402

TILT_DEG = 5.0  #: entry tilts of U(0, TILT_DEG) per drop (the entry attitude nuisance's variation)
SEED = 11


def points(kind: str, name: str) -> list[tuple[str, dict[str, float]]]:
    """Seeded points of an effect's documented range: ``(label, {parameter: value})``.

    The strength (the first freed parameter with a "no effect" value) at its upper bound, at its lower
    bound when the range extends below the null, and at a random fraction U(0.1, 0.9) of the way to the
    upper bound; the other freed parameters at one seeded draw of their range (log-uniform when
    positive). An effect without a null (a frequency) takes its first parameter's lower edge and an
    interior point.
    """
    cls = catalogue(kind, plugins=False)[name]
    cand = candidate_from_effect(name, cls)
    short = {k: k.split(".", 1)[1] for k in cand.free}
    by_name = {p.name: p for p in cls.PARAMS}
    rng = np.random.default_rng(sum(map(ord, name)))

    def draw(p) -> float:
        if p.lower > 0:
            return float(np.exp(rng.uniform(np.log(p.lower), np.log(p.upper))))
        return float(rng.uniform(p.lower, p.upper))

    strength = [short[k] for k in cand.free if cand.null.get(k) is not None]
    if not strength:  # e.g. slosh: f_s -> infinity is the null
        k = short[cand.free[0]]
        p = by_name[k]
        return [("lower edge", {k: float(p.lower)}), ("interior", {k: draw(p)})]
    k = strength[0]
    p, null = by_name[k], float(cand.null[next(f for f in cand.free if short[f] == k)])
    others = {short[f]: draw(by_name[short[f]]) for f in cand.free if short[f] != k}
    frac = float(rng.uniform(0.1, 0.9))
    out = [("upper edge", {k: float(p.upper), **others})]
    if p.lower < null:
        out.append(("lower edge", {k: float(p.lower), **others}))
    out.append(("interior", {k: null + frac * (float(p.upper) - null), **others}))
    return out


def refit(directory: Path, kind: str, name: str) -> dict:
    """The diagnosis of ``directory`` with the one candidate ``name`` (no discovery), as its JSON dict."""
    trials = load_trials_for([directory], kind)
    build, _, _, unit, names = comparison_builder(trials, kind, fit=list(get_kind(kind).fitted))
    return run_diagnosis(build, candidates_for(kind, only=[name]), model=kind, trials=names, unit=unit,
                         analytic=get_kind(kind).analytic).to_dict()


#: (kind, effect, point) -> why its refit still fails (docs/diagnose.md, "Refit tests")
KNOWN = {
    ("impact", "bias_drift", "lower edge"): "a drift of -500 m/s^3 keeps the reading below 1 g through the "
                                            "impact: the drop's free fall and entry are not found",
}
#: takeoff points whose refit still leaves more than 1.05x the noise floor (docs/diagnose.md, "Refit tests")
_TAKEOFF_FAILING = {
    "body_drag_air": ("upper edge",), "hinge_spring": ("interior",), "slosh": ("lower edge",),
    "surface_drag": ("upper edge", "lower edge"), "thrust_near_water": ("interior",),
    "wing_suction": ("upper edge", "lower edge", "interior"),
}
KNOWN.update({("takeoff", n, lab): "the takeoff refit stops short of the noise floor (docs/diagnose.md)"
              for n, labs in _TAKEOFF_FAILING.items() for lab in labs})


def _cases(kind: str) -> list:
    out = []
    for name in sorted(n for n in catalogue(kind, plugins=False) if n != "dead_time"):
        for label, vals in points(kind, name):
            why = KNOWN.get((kind, name, label))
            marks = [pytest.mark.slow] + ([pytest.mark.xfail(reason=why, strict=True)] if why else [])
            out.append(pytest.param(kind, name, vals, id=f"{kind}-{name}-{label.replace(' ', '_')}", marks=marks))
    return out


@pytest.mark.parametrize(("kind", "name", "values"), _cases("impact") + _cases("takeoff"))
def test_effect_anywhere_in_its_range_is_refitted_to_the_noise_floor(tmp_path, kind, name, values):
    cls = catalogue(kind, plugins=False)[name]
    write_campaign(tmp_path, kind, Drawn("catalogue", kind, cls, dict(values), (name,)), SEED,
                   **({"tilt_deg": TILT_DEG} if kind == "impact" else {}))
    d = refit(tmp_path, kind, name)
    (cand,) = d["candidates"]
    if d["baseline"]["rms_over_noise"] <= 1.05:
        return  # the nuisances and the model's own parameters absorb it: nothing to refit
    assert cand["refitted"] and cand["rms_over_noise"] <= 1.05, (d["baseline"]["rms_over_noise"], cand["params"])


def test_the_points_cover_each_edge_away_from_the_null():
    pts = dict(points("impact", "cavity"))
    assert pts["upper edge"] == {"kappa": 1.0} and pts["lower edge"] == {"kappa": -0.5}
    assert 0.0 < pts["interior"]["kappa"] < 1.0
    assert [lab for lab, _ in points("impact", "skin_friction")] == ["upper edge", "interior"]  # null = lower bound
