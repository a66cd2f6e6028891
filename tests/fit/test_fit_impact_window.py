"""The analysis window of a drop ends with its FIRST water-entry event: a later secondary impact or an arrest
is never taken as the peak or as point C; fits that end on a bound or disagree with the paper procedure warn."""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.data import Recording, Table
from suwave_analysis.fit.impact import first_event_end, fit_impact
from suwave_analysis.ingest.campaign import Trial
from suwave_analysis.models.impact import ImpactModel
from suwave_analysis.synth.sensors import drop_timeline

G = 9.81


def pass_through_drop(rate: float = 4000.0, seed: int = 0):
    """A cone-nosed cylinder: 0.5 s free fall, a 4.6 g entry pulse at 5 ms, then 1.8 g while it keeps going
    (v stays > 3 m/s), and at 0.1 s a 30 g secondary impact that stops it, then it hangs at 1 g."""
    rng = np.random.default_rng(seed)
    t = np.arange(-0.6, 0.6, 1.0 / rate)
    f = np.zeros_like(t)
    w = t > 0
    tau = 0.005
    f[w] = 45.0 * (t[w] / tau) * np.exp(1 - t[w] / tau) + 17.8 * (1 - np.exp(-t[w] / 0.003))
    s = t > 0.1
    f[s] += 300.0 * np.exp(-0.5 * ((t[s] - 0.115) / 0.006) ** 2)
    f[t > 0.14] = G
    f[t < -0.5] = G  # hanging before the release
    f += rng.normal(0, 0.05, t.size)
    a = np.stack([f, rng.normal(0, 0.05, t.size), rng.normal(0, 0.05, t.size)], axis=1)
    return t, a


def wedge_drop(v0: float = 4.0, rate: float = 512.0):
    model = ImpactModel(geometry="wedge")
    t_C = model.simulate({}, v0=v0).t_C_s

    def force(t_rel):
        grid = np.unique(np.clip(np.append(np.asarray(t_rel, float), 0.0), 0.0, t_C))
        r = model.simulate({}, v0=v0, t_end=t_C, t_eval=grid)
        return np.interp(t_rel, r.t_s, r.specific_force_mps2)

    t, f, _ = drop_timeline(v0, force, t_C, rate_hz=rate, t_phase=0.3, rest_before_s=0.4)
    return t, np.stack([f, 0 * f, 0 * f], axis=1)


def trial(t, a, name, config=None) -> Trial:
    cols = {k: a[:, i] for i, k in enumerate(("a_x", "a_y", "a_z"))}
    tab = Table("accel", t, cols, {k: "m/s^2" for k in cols}, meta={"sensor": "accel"})
    rec = Recording(path=f"{name}.csv", format="accel_csv", tables={"accel": tab}, sha256="0" * 64)
    return Trial(path=rec.path, name=name, kind="impact", recording=rec, config=dict(config or {}))


def test_secondary_impact_is_not_the_peak_nor_point_C() -> None:
    t, a = pass_through_drop()
    good = trial(*wedge_drop(), "wedge", {"impact_velocity_mps": 4.0})
    bad = trial(t, a, "cone", {"nose": "cone", "cone_half_angle_deg": 45.0})
    rep = fit_impact([good, bad])
    assert [d.name for d in rep.drops] == ["wedge"]  # the other drop is refused, this one still fits
    (where, err), = rep.failures
    assert "cone" in where and "no point C inside the first water-entry event" in str(err)
    assert "second impact" in str(err) and "--max-depth" in str(err)
    # with an explicit window the entry is analysed, and the peak is the entry pulse, not the 30 g impact
    rep = fit_impact([bad], max_time_s=0.3)
    (d,) = rep.drops
    assert d.t_peak_s == pytest.approx(0.005, abs=0.001)
    assert d.peak_decel_mps2 + G == pytest.approx(45.0 + 17.8 * (1 - np.exp(-5 / 3)), abs=2.0)
    assert d.t_s[-1] < 0.105 and any("first water-entry event" in n for n in d.notes)


