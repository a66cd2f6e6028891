"""Righting model (docs/model.md §8): every number of §8.3 and §8.8 to its printed digits."""

import math

import numpy as np
import pytest

from suwave_analysis.errors import ModelError
from suwave_analysis.models.righting import RightingModel
from suwave_analysis.models.righting import capsized_state
from suwave_analysis.models.righting_sweep import righting_range, walk_range

D = math.radians


def same(value, printed: str) -> bool:
    """``value`` rounds to ``printed`` (within half a unit of its last digit, plus 1e-9 relative slack)."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return abs(value - float(printed)) <= 0.5 * 10 ** -decimals * (1 + 1e-9)


@pytest.fixture(scope="module")
def model():
    return RightingModel()


@pytest.fixture(scope="module")
def nominal(model):
    return model.simulate()


# ----------------------------------------------------------------------------------------------- §8.3
EQUILIBRIA = {  # y, qW, qB, θB, L_I0, F_B, F_Bw, y_S (docs/model.md §8.3)
    "hanging": ("0.0053524", "180.0118", "288.6762", "108.6880", "0.15435", "2.6498", "3.0792", "0.00542"),
    "latched": ("-0.0003979", "181.2733", "0", "181.2733", "0.01790", "0.3074", "5.4217", "0.00716"),
    "forward": ("0.0005368", "181.2293", "179.1226", "0.3519", "0.07259", "1.2463", "4.4828", "0.00783"),
}


@pytest.mark.parametrize("kind", sorted(EQUILIBRIA))
def test_capsized_equilibria_table(kind):
    s = capsized_state(kind)
    got = (s.y_m, s.qW_deg, s.qB_deg, s.thetaB_deg, s.L_I0_m, s.F_B_N, s.F_Bw_N, s.y_S_m)
    for name, g, printed in zip(("y", "qW", "qB", "thetaB", "L_I0", "F_B", "F_Bw", "y_S"), got, EQUILIBRIA[kind]):
        assert same(g, printed), (kind, name, g, printed)
    assert s.residual_N < 4e-14
    assert s.latched == (kind == "latched")


def test_hanging_state_is_unstable_with_the_printed_modes():
    s = capsized_state("hanging")
    assert s.stability == "unstable"
    assert same(s.growth_rate_per_s, "6.267")
    assert [round(w, 1) for w in s.frequencies_rad_s] == [57.9, 29.8]
    # exactly one real mode grows
    assert sum(1 for v in s.eigenvalues if v.real > 1e-3) == 1


@pytest.mark.parametrize("kind", ["latched", "forward"])
def test_other_capsized_states_are_neutrally_stable(kind):
    assert capsized_state(kind).stability == "neutrally stable"


def test_equilibrium_follows_the_parameters():
    a, b = capsized_state("hanging"), capsized_state("hanging", params={"S_B": 0.0025 * 0.9})
    assert b.residual_N < 1e-12 and abs(b.qB_deg - a.qB_deg) > 0.1
    with pytest.raises(ModelError, match="expected one of hanging, latched, forward"):
        capsized_state("sideways")


# ----------------------------------------------------------------------------------------------- §8.8
TRAJECTORY = [  # t, x, y, qW, qB, θB mod 360, T (docs/model.md §8.8)
    (0.05, "0.0000", "0.0054", "180.01", "288.68", "108.69", "0.000"),
    (0.10, "-0.0003", "0.0089", "179.15", "288.89", "108.04", "3.344"),
    (0.20, "-0.0040", "0.0646", "168.84", "289.96", "98.80", "6.603"),
    (0.30, "0.0161", "0.1939", "145.06", "292.55", "77.61", "7.802"),
    (0.40, "0.1067", "0.3145", "112.03", "275.78", "27.81", "2.870"),
    (0.50, "0.2085", "0.3354", "88.34", "238.84", "327.19", "1.056"),
    (0.60, "0.3018", "0.3123", "67.67", "221.57", "289.24", "0.388"),
    (0.70, "0.4028", "0.2143", "39.24", "221.27", "260.51", "0.143"),
    (0.80, "0.4881", "0.0226", "3.47", "220.57", "224.04", "0.053"),
    (1.00, "0.6788", "-0.0026", "-1.42", "75.02", "73.60", "0.007"),
    (1.50, "1.1493", "-0.0011", "-1.03", "0", "358.97", "0.000"),
    (4.00, "3.2449", "-0.0011", "-1.09", "0", "358.91", "0.000"),
]


@pytest.fixture(scope="module")
def nominal_tight(model):
    return model.simulate(rtol=1e-9, atol=1e-11, max_step=4e-4)


@pytest.mark.parametrize("tight", [False, True], ids=["default", "tight"])
@pytest.mark.parametrize("row", TRAJECTORY, ids=[f"t={r[0]}" for r in TRAJECTORY])
def test_nominal_trajectory_rows(request, row, tight):
    nominal = request.getfixturevalue("nominal_tight" if tight else "nominal")
    t, *printed = row
    i = int(np.argmin(np.abs(nominal.t_s - t)))
    assert abs(nominal.t_s[i] - t) < 1e-12
    z = nominal.states[i]
    got = (z[0], z[1], math.degrees(z[2]), math.degrees(z[3]), math.degrees(z[2] + z[3]) % 360.0, nominal.T[i])
    for name, g, p in zip(("x", "y", "qW", "qB", "thetaB", "T"), got, printed):
        assert same(g, p), (t, name, g, p)


def test_nominal_events(nominal):
    r = nominal
    assert r.outcome == "righted" and r.start == "hanging"
    assert same(r.t_vertical_s, "0.4909") and same(r.t_righted_s, "0.7839")
    assert same(r.t_righted_s - r.t_start_s, "0.734")
    assert same(r.t_settled_s, "0.866")
    assert r.latch_face == "lower" and same(r.latch_time_s, "1.1371") and same(r.latch_angle_deg, "-1.78")
    assert same(r.y_min_m, "-0.0123") and same(r.qW_min_deg, "-5.38")
    # the trailing edge stays in the water for the whole turn-over; the nose rises to 0.336 m at 0.483 s
    turn = (r.t_s >= 0.15) & (r.t_s <= 0.78)
    yS = r.signal("y_S_m")[turn]
    assert yS.max() < 0 and same(yS.min(), "-0.0045") and same(yS.max(), "-0.0001")
    k = int(np.argmax(r.y))
    assert same(r.y[k], "0.336") and same(r.t_s[k], "0.483")
    # 0.838 m/s mean drift over 1.5-4 s (no skin friction in the base model)
    i, j = int(np.argmin(abs(r.t_s - 1.5))), len(r.t_s) - 1
    assert same((r.x[j] - r.x[i]) / (r.t_s[j] - r.t_s[i]), "0.838")


MOTOR_TABLE = [  # qC, outcome, t_V, t_U, (face, t, qW), qW_min (docs/model.md §8.8)
    (-16, "not_righted", None, None, ("upper", "0.8749", "151.0"), "111.85"),
    (-14, "not_righted", None, None, ("upper", "0.8377", "100.8"), "94.39"),
    (-13, "righted", "0.7122", "1.0526", ("upper", "0.8375", "78.4"), "-3.62"),
    (-12, "righted", "0.6717", "0.9483", ("upper", "0.8477", "54.6"), "-4.19"),
    # §8.8 prints -7.4: the converged value is -7.3466 (also with 10x tighter tolerances and the reference
    # integrator; q̇W = 58°/s there, so -7.4 would latch 1 ms earlier than the printed 0.9380 s), i.e.
    # -7.35 rounded a second time. The test holds the two-decimal value.
    (-9, "righted", "0.5692", "0.8348", ("upper", "0.9380", "-7.35"), "-8.18"),
    (-6.73, "righted", "0.5069", "0.7898", ("lower", "1.1668", "-1.74"), "-6.85"),
    (-5.12, "righted", "0.4909", "0.7839", ("lower", "1.1371", "-1.78"), "-5.38"),
    (-3.77, "righted", "0.4766", "0.7787", ("lower", "1.1304", "-1.72"), "-4.91"),
    (-1, "righted", "0.4551", "0.7532", ("lower", "1.1479", "-1.41"), "-2.68"),
    (2, "righted", "0.4576", "0.7070", ("lower", "1.2007", "-1.08"), "-2.31"),
    (5, "righted", "0.4987", "0.7768", ("upper", "0.7450", "19.4"), "-5.36"),
    (6, "not_righted", None, None, None, "103.49"),
    (8, "not_righted", None, None, ("upper", "0.4357", "130.5"), "128.16"),
]


TIGHT = {"rtol": 1e-9, "atol": 1e-11, "max_step": 4e-4}   # §8.9: 10x tighter, the same digits


@pytest.mark.parametrize("tol", [{}, TIGHT], ids=["default", "tight"])
@pytest.mark.parametrize("row", MOTOR_TABLE, ids=[f"qC={r[0]}" for r in MOTOR_TABLE])
def test_motor_angle_table(model, row, tol):
    qC, outcome, tV, tU, latch, qmin = row
    r = model.simulate({"qC": D(qC)}, **tol)
    assert r.outcome == outcome
    for got, printed in ((r.t_vertical_s, tV), (r.t_righted_s, tU)):
        assert (not math.isfinite(got)) if printed is None else same(got, printed)
    if latch is None:
        assert r.latch_face is None and not r.latched
    else:
        assert r.latch_face == latch[0] and same(r.latch_time_s, latch[1]) and same(r.latch_angle_deg, latch[2])
    assert same(r.qW_min_deg, qmin)


def test_not_righted_capsized_starts(model):
    lat = model.simulate(start="latched")
    assert lat.outcome == "not_righted" and lat.start_latched and lat.latch_face is None
    assert same(lat.qW_min_deg, "180.49")
    fwd = model.simulate(start="forward")
    assert fwd.outcome == "not_righted" and same(fwd.qW_min_deg, "180.27")


def test_held_thrust_dives_after_a_lower_latch(model):
    r = model.simulate({"t_c": 100.0})
    assert r.outcome == "dive" and r.stop_reason == "dive"
    assert r.latch_face == "lower" and same(r.latch_time_s, "0.734") and same(r.latch_angle_deg, "-25.8")


def test_beyond_the_motor_angle_edges(model):
    """§8.8's text: just above +5.32° the wing passes vertical briefly (qW_min 80.8° at 5.33°) and falls
    back; at 7° the body latches on the upper face at qW = 118.7°."""
    r = model.simulate({"qC": D(5.33)})
    assert r.outcome == "not_righted" and math.isfinite(r.t_vertical_s) and same(r.qW_min_deg, "80.8")
    r = model.simulate({"qC": D(7.0)})
    assert r.outcome == "not_righted" and r.latch_face == "upper" and same(r.latch_angle_deg, "118.7")


def test_too_much_thrust_dives_then_tumbles(model):
    """§8.8: above the T_ss range the vehicle dives, and from 10.75 N it tumbles (over twice)."""
    assert model.simulate({"T_ss": 10.0}).outcome == "dive"
    r = model.simulate({"T_ss": 10.75})
    assert r.outcome == "tumble" and r.stop_reason == "t_end"
    assert abs(math.degrees(r.qW[-1]) + 180.0) < 5.0   # over twice: qW(t_end) ≈ −180°


def test_perturbed_starts_still_right(model):
    eq = capsized_state("hanging")
    t_U = []
    for dq in (-5.0, 5.0):
        z = eq.z0.copy()
        z[3] += D(dq)
        t_U.append(model.simulate(z0=z).t_righted_s)
    z = eq.z0.copy()
    z[3] = D(90.0) - z[2]  # body exactly vertical (not an equilibrium)
    t_U.append(model.simulate(z0=z).t_righted_s)
    assert all(0.761 - 5e-4 <= t <= 0.817 + 5e-4 for t in t_U), t_U


@pytest.mark.parametrize("name,printed,below,above", [
    ("qC", ("-13.79", "5.32"), "not_righted", "not_righted"),
    ("t_c", ("0.2705", "0.3742"), "not_righted", "dive"),
    ("T_ss", ("7.751", "9.829"), "not_righted", "dive"),
])
def test_acceptable_ranges_walked_and_bisected(model, name, printed, below, above):
    out = walk_range(model, name)
    rng = out["acceptable_range_deg"] if name == "qC" else out["acceptable_range"]
    assert same(rng[0], printed[0]) and same(rng[1], printed[1]), rng
    assert (out["below"], out["above"]) == (below, above)


def test_grid_range_of_the_cli_sweep(model):
    out = righting_range(model, "qC", D(-20), D(10), points=31)
    lo, hi = out["acceptable_range_deg"]
    assert abs(lo + 13.79) <= 0.02 and abs(hi - 5.32) <= 0.02
    assert list(out["table"]["outcome"].iloc[[0, 10, 27]]) == ["not_righted", "righted", "not_righted"]


def test_sensitivity_rows(model):
    """§8.8's ±10 % table for the impulse and L_WS (the equilibrium is solved again for each)."""
    nom = model.params()
    expect = {("t_c", 0.9): ("not_righted", None), ("t_c", 1.1): ("righted", "0.759"),
              ("T_ss", 0.9): ("not_righted", None), ("T_ss", 1.1): ("righted", "0.704"),
              ("L_WS", 0.9): ("righted", "0.718"), ("L_WS", 1.1): ("not_righted", None),
              ("S_B", 0.9): ("righted", "0.829"), ("S_B", 1.1): ("righted", "0.765")}
    for (name, f), (outcome, tU) in expect.items():
        r = model.simulate({name: nom[name].value * f})
        assert r.outcome == outcome, (name, f)
        if tU is not None:  # quoted to 1 ms; S_B -10 % gives 0.82850 s, 2 µs from the rounding edge
            assert abs(r.t_righted_s - float(tU)) <= 1e-3, (name, f, r.t_righted_s)
    t0 = model.simulate().t_righted_s
    for name in ("w_W", "e_W", "k", "b", "L_P", "w_B"):
        for f in (0.9, 1.1):
            r = model.simulate({name: nom[name].value * f})
            assert r.outcome == "righted" and abs(r.t_righted_s - t0) <= 4e-3 + 5e-4, (name, f)
