"""Which missing marker frames are the water's doing: a marker below the surface is not seen (docs/model.md §6).

Vicon cannot see through water, so a marker under the surface is a gap by design, not a capture drop-out.
Whether a missing marker is under water is decided per frame from the geometry of docs/model.md §2.1 and §6,
with no threshold: both bodies are rigid, move in the vertical plane of the lab's X and Z axes (§6: X along
x̂N, Z up, Y = −ẑN out of the plane) and hinge at the pivot Wo, the origin of every marker's body
coordinates (u, v). The waterline is the model's y = 0, at the lab height ``water_level_mm`` (§6). The
capture frame's yaw about the vertical is estimated from the data (:func:`capture_yaw`), as the kinds fit it.

For each frame and body:

1. two or more visible markers of the body at distinct (u, v) give its pose (the Procrustes rotation the
   kinds measure angles with, :func:`~suwave_analysis.kinds.takeoff.body_angle`, and the origin), and so the
   height of each of its hidden markers;
2. otherwise the visible markers (one, or several at one (u, v)) and the pivot (from the other body's pose) give it;
3. a body with no visible marker and a known pivot is under water when some orientation about the pivot puts
   all its markers below the surface at once (the pose cannot be measured, but it can be consistent with
   the water and nothing else);
4. anything else (no pose, no pivot) is left unexplained.

A hidden marker is *submerged* (an explained gap) when its reconstructed centre is below the surface by
more than its radius would reach (``radius_mm`` of the marker set, 0 when it declares none: the centre).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..kinds.takeoff import YAW_BOUND, body_angle, marker_set

__all__ = ["MarkerGaps", "marker_gaps", "capture_yaw"]


@dataclass(frozen=True)
class MarkerGaps:
    """The gaps of one marker.

    Attributes
    ----------
    name : str
        The marker (as in the marker set).
    missing : ndarray of bool, shape (n,)
        Frames where the marker is not seen.
    submerged : ndarray of bool, shape (n,)
        Missing frames explained by the water (a subset of ``missing``).
    height_m : ndarray, shape (n,)
        Reconstructed height of the marker's centre above the surface [m] where its body's pose is known
        (NaN elsewhere, and where the marker is seen).
    """

    name: str
    missing: np.ndarray
    submerged: np.ndarray
    height_m: np.ndarray

    @property
    def unexplained(self) -> np.ndarray:
        """Missing frames the water does not explain: capture drop-outs."""
        return self.missing & ~self.submerged


def marker_gaps(pos: Mapping[str, np.ndarray], config_markers: Mapping[str, Any] | None = None,
                water_level_m: float = 0.0) -> dict[str, MarkerGaps]:
    """Split every marker's missing frames into submerged (explained) and unexplained ones.

    Parameters
    ----------
    pos : mapping of str to ndarray, shape (n, 3)
        Lab positions X, Y, Z [m] of the markers of the file, NaN where not seen; names as in the marker set.
    config_markers : mapping, optional
        The trial's ``markers`` table (docs/model.md §6 defaults plus ``[markers.NAME]`` overrides).
    water_level_m : float
        Lab height of the water surface [m] (the sidecar's ``water_level_mm``).

    Returns
    -------
    dict of str to MarkerGaps
        One entry per marker of ``pos`` that the marker set places on a body.
    """
    mset = {m: spec for m, spec in marker_set(config_markers).items() if m in pos}
    radius = {m: float((config_markers or {}).get(m, {}).get("radius_mm", 0.0)) * 1e-3 for m in mset}
    if not mset:
        return {}
    n = next(iter(pos.values())).shape[0]
    yaw = capture_yaw(pos)
    c, s = np.cos(yaw), np.sin(yaw)
    plane = {m: np.column_stack([c * pos[m][:, 0] + s * pos[m][:, 1], pos[m][:, 2] - water_level_m])
             for m in mset}  # (x, y) of §2.1, up to a constant horizontal offset
    bodies = sorted({spec[0] for spec in mset.values()})
    names = {b: [m for m in mset if mset[m][0] == b] for b in bodies}
    uv = {b: np.array([mset[m][1:3] for m in names[b]]) for b in bodies}
    pts = {b: np.stack([plane[m] for m in names[b]], axis=1) for b in bodies}
    theta = {b: body_angle(uv[b], pts[b]) for b in bodies}
    origin = {b: _origin(uv[b], pts[b], theta[b]) for b in bodies}
    for b in bodies:  # visible markers at one (u, v) only, and the pivot from the other body
        pivot = _pivot(origin, b)
        vis = np.isfinite(pts[b][..., 0])
        one = np.isnan(theta[b]) & vis.any(axis=1) & np.isfinite(pivot[:, 0])
        for i in np.flatnonzero(one):
            k = np.flatnonzero(vis[i])
            u_k, p_k = uv[b][k].mean(axis=0), pts[b][i, k].mean(axis=0)  # one point: pose NaN means one (u, v)
            if np.hypot(*u_k) == 0.0:
                continue
            d = p_k - pivot[i]
            theta[b][i] = np.arctan2(d[1], d[0]) - np.arctan2(u_k[1], u_k[0])
            origin[b][i] = pivot[i]
    out: dict[str, MarkerGaps] = {}
    for b in bodies:
        c, s = np.cos(theta[b]), np.sin(theta[b])
        r = np.array([radius[m] for m in names[b]])
        heights = origin[b][:, 1:2] + uv[b][None, :, 0] * s[:, None] + uv[b][None, :, 1] * c[:, None]
        pivot = _pivot(origin, b)
        hidden = ~np.isfinite(pts[b][..., 0]).any(axis=1) & np.isnan(theta[b]) & np.isfinite(pivot[:, 1])
        can_sink = np.zeros(n, dtype=bool)
        can_sink[hidden] = [_can_all_sink(py, uv[b], r) for py in pivot[hidden, 1]]
        for k, m in enumerate(names[b]):
            missing = ~np.isfinite(pos[m]).all(axis=1)
            below = np.isfinite(heights[:, k]) & (heights[:, k] < r[k])
            h = np.where(missing, heights[:, k], np.nan)
            out[m] = MarkerGaps(m, missing, missing & (below | can_sink), h)
    return out


def capture_yaw(pos: Mapping[str, np.ndarray]) -> float:
    """The capture frame's yaw ψ [rad] about the vertical, from the markers' horizontal tracks.

    In the plane of motion a marker's out-of-plane coordinate ``sin ψ X − cos ψ Y`` is constant (its body
    offset z plus the frame offset), so ψ minimises its variance over time, pooled over the markers: a
    sinusoid in 2ψ, minimised exactly within the kinds' bound ±:data:`~suwave_analysis.kinds.takeoff.YAW_BOUND`
    (without horizontal motion it is flat, and any ψ in the bound is as good).

    Parameters
    ----------
    pos : mapping
        Marker name -> ``(n, 3)`` lab positions (X, Y horizontal, Z up) [m], NaN where unseen; a marker seen
        in fewer than two frames is ignored.

    Returns
    -------
    float
        ψ [rad], within ±``YAW_BOUND`` (the smallest |ψ| among equally good ones).
    """
    sxx = sxy = syy = 0.0
    for p in pos.values():
        ok = np.isfinite(p[:, :2]).all(axis=1)
        if ok.sum() < 2:
            continue
        d = p[ok, :2] - p[ok, :2].mean(axis=0)
        sxx, sxy, syy = sxx + d[:, 0] @ d[:, 0], sxy + d[:, 0] @ d[:, 1], syy + d[:, 1] @ d[:, 1]
    # J(ψ) = sxx sin²ψ − 2 sxy sinψ cosψ + syy cos²ψ = (sxx + syy)/2 − ((sxx − syy) cos 2ψ + 2 sxy sin 2ψ)/2:
    # least at 2ψ = atan2(2 sxy, sxx − syy) (mod 2π); within the bound, there or at an end of it
    best = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    cands = [-YAW_BOUND, YAW_BOUND, best, best - np.pi, best + np.pi]
    inside = [float(q) for q in cands if abs(q) <= YAW_BOUND]

    def cost(q: float) -> float:
        return sxx * np.sin(q) ** 2 - 2.0 * sxy * np.sin(q) * np.cos(q) + syy * np.cos(q) ** 2

    return min(inside, key=lambda q: (cost(q), abs(q)))


def _origin(uv: np.ndarray, pts: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Body origin (the pivot) per frame from the visible markers and the angle: mean(p) − R(θ) mean(uv)."""
    vis = np.isfinite(pts[..., 0])
    cnt = vis.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mu_p = np.where(vis[..., None], pts, 0.0).sum(axis=1) / cnt[:, None]
        mu_u = (vis.astype(float) @ uv) / cnt[:, None]
    c, s = np.cos(theta), np.sin(theta)
    out = np.column_stack([mu_p[:, 0] - (c * mu_u[:, 0] - s * mu_u[:, 1]),
                           mu_p[:, 1] - (s * mu_u[:, 0] + c * mu_u[:, 1])])
    out[~np.isfinite(theta)] = np.nan
    return out


