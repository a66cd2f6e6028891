"""The gaps rule tells markers under water (explained, docs/model.md §6) from capture drop-outs above it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from suwave_analysis.kinds.takeoff import marker_set, marker_tracks
from suwave_analysis.synth import make_campaign
from suwave_analysis.synth.sensors import Noise, vicon_from_newtonian
from suwave_analysis.validate import validate
from suwave_analysis.validate.output import write_junit
from suwave_analysis.validate.submerged import capture_yaw, marker_gaps


def _capture(x, y, qW, qB, rng, hide_underwater=True):
    """Lab positions (Vicon axes, water at Z = 0) of the default marker set, 0.5 mm noise, NaN under water."""
    tracks = marker_tracks(x, y, qW, qB, marker_set(None))
    out = {}
    for m, p in tracks.items():
        v = vicon_from_newtonian(p) + rng.normal(0.0, 5e-4, p.shape)
        if hide_underwater:
            v[p[:, 1] < 0.0] = np.nan
        out[m] = v
    return out, tracks


def _rocking(n=400):
    """A hull that rocks: the pivot 40 mm above the water, the body swinging so that B3 dips in and out."""
    t = np.linspace(0.0, 2.0, n)
    qW = np.zeros(n)
    qB = math.radians(20.0) + math.radians(30.0) * np.sin(2 * math.pi * t)
    return t, np.linspace(0.0, 0.3, n), np.full(n, 0.04), qW, qB


def test_markers_hidden_under_water_are_explained_and_a_dropout_above_is_not() -> None:
    rng = np.random.default_rng(3)
    t, x, y, qW, qB = _rocking()
    pos, truth = _capture(x, y, qW, qB, rng)
    under = truth["B3"][:, 1] < 0.0
    assert 0.2 < under.mean() < 0.8  # B3 really goes in and out of the water
    above = np.flatnonzero(~under)[40:80]
    pos["B3"][above] = np.nan  # 40 frames lost by the cameras while B3 is in the air
    g = marker_gaps(pos)
    assert np.array_equal(g["B3"].missing, under | np.isin(np.arange(t.size), above))
    # every dropped frame is unexplained; of the submerged ones, only frames within noise of the surface may be
    assert g["B3"].unexplained[above].all()
    near = np.abs(truth["B3"][:, 1]) < 5e-3
    assert not (g["B3"].unexplained & under & ~near).any()
    assert g["B3"].submerged[under & ~near].all()
    for m in ("W1", "W2", "W3", "B1", "B2"):
        assert not g[m].missing.any() and not g[m].submerged.any()


def test_a_wing_entirely_under_water_is_explained_only_if_it_can_be() -> None:
    """No wing marker seen: the pivot (from the body) decides whether the whole wing can be below the surface."""
    rng = np.random.default_rng(4)
    n = 50
    x = np.zeros(n)
    qW, qB = np.full(n, math.pi), np.full(n, -math.radians(90.0))  # capsized: the wing upside down
    for pivot_y, expected in [(0.01, True), (0.5, False)]:
        pos, _ = _capture(x, np.full(n, pivot_y), qW, qB, rng, hide_underwater=False)
        for m in ("W1", "W2", "W3"):
            pos[m][:] = np.nan
        g = marker_gaps(pos)
        for m in ("W1", "W2", "W3"):
            assert g[m].missing.all() and bool(g[m].submerged.all()) is expected, (pivot_y, m)


def _takeoff(tmp_path: Path) -> Path:
    make_campaign(tmp_path, {"takeoff": 1}, seed=11, noise=Noise(mocap_dropouts_per_s=0.0))
    (f,) = sorted((tmp_path / "takeoff").glob("*.csv"))
    return f


def _rows(f: Path) -> tuple[list[str], str]:
    text = f.read_text()
    nl = "\r\n" if "\r\n" in text else "\n"
    return text.split(nl), nl


def test_validate_passes_a_marker_hidden_only_under_water_and_fails_one_dropped_above(tmp_path: Path) -> None:
    f = _takeoff(tmp_path)
    lines, nl = _rows(f)
    head = lines[2].split(",")
    col = head.index("SUWAVE:B3")
    data = [i for i, ln in enumerate(lines) if ln[:1].isdigit() and i > 4]
    hidden = [i for i in data if lines[i].split(",")[col] == ""]
    assert 0.2 < len(hidden) / len(data) < 0.8  # B3 starts under water: the takeoff's gaps by design
    rep = validate([f])
    assert rep.exit_code == 0, rep.text()
    (ok,) = [x for x in rep.findings if x.check == "gaps" and "missing per channel" in x.message]
    assert ok.details["submerged_fraction"]["SUWAVE:B3"] == pytest.approx(len(hidden) / len(data), abs=0.02)
    assert ok.value < 0.05
    junit = write_junit(rep, tmp_path / "junit.xml").read_text()
    assert 'name="submerged_fraction.SUWAVE:B3"' in junit  # the details are JUnit properties too
    # the cameras lose B3 for 10 % of the record while it is in the air (after it came out of the water)
    seen = [i for i in data if lines[i].split(",")[col] != ""]
    for i in seen[-len(data) // 10:]:
        cells = lines[i].split(",")
        cells[col:col + 3] = ["", "", ""]
        lines[i] = ",".join(cells)
    f.write_text(nl.join(lines))
    rep = validate([f])
    (bad,) = [x for x in rep.failed if x.check == "gaps"]
    assert "SUWAVE:B3" in bad.message and "above the water" in bad.message
    assert bad.value == pytest.approx(0.10, abs=0.02) and bad.limit == 0.05
    assert bad.details["submerged_fraction"]["SUWAVE:B3"] == pytest.approx(len(hidden) / len(data), abs=0.02)


def test_a_declared_marker_radius_lets_the_water_hide_a_marker_whose_centre_is_just_above() -> None:
    rng = np.random.default_rng(5)
    n = 40
    th = math.radians(20.0)  # B3 (u = -120, v = 30 mm) at 0.019 - 0.120 sin(th) + 0.030 cos(th) = +6.2 mm
    pos, truth = _capture(np.zeros(n), np.full(n, 0.019), np.zeros(n), np.full(n, th), rng, hide_underwater=False)
    assert 0.004 < truth["B3"][0, 1] < 0.008
    pos["B3"][:] = np.nan
    assert not marker_gaps(pos)["B3"].submerged.any()  # the centre is above the surface: a drop-out
    g = marker_gaps(pos, {"B3": {"radius_mm": 15.0}})
    assert g["B3"].submerged.all()  # a 15 mm marker with its centre 6 mm up dips into the water
    assert not marker_gaps(pos, {"B3": {"radius_mm": 1.0}})["B3"].submerged.any()


def test_a_yawed_capture_frame_is_found_and_changes_nothing() -> None:
    rng = np.random.default_rng(3)
    t, x, y, qW, qB = _rocking()
    pos, _ = _capture(x, y, qW, qB, rng)
    assert abs(capture_yaw(pos)) < 0.01
    psi = 0.15  # the kinds' lab axes turned about the vertical: X = c x + s z, Y = s x - c z
    c, s = math.cos(psi), math.sin(psi)
    turned = {m: np.column_stack([c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1], p[:, 2]])
              for m, p in pos.items()}
    assert capture_yaw(turned) == pytest.approx(psi, abs=0.01)
    a, b = marker_gaps(pos), marker_gaps(turned)
    for m in a:
        assert np.array_equal(a[m].submerged, b[m].submerged), m
