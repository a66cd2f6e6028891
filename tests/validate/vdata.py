"""Small campaigns written from a known truth, into which single defects are injected."""

from __future__ import annotations

from pathlib import Path

import numpy as np

G0 = 9.80665  # what a logger means by 1 g


def write_drop(path: Path, *, rate: float = 512.0, n: int = 1024, entry_s: float = 0.8, seed: int = 0,
               times: np.ndarray | None = None, clip_g: float | None = None, rows: slice | None = None,
               sidecar: str | None = 'impact_velocity_mps = 6.0\n', declared_hz: float | None | str = "rate",
               comments: tuple[str, ...] = ()) -> Path:
    """A drop: free fall (0 g), entry, a braking pulse of ~6 g, then rest at 1 g.

    The file declares ``declared_hz`` in a ``# sample_rate_hz`` comment (by default the true ``rate``; None: no
    declaration); ``comments`` are further ``# key: value`` lines.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate if times is None else times
    a = np.where(t < entry_s, 0.0, 1.0)
    pulse = (t >= entry_s) & (t < entry_s + 0.15)
    a = a + np.where(pulse, 5.0 * np.sin(np.pi * (t - entry_s) / 0.15), 0.0)
    if clip_g is not None:
        a = np.minimum(a, clip_g)
    ax = a + rng.normal(0, 0.01, t.size)
    ay, az = rng.normal(0, 0.01, t.size), rng.normal(0, 0.01, t.size)
    if clip_g is not None:
        ax = np.minimum(ax, clip_g)
    sel = slice(None) if rows is None else rows
    declared = rate if declared_hz == "rate" else declared_hz
    lines = ([] if declared is None else [f"# sample_rate_hz: {declared:g}"]) + [f"# {c}" for c in comments]
    lines += ["t_s,a_x [g],a_y [g],a_z [g]"]
    lines += [f"{ti:.6f},{x:.5f},{y:.5f},{z:.5f}" for ti, x, y, z in
              zip(t[sel], ax[sel], ay[sel], az[sel])]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    if sidecar is not None:
        path.with_suffix(".toml").write_text(sidecar, encoding="utf-8")
    return path


def write_stand(path: Path, *, T_ss: float = 8.5, seed: int = 0, fs: float = 1000.0, dur: float = 2.5,
                t_cmd: float = 0.5) -> Path:
    """A plain `t_s,command,thrust_N` stand log with a full-throttle step at ``t_cmd``."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(dur * fs)) / fs
    cmd = (t >= t_cmd).astype(float)
    s = np.clip(t - t_cmd - 0.05, 0, None)
    thrust = np.where(t >= t_cmd + 0.05, T_ss * (1 - np.exp(-s / 0.1)), 0.0) + rng.normal(0, 0.02, t.size)
    lines = ["t_s,command,thrust_N"] + [f"{a:.4f},{c:.0f},{b:.5f}" for a, c, b in zip(t, cmd, thrust)]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