def _pivot(origin: Mapping[str, np.ndarray], body: str) -> np.ndarray:
    """The pivot per frame as the other bodies' poses give it (NaN where none is known)."""
    others = [o for b, o in origin.items() if b != body]
    if not others:
        return np.full_like(origin[body], np.nan)
    with np.errstate(invalid="ignore"):
        stack = np.stack(others)
        cnt = np.isfinite(stack[..., 0]).sum(axis=0)
        return np.where(cnt[:, None] > 0, np.nansum(stack, axis=0) / np.maximum(cnt, 1)[:, None], np.nan)


def _can_all_sink(pivot_y: float, uv: np.ndarray, radius: np.ndarray) -> bool:
    """Whether some rotation about a pivot at height ``pivot_y`` puts every marker (u, v) below its radius.

    Marker k is at height ``pivot_y + ρ_k sin(θ + φ_k)``; below ``r_k`` on an open arc of θ centred where it
    points straight down. Open arcs on a circle meet iff a point just after the latest-starting one is in all.
    """
    rho = np.hypot(uv[:, 0], uv[:, 1])
    phi = np.arctan2(uv[:, 1], uv[:, 0])
    arcs = []
    for rk, pk, lim in zip(rho, phi, radius):
        a = (lim - pivot_y) / rk if rk > 0 else (np.inf if pivot_y < lim else -np.inf)
        if a <= -1.0:
            return False  # this marker stays at or above the surface whatever the orientation
        if a < 1.0:
            half = np.pi / 2 + np.arcsin(a)  # sin(θ + φ) < a around θ + φ = −π/2
            arcs.append((-np.pi / 2 - pk - half, 2 * half))
    if not arcs:
        return True
    eps = 1e-9
    for start, _ in arcs:
        x = start + eps
        if all(((x - s0) % (2 * np.pi)) < w for s0, w in arcs):
            return True
    return False