def test_model_drops_have_no_early_event_end() -> None:
    """Eq. 12's specific force falls monotonically from the peak to C: the wedge drop keeps its whole window."""
    for v0 in (2.0, 10.0):
        t, a = wedge_drop(v0, rate=4000.0)
        (d,) = fit_impact([trial(t, a, "w", {"impact_velocity_mps": v0})]).drops
        assert np.isfinite(d.t_C_s) and d.t_s[-1] == pytest.approx(d.t_C_s)
        k = t >= d.t_entry_s
        end = first_event_end(t[k] - d.t_entry_s, a[k, 0], noise=0.05)
        assert end is None or t[k][end[0]] - d.t_entry_s > d.t_C_s


def test_bound_is_a_flag_and_disagreement_a_warning_in_the_report_and_json() -> None:
    t, a = pass_through_drop()
    trials = [trial(t, a, f"cone{i}", {"nose": "cone", "cone_half_angle_deg": 45.0}) for i in range(3)]
    rep = fit_impact(trials, max_time_s=0.3)
    assert rep.result is not None and "C_B" in rep.result.at_bound
    js = rep.to_dict()
    assert js["warnings"] == rep.warnings and js["flags"] == rep.flags
    assert any("C_B" in w and "bound" in w for w in rep.flags)  # not an estimate: a flag (exit 1)
    assert not any("C_B" in w and "ended on its bound" in w for w in rep.warnings)
    assert any("mass 0.584 kg" in w for w in rep.warnings)  # SUWAVE default mass on a cone: said so
    assert js["mass"] == [{"mass_kg": 0.584, "source": "docs/model.md default: the SUWAVE's mass"}]
    assert "FLAGGED:" in str(rep) and "WARNING:" in str(rep) and "mass: 0.584 kg" in str(rep)


def soft_spring_drop(rate: float = 4000.0, seed: int = 0):
    """A drop seen through a soft mount: after entry the specific force creeps up to 0.6 g (never above 1 g in
    the first 100 ms) before the mount bottoms out, so a window of 50 ms holds no deceleration at all."""
    rng = np.random.default_rng(seed)
    t = np.arange(-0.6, 0.3, 1.0 / rate)
    f = np.zeros_like(t)
    w = t > 0
    f[w] = 0.6 * G * (1 - np.exp(-t[w] / 0.01))
    late = t > 0.1
    f[late] += 0.9 * G * (1 - np.exp(-(t[late] - 0.1) / 0.02))  # the mount bottoms out later: 1.5 g
    f[t < -0.5] = G
    f += rng.normal(0, 0.05, t.size)
    return t, np.stack([f, rng.normal(0, 0.05, t.size), rng.normal(0, 0.05, t.size)], axis=1)


def test_a_window_without_deceleration_is_flagged(tmp_path) -> None:
    t, a = soft_spring_drop()
    trials = [trial(t, a, f"soft{i}", {"nose": "cone", "cone_half_angle_deg": 45.0, "impact_velocity_mps": 4.4})
              for i in range(2)]
    rep = fit_impact(trials, max_time_s=0.05, fit_C_B=False)
    assert rep.drops and all(d.peak_decel_mps2 <= 0 for d in rep.drops)
    flags = [f for f in rep.flags if "holds no deceleration" in f]
    assert len(flags) == 2 and "soft0" in flags[0] and rep.to_dict()["flags"] == rep.flags
    assert "FLAGGED: soft0: the window holds no deceleration" in str(rep)
    # a drop with a deceleration pulse is not flagged for it
    good = fit_impact([trial(*wedge_drop(), "wedge", {"impact_velocity_mps": 4.0})])
    assert not [f for f in good.flags if "deceleration" in f]


def test_console_table_tells_multi_drop_names_apart() -> None:
    tabs = {}
    for k, v0 in (("SR451001", 3.0), ("SR451002", 4.0)):
        t, a = wedge_drop(v0)
        cols = {c: a[:, i] for i, c in enumerate(("a_x", "a_y", "a_z"))}
        tabs[k] = Table(k, t, cols, {c: "m/s^2" for c in cols}, meta={"sensor": "accel"})
    rec = Recording(path="cone_water_impact_SR45100.mat", format="mat", tables=tabs, sha256="0" * 64)
    tr = Trial(path=rec.path, name="cone_water_impact_SR45100", kind="impact", recording=rec,
               config={"drop_height_m": 0.6})
    rep = fit_impact([tr])
    rows = str(rep).splitlines()[1:3]
    assert rows[0].split()[0] == "cone_water_impact_SR45100/SR451001"
    assert rows[1].split()[0] == "cone_water_impact_SR45100/SR451002"
