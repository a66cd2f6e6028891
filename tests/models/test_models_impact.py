"""Impact model (docs/model.md §3): the §3.2 table to 3 significant digits, cone geometry, effects."""

import math

import numpy as np
import pytest

from suwave_analysis.errors import ModelError
from suwave_analysis.models.effects.added_mass import AddedMass
from suwave_analysis.models.impact import ImpactModel, characteristic_points

# v, a_peak, t_peak, x_peak, plateau, a_C, x_max  (docs/model.md §3.2)
TABLE = [
    (2, 26.6, 0.2055, 0.360, None, 26.6, 0.360),
    (3, 35.2, 0.1766, 0.401, None, 35.2, 0.401),
    (4, 44.2, 0.1578, 0.439, None, 44.2, 0.439),
    (5, 52.9, 0.1445, 0.473, None, 52.9, 0.473),
    (6, 61.5, 0.1084, 0.483, 61.4, 61.4, 0.504),
    (7, 71.8, 0.0782, 0.450, 70.4, 69.4, 0.532),
    (8, 84.4, 0.0621, 0.424, 79.9, 77.0, 0.557),
    (9, 99.2, 0.0517, 0.405, 89.8, 84.2, 0.579),
    (10, 116.1, 0.0443, 0.391, 100.0, 91.1, 0.600),
]


def _sig3(x):
    return float(f"{x:.3g}")


@pytest.mark.parametrize("row", TABLE, ids=lambda r: f"v{r[0]}")
def test_table_3_2(row):
    v, a_pk, t_pk, x_pk, plateau, a_C, x_max = row
    r = ImpactModel().simulate(v0=float(v))
    assert _sig3(r.peak_decel_mps2) == _sig3(a_pk)
    assert round(r.t_peak_s, 4) == t_pk
    assert round(r.x_peak_m, 3) == x_pk
    assert _sig3(r.a_C_mps2) == _sig3(a_C)
    assert round(r.x_max_m, 3) == x_max
    if plateau is None:
        assert r.plateau_mps2 is None
    else:
        assert _sig3(r.plateau_mps2) == _sig3(plateau)
    assert round(r.peak_decel_mps2 / 9.81, 2) == pytest.approx(round(a_pk / 9.81, 2), abs=0.011)


def test_ten_mps_details_and_signals():
    r = ImpactModel().simulate(v0=10.0)
    assert round(r.t_C_s, 4) == 0.1101
    assert r.v_mps[-1] == pytest.approx(0.0, abs=1e-9)
    assert r.specific_force_mps2[0] == pytest.approx(0.0, abs=1e-9)  # free fall at entry reads 0
    np.testing.assert_allclose(r.specific_force_mps2 - r.a_dec_mps2, 9.81)
    df = r.to_pandas()
    assert list(df.columns) == ["x_m", "v_mps", "a_dec_mps2", "specific_force_mps2"]
    assert np.all(np.diff(df.index.values) > 0)


def test_fast_equals_reference():
    fast = ImpactModel().simulate(v0=7.0)
    ref = ImpactModel().simulate(v0=7.0, method="reference")
    assert fast.peak_decel_mps2 == pytest.approx(ref.peak_decel_mps2, rel=1e-7)
    assert fast.x_max_m == pytest.approx(ref.x_max_m, rel=1e-7)
    assert fast.t_C_s == pytest.approx(ref.t_C_s, rel=1e-7)


def test_cone_geometry_matches_its_equation():
    theta = math.radians(20.0)
    m = ImpactModel(geometry="cone")
    r = m.simulate({"cone_half_angle": theta}, v0=5.0)
    k2 = math.pi * math.tan(theta) ** 2
    # at C (v = 0) the drag vanishes: m a_dec = C_B rho g k2 x^3/3 - m g
    expect = (0.6 * 1000 * 9.81 * k2 * r.x_max_m ** 3 / 3 - 0.584 * 9.81) / 0.584
    assert r.a_C_mps2 == pytest.approx(expect, rel=1e-9)
    # and it differs from the wedge
    assert abs(r.x_max_m - ImpactModel().simulate(v0=5.0).x_max_m) > 0.01
    with pytest.raises(ModelError):
        ImpactModel(geometry="ellipsoid")  # sphere is a geometry now (tests/models/test_impact_sphere.py)


def test_wedge_point_c_identity():
    """C_B = m (a_C + g) / (rho g K x_C^2) recovers the parameter (docs/model.md §3.3)."""
    r = ImpactModel().simulate(v0=10.0)
    K = 0.01605 * math.tan(math.radians(60))
    assert 0.584 * (r.a_C_mps2 + 9.81) / (1000 * 9.81 * K * r.x_max_m ** 2) == pytest.approx(0.6, rel=1e-6)


def test_past_point_c_the_wing_rises():
    r = ImpactModel().simulate(v0=3.0, t_end=1.0)
    assert r.t_C_s == pytest.approx(0.1766, abs=1e-4)
    assert r.v_mps.min() < -0.1
    assert r.x_m[-1] < r.x_max_m


def test_added_mass_brakes_more_at_entry():
    base = ImpactModel().simulate(v0=10.0)
    am = (ImpactModel() + AddedMass).simulate(v0=10.0)
    assert am.x_max_m < base.x_max_m
    # with mu_a = 0 it is the base model exactly
    zero = (ImpactModel() + AddedMass).simulate({"added_mass.mu_a": 0.0}, v0=10.0)
    assert zero.peak_decel_mps2 == pytest.approx(base.peak_decel_mps2, rel=1e-12)
    ref = (ImpactModel() + AddedMass).simulate(v0=10.0, method="reference")
    assert ref.x_max_m == pytest.approx(am.x_max_m, rel=1e-7)


def test_characteristic_points_low_speed_has_no_plateau():
    t = np.linspace(0, 0.1, 11)
    pts = characteristic_points(t, t * 100, 0.1, 10.0)
    assert pts["B"] is None and pts["A"] == (0.1, 10.0)


def test_bad_velocity():
    with pytest.raises(ModelError):
        ImpactModel().simulate(v0=0.0)


def test_pure_rhs_interface():
    m = ImpactModel()
    dz = m.rhs(0.0, [0.0, 10.0])
    assert dz[0] == 10.0 and dz[1] == pytest.approx(9.81)  # free fall at entry
    K = 0.01605 * math.tan(math.radians(60))
    dz = m.rhs(0.0, [0.3, 2.0])
    expect = 9.81 - (0.6 * 1000 * 9.81 * K * 0.09 + 50 * 2 * K * 0.3 * 4.0) / 0.584
    assert dz[1] == pytest.approx(expect, rel=1e-12)


def test_t_eval_matches_the_default_grid():
    m = ImpactModel()
    full = m.simulate(v0=6.0)
    te = full.t_s[[5, 100, 700]]
    sub = m.simulate(v0=6.0, t_eval=te[::-1])  # any order
    np.testing.assert_allclose(sub.x_m[::-1], full.x_m[[5, 100, 700]], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(sub.a_dec_mps2[::-1], full.a_dec_mps2[[5, 100, 700]], rtol=1e-8)
    assert sub.peak_decel_mps2 == full.peak_decel_mps2  # points always come from the 0.1 ms grid
