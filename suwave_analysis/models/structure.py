"""Wing root stress in a dive (docs/model.md §4): the half wing as a foam cantilever.

    M_root = m a_max l / 4,    sigma_root = 3 m a_max l / (2 e c^2)        (in-plane, chordwise)
    sigma_normal = 3 m a_max l / (2 c e^2)                                 (load normal to the wing)

>>> r = root_stress(116.1)
>>> round(r.moment_Nm, 2), round(r.stress_pa / 1e3), round(r.safety_factor, 1)
(6.78, 63, 4.7)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ..errors import ModelError
from .params import Parameter, Parameters

__all__ = ["structure_params", "root_stress", "RootStress"]


def structure_params() -> Parameters:
    """l, c, e, m and the foam strength of docs/model.md §4."""
    return Parameters([
        Parameter("m", 0.584, "kg", 1e-3, 100.0, doc="vehicle mass", source="Table I (m_W + m_B)"),
        Parameter("l", 0.40, "m", 1e-3, 10.0, doc="semi-span (cantilever length)", source="ASSUMPTION (docs/model.md §4)"),
        Parameter("c", 0.20, "m", 1e-3, 10.0, doc="mean chord (in-plane section depth)",
                  source="ASSUMPTION (docs/model.md §4)"),
        Parameter("e", 0.01605, "m", 1e-4, 1.0, doc="wing thickness", source="ASSUMPTION (docs/model.md §3.1)"),
        Parameter("strength", 0.30e6, "Pa", 1.0, 1e10, doc="foam (EPP/EPS) bending strength",
                  source="ASSUMPTION (docs/model.md §4)"),
    ])


@dataclass(frozen=True)
class RootStress:
    """Root bending of the half wing.

    Attributes
    ----------
    a_max_mps2 : float  peak deceleration [m/s^2]
    moment_Nm : float   root bending moment [N m]
    stress_pa : float   in-plane root stress [Pa]
    safety_factor : float   strength / stress_pa [1]
    stress_normal_pa : float   root stress if the load acted normal to the wing [Pa]
    safety_factor_normal : float
    """

    a_max_mps2: float
    moment_Nm: float
    stress_pa: float
    safety_factor: float
    stress_normal_pa: float
    safety_factor_normal: float

    def to_dict(self) -> dict[str, float]:
        """The stresses as a dict."""
        return asdict(self)


def root_stress(a_max: float, m: float = 0.584, l: float = 0.40, c: float = 0.20, e: float = 0.01605,
                strength: float = 0.30e6) -> RootStress:
    """Root moment, stress and safety factor for a peak deceleration ``a_max`` [m/s^2].

    Parameters
    ----------
    a_max : float
        Peak deceleration [m/s^2] (e.g. :attr:`ImpactResult.peak_decel_mps2`).
    m : float
        Vehicle mass [kg].
    l, c, e : float
        Semi-span, mean chord and thickness [m].
    strength : float
        Foam bending strength [Pa].

    Returns
    -------
    RootStress
        The root moment, stress and safety factor.
    """
    for name, val in (("m", m), ("l", l), ("c", c), ("e", e), ("strength", strength)):
        if not val > 0:
            raise ModelError(f"root_stress: {name} must be > 0, found {val!r}")
    moment = m * a_max * l / 4.0
    sigma = 3.0 * m * a_max * l / (2.0 * e * c * c)
    sigma_n = 3.0 * m * a_max * l / (2.0 * c * e * e)
    inf = float("inf")
    return RootStress(float(a_max), moment, sigma, strength / sigma if sigma > 0 else inf,
                      sigma_n, strength / sigma_n if sigma_n > 0 else inf)
